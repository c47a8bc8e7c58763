# Command-line tests of `cshell flatten` (planarization of a target surface into a design).
# Sourced by tests/cli/run.sh (uses its TOOL, TMP, run, check, check_error, check_file, json_ok, ok, bad).

echo "cli: flatten"
check "flatten --help" 0 "$TOOL" flatten --help
grep -q -- '--topology' "$OUT" && grep -q -- '--w-eq' "$OUT" || bad "flatten --help lists the options"
run "$TOOL" --help
grep -q '^  flatten' "$OUT" && ok "--help lists flatten" || bad "--help lists flatten"

# flat_ok NAME TOPOLOGY SURFACE ROWS COLS: a short planarization writes a design and its report
flat_ok() {
    fn=$1; topo=$2; surf=$3; rows=$4; cols=$5
    check "flatten $fn" 0 "$TOOL" flatten "$surf" --topology "$topo" --rows "$rows" --cols "$cols" --max-iterations 150 \
        -o "$TMP/flat_$fn.json" --report "$TMP/flat_$fn.report.json"
    if grep -q "^flatten: .*: topology $topo, $rows x $cols grid: [0-9]* joints, [0-9]* curves, [0-9]* segments, [0-9]* quadrilaterals" "$ERR" &&
       grep -q '^flatten: before: segment length deviation max [0-9.]* %, mean [0-9.]* %; residual force per joint max' "$ERR" &&
       grep -q '^flatten: after: segment length deviation max [0-9.]* %' "$ERR" &&
       grep -q "^flatten: design: .* nodes, .* curves, .* segments, k = 1; opening angles of its splines .* deploys to .* deg -> $TMP/flat_$fn.json\$" "$ERR"
    then ok "$fn: grid, before, after and design lines"; else bad "$fn: grid, before, after and design lines"; fi
    check_file "$fn: report is JSON" json_ok "$TMP/flat_$fn.report.json"
    check "$fn: the design loads in layout" 0 "$TOOL" layout "$TMP/flat_$fn.json" -o "$TMP/flat_$fn.svg"
}
flat_ok dome_a a examples/surfaces/dome.json 5 6
flat_ok saddle_b b examples/surfaces/saddle.json 7 7
run python3 -c 'import json,sys
r = json.load(open(sys.argv[1])); d = json.load(open(sys.argv[2]))
assert r["format"] == "cshell.flatten-report/1" and r["topology"] == "a" and r["rows"] == 5 and r["cols"] == 6
assert r["joints"] == 30 and r["curves"] == 11 and r["segments"] == 49 and r["quadrilaterals"] == 20
assert r["weights"] == {"len": 5000, "alpha": 5, "eq": 0.01, "bnd": 5, "area_eps": 1e-05}
i, f = r["initial"], r["final"]
assert f["objective"] < 0.1 * i["objective"], (i["objective"], f["objective"])
assert f["length_deviation_max"] < 0.2 * i["length_deviation_max"]
assert f["force_max"] < i["force_max"] and f["min_constraint"] > 0
assert abs(i["flat_angle_min_deg"] - 60) < 1e-9 and abs(i["flat_angle_max_deg"] - 60) < 1e-9
assert r["reachable"] is True and r["verdict"] == "" and sum(r["flat_angles"]["histogram"]) == 30
assert d["format"] == "cshell.design/1" and d["name"] == "dome" and len(d["nodes"]) == 30 and len(d["curves"]) == 11
assert d["deployment"]["steps"] == 20 and abs(d["deployment"]["angle_deg"] - f["deployed_angle_mean_deg"]) < 1e-6
assert d["description"].startswith("cshell flatten examples/surfaces/dome.json") and "-o" not in d["description"].split()' \
    "$TMP/flat_dome_a.report.json" "$TMP/flat_dome_a.json"
if [ "$rc" = 0 ]; then ok "dome_a: the report and the design"; else bad "dome_a: the report and the design"; cat "$ERR"; fi

# the design deploys to its default angle, and is a start for design optimization
check "flatten: the design deploys" 0 "$TOOL" deploy "$TMP/flat_dome_a.json" --steps 6 -o "$TMP/flat_dome_a_dep"
check "surface mesh of the target" 0 "$TOOL" surface examples/surfaces/dome.json --obj "$TMP/flat_dome.obj" --obj-cells 12
check "flatten: the design optimizes towards the surface" 0 "$TOOL" optimize "$TMP/flat_dome_a.json" --target "$TMP/flat_dome.obj" \
    --max-iterations 2 -o "$TMP/flat_dome_a_opt"

# no iterations: the initial grid keeps its length deviation (9 %): a warning, the design written
check "flatten: unreachable is a warning" 0 "$TOOL" flatten examples/surfaces/dome.json --rows 5 --cols 5 --max-iterations 0 \
    -o "$TMP/flat_unreach.json" --report "$TMP/flat_unreach.report.json"
grep -q '^cshell: warning: examples/surfaces/dome.json: the surface is not reachable with this grid: segment lengths not kept' "$ERR" &&
    grep -q '"reachable": false' "$TMP/flat_unreach.report.json" && [ -s "$TMP/flat_unreach.json" ] &&
    ok "flatten: unreachable: warning, report and design" || bad "flatten: unreachable: warning, report and design"

check_error "flatten: missing surface" 2 "missing the surface file" "$TOOL" flatten -o "$TMP/x.json"
check_error "flatten: missing output" 2 "missing the design file" "$TOOL" flatten examples/surfaces/dome.json
check_error "flatten: bad topology" 2 "option '--topology': 'c' is not a or b" "$TOOL" flatten examples/surfaces/dome.json --topology c -o "$TMP/x.json"
check_error "flatten: rows out of range" 2 "option '--rows'" "$TOOL" flatten examples/surfaces/dome.json --rows 1 -o "$TMP/x.json"
check_error "flatten: topology b too small" 2 "topology b needs --rows and --cols of at least 3" "$TOOL" flatten examples/surfaces/dome.json --topology b --rows 2 -o "$TMP/x.json"
check_error "flatten: area epsilon" 2 "option '--area-eps': must be below 0.01" "$TOOL" flatten examples/surfaces/dome.json --area-eps 0.01 -o "$TMP/x.json"
check_error "flatten: unknown method" 2 "is not newton-cg, ipopt or slsqp" "$TOOL" flatten examples/surfaces/dome.json --method bfgs -o "$TMP/x.json"
check_error "flatten: output over the input" 2 "would overwrite" "$TOOL" flatten "$TMP/surf_dome.json" -o "$TMP/surf_dome.json"
check_error "flatten: missing surface file" 4 "nope.json: cannot open" "$TOOL" flatten "$TMP/nope.json" -o "$TMP/x.json"
check_error "flatten: invalid surface file" 3 "bad_surface.json: knots_v[3]" "$TOOL" flatten "$TMP/bad_surface.json" -o "$TMP/x.json"
printf '{"format": "cshell.surface/1", "degree_u": 1, "degree_v": 1, "knots_u": [0, 0, 1, 1], "knots_v": [0, 0, 1, 1],\n "control_points": [[[0, 0, 0], [1, 0, 0]], [[0, 0, 0], [1, 0, 0]]]}\n' >"$TMP/flat_surface.json"
check_error "flatten: a surface without normals" 3 "flat_surface.json: planarize: the surface has no normal at a grid point" "$TOOL" flatten "$TMP/flat_surface.json" -o "$TMP/x.json"
check_error "flatten: unwritable design" 4 "no/such" "$TOOL" flatten examples/surfaces/vault.json --rows 3 --cols 3 --max-iterations 5 -o "$TMP/no/such/x.json"
[ ! -e "$TMP/x.json" ] && ok "flatten: no output after the errors" || bad "flatten: no output after the errors"
