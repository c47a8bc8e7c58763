# Command-line tests of `cshell layout` and of `cshell deploy` on designs (cshell.design/1).
# Sourced by tests/cli/run.sh (uses its TOOL, TMP, check, check_error, check_file, deploy_outputs).

# A python with ezdxf (Debian python3-ezdxf, installed by scripts/deps.sh) for the DXF checks:
# without it the DXF checks fail (a missing checker must not pass silently).
PYDXF=""
for py in python3 /usr/bin/python3; do
    if "$py" -c 'import ezdxf' 2>/dev/null; then PYDXF=$py; break; fi
done

echo "cli: layout (designs)"
check "layout --help" 0 "$TOOL" layout --help
grep -q -- '--hole-diameter' "$OUT" || bad "layout --help lists the options"
run "$TOOL" --help
grep -q '^  layout' "$OUT" && ok "--help lists layout" || bad "--help lists layout"

# expected DESIGN: "beams_A beams_B holes_A holes_B" from the design file itself
expected() {
    python3 -c 'import json,sys
d = json.load(open(sys.argv[1])); cv = d["curves"]
on = {}
for c in cv:
    for n in c: on[n] = on.get(n, 0) + 1
fam = [-1] * len(cv); fam[0] = 0; todo = [0]
while todo:
    c = todo.pop()
    for o in range(len(cv)):
        if fam[o] < 0 and set(cv[c]) & set(cv[o]): fam[o] = 1 - fam[c]; todo.append(o)
b = [fam.count(0), fam.count(1)]
h = [sum(1 for i, c in enumerate(cv) if fam[i] == f for n in c if on[n] == 2) for f in (0, 1)]
print(b[0], b[1], h[0], h[1])' "$1"
}

for ex in curved_lattice ring rhombic; do
    design=examples/designs/$ex.json
    exp=$(expected "$design")
    check "layout $ex (SVG, CSV)" 0 "$TOOL" layout "$design" -o "$TMP/$ex.svg" --csv "$TMP/$ex.csv" --widen 2 --hole-diameter 3.5
    grep -q '^layout: .* beams' "$ERR" || bad "$ex: summary line on stderr"
    run python3 -c 'import sys, xml.etree.ElementTree as E
ns = {"s": "http://www.w3.org/2000/svg"}
root = E.parse(sys.argv[1]).getroot()
ba, bb, ha, hb = map(int, sys.argv[2].split())
assert root.tag == "{http://www.w3.org/2000/svg}svg"
assert root.get("width").endswith("mm") and root.get("height").endswith("mm")
vb = [float(v) for v in root.get("viewBox").split()]
assert abs(vb[2] - float(root.get("width")[:-2])) < 1e-6, "1 user unit = 1 mm"
groups = {g.get("id"): g for g in root.findall("s:g", ns)}
label = "{http://www.inkscape.org/namespaces/inkscape}label"
for fam, nb, nh in (("A", ba, ha), ("B", bb, hb)):
    g = groups["family_" + fam]
    assert g.get(label) == "family_" + fam and g.get("fill") == "none"
    paths, circles = g.findall("s:path", ns), g.findall("s:circle", ns)
    assert len(paths) == nb, (fam, len(paths), nb)
    assert len(circles) == nh, (fam, len(circles), nh)
    for p in paths:
        d = p.get("d").split()
        assert d[0] == "M" and d[-1] == "Z", "closed outline"
assert len(groups["engrave"].findall("s:text", ns)) == ba + bb' "$TMP/$ex.svg" "$exp"
    if [ "$rc" = 0 ]; then ok "$ex: SVG parses, outlines and holes per family layer"; else bad "$ex: SVG structure"; fi
    run python3 -c 'import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
ba, bb, ha, hb = map(int, sys.argv[2].split())
assert list(rows[0].keys()) == "beam,label,family,length_mm,holes,xmin_mm,ymin_mm,xmax_mm,ymax_mm".split(",")
assert len(rows) == ba + bb
assert sum(int(r["holes"]) for r in rows) == ha + hb
for r in rows:
    assert float(r["length_mm"]) > 0 and float(r["xmax_mm"]) > float(r["xmin_mm"]) and float(r["ymax_mm"]) > float(r["ymin_mm"])' "$TMP/$ex.csv" "$exp"
    if [ "$rc" = 0 ]; then ok "$ex: CSV has one row per beam"; else bad "$ex: CSV rows"; fi
    check "layout $ex (DXF, square ends)" 0 "$TOOL" layout "$design" -o "$TMP/$ex.dxf" --square-ends --widen 1
    if [ -n "$PYDXF" ]; then
        run "$PYDXF" -c 'import sys, ezdxf
doc = ezdxf.readfile(sys.argv[1])
aud = doc.audit()
assert not aud.has_errors and len(aud.fixes) == 0, (aud.errors, aud.fixes)
assert doc.header.get("$INSUNITS") == 4 and doc.dxfversion == "AC1009"
ba, bb, ha, hb = map(int, sys.argv[2].split())
msp = doc.modelspace()
for layer, nb, nh in (("FAMILY_A", ba, ha), ("FAMILY_B", bb, hb)):
    pl = [e for e in msp if e.dxftype() == "POLYLINE" and e.dxf.layer == layer]
    assert len(pl) == nb and all(p.is_closed for p in pl), (layer, len(pl))
    assert len([e for e in msp if e.dxftype() == "CIRCLE" and e.dxf.layer == layer]) == nh
assert len([e for e in msp if e.dxftype() == "TEXT" and e.dxf.layer == "ENGRAVE"]) == ba + bb
assert {e.dxftype() for e in msp} == {"POLYLINE", "CIRCLE", "TEXT"}' "$TMP/$ex.dxf" "$exp"
        if [ "$rc" = 0 ]; then ok "$ex: DXF reads (ezdxf, audit clean), closed polylines and circles per layer"; else bad "$ex: DXF structure"; fi
    else
        bad "$ex: DXF not checked: no python3 with ezdxf (install the Debian package python3-ezdxf: sudo apt-get install python3-ezdxf, or run sh scripts/deps.sh as root)"
    fi
    K=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["deployment"]["steps"])' "$design")
    check "deploy design $ex" 0 "$TOOL" deploy "$design" -o "$TMP/dd_$ex"
    [ "$(grep -c '^deploy: step ' "$ERR")" = "$K" ] || bad "$ex: $K progress lines"
    deploy_outputs "design $ex" "$TMP/dd_$ex" "$K"
done

check_error "layout: missing design file" 4 "nope.json: cannot open" "$TOOL" layout "$TMP/nope.json" -o "$TMP/x.svg"
check_error "layout: bad extension" 2 "use a .svg or .dxf name" "$TOOL" layout examples/designs/ring.json -o "$TMP/x.pdf"
check_error "layout: missing -o" 2 "missing the cut file" "$TOOL" layout examples/designs/ring.json
check_error "layout: missing design" 2 "missing the design file" "$TOOL" layout -o "$TMP/x.svg"
check_error "layout: bad number" 2 "option '--widen': -1 must be >= 0" "$TOOL" layout examples/designs/ring.json -o "$TMP/x.svg" --widen -1
check_error "layout: hole wider than the beam" 2 "does not fit in the beam" "$TOOL" layout examples/designs/ring.json -o "$TMP/x.svg" --hole-diameter 9
sed 's/"control_points"/"control_point"/' examples/designs/ring.json >"$TMP/dz_key.json"
check_error "layout: invalid design (unknown key)" 3 "dz_key.json: control_point: unknown key (did you mean 'control_points'?)" "$TOOL" layout "$TMP/dz_key.json" -o "$TMP/x.svg"
python3 -c 'import json,sys; d = json.load(open(sys.argv[1])); d["curves"][2][1] = 999; json.dump(d, open(sys.argv[2], "w"))' examples/designs/ring.json "$TMP/dz_node.json"
check_error "layout: invalid design (node index)" 3 "dz_node.json: curves[2][1]: node 999 does not exist" "$TOOL" layout "$TMP/dz_node.json" -o "$TMP/x.dxf"
check_error "deploy: invalid design" 3 "dz_node.json: curves[2][1]: node 999 does not exist" "$TOOL" deploy "$TMP/dz_node.json" -o "$TMP/d1"
printf '{"format": "cshell.design/1",\n "nodes": [}\n' >"$TMP/dz_bad.json"
check_error "layout: malformed JSON" 3 "dz_bad.json: line 2, column" "$TOOL" layout "$TMP/dz_bad.json" -o "$TMP/x.svg"
check_error "layout: linkage file is not a design" 3 "format: unsupported format 'cshell.linkage/1'" "$TOOL" layout examples/linkages/fan_grid.json -o "$TMP/x.svg"
check_error "layout: output directory missing" 4 "no/such/dir/x.svg" "$TOOL" layout examples/designs/ring.json -o "$TMP/no/such/dir/x.svg"
[ ! -e "$TMP/x.svg" ] && [ ! -e "$TMP/x.dxf" ] && ok "layout: failures write no cut file" || bad "layout: failures write no cut file"
no_temp_files "$TMP" "the layout outputs"
