# Command-line tests of `cshell layout` and of `cshell deploy` on designs (cshell.design/1).
# Sourced by tests/cli/run.sh (uses its TOOL, TMP, check, check_error, check_file, deploy_outputs).

# A python with ezdxf (Debian python3-ezdxf, installed by scripts/deps.sh) for the DXF checks:
# without it the DXF checks fail (a missing checker must not pass silently).
PYDXF=""
for py in python3 /usr/bin/python3; do
    if "$py" -c 'import ezdxf' 2>/dev/null; then PYDXF=$py; break; fi
done

# ezdxf_check NAME FILE CODE: FILE reads with ezdxf, its audit is clean, and the python CODE's
# assertions hold (doc and msp, the model space, defined)
ezdxf_check() {
    if [ -z "$PYDXF" ]; then
        bad "$1: DXF not checked: no python3 with ezdxf (install the Debian package python3-ezdxf: sudo apt-get install python3-ezdxf, or run sh scripts/deps.sh as root)"
        return
    fi
    run "$PYDXF" -c 'import sys, ezdxf
doc = ezdxf.readfile(sys.argv[1])
aud = doc.audit()
assert not aud.has_errors and len(aud.fixes) == 0, (aud.errors, aud.fixes)
msp = doc.modelspace()
exec(sys.argv[2])' "$2" "$3"
    if [ "$rc" = 0 ]; then ok "$1"; else bad "$1"; fi
}

echo "cli: layout (designs)"
check "layout --help" 0 "$TOOL" layout --help
grep -q -- '--hole-diameter' "$OUT" || bad "layout --help lists the options"
run "$TOOL" --help
grep -q '^  layout' "$OUT" && ok "--help lists layout" || bad "--help lists layout"

CUTCHECK="python3 tests/cli/cut_check.py"
for ex in curved_lattice ring rhombic; do
    design=examples/designs/$ex.json
    # a 600 x 400 mm bed: the ring's beams nest on one sheet (two as boxes, below)
    check "layout $ex (SVG on 600x400 sheets, CSV, assembly)" 0 "$TOOL" layout "$design" -o "$TMP/$ex.svg" --csv "$TMP/$ex.csv" \
        --widen 2 --hole-diameter 3.5 --sheet 600x400 --colors cut=#00ff00,engrave=#FF00FF \
        --assembly "$TMP/${ex}_assembly.svg" --assembly-list "$TMP/${ex}_assembly.csv"
    grep -q '^layout: .* beams' "$ERR" || bad "$ex: summary line on stderr"
    nsheets=$(grep -c '^layout: sheet [0-9]*: .* beams, material use .* %' "$ERR")
    if [ "$nsheets" = 1 ]; then sheets=$TMP/$ex.svg; else sheets=$(seq -f "$TMP/$ex-%g.svg" 1 "$nsheets"); fi
    [ "$ex" != ring ] || [ "$nsheets" = 1 ] || bad "ring: 1 nested sheet of 600 x 400 mm ($nsheets)"
    # shellcheck disable=SC2086
    run python3 tests/cli/cut_check.py apart 5 $sheets
    if [ "$rc" = 0 ]; then ok "$ex: nested outlines at least the 5 mm gap apart and from the edges (re-read SVG)"; else bad "$ex: nested outlines apart"; fi
    # shellcheck disable=SC2086
    run $CUTCHECK svg "$design" "$TMP/$ex.csv" 600 400 '#00ff00' '#ff00ff' $sheets
    if [ "$rc" = 0 ]; then ok "$ex: SVG sheets: joint IDs on two beams each, names, no text, within the bed, colours, CSV boxes"; else bad "$ex: SVG sheets"; fi
    run $CUTCHECK list "$design" "$TMP/${ex}_assembly.csv"
    if [ "$rc" = 0 ]; then ok "$ex: assembly list: every joint twice, holes in order"; else bad "$ex: assembly list"; fi
    run $CUTCHECK notext "$TMP/${ex}_assembly.svg"
    if [ "$rc" = 0 ]; then ok "$ex: assembly sheet is SVG without live text"; else bad "$ex: assembly sheet"; fi
    check "layout $ex (DXF, square ends, unbounded strip)" 0 "$TOOL" layout "$design" -o "$TMP/$ex.dxf" --square-ends --widen 1 \
        --csv "$TMP/${ex}_dxf.csv"
    run $CUTCHECK dxf "$design" "$TMP/${ex}_dxf.csv" 0 0 '#ff0000' '#0000ff' "$TMP/$ex.dxf"
    if [ "$rc" = 0 ]; then ok "$ex: DXF (group codes): CUT/ENGRAVE layers and colours, no TEXT, an ID by every hole, CSV boxes"; else bad "$ex: DXF sheets"; fi
    ezdxf_check "$ex: DXF reads (ezdxf, audit clean)" "$TMP/$ex.dxf" 'assert doc.header.get("$INSUNITS") == 4 and doc.dxfversion == "AC1009"
assert {e.dxf.layer for e in msp} == {"CUT", "ENGRAVE"}
assert {e.dxftype() for e in msp} == {"POLYLINE", "CIRCLE"}'
    K=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["deployment"]["steps"])' "$design")
    check "deploy design $ex" 0 "$TOOL" deploy "$design" -o "$TMP/dd_$ex"
    [ "$(grep -c '^deploy: step ' "$ERR")" = "$K" ] || bad "$ex: $K progress lines"
    deploy_outputs "design $ex" "$TMP/dd_$ex" "$K"
done

# the default annulus: closed rings (tests/cli/generate.sh), each cut as one beam of two closed
# loops, outline_A1 and inner_A1 in SVG, two closed CUT polylines in DXF; the smaller rings and
# the radial beams nest in the outer ring's hole (one 620 mm square of the 600 mm strip: the
# 608 mm ring and its margins), clear of both loops (the check fails on a beam moved onto a ring);
# layout and the assembly list with no extra flags, deploy
check "generate annulus (default: closed rings)" 0 "$TOOL" generate annulus -o "$TMP/annulus.json"
check "layout: the default annulus (SVG)" 0 "$TOOL" layout "$TMP/annulus.json" -o "$TMP/annulus.svg" --csv "$TMP/annulus.csv" \
    --assembly "$TMP/annulus_assembly.svg" --assembly-list "$TMP/annulus_assembly.csv"
! grep -q warning "$ERR" && grep -q '^layout: 16 beams (4 in family A, 12 in B), 96 holes, 1 sheet of 620.0 x 620.0 mm' "$ERR" \
    && ok "layout: annulus: 16 beams, 96 holes, no warning, all in the outer ring's 620 mm square" \
    || bad "layout: annulus: 16 beams, 96 holes, no warning, all in the outer ring's square"
[ "$(grep -c '<path id="inner_A[1-4]"' "$TMP/annulus.svg")" = 4 ] && [ "$(grep -c '<path id="inner_' "$TMP/annulus.svg")" = 4 ] \
    && ok "layout: annulus: an inner loop for each of the 4 rings, none for the radial beams" || bad "layout: annulus: inner loops"
run $CUTCHECK svg "$TMP/annulus.json" "$TMP/annulus.csv" 0 0 '#ff0000' '#0000ff' "$TMP/annulus.svg"
if [ "$rc" = 0 ]; then ok "layout: annulus SVG: two closed loops per ring, the inner inside the outer, holes, names, CSV boxes"; else bad "layout: annulus SVG"; fi
run python3 tests/cli/cut_check.py apart 5 "$TMP/annulus.svg"
if [ "$rc" = 0 ]; then ok "layout: annulus: outlines and rings' inner loops 5 mm apart"; else bad "layout: annulus: outlines apart"; fi
run $CUTCHECK list "$TMP/annulus.json" "$TMP/annulus_assembly.csv"
if [ "$rc" = 0 ]; then ok "layout: annulus assembly list: every joint twice, holes in order around the rings"; else bad "layout: annulus assembly list"; fi
run $CUTCHECK notext "$TMP/annulus_assembly.svg"
if [ "$rc" = 0 ]; then ok "layout: annulus assembly sheet"; else bad "layout: annulus assembly sheet"; fi
# the checks fail on a ring without its inner loop, and on a radial beam moved onto the smallest ring
python3 -c 'import re, sys
t = open(sys.argv[1]).read()
open(sys.argv[2], "w").write(re.sub(r"<path id=\"inner_A2\"[^>]*/>\n", "", t))
num = r"-?[0-9.]+"
loop = lambda name: [float(v) for v in re.findall(num, re.search(r"<path id=\"" + name + r"\" d=\"([^\"]*)\"", t).group(1))]
outer, inner = loop("outline_A1"), loop("inner_A1")
near = min(zip(inner[0::2], inner[1::2]), key=lambda p: (p[0] - outer[0]) ** 2 + (p[1] - outer[1]) ** 2)
cx, cy = 0.5 * (outer[0] + near[0]), 0.5 * (outer[1] + near[1])  # on the ring, between its loops
m = re.search(r"<path id=\"outline_B1\" d=\"([^\"]*)\"", t)
b = [float(v) for v in re.findall(num, m.group(1))]
dx, dy = cx - sum(b[0::2]) / len(b[0::2]), cy - sum(b[1::2]) / len(b[1::2])
pts = " L".join(" %.4f,%.4f" % (x + dx, y + dy) for x, y in zip(b[0::2], b[1::2]))
open(sys.argv[3], "w").write(t.replace(m.group(1), "M" + pts[0:] + " Z"))' "$TMP/annulus.svg" "$TMP/annulus_noinner.svg" "$TMP/annulus_onring.svg"
run $CUTCHECK svg "$TMP/annulus.json" "$TMP/annulus.csv" 0 0 '#ff0000' '#0000ff' "$TMP/annulus_noinner.svg"
[ "$rc" = 1 ] && grep -q "beam A2: paths \['outline_A2'\], want" "$OUT" && ok "layout: the SVG check fails on a ring without its inner loop" \
    || bad "layout: the SVG check fails on a ring without its inner loop"
run python3 tests/cli/cut_check.py apart 5 "$TMP/annulus_onring.svg"
[ "$rc" = 1 ] && grep -q "beams \(B1 and A1\|A1 and B1\) are [0-9.]* mm apart, closer than the 5 mm gap" "$OUT" && ok "layout: the nesting check fails on a beam across a ring" \
    || bad "layout: the nesting check fails on a beam across a ring"
check "layout: the default annulus (DXF, widened)" 0 "$TOOL" layout "$TMP/annulus.json" -o "$TMP/annulus.dxf" --widen 2 --csv "$TMP/annulus_dxf.csv"
run $CUTCHECK dxf "$TMP/annulus.json" "$TMP/annulus_dxf.csv" 0 0 '#ff0000' '#0000ff' "$TMP/annulus.dxf"
if [ "$rc" = 0 ]; then ok "layout: annulus DXF: 20 closed CUT polylines (16 outlines, 4 inner loops inside their rings), an ID by every hole"; else bad "layout: annulus DXF"; fi
ezdxf_check "layout: annulus DXF reads (ezdxf, audit clean, 20 closed CUT polylines)" "$TMP/annulus.dxf" 'cut = [e for e in msp if e.dxftype() == "POLYLINE" and e.dxf.layer == "CUT"]
assert len(cut) == 20 and all(e.is_closed for e in cut), len(cut)'
check "deploy the default annulus" 0 "$TOOL" deploy "$TMP/annulus.json" --angle 80 --steps 4 -o "$TMP/dd_annulus"
deploy_outputs "default annulus" "$TMP/dd_annulus" 4

# deploy continuing from a saved state (the ring's deployed.json): flat.png is the flat layout, the
# same picture below the title as the design's own flat.png, not the saved 3D state
check "deploy: continue from a saved state" 0 "$TOOL" deploy "$TMP/dd_ring/deployed.json" --delta 5 --steps 2 -o "$TMP/dd_ring2"
run python3 tests/cli/png_same.py "$TMP/dd_ring/flat.png" "$TMP/dd_ring2/flat.png" 100
if [ "$rc" = 0 ]; then ok "deploy: flat.png of a continued deployment is the flat layout"; else bad "deploy: flat.png of a continued deployment"; fi
run python3 tests/cli/png_same.py "$TMP/dd_ring/flat.png" "$TMP/dd_ring2/deployed.png" 100
[ "$rc" = 1 ] && ok "deploy: the picture comparison tells states apart" || bad "deploy: the picture comparison tells states apart"

# the boxes packing: the ring needs two sheets (NAME-1.svg, NAME-2.svg), their boxes apart
check "layout ring --packing boxes" 0 "$TOOL" layout examples/designs/ring.json -o "$TMP/boxes.svg" --sheet 600x400 --packing boxes \
    --gap 3
[ "$(grep -c '^layout: sheet [0-9]*: .* beams, material use .* %' "$ERR")" = 2 ] && [ -f "$TMP/boxes-2.svg" ] \
    && ok "layout: ring boxes on 2 sheets" || bad "layout: ring boxes on 2 sheets"
run python3 tests/cli/cut_check.py apart 3 "$TMP/boxes-1.svg" "$TMP/boxes-2.svg"
if [ "$rc" = 0 ]; then ok "layout: boxes apart"; else bad "layout: boxes apart"; fi
run python3 tests/cli/cut_check.py apart 5 "$TMP/boxes-1.svg"
if [ "$rc" = 1 ] && grep -q "closer than the 5 mm gap\|within the 5 mm margin" "$OUT"; then ok "layout: the nesting check fails on a smaller gap"; else bad "layout: the nesting check fails on a smaller gap"; fi
check_error "layout: bad packing" 2 "option '--packing': 'tight' is neither shapes nor boxes" "$TOOL" layout examples/designs/ring.json -o "$TMP/x.svg" --packing tight

# utilization of the deployed design (the flat beams are stress-free): PETG's 50 MPa yield stress,
# then 3 MPa (1.637 times exceeded by the 4.912 MPa of cshell deploy's final state), none, skipped
python3 -c 'import json,sys; d = json.load(open(sys.argv[1]))
d["materials"]["acrylic"] = {"name": "PETG"}; json.dump(d, open(sys.argv[2], "w"))
d["materials"]["acrylic"]["yield_stress"] = 3e6; json.dump(d, open(sys.argv[3], "w"))' examples/designs/ring.json "$TMP/ring_petg.json" "$TMP/ring_weak.json"
check "layout: utilization of the deployed design" 0 "$TOOL" layout "$TMP/ring_petg.json" -o "$TMP/u.svg"
grep -q "^layout: $TMP/ring_petg.json: the flat layout is stress-free; deployed to 70.65 deg (as cshell deploy would): max von Mises 4.912 MPa, utilization 0.09823$" "$ERR" \
    && ! grep -q warning "$ERR" && ok "layout: utilization 0.09823 of PETG" || bad "layout: utilization 0.09823 of PETG"
check "layout: utilization above 1" 0 "$TOOL" layout "$TMP/ring_weak.json" -o "$TMP/u.svg"
grep -q "utilization 1.637$" "$ERR" && grep -q "^cshell: warning: $TMP/ring_weak.json: rod [0-9]*: von Mises stress 1.637 times the yield stress" "$ERR" \
    && ok "layout: utilization warning above 1" || bad "layout: utilization warning above 1"
check "layout: no yield stress" 0 "$TOOL" layout examples/designs/ring.json -o "$TMP/u.svg"
grep -q "the flat layout is stress-free; no material gives a yield stress: utilization of the deployed state not evaluated" "$ERR" \
    && ok "layout: no yield stress: said" || bad "layout: no yield stress: said"
check "layout --no-deploy" 0 "$TOOL" layout "$TMP/ring_weak.json" -o "$TMP/u.svg" --no-deploy
! grep -q "utilization\|warning" "$ERR" && ok "layout --no-deploy: no utilization" || bad "layout --no-deploy: no utilization"

# layers, colours and the preview width as configured; centrelines on the score layer
check "layout: --score, --preview-width, --hairline" 0 "$TOOL" layout examples/designs/ring.json -o "$TMP/score.svg" --score \
    --preview-width 0.5 --hairline 0.01 --colors score=#123456
run python3 -c 'import sys, xml.etree.ElementTree as E
ns = "{http://www.w3.org/2000/svg}"
text = open(sys.argv[1]).read()
assert "@media screen { .cs-line { stroke-width: 0.5000; } }" in text
root = E.fromstring(text)
layers = {g.get("id"): g for g in root.find(ns + "g").findall(ns + "g")}
assert layers["score"].get("stroke") == "#123456" and layers["cut"].get("stroke") == "#ff0000"
assert layers["cut"].get("stroke-width") == "0.0100" and layers["engrave"].get("fill") == "#0000ff"
assert len(layers["score"].findall(ns + "path")) == 16' "$TMP/score.svg"
if [ "$rc" = 0 ]; then ok "layout: score layer, hairline and preview width"; else bad "layout: score layer, hairline and preview width"; fi
check "layout: assembly sheet as PDF" 0 "$TOOL" layout examples/designs/ring.json -o "$TMP/pdf.svg" --assembly "$TMP/assembly.pdf"
[ "$(head -c 5 "$TMP/assembly.pdf")" = "%PDF-" ] && ok "layout: assembly PDF" || bad "layout: assembly PDF"
check "layout: assembly sheet as PNG" 0 "$TOOL" layout examples/designs/ring.json -o "$TMP/png.svg" --assembly "$TMP/assembly.png"
check_file "layout: assembly PNG" png_ok "$TMP/assembly.png"
# a ring cut at its seam with stubs that overlap: the warning names the cause
"$TOOL" generate annulus -o "$TMP/seam.json" --nangular 6 --seam-stub 0.49 >/dev/null 2>&1
check "layout: overlapping seam ends" 0 "$TOOL" layout "$TMP/seam.json" -o "$TMP/seam.svg"
grep -q "warning: .*seam.json: beam A2: the outline crosses itself: the beam's two ends overlap (4.19 mm apart" "$ERR" \
    && ok "layout: the warning names the overlapping ends" || bad "layout: the warning names the overlapping ends"
check_error "layout: beam fits no sheet" 3 "layout: beam A1 (" "$TOOL" layout examples/designs/ring.json -o "$TMP/x.svg" --sheet 200x200
grep -q "fits the 200 x 200 mm sheet in no orientation" "$ERR" || bad "layout: the sheet error names the sheet"
check_error "layout: bad sheet" 2 "option '--sheet': '600' is not WIDTHxHEIGHT" "$TOOL" layout examples/designs/ring.json -o "$TMP/x.svg" --sheet 600
check_error "layout: bad colour" 2 "option '--colors': 'cut=red': the colour must be #rrggbb" "$TOOL" layout examples/designs/ring.json -o "$TMP/x.svg" --colors cut=red
check_error "layout: bad colour kind" 2 "'fill': unknown kind" "$TOOL" layout examples/designs/ring.json -o "$TMP/x.svg" --colors fill=#000000
check_error "layout: bad assembly name" 2 "option '--assembly': use a .svg, .pdf or .png name" "$TOOL" layout examples/designs/ring.json -o "$TMP/x.svg" --assembly "$TMP/a.txt"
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
