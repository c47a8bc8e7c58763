# Command-line tests of `cshell inverse` (planarization, spline design and design optimization
# towards a surface; docs/inverse.md). Sourced by tests/cli/run.sh (uses its TOOL, TMP, run, check,
# check_error, check_file, json_ok, png_ok, ok, bad).

echo "cli: inverse"
check "inverse --help" 0 "$TOOL" inverse --help
grep -q -- '--flatten-max-iterations' "$OUT" && grep -q -- '--target-cells' "$OUT" && grep -q 'exit codes:.*' "$OUT" ||
    bad "inverse --help lists the options"
run "$TOOL" --help
grep -q '^  inverse' "$OUT" && grep -q '^  7  inverse' "$OUT" && ok "--help lists inverse and exit 7" || bad "--help lists inverse and exit 7"

# a small pipeline: 5 x 5 grid, a short planarization, two design-optimization iterations
check "inverse: dome 5 x 5" 0 "$TOOL" inverse examples/inverse/dome.json --rows 5 --cols 5 --flatten-max-iterations 150 \
    --max-iterations 2 -o "$TMP/inv_dome"
grep -q '^flatten: after: segment length deviation max' "$ERR" && grep -q '^optimize: outputs written to' "$ERR" &&
    grep -q "^inverse: examples/inverse/dome.json -> $TMP/inv_dome in [0-9.]* s\$" "$ERR" &&
    ok "inverse: flatten, optimize and summary lines" || bad "inverse: flatten, optimize and summary lines"
missing=
for f in design.json planarization.json planarization.md flat_angles.png optimized.json deployed.json report.json report.md \
         history.csv objective.png initial_deviation.png optimized_deviation.png optimized_stress.png cut.svg cut.dxf beams.csv; do
    [ -s "$TMP/inv_dome/$f" ] || missing="$missing $f"
done
[ -z "$missing" ] && ok "inverse: every output" || bad "inverse: missing outputs:$missing"
check_file "inverse: flat_angles.png is a PNG" png_ok "$TMP/inv_dome/flat_angles.png"
run python3 -c 'import json,sys
d = sys.argv[1]
p = json.load(open(d + "/planarization.json")); r = json.load(open(d + "/report.json"))
flat = json.load(open(d + "/design.json")); dep = json.load(open(d + "/deployed.json"))
assert p["format"] == "cshell.flatten-report/1" and p["rows"] == 5 and p["joints"] == 25 and p["iterations"] == 150
assert p["design"] == d + "/design.json" and p["reachable"] is True and p["verdict"] == ""
assert p["admissible"] == {"max_length_deviation": 0.05, "min_angle_deg": 10, "lengths_kept": True, "angles_inside": True, "reachable": True}
fa = p["flat_angles"]
assert len(fa["histogram"]) == 18 and fa["bin_width_deg"] == 10 and sum(fa["histogram"]) == 25
assert 10 < fa["min_deg"] <= fa["mean_deg"] <= fa["max_deg"] < 170
assert p["final"]["length_deviation_max"] < 0.2 * p["initial"]["length_deviation_max"]
assert r["format"] == "cshell.optimize-report/1" and r["design"] == d + "/design.json" and r["target"] == "examples/inverse/dome.json"
assert r["iterations"] == 2
assert flat["format"] == "cshell.design/1" and flat["description"].startswith("cshell inverse examples/inverse/dome.json")
assert dep["format"] == "cshell.linkage/1" and "state" in dep
md = open(d + "/planarization.md").read()
assert "| before |" in md and "| after |" in md and "Reachable:" in md' "$TMP/inv_dome"
if [ "$rc" = 0 ]; then ok "inverse: reports, design and deployed linkage"; else bad "inverse: reports, design and deployed linkage"; fi
check "inverse: the deployed linkage reloads" 0 "$TOOL" deploy "$TMP/inv_dome/deployed.json" --steps 1 -o "$TMP/inv_dome_re"
ls -a "$TMP" | grep -q '^\.inv_dome\.' && bad "inverse: a staging directory left behind" || ok "inverse: no staging directory left"

# an unreachable surface: no planarization iterations leave the initial grid's 9 % length deviation
run "$TOOL" inverse examples/inverse/dome.json --rows 5 --cols 5 --flatten-max-iterations 0 -o "$TMP/inv_fail"
errors=$(grep -c '^cshell: ' "$ERR")
if [ "$rc" = 7 ] && [ "$errors" = 1 ] &&
   grep -q '^cshell: examples/inverse/dome.json: not reachable with the 5 x 5 grid of topology a: segment lengths not kept: deviation up to [0-9.]* % (bound 5 %); .*likely cause: too much Gaussian curvature for the 5 x 5 grid; try fewer rows and columns or topology b; design optimization not run' "$ERR"
then ok "inverse: unreachable surface: exit 7 and the reason"; else bad "inverse: unreachable surface: exit 7 and the reason (exit $rc)"; fi
[ -s "$TMP/inv_fail/planarization.json" ] && [ -s "$TMP/inv_fail/flat_angles.png" ] && [ ! -e "$TMP/inv_fail/optimized.json" ] &&
    grep -q '"reachable": false' "$TMP/inv_fail/planarization.json" && grep -q '^\*\*Not reachable\*\*: segment lengths not kept' "$TMP/inv_fail/planarization.md" &&
    ok "inverse: unreachable: planarization outputs only" || bad "inverse: unreachable: planarization outputs only"

# a mesh surface with texture coordinates, and one without
check "surface mesh with vt" 0 "$TOOL" surface examples/inverse/dome.json --obj "$TMP/inv_dome.obj" --obj-cells 12
check "inverse: OBJ surface" 0 "$TOOL" inverse "$TMP/inv_dome.obj" --rows 4 --cols 4 --flatten-max-iterations 60 --max-iterations 1 \
    -o "$TMP/inv_obj"
grep -q '^inverse: design optimization towards .*inv_dome.obj (288 triangles)' "$ERR" && ok "inverse: OBJ surface is its own target" ||
    bad "inverse: OBJ surface is its own target"
grep -v '^vt' "$TMP/inv_dome.obj" | sed 's|/[0-9]*||g' >"$TMP/inv_plain.obj"
# without vt: the harmonic chart onto the unit square (cs_mesh_square_chart) is the surface's uv
check "flatten: OBJ without vt" 0 "$TOOL" flatten "$TMP/inv_plain.obj" --rows 4 --cols 4 --max-iterations 60 -o "$TMP/inv_plain.json"
grep -q '^flatten: .*inv_plain.obj: no texture coordinates (vt): its harmonic chart onto the unit square is the surface.s uv' "$ERR" &&
    ok "flatten: the harmonic chart is announced" || bad "flatten: the harmonic chart is announced"
check "inverse: OBJ without vt" 0 "$TOOL" inverse "$TMP/inv_plain.obj" --rows 4 --cols 4 --flatten-max-iterations 60 \
    --max-iterations 1 -o "$TMP/inv_plain"
[ -f "$TMP/inv_plain/optimized.json" ] && ok "inverse: OBJ without vt: optimized.json" || bad "inverse: OBJ without vt: optimized.json"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 0\nv 6 5 0\nv 5 6 0\nf 1 2 3\nf 4 5 6\n' >"$TMP/inv_two.obj"
check_error "flatten: OBJ without vt that is no disk" 3 "inv_two.obj: no texture coordinates (vt), and no chart onto the unit square: map: the mesh is not a disk" \
    "$TOOL" flatten "$TMP/inv_two.obj" -o "$TMP/inv_x.json"

check_error "inverse: missing surface" 2 "missing the surface file" "$TOOL" inverse -o "$TMP/inv_x"
check_error "inverse: missing output" 2 "missing the output directory" "$TOOL" inverse examples/inverse/dome.json
check_error "inverse: no --target" 2 "unknown option '--target'" "$TOOL" inverse examples/inverse/dome.json --target x.obj -o "$TMP/inv_x"
check_error "inverse: no --report" 2 "unknown option '--report'" "$TOOL" inverse examples/inverse/dome.json --report x.json -o "$TMP/inv_x"
check_error "inverse: bad flatten option" 2 "option '--topology': 'c' is not a or b" "$TOOL" inverse examples/inverse/dome.json --topology c -o "$TMP/inv_x"
check_error "inverse: bad optimize option" 2 "option '--w-target'" "$TOOL" inverse examples/inverse/dome.json --w-target -1 -o "$TMP/inv_x"
check_error "inverse: bad flatten method" 2 "option '--flatten-method': 'x' is not newton-cg, ipopt or slsqp" "$TOOL" inverse examples/inverse/dome.json --flatten-method x -o "$TMP/inv_x"
check_error "inverse: flatten iterations" 2 "option '--flatten-max-iterations'" "$TOOL" inverse examples/inverse/dome.json --flatten-max-iterations -3 -o "$TMP/inv_x"
check_error "inverse: target cells" 2 "option '--target-cells'" "$TOOL" inverse examples/inverse/dome.json --target-cells 1 -o "$TMP/inv_x"
check_error "inverse: topology b too small" 2 "topology b needs --rows and --cols of at least 3" "$TOOL" inverse examples/inverse/dome.json --topology b --rows 2 -o "$TMP/inv_x"
check_error "inverse: missing surface file" 4 "nope.json: cannot open" "$TOOL" inverse "$TMP/nope.json" -o "$TMP/inv_x"
check_error "inverse: invalid surface file" 3 "bad_surface.json: knots_v[3]" "$TOOL" inverse "$TMP/bad_surface.json" -o "$TMP/inv_x"
echo x >"$TMP/inv_file.json"
check_error "inverse: output is a file" 4 "inv_file" "$TOOL" inverse examples/inverse/dome.json -o "$TMP/inv_file.json" --rows 3 --cols 3
[ ! -e "$TMP/inv_x" ] && ok "inverse: no output after the errors" || bad "inverse: no output after the errors"

# the shipped surfaces are what make_examples.sh makes
run sh examples/inverse/make_examples.sh "$TOOL" "$TMP/inv_examples"
same=0
for f in dome saddle bumps steep_dome; do cmp -s "examples/inverse/$f.json" "$TMP/inv_examples/$f.json" && same=$((same+1)); done
[ "$rc" = 0 ] && [ "$same" = 4 ] && ok "inverse: examples/inverse is make_examples.sh's output" ||
    bad "inverse: examples/inverse is make_examples.sh's output ($same of 4 equal)"
