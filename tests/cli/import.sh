# Command-line tests of `cshell import`: a curve network drawn as DXF and as SVG becomes a design
# that deploys and lays out; errors name the curve. Sourced by tests/cli/run.sh (uses its TOOL,
# TMP, check, check_error).

echo "cli: import (drawings)"
check "import --help" 0 "$TOOL" import --help
grep -q -- '--tolerance' "$OUT" || bad "import --help lists the options"
# a grid: four polylines (with a kink) crossed by three lines and an arc, in mm
python3 -c 'import sys
L = ["0\nSECTION\n2\nHEADER\n9\n$INSUNITS\n70\n4\n0\nENDSEC\n0\nSECTION\n2\nENTITIES\n"]
for y in (0, 50, 100, 150):
    L.append("0\nLWPOLYLINE\n8\nA\n90\n3\n70\n0\n10\n-20\n20\n%g\n10\n85\n20\n%g\n10\n190\n20\n%g\n" % (y, y + 6, y))
for x in (0, 50, 100):
    L.append("0\nLINE\n8\nB\n10\n%g\n20\n-20\n11\n%g\n21\n170\n" % (x, x))
L.append("0\nARC\n8\nB\n10\n-250\n20\n75\n40\n400\n50\n-15\n51\n15\n0\nENDSEC\n0\nEOF\n")
open(sys.argv[1], "w").write("".join(L))
S = ["<svg xmlns=\"http://www.w3.org/2000/svg\">"]
for y in (0, 50, 100, 150):
    S.append("<polyline points=\"-20,%g 85,%g 190,%g\"/>" % (-y, -y - 6, -y))
for x in (0, 50, 100):
    S.append("<path d=\"M%g,20 V-170\"/>" % x)
S.append("<path d=\"M140,20 C160,-40 160,-110 140,-170\"/></svg>")
open(sys.argv[2], "w").write("\n".join(S) + "\n")' "$TMP/grid.dxf" "$TMP/grid.svg"
for f in dxf svg; do
    check "import grid.$f" 0 "$TOOL" import "$TMP/grid.$f" -o "$TMP/grid_$f.json" --tolerance 0.01
    grep -q "^import: 8 drawn curves -> 8 curves (4 and 4 in the two families), 16 joints, 16 free ends" "$ERR" \
        && ok "grid.$f: 16 joints, 16 free ends" || bad "grid.$f: summary"
    check "grid.$f: the design deploys" 0 "$TOOL" deploy "$TMP/grid_$f.json" --delta 10 --steps 3 -o "$TMP/grid_${f}_d"
    check "grid.$f: the design lays out" 0 "$TOOL" layout "$TMP/grid_$f.json" -o "$TMP/grid_$f.svg" --csv "$TMP/grid_$f.csv"
    run python3 tests/cli/cut_check.py svg "$TMP/grid_$f.json" "$TMP/grid_$f.csv" 0 0 '#ff0000' '#0000ff' "$TMP/grid_$f.svg"
    if [ "$rc" = 0 ]; then ok "grid.$f: its cut file checks"; else bad "grid.$f: its cut file"; fi
done
printf '<svg>\n<path d="M0 0 L100 0"/>\n<path d="M10 -10 L60 60"/>\n<path d="M90 -10 L40 60"/>\n</svg>\n' >"$TMP/odd.svg"
check_error "import: not two families" 3 "crosses curve 1 (path at line 3) at" "$TOOL" import "$TMP/odd.svg" -o "$TMP/odd.json"
grep -q "odd cycle of crossings puts them in the same family" "$ERR" || bad "import: the family error says why"
printf '<svg><path d="M0 0 L100 0"/><path d="M0 10 L100 10"/></svg>\n' >"$TMP/apart.svg"
check_error "import: a curve that crosses nothing" 3 "curve 0 (path at line 1) crosses no other curve" "$TOOL" import "$TMP/apart.svg" -o "$TMP/x.json"
printf '0\nSECTION\n2\nENTITIES\n0\nLINE\n10\nzero\n' >"$TMP/bad.dxf"
check_error "import: malformed DXF" 3 "bad.dxf: line 8: group code 10: 'zero' is not a number" "$TOOL" import "$TMP/bad.dxf" -o "$TMP/x.json"
check_error "import: bad extension" 2 "use a .dxf or .svg name" "$TOOL" import "$TMP/grid.txt" -o "$TMP/x.json"
check_error "import: missing drawing" 4 "nope.dxf" "$TOOL" import "$TMP/nope.dxf" -o "$TMP/x.json"
check_error "import: missing -o" 2 "missing the design file" "$TOOL" import "$TMP/grid.dxf"
check_error "import: bad tolerance" 2 "option '--tolerance'" "$TOOL" import "$TMP/grid.dxf" -o "$TMP/x.json" --tolerance 0
[ ! -e "$TMP/x.json" ] && ok "import: failures write no design" || bad "import: failures write no design"
