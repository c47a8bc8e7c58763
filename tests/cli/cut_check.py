"""Reads cshell layout outputs back (python3 stdlib only) and checks them.

usage: cut_check.py svg|dxf DESIGN.json CSV SHEETW SHEETH CUT_COLOUR ENGRAVE_COLOUR FILE...
  Each FILE is one sheet's cut file. Checks: every joint of the design has a hole on exactly two
  beams (one of each family) carrying its ID, beams named A1.., B1.. per family, every sheet within
  the bed (SHEETW x SHEETH mm, 0 0: unbounded), no live text, the layers and their colours, and
  that the beam list's bounding boxes are the files' own (one coordinate convention). A closed
  curve of the design (first node repeated at its end) is a ring: two closed loops (SVG: paths
  outline_NAME and inner_NAME; DXF: two closed POLYLINEs on CUT), the inner one inside the outer.
usage: cut_check.py list DESIGN.json ASSEMBLY.csv
  The assembly list: every joint twice, holes in order along each beam.
usage: cut_check.py kit OUTDIR all|reuse
  The cut pieces of `cshell kit` on C-shells or orthogonal grids (OUTDIR: kit.json, parts.csv, parts_sheet_K.svg/.dxf,
  assembly_designK.csv): parts.csv's dimensions, uses and pieces are kit.json's; every piece's bar
  its part's cut length by its width with the hole where parts.csv puts it, as many pieces per part
  as parts.csv says, each DXF sheet the SVG's outlines and holes; every assembly row a linear or end
  element of kit.json (in order: rod, joint, part, mirrored) on a real joint of its design (each
  joint on two rods), its piece on the sheets (with "all" every piece used once, its hole labelled
  with the row's design and joint), its corners kit.json's angular parts at the signed angle.
usage: cut_check.py notext FILE.svg
usage: cut_check.py apart GAP FILE.svg...
  Nesting: on every sheet, every outline at least GAP mm (less the files' 1e-4 mm rounding) from
  the sheet's edges and from every other outline (exact, edge by edge, a ring's two loops), none
  inside another's material (a beam in a ring's hole is not inside the ring).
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
    """Joint IDs as the linkage numbers them: nodes on two curves, in node order; curve families;
    the curves as node lists, a closed one's repeated first node dropped (closed[c] tells)."""
    d = json.load(open(path))
    closed = [len(c) > 2 and c[0] == c[-1] for c in d["curves"]]
    cv = [c[:-1] if z else c for c, z in zip(d["curves"], closed)]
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


def is_closed(path):
    return [len(c) > 2 and c[0] == c[-1] for c in json.load(open(path))["curves"]]


def check_ring(name, outer, inner):
    """A ring's inner loop: inside the outer one (every vertex), the outer not inside the inner."""
    if len(inner) < 3:
        fail("ring %s: the inner loop has %d points" % (name, len(inner)))
    step = max(1, len(inner) // 200)
    if not all(inside(outer, p) for p in inner[::step]) or any(inside(inner, p) for p in outer[::step]):
        fail("ring %s: the inner loop is not inside the outer one" % name)


def grid_joints(path):
    """An orthogonal grid's joint IDs (joint (i, k) is k n_u + i) and its rods' families: the n_v rods of
    constant v (A) before the n_u of constant u (B), as src/kit/ortho.c lays them out."""
    g = json.load(open(path))
    n = g["nu"] * g["nv"]
    return {k: k for k in range(n)}, [0] * g["nv"] + [1] * g["nu"], None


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
    ring = dict(zip(names, is_closed(design)))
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
            paths = g.findall(NS + "path")
            outline = paths[0]
            for p in paths:
                d = p.get("d").split()
                if d[0] != "M" or d[-1] != "Z":
                    fail("beam %s: the outline is not closed" % name)
            want = ["outline_" + name] + (["inner_" + name] if ring.get(name) else [])
            if [p.get("id") for p in paths] != want:
                fail("beam %s: paths %s, want %s" % (name, [p.get("id") for p in paths], want))
            v = nums(outline.get("d"))
            xs, ys = v[0::2], v[1::2]
            if ring.get(name):
                iv = nums(paths[1].get("d"))
                check_ring(name, list(zip(xs, ys)), list(zip(iv[0::2], iv[1::2])))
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
    ring = dict(zip(names, is_closed(design)))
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
        nrings = sum(1 for r in sheet_rows if ring.get(r["label"]))
        if len(cuts) != len(sheet_rows) + nrings:
            fail(path + ": %d closed cut polylines, the beam list has %d beams (%d rings: two each) on this sheet"
                 % (len(cuts), len(sheet_rows), nrings))
        outers, inners = {}, []
        for e in cuts:
            xs, ys = [p[0] for p in e[2]], [p[1] for p in e[2]]
            box = (min(xs), min(ys), max(xs), max(ys))
            in_bed("?", box, w, h, fw, fh)
            match = [r for r in sheet_rows if max(abs(float(r[c]) - b) for c, b in
                                                   zip(("xmin_mm", "ymin_mm", "xmax_mm", "ymax_mm"), box)) < 2e-3]
            if len(match) != 1:
                inners.append(e[2])  # a ring's inner loop, or a stray outline (found below)
                continue
            boxes[match[0]["label"]] = box
            outers[match[0]["label"]] = e[2]
        used = set()

        def area(n):
            b = boxes[n]
            return (b[2] - b[0]) * (b[3] - b[1])
        for loop in inners:  # each inside the outer loop of a ring (the smallest around it: rings nest), one per ring
            host = sorted((n for n, o in outers.items() if ring.get(n) and inside(o, loop[0])), key=area)[:1]
            if len(host) != 1 or host[0] in used:
                fail(path + ": a cut polyline (box %s) is neither in the beam list nor a ring's inner loop"
                     % ((min(p[0] for p in loop), min(p[1] for p in loop)),))
            check_ring(host[0], outers[host[0]], loop)
            used.add(host[0])
        if len(inners) != nrings:
            fail(path + ": %d inner loops for %d rings" % (len(inners), nrings))
        # every hole has an engraved ID next to it (within the beam width plus the label's length)
        pts = [p for e in strokes for p in e[2]]
        for c in circles:
            x, y, r = float(c[1][10][0]), float(c[1][20][0]), float(c[1][40][0])
            if not any(math.hypot(p[0] - x, p[1] - y) < r + 20 for p in pts):
                fail(path + ": no engraving near the hole at %g, %g" % (x, y))
        nholes += len(circles)
        total_polys += len(cuts) - nrings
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
        polys, holes = {}, {}
        for g in cut.findall(NS + "g"):
            paths = g.findall(NS + "path")
            v = nums(paths[0].get("d"))
            polys[g.get("id")[5:]] = list(zip(v[0::2], v[1::2]))
            if len(paths) > 1:  # a ring's inner loop
                v = nums(paths[1].get("d"))
                holes[g.get("id")[5:]] = list(zip(v[0::2], v[1::2]))
        cell, bins = max(gap, 1.0), {}
        for name, pts in polys.items():
            xs, ys = [p[0] for p in pts], [p[1] for p in pts]
            if min(xs) < gap - tol or min(ys) < gap - tol or max(xs) > fw - gap + tol or max(ys) > fh - gap + tol:
                fail("%s: beam %s is within the %g mm margin of the %g x %g mm sheet" % (path, name, gap, fw, fh))
            loops = [pts] + ([holes[name]] if name in holes else [])
            edges = [(lp[i], lp[(i + 1) % len(lp)]) for lp in loops for i in range(len(lp))]
            for a, b in edges:  # each edge in the bins its box grown by half the gap covers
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
                if n1 != n2 and inside(p2, p1[0]) and not (n2 in holes and inside(holes[n2], p1[0])):
                    fail("%s: beam %s lies inside beam %s" % (path, n1, n2))
        print("%s: %d outlines, the closest %.4f mm apart" % (path, len(polys), closest))


def kit_sheets(outdir):
    """Pieces on the SVG sheets {name: (sheet, bbox, holes, labels)}, the number of sheets and each sheet's
    thickness note (the SVG's <desc id="sheet_thickness">, the same as the DXF's TEXT on layer NOTE; None)."""
    pieces, counts, notes, k = {}, [], [], 1
    while True:
        path = "%s/parts_sheet_%d.svg" % (outdir, k)
        try:
            text = open(path).read()
        except FileNotFoundError:
            break
        if "<text" in text:
            fail(path + ": live text")
        root = E.fromstring(text)
        fw, fh = float(root.get("width")[:-2]), float(root.get("height")[:-2])
        layers = {g.get("id"): g for g in root.find(NS + "g").findall(NS + "g")}
        labels = {p.get("id") for p in layers["engrave"].findall(NS + "path")}
        desc = [d for d in root.findall(NS + "desc") if d.get("id") == "sheet_thickness"]
        notes.append(desc[0].text if desc else None)
        nh = 0
        for g in layers["cut"].findall(NS + "g"):
            name = g.get("id")[5:]
            v = nums(g.find(NS + "path").get("d"))
            box = (min(v[0::2]), min(v[1::2]), max(v[0::2]), max(v[1::2]))
            in_bed(name, box, 0, 0, fw, fh)
            holes = [(float(c.get("cx")), float(c.get("cy")), c.get("id")) for c in g.findall(NS + "circle")]
            nh += len(holes)
            mine = {x[len("label_" + name):] for x in labels if x == "label_" + name or x.startswith("label_" + name + "_")}
            pieces[name] = (k, box, holes, mine)
        counts.append((len(layers["cut"].findall(NS + "g")), nh))
        k += 1
    if not counts:
        fail(outdir + ": no parts_sheet_1.svg")
    for k, (nb, nh) in enumerate(counts):
        header, layers, ents = dxf_read("%s/parts_sheet_%d.dxf" % (outdir, k + 1))
        if header.get("$ACADVER") != ["AC1009"] or header.get("$INSUNITS") != ["4"]:
            fail("parts_sheet_%d.dxf: not R12 in mm" % (k + 1))
        cuts = [e for e in ents if e[0] == "POLYLINE" and e[1][8][0] == "CUT" and int(e[1][70][0]) == 1]
        circles = [e for e in ents if e[0] == "CIRCLE"]
        texts = [e for e in ents if e[0] == "TEXT"]
        if len(cuts) != nb or len(circles) != nh or {e[0] for e in ents} - {"POLYLINE", "CIRCLE", "TEXT"}:
            fail("parts_sheet_%d.dxf: %d outlines and %d holes, the SVG %d and %d" % (k + 1, len(cuts), len(circles), nb, nh))
        # the note: live text on its own layer, above the sheet (off the bed), as the SVG's desc says
        if [e[1][1][0] for e in texts] != ([notes[k]] if notes[k] else []) or \
                any(e[1][8][0] != "NOTE" or float(e[1][20][0]) <= float(header["$EXTMAX"][1]) for e in texts) or \
                (texts and "NOTE" not in layers):
            fail("parts_sheet_%d.dxf: notes %s, the SVG's %s" % (k + 1, [(e[1][8][0], e[1][1][0]) for e in texts], notes[k]))
    return pieces, len(counts), notes


def section_thickness(path, grid):
    """The sheet a design's pieces are cut from (mm): a grid lamella's section width (along u), a C-shell
    beam's section height (along v, the joint normal); the sections' extents for other shapes."""
    d = json.load(open(path))
    s = d["sections"][d["section"]]
    if s.get("type", "rectangle") != "rectangle":
        fail("%s: section type %s: extents not known here" % (path, s.get("type")))
    return 1e3 * (s["width"] if grid else s["height"])


def check_kit(args):
    outdir, mode = args
    kit = json.load(open(outdir + "/kit.json"))
    designs = kit["designs"]
    kinds = {"linear": ("L", kit["linear_parts"]), "end": ("E", kit["end_parts"]), "angular": ("C", kit["angular_parts_deg"])}
    rows = list(csv.DictReader(open(outdir + "/parts.csv")))
    want_header = "part,kind,a_mm,b_mm,angle_deg,cut_length_mm,hole_mm,width_mm,thickness_mm".split(",") + \
        ["design_%d" % (i + 1) for i in range(len(designs))] + ["uses", "pieces"]
    if list(rows[0].keys()) != want_header:
        fail("parts.csv header " + str(list(rows[0].keys())))
    parts = {r["part"]: r for r in rows}
    thick = [section_thickness(d["file"], d.get("structure") == "orthogonal") for d in designs]
    if [r["part"] for r in rows] != [kinds[k][0] + str(i + 1) for k in ("linear", "end", "angular") for i in range(len(kinds[k][1]))]:
        fail("parts.csv parts %s" % [r["part"] for r in rows])
    for kind, (letter, plist) in kinds.items():
        for i, p in enumerate(plist):
            r = parts[letter + str(i + 1)]
            if r["kind"] != kind:
                fail("%s is %s, want %s" % (r["part"], r["kind"], kind))
            if kind == "angular":
                got = [float(r["angle_deg"])]
                want = p["values"]
            else:
                got = [float(r["a_mm"])] + ([float(r["b_mm"])] if kind == "linear" else [])
                want = [1e3 * v for v in p["values"]]
            if max(abs(a - b) for a, b in zip(got, want)) > 1e-12 * max(1.0, max(want)):
                fail("%s: dimensions %s, kit.json %s" % (r["part"], got, want))
            per = [sum(1 for e in d["elements"] if e["kind"] == kind and e["part"] == i) for d in designs]
            if [int(r["design_%d" % (k + 1)]) for k in range(len(designs))] != per or int(r["uses"]) != p["count"] != sum(per):
                fail("%s: uses per design %s, kit.json %s (count %d)" % (r["part"], [r["design_%d" % (k + 1)] for k in range(len(designs))], per, p["count"]))
            if int(r["pieces"]) != (sum(per) if mode == "all" else max(per)):
                fail("%s: %s pieces for uses %s (%s)" % (r["part"], r["pieces"], per, mode))
            # cut from the thickest sheet of the designs that use it (none for a connector or an unused part)
            t = [thick[k] for k in range(len(designs)) if per[k] > 0]
            want = "" if kind == "angular" or not t else max(t)
            if (r["thickness_mm"] == "") != (want == "") or (want != "" and abs(float(r["thickness_mm"]) - want) > 1e-12 * want):
                fail("%s: sheet thickness %s mm, its designs' sections %s" % (r["part"], r["thickness_mm"], want))
    pieces, nsheets, notes = kit_sheets(outdir)
    for name, (sheet, box, holes, labels) in pieces.items():
        part, copy = name.rsplit("-", 1)
        r = parts[part]
        L, hole, w = float(r["cut_length_mm"]), float(r["hole_mm"]), float(r["width_mm"])
        dx, dy = box[2] - box[0], box[3] - box[1]
        along = 0 if dx >= dy else 1
        if abs(max(dx, dy) - L) > 2e-3 or abs(min(dx, dy) - w) > 2e-3 or len(holes) != 1:
            fail("piece %s: %.4f x %.4f mm with %d holes, parts.csv %g x %g" % (name, dx, dy, len(holes), L, w))
        d = holes[0][along] - box[along]
        c = holes[0][1 - along] - box[1 - along]
        if abs(min(d, L - d) - min(hole, L - hole)) > 2e-3 or abs(c - w / 2) > 2e-3:
            fail("piece %s: hole %.4f mm from an end, %.4f across; parts.csv %g" % (name, d, c, hole))
        if "" not in labels:
            fail("piece %s has no engraved name" % name)
    for part, r in parts.items():
        mine = sorted(int(n.rsplit("-", 1)[1]) for n in pieces if n.rsplit("-", 1)[0] == part)
        if r["kind"] != "angular" and mine != list(range(1, int(r["pieces"]) + 1)):
            fail("%s: pieces %s on the sheets, parts.csv %s" % (part, mine, r["pieces"]))
    used, piece_thick = {}, {}
    for k, d in enumerate(designs):
        jid, fam, cv = (grid_joints if d.get("structure") == "orthogonal" else design_joints)(d["file"])
        ang = {e["segment"]: e for e in d["elements"] if e["kind"] == "angular"}
        els = [e for e in d["elements"] if e["kind"] != "angular"]
        arows = list(csv.DictReader(open("%s/assembly_design%d.csv" % (outdir, k + 1))))
        if len(arows) != len(els):
            fail("assembly_design%d.csv: %d rows for %d elements" % (k + 1, len(arows), len(els)))
        rods, corners, here = {}, {}, set()
        for a, e in zip(arows, els):
            got = (int(a["design"]), int(a["rod"]), a["kind"], int(a["joint"]), a["part"], int(a["mirrored"]))
            want = (k + 1, e["rod"], e["kind"], e["joint"], kinds[e["kind"]][0] + str(e["part"] + 1), int(e["mirrored"]))
            if got != want:
                fail("assembly_design%d.csv: row %s, kit.json %s" % (k + 1, got, want))
            if a["beam"] != expected_names(fam)[e["rod"]]:
                fail("rod %d is beam %s, the cut files' %s" % (e["rod"], a["beam"], expected_names(fam)[e["rod"]]))
            # end for end: a mirrored linear part, an end part where the rod comes into its last joint
            turned = int(e["mirrored"]) if e["kind"] == "linear" else int(a["corner_before"] != "")
            if int(a["turned"]) != turned:
                fail("row %s: turned %s, want %d" % (got, a["turned"], turned))
            rods.setdefault(int(a["joint"]), set()).add(int(a["rod"]))
            piece = a["piece"]
            if piece not in pieces or piece.rsplit("-", 1)[0] != a["part"]:
                fail("row %s: piece %s is not on the sheets as a %s" % (got, piece, a["part"]))
            if piece in here:
                fail("assembly_design%d.csv: piece %s used twice" % (k + 1, piece))
            here.add(piece)
            piece_thick.setdefault(piece, set()).add(thick[k])
            if mode == "all":
                used[piece] = used.get(piece, 0) + 1
                label = ("_joint_%d-%d" % (k + 1, e["joint"])) if len(designs) > 1 else ("_joint_%d" % e["joint"])
                if label not in pieces[piece][3] or not pieces[piece][2][0][2].startswith("joint_%d_" % e["joint"]):
                    fail("piece %s: hole labels %s, want %s" % (piece, sorted(pieces[piece][3]), label))
            for side in ("before", "after"):
                if a["corner_" + side] == "":
                    continue
                seg = int(a["corner_" + side])
                c = ang[seg]
                theta = kit["angular_parts_deg"][c["part"]]["values"][0] * (-1 if c["mirrored"] else 1)
                if a["angular_" + side] != "C%d" % (c["part"] + 1) or abs(float(a["angle_%s_deg" % side]) - theta) > 1e-12 * max(1, abs(theta)):
                    fail("row %s: corner %d %s %s, kit.json C%d %g" % (got, seg, a["angular_" + side], a["angle_%s_deg" % side], c["part"] + 1, theta))
                corners.setdefault(seg, []).append(side)
        if sorted(rods) != sorted(jid.values()) or any(len(v) != 2 for v in rods.values()):
            fail("assembly_design%d.csv: joints %d, the design has %d (each on two rods)" % (k + 1, len(rods), len(jid)))
        if sorted(corners) != sorted(ang) or any(sorted(v) != ["after", "before"] for v in corners.values()):
            fail("assembly_design%d.csv: every corner once after a joint and once before the next" % (k + 1))
    if mode == "all" and (sorted(used) != sorted(pieces) or any(v != 1 for v in used.values())):
        fail("with one piece per use every piece serves one row")
    # one stock plate per sheet, the thinnest first: the pieces of a sheet are of one thickness (their
    # design's, the thickest of a reused one's), which its note states
    sheet_thick = []
    for k in range(nsheets):
        t = sorted({max(piece_thick[n]) if mode == "all" else float(parts[n.rsplit("-", 1)[0]]["thickness_mm"])
                    for n, p in pieces.items() if p[0] == k + 1})
        if len(t) != 1:
            fail("parts_sheet_%d: pieces of sheet thicknesses %s mm, want one" % (k + 1, t))
        want = "sheet thickness %.6g mm" % t[0]
        if notes[k] != want:
            fail("parts_sheet_%d: note %r, its pieces' sheet %r" % (k + 1, notes[k], want))
        sheet_thick += t
    if sheet_thick != sorted(sheet_thick):
        fail("sheet thicknesses %s mm: not the thinnest first" % sheet_thick)
    print("%s: %d pieces on %d sheets (%s mm), %d assembly lists" % (outdir, len(pieces), nsheets,
          ", ".join("%.6g" % t for t in sheet_thick), len(designs)))


{"svg": check_svg, "dxf": check_dxf, "list": check_list, "notext": check_notext, "apart": check_apart, "kit": check_kit}[sys.argv[1]](sys.argv[2:])
