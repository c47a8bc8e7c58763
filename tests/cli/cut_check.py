"""Reads cshell layout outputs back (python3 stdlib only) and checks them.

usage: cut_check.py svg|dxf DESIGN.json CSV SHEETW SHEETH CUT_COLOUR ENGRAVE_COLOUR FILE...
  Each FILE is one sheet's cut file. Checks: every joint of the design has a hole on exactly two
  beams (one of each family) carrying its ID, beams named A1.., B1.. per family, every sheet within
  the bed (SHEETW x SHEETH mm, 0 0: unbounded), no live text, the layers and their colours, and
  that the beam list's bounding boxes are the files' own (one coordinate convention).
usage: cut_check.py list DESIGN.json ASSEMBLY.csv
  The assembly list: every joint twice, holes in order along each beam.
usage: cut_check.py notext FILE.svg
usage: cut_check.py apart GAP FILE.svg...
  Nesting: on every sheet, every outline at least GAP mm (less the files' 1e-4 mm rounding) from
  the sheet's edges and from every other outline (exact, edge by edge), none inside another.
"""
import csv, json, math, re, sys
import xml.etree.ElementTree as E

NS = "{http://www.w3.org/2000/svg}"
LABEL = "{http://www.inkscape.org/namespaces/inkscape}label"
ACI = {1: (255, 0, 0), 2: (255, 255, 0), 3: (0, 255, 0), 4: (0, 255, 255), 5: (0, 0, 255), 6: (255, 0, 255),
       7: (255, 255, 255)}


def fail(msg):
    print("cut_check: " + msg)
    sys.exit(1)


def design_joints(path):
    """Joint IDs as the linkage numbers them: nodes on two curves, in node order; curve families."""
    d = json.load(open(path))
    cv = d["curves"]
    on = {}
    for c in cv:
        for n in c:
            on[n] = on.get(n, 0) + 1
    joints = sorted(n for n in on if on[n] == 2)
    fam = [-1] * len(cv)
    fam[0] = 0
    todo = [0]
    while todo:
        c = todo.pop()
        for o in range(len(cv)):
            if fam[o] < 0 and set(cv[c]) & set(cv[o]):
                fam[o] = 1 - fam[c]
                todo.append(o)
    return {n: j for j, n in enumerate(joints)}, fam, cv


def expected_names(fam):
    names, k = [], [0, 0]
    for f in fam:
        k[f] += 1
        names.append("AB"[f] + str(k[f]))
    return names


def nums(d):
    return [float(v) for v in re.findall(r"-?\d+(?:\.\d+)?(?:e-?\d+)?", d)]


def check_holes(holes, fam, cv, jid, names):
    """holes: {beam name: [joint IDs]}: every joint on exactly two beams, one per family, as designed."""
    where = {}
    for beam, ids in holes.items():
        for j in ids:
            where.setdefault(j, []).append(beam)
    if sorted(where) != sorted(jid.values()):
        fail("joint IDs on the holes %s, the design has %d joints" % (sorted(where)[:8], len(jid)))
    for j, beams in where.items():
        if len(beams) != 2 or sorted(b[0] for b in beams) != ["A", "B"]:
            fail("joint %d is on beams %s (want one A and one B)" % (j, beams))
    for c, nodes in enumerate(cv):  # the IDs are the design's own joints of that curve
        want = sorted(jid[n] for n in nodes if n in jid)
        if sorted(holes.get(names[c], [])) != want:
            fail("beam %s holes %s, want %s" % (names[c], sorted(holes.get(names[c], [])), want))


def check_csv_boxes(csv_path, boxes):
    rows = {r["label"]: r for r in csv.DictReader(open(csv_path))}
    for name, (x0, y0, x1, y1, sheet) in boxes.items():
        r = rows[name]
        got = [float(r[k]) for k in ("xmin_mm", "ymin_mm", "xmax_mm", "ymax_mm")]
        if max(abs(a - b) for a, b in zip(got, (x0, y0, x1, y1))) > 2e-3 or int(r["sheet"]) != sheet:
            fail("beam %s: beam list box %s sheet %s, cut file %s sheet %d" % (name, got, r["sheet"],
                                                                           (x0, y0, x1, y1), sheet))
    if sorted(rows) != sorted(boxes):
        fail("beam list %s, cut files %s" % (sorted(rows), sorted(boxes)))


def in_bed(name, box, w, h, fw, fh):
    x0, y0, x1, y1 = box
    if w > 0 and (abs(fw - w) > 1e-3 or abs(fh - h) > 1e-3):
        fail("sheet is %g x %g mm, the bed %g x %g" % (fw, fh, w, h))
    if x0 < -1e-6 or y0 < -1e-6 or x1 > fw + 1e-6 or y1 > fh + 1e-6:
        fail("beam %s (%s) is outside the %g x %g mm sheet" % (name, box, fw, fh))


def check_svg(args):
    design, csv_path, w, h, cut, engrave = args[:6]
    w, h = float(w), float(h)
    jid, fam, cv = design_joints(design)
    names = expected_names(fam)
    holes, boxes = {}, {}
    for k, path in enumerate(args[6:]):
        text = open(path).read()
        if "<text" in text:
            fail(path + ": live text")
        root = E.fromstring(text)
        fw, fh = float(root.get("width")[:-2]), float(root.get("height")[:-2])
        vb = [float(v) for v in root.get("viewBox").split()]
        if abs(vb[2] - fw) > 1e-6 or abs(vb[3] - fh) > 1e-6:
            fail(path + ": 1 user unit is not 1 mm")
        sheet = root.find(NS + "g")
        if sheet.get("transform") != "matrix(1 0 0 -1 0 %.4f)" % fh:
            fail(path + ": the sheet group does not flip y (coordinates y up): " + str(sheet.get("transform")))
        layers = {g.get("id"): g for g in sheet.findall(NS + "g")}
        if sorted(layers) != ["cut", "engrave", "score"] or any(g.get(LABEL) != i for i, g in layers.items()):
            fail(path + ": layers " + str(sorted(layers)))
        if layers["cut"].get("stroke") != cut or layers["cut"].get("fill") != "none":
            fail(path + ": cut layer stroke %s, want %s" % (layers["cut"].get("stroke"), cut))
        if layers["engrave"].get("fill") != engrave:
            fail(path + ": engrave layer fill %s, want %s" % (layers["engrave"].get("fill"), engrave))
        here = []
        for g in layers["cut"].findall(NS + "g"):
            name = g.get("id")[5:]
            here.append(name)
            outline = g.find(NS + "path")
            d = outline.get("d").split()
            if d[0] != "M" or d[-1] != "Z":
                fail("beam %s: the outline is not closed" % name)
            v = nums(outline.get("d"))
            xs, ys = v[0::2], v[1::2]
            boxes[name] = (min(xs), min(ys), max(xs), max(ys), k + 1)
            in_bed(name, boxes[name][:4], w, h, fw, fh)
            holes[name] = []
            for c in g.findall(NS + "circle"):
                m = re.fullmatch(r"joint_(\d+)_" + name, c.get("id"))
                if not m:
                    fail("hole id " + c.get("id"))
                holes[name].append(int(m.group(1)))
        labels = [p.get("id") for p in layers["engrave"].findall(NS + "path")]
        for p in layers["engrave"].findall(NS + "path"):
            if len(nums(p.get("d"))) < 6:
                fail("label %s has no outline" % p.get("id"))
        for name in here:
            if "label_" + name not in labels:
                fail("beam %s has no engraved name" % name)
    if sorted(holes) != sorted(names):
        fail("beams %s, want %s" % (sorted(holes), sorted(names)))
    check_holes(holes, fam, cv, jid, names)
    check_csv_boxes(csv_path, boxes)


def dxf_pairs(path):
    lines = open(path).read().split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    if len(lines) % 2:
        fail(path + ": odd number of lines")
    return [(int(lines[i].strip()), lines[i + 1].strip()) for i in range(0, len(lines), 2)]


def dxf_read(path):
    """Layers {name: colour}, header {var: [values]}, entities [(type, {code: [values]}, vertices)]."""
    pairs = dxf_pairs(path)
    header, layers, ents, section = {}, {}, [], None
    i = 0
    while i < len(pairs):
        code, val = pairs[i]
        if code == 0 and val == "SECTION":
            section = pairs[i + 1][1]
            i += 2
            continue
        if code == 9 and section == "HEADER":
            var, vals, i = val, [], i + 1
            while i < len(pairs) and pairs[i][0] not in (0, 9):
                vals.append(pairs[i][1])
                i += 1
            header[var] = vals
            continue
        if code == 0 and section in ("TABLES", "ENTITIES") and val not in ("ENDSEC", "TABLE", "ENDTAB", "EOF"):
            group, i = {}, i + 1
            while i < len(pairs) and pairs[i][0] != 0:
                group.setdefault(pairs[i][0], []).append(pairs[i][1])
                i += 1
            if section == "TABLES" and val == "LAYER":
                layers[group[2][0]] = int(group[62][0])
            elif section == "ENTITIES":
                if val == "VERTEX":
                    ents[-1][2].append((float(group[10][0]), float(group[20][0])))
                elif val != "SEQEND":
                    ents.append((val, group, []))
            continue
        i += 1
    return header, layers, ents


def nearest_aci(hexcol):
    r, g, b = int(hexcol[1:3], 16), int(hexcol[3:5], 16), int(hexcol[5:7], 16)
    return min(ACI, key=lambda k: (ACI[k][0] - r) ** 2 + (ACI[k][1] - g) ** 2 + (ACI[k][2] - b) ** 2)


def check_dxf(args):
    design, csv_path, w, h, cut, engrave = args[:6]
    w, h = float(w), float(h)
    jid, fam, cv = design_joints(design)
    names = expected_names(fam)
    boxes, nholes, total_polys = {}, 0, 0
    rows = list(csv.DictReader(open(csv_path)))
    for k, path in enumerate(args[6:]):
        header, layers, ents = dxf_read(path)
        if header.get("$ACADVER") != ["AC1009"] or header.get("$INSUNITS") != ["4"]:
            fail(path + ": not R12 in mm")
        fw, fh = float(header["$EXTMAX"][0]), float(header["$EXTMAX"][1])
        if layers.get("CUT") != nearest_aci(cut) or layers.get("ENGRAVE") != nearest_aci(engrave) or "SCORE" not in layers:
            fail(path + ": layers %s (cut %s, engrave %s)" % (layers, cut, engrave))
        types = {e[0] for e in ents}
        if "TEXT" in types or "MTEXT" in types or types - {"POLYLINE", "CIRCLE"}:
            fail(path + ": entity types %s (no live text)" % sorted(types))
        cuts = [e for e in ents if e[0] == "POLYLINE" and e[1][8][0] == "CUT"]
        strokes = [e for e in ents if e[0] == "POLYLINE" and e[1][8][0] == "ENGRAVE"]
        circles = [e for e in ents if e[0] == "CIRCLE"]
        if any(e[1][8][0] != "CUT" for e in circles) or any(int(e[1][70][0]) != 1 for e in cuts):
            fail(path + ": holes and outlines must be closed cuts on CUT")
        if any(int(e[1][70][0]) != 0 or len(e[2]) < 2 for e in strokes):
            fail(path + ": engraving strokes are open polylines")
        sheet_rows = [r for r in rows if int(r["sheet"]) == k + 1]
        if len(cuts) != len(sheet_rows):
            fail(path + ": %d outlines, beam list has %d on this sheet" % (len(cuts), len(sheet_rows)))
        for e in cuts:
            xs, ys = [p[0] for p in e[2]], [p[1] for p in e[2]]
            box = (min(xs), min(ys), max(xs), max(ys))
            in_bed("?", box, w, h, fw, fh)
            match = [r for r in sheet_rows if max(abs(float(r[c]) - b) for c, b in
                                                   zip(("xmin_mm", "ymin_mm", "xmax_mm", "ymax_mm"), box)) < 2e-3]
            if len(match) != 1:
                fail(path + ": an outline's box %s is not in the beam list" % (box,))
            boxes[match[0]["label"]] = box
        # every hole has an engraved ID next to it (within the beam width plus the label's length)
        pts = [p for e in strokes for p in e[2]]
        for c in circles:
            x, y, r = float(c[1][10][0]), float(c[1][20][0]), float(c[1][40][0])
            if not any(math.hypot(p[0] - x, p[1] - y) < r + 20 for p in pts):
                fail(path + ": no engraving near the hole at %g, %g" % (x, y))
        nholes += len(circles)
        total_polys += len(cuts)
    if sorted(boxes) != sorted(names) or total_polys != len(names):
        fail("beams %s, want %s" % (sorted(boxes), sorted(names)))
    if nholes != 2 * len(jid):
        fail("%d holes, want %d" % (nholes, 2 * len(jid)))


def check_list(args):
    jid, fam, cv = design_joints(args[0])
    names = expected_names(fam)
    rows = list(csv.DictReader(open(args[1])))
    if list(rows[0].keys()) != "beam,label,family,hole,joint,s_mm,x_mm,y_mm".split(","):
        fail("assembly list header " + str(list(rows[0].keys())))
    seen = {}
    for r in rows:
        seen.setdefault(int(r["joint"]), []).append(r["label"])
    if sorted(seen) != sorted(jid.values()) or any(len(v) != 2 for v in seen.values()):
        fail("joints in the assembly list: %d, want each of %d twice" % (len(seen), len(jid)))
    for c, nodes in enumerate(cv):
        mine = [r for r in rows if r["label"] == names[c]]
        want = [jid[n] for n in nodes if n in jid]  # the design's order along the curve
        if [int(r["joint"]) for r in mine] != want:
            fail("beam %s holes %s, want %s" % (names[c], [r["joint"] for r in mine], want))
        s = [float(r["s_mm"]) for r in mine]
        if [int(r["hole"]) for r in mine] != list(range(1, len(mine) + 1)) or s != sorted(s):
            fail("beam %s: holes not in order along it" % names[c])
    d = json.load(open(args[0]))  # positions: the joints' nodes, in mm
    for r in rows:
        node = [n for n, j in jid.items() if j == int(r["joint"])][0]
        x, y = 1e3 * d["nodes"][node][0], 1e3 * d["nodes"][node][1]
        if math.hypot(float(r["x_mm"]) - x, float(r["y_mm"]) - y) > 2e-3:
            fail("joint %s at %s, %s; its node is at %g, %g" % (r["joint"], r["x_mm"], r["y_mm"], x, y))


def check_notext(args):
    text = open(args[0]).read()
    root = E.fromstring(text)
    if root.tag != NS + "svg" or "<text" in text or any(True for _ in root.iter(NS + "text")):
        fail(args[0] + ": not SVG, or live text")
    if not any(True for _ in root.iter(NS + "path")):
        fail(args[0] + ": nothing drawn")


def seg_distance(a, b, c, d):
    """Distance between segments ab and cd: 0 when they cross, else the nearest endpoint pair."""
    def side(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    if side(a, b, c) * side(a, b, d) < 0 and side(c, d, a) * side(c, d, b) < 0:
        return 0.0

    def to_seg(p, q, r):
        ex, ey = r[0] - q[0], r[1] - q[1]
        ll = ex * ex + ey * ey
        t = 0.0 if ll == 0 else max(0.0, min(1.0, ((p[0] - q[0]) * ex + (p[1] - q[1]) * ey) / ll))
        return math.hypot(q[0] + t * ex - p[0], q[1] + t * ey - p[1])

    return min(to_seg(a, c, d), to_seg(b, c, d), to_seg(c, a, b), to_seg(d, a, b))


def inside(poly, p):
    n, odd = len(poly), False
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        if (a[1] <= p[1]) != (b[1] <= p[1]) and a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]) > p[0]:
            odd = not odd
    return odd


def check_apart(args):
    gap, tol = float(args[0]), 2e-4
    for path in args[1:]:
        root = E.fromstring(open(path).read())
        fw, fh = float(root.get("width")[:-2]), float(root.get("height")[:-2])
        cut = [g for g in root.find(NS + "g").findall(NS + "g") if g.get("id") == "cut"][0]
        polys = {}
        for g in cut.findall(NS + "g"):
            v = nums(g.find(NS + "path").get("d"))
            polys[g.get("id")[5:]] = list(zip(v[0::2], v[1::2]))
        cell, bins = max(gap, 1.0), {}
        for name, pts in polys.items():
            xs, ys = [p[0] for p in pts], [p[1] for p in pts]
            if min(xs) < gap - tol or min(ys) < gap - tol or max(xs) > fw - gap + tol or max(ys) > fh - gap + tol:
                fail("%s: beam %s is within the %g mm margin of the %g x %g mm sheet" % (path, name, gap, fw, fh))
            for i in range(len(pts)):  # each edge in the bins its box grown by half the gap covers
                a, b = pts[i], pts[(i + 1) % len(pts)]
                x0, x1 = int((min(a[0], b[0]) - gap / 2) // cell), int((max(a[0], b[0]) + gap / 2) // cell)
                y0, y1 = int((min(a[1], b[1]) - gap / 2) // cell), int((max(a[1], b[1]) + gap / 2) // cell)
                for x in range(x0, x1 + 1):
                    for y in range(y0, y1 + 1):
                        bins.setdefault((x, y), []).append((name, a, b))
        closest, seen = math.inf, set()
        for edges in bins.values():  # two edges closer than the gap share a bin
            for i, (n1, a, b) in enumerate(edges):
                for n2, c, d in edges[i + 1:]:
                    if n1 == n2 or (a, b, c, d) in seen:
                        continue
                    seen.add((a, b, c, d))
                    dist = seg_distance(a, b, c, d)
                    closest = min(closest, dist)
                    if dist < gap - tol:
                        fail("%s: beams %s and %s are %.4f mm apart, closer than the %g mm gap" % (path, n1, n2, dist, gap))
        for n1, p1 in polys.items():
            for n2, p2 in polys.items():
                if n1 != n2 and inside(p2, p1[0]):
                    fail("%s: beam %s lies inside beam %s" % (path, n1, n2))
        print("%s: %d outlines, the closest %.4f mm apart" % (path, len(polys), closest))


{"svg": check_svg, "dxf": check_dxf, "list": check_list, "notext": check_notext, "apart": check_apart}[sys.argv[1]](sys.argv[2:])
