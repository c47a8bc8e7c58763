#!/bin/sh
# Command-line tests on the shipped examples: exit codes, outputs, error lines.
# Usage: sh tests/cli/run.sh [path/to/cshell]
set -u
TOOL=${1:-build/cshell}
case $TOOL in /*) ;; *) TOOL=$(pwd)/$TOOL ;; esac
TMP=$(mktemp -d "${TMPDIR:-/tmp}/cshell_cli.XXXXXX") || exit 1
trap 'rm -rf "$TMP"' EXIT INT TERM
OUT=$TMP/stdout; ERR=$TMP/stderr
pass=0; fail=0
ok()  { pass=$((pass+1)); echo "  ok   $1"; }
bad() { fail=$((fail+1)); echo "  FAIL $1"; sed 's/^/       | /' "$OUT" "$ERR" | head -20; }

# run CMD...: run it, keeping stdout, stderr and the exit status in $rc
run() { "$@" >"$OUT" 2>"$ERR"; rc=$?; }

# check NAME EXPECTED_RC CMD...
check() {
    name=$1; want=$2; shift 2
    run "$@"
    if [ "$rc" = "$want" ]; then ok "$name"; else bad "$name (exit $rc, want $want)"; fi
}

# check_error NAME EXPECTED_RC TEXT CMD...: the exit code, and stderr has exactly one error
# line "cshell: ..." (besides progress lines "solve: ...") and it contains TEXT
check_error() {
    name=$1; want=$2; text=$3; shift 3
    run "$@"
    errors=$(grep -c '^cshell: ' "$ERR")
    others=$(grep -v -c -e '^cshell: ' -e '^solve: ' "$ERR")
    if [ "$rc" != "$want" ]; then bad "$name (exit $rc, want $want)"
    elif [ "$errors" != 1 ] || [ "$others" != 0 ]; then bad "$name ($errors error lines and $others other lines on stderr, want 1 and 0)"
    elif ! grep '^cshell: ' "$ERR" | grep -qF -- "$text"; then bad "$name (error line lacks '$text')"
    else ok "$name"; fi
}

json_ok() { python3 -c 'import json,sys; json.load(open(sys.argv[1]))' "$1" 2>/dev/null; }
png_ok()  { [ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ]; }
# check_file NAME TEST FILE: a predicate on an output file
check_file() { if "$2" "$3"; then ok "$1"; else bad "$1 ($3)"; fi; }
no_temp_files() {
    left=$(find "$1" -name '.*.tmp-*' | head -5)
    if [ -z "$left" ]; then ok "no temporary files left in $2"; else bad "temporary files left: $left"; fi
}

echo "cli: help and version"
check "--version" 0 "$TOOL" --version
grep -q '^cshell [0-9]' "$OUT" || bad "--version prints 'cshell <version>'"
check "--help" 0 "$TOOL" --help
grep -q 'exit codes' "$OUT" || bad "--help lists the exit codes"
check "solve --help" 0 "$TOOL" solve --help
grep -q -- '--max-iterations' "$OUT" || bad "solve --help lists the options"

echo "cli: every example solves"
for ex in examples/*.json; do
    base=$(basename "$ex" .json)
    check "solve $base" 0 "$TOOL" solve "$ex" -o "$TMP/$base.result.json" --png "$TMP/$base.png"
    grep -q "^solve: rod '.*': ok after" "$ERR" || bad "$base: progress line on stderr"
    check_file "$base: result is JSON" json_ok "$TMP/$base.result.json"
    check_file "$base: picture is a PNG" png_ok "$TMP/$base.png"
done
run python3 -c 'import json,sys
d = json.load(open(sys.argv[1]))
assert d["format"] == "cshell.result/1"
r = d["rods"][0]
for k in ("name", "status", "iterations", "stable", "gradient_norm", "energy", "points",
          "theta", "frames", "reactions", "max_von_mises", "von_mises"):
    assert k in r, k
assert len(r["points"]) == len(r["von_mises"]) == len(r["theta"]) + 1 == len(r["frames"]) + 1
assert r["status"] == "ok" and r["stable"] is True' "$TMP/cantilever.result.json"
if [ "$rc" = 0 ]; then ok "result fields"; else bad "result fields"; fi

echo "cli: result on stdout, overrides"
run "$TOOL" solve examples/cantilever.json -o -
if [ "$rc" = 0 ] && python3 -c 'import json,sys; json.load(sys.stdin)' <"$OUT"; then ok "-o - writes the result to stdout"
else bad "-o - writes the result to stdout"; fi
check "not converged: exit 5" 5 "$TOOL" solve examples/cantilever.json -o "$TMP/nc.json" --max-iterations 1
grep -q "warning: rod 'strip' did not converge" "$ERR" || bad "not converged: warning line"
run python3 -c 'import json,sys; assert json.load(open(sys.argv[1]))["rods"][0]["status"] == "not_converged"' "$TMP/nc.json"
if [ "$rc" = 0 ]; then ok "not converged: result written with its status"; else bad "not converged: result status"; fi
cat >"$TMP/unstable.json" <<'EOF'
{"format": "cshell.scenario/1",
 "materials": {"m": {"E": 1e9, "nu": 0.3}},
 "sections": {"s": {"type": "rectangle", "width": 0.01, "height": 0.002}},
 "rods": [{"name": "spinning", "line": {"from": [0, 0, 0], "to": [1, 0, 0], "edges": 10},
           "material": "m", "section": "s",
           "supports": [{"type": "pin", "vertex": 0}, {"type": "pin", "vertex": 10}]}]}
EOF
check "free rotation: not stable, exit 1" 1 "$TOOL" solve "$TMP/unstable.json" -o "$TMP/u.json"
grep -q "warning: rod 'spinning': the equilibrium is not stable" "$ERR" || bad "not stable: warning line"
check_file "not stable: result written" json_ok "$TMP/u.json"
check "--tolerance=1e-6 --verbose" 0 "$TOOL" solve examples/twisted.json -o "$TMP/t.json" --tolerance=1e-6 --verbose
grep -q '^newton ' "$ERR" || bad "--verbose prints Newton iterations"

echo "cli: usage errors (exit 2)"
check_error "no command" 2 "missing command" "$TOOL"
check_error "unknown command" 2 "unknown command 'solv'" "$TOOL" solv
check_error "unknown option" 2 "unknown option '--frobnicate'" "$TOOL" solve examples/cantilever.json -o "$TMP/x.json" --frobnicate
check_error "unknown global option" 2 "unknown option '--verbose'" "$TOOL" --verbose
check_error "missing -o" 2 "missing the result file" "$TOOL" solve examples/cantilever.json
check_error "missing scenario" 2 "missing the scenario file" "$TOOL" solve -o "$TMP/x.json"
check_error "two scenarios" 2 "unexpected argument" "$TOOL" solve examples/cantilever.json examples/twisted.json -o "$TMP/x.json"
check_error "option without value" 2 "needs a value" "$TOOL" solve examples/cantilever.json -o
check_error "partial integer" 2 "'12x' is not an integer" "$TOOL" solve examples/cantilever.json -o "$TMP/x.json" --max-iterations 12x
check_error "negative tolerance" 2 "'-1' is not a positive number" "$TOOL" solve examples/cantilever.json -o "$TMP/x.json" --tolerance -1
check_error "value for a flag" 2 "takes no value" "$TOOL" solve examples/cantilever.json -o "$TMP/x.json" --verbose=yes
check_error "output over the scenario" 2 "would overwrite the scenario" "$TOOL" solve examples/cantilever.json -o examples/cantilever.json

echo "cli: solve utilization (von Mises over the yield stress)"
check "solve: no yield stress" 0 "$TOOL" solve examples/cantilever.json -o "$TMP/u0.json"
grep -q "^solve: examples/cantilever.json: no material gives a yield stress: utilization not evaluated" "$ERR" \
    && ok "solve: no yield stress: said" || bad "solve: no yield stress: said"
# the library's spring steel (1100 MPa) under the cantilever's 205.8 MPa: 0.1871
python3 -c 'import json,sys; d = json.load(open(sys.argv[1])); d["materials"]["spring_steel"] = {"name": "spring_steel"}
json.dump(d, open(sys.argv[2], "w"))' examples/cantilever.json "$TMP/u_named.json"
check "solve: named material" 0 "$TOOL" solve "$TMP/u_named.json" -o "$TMP/u1.json"
grep -q "max von Mises 205.8 MPa, utilization 0.1871 (yield stress 1100 MPa)$" "$ERR" && ! grep -q warning "$ERR" \
    && ok "solve: utilization 0.1871 of the library's spring steel" || bad "solve: utilization of the library's spring steel"
sed 's/"density": 7850/"density": 7850, "yield_stress": 1.5e8/' examples/cantilever.json >"$TMP/u_weak.json"
check "solve: yield stress below the stress" 0 "$TOOL" solve "$TMP/u_weak.json" -o "$TMP/u2.json"
grep -q "^cshell: warning: $TMP/u_weak.json: rod 'strip': von Mises stress 1.372 times the yield stress (205.8 MPa, yield stress 150 MPa of material 'spring_steel')" "$ERR" \
    && ok "solve: utilization warning above 1" || bad "solve: utilization warning above 1"

echo "cli: invalid input (exit 3)"
printf '{"format": "cshell.scenario/1",\n "rods": [}\n' >"$TMP/malformed.json"
check_error "malformed JSON" 3 "malformed.json: line 2, column" "$TOOL" solve "$TMP/malformed.json" -o "$TMP/x.json"
printf '{"format": "cshell.linkage/1"}\n' >"$TMP/format.json"
check_error "wrong format" 3 "format: unsupported format 'cshell.linkage/1'" "$TOOL" solve "$TMP/format.json" -o "$TMP/x.json"
sed 's/"vertex": 40/"vertex": 57/' examples/cantilever.json >"$TMP/range.json"
check_error "vertex out of range" 3 "range.json: rods[0].loads[0].vertex: 57 is out of range (rod 'strip' has 41 vertices)" "$TOOL" solve "$TMP/range.json" -o "$TMP/x.json"
sed 's/"density"/"densty"/' examples/cantilever.json >"$TMP/typo.json"
check_error "unknown key" 3 "materials.spring_steel.densty: unknown key (did you mean 'density'?)" "$TOOL" solve "$TMP/typo.json" -o "$TMP/x.json"
sed 's/"nu": 0.3/"nu": 0.7/' examples/cantilever.json >"$TMP/nu.json"
check_error "nu out of range" 3 "materials.spring_steel.nu: 0.7 is outside (-1, 0.5)" "$TOOL" solve "$TMP/nu.json" -o "$TMP/x.json"
sed 's/"supports": \[/"supports": [{"type": "clamp", "end": "start"}, /' examples/pinched_ring.json >"$TMP/ringclamp.json"
check_error "clamp on a closed rod" 3 "ringclamp.json: rods[0].supports[0].type: 'clamp' holds an end, and closed rod 'ring' has none" "$TOOL" solve "$TMP/ringclamp.json" -o "$TMP/x.json"
sed 's/"type": "couple", "vertex": 40/"type": "couple", "vertex": 41/' examples/end_couple.json >"$TMP/couple.json"
check_error "couple vertex out of range" 3 "couple.json: rods[0].loads[0].vertex: 41 is out of range (rod 'strip' has 41 vertices)" "$TOOL" solve "$TMP/couple.json" -o "$TMP/x.json"
run python3 -c 'import json,sys
r = json.load(open(sys.argv[1]))["rods"][0]
assert r["closed"] is True and len(r["points"]) == len(r["theta"]) == len(r["frames"]) == len(r["von_mises"]) == 64
assert r["status"] == "ok" and r["stable"] is True' "$TMP/pinched_ring.result.json"
if [ "$rc" = 0 ]; then ok "closed ring result: one edge per vertex"; else bad "closed ring result: one edge per vertex"; fi
echo "previous result" >"$TMP/keep.json"
check_error "failure keeps the old output" 3 "rods[0]" "$TOOL" solve "$TMP/range.json" -o "$TMP/keep.json" --png "$TMP/keep.png"
if [ "$(cat "$TMP/keep.json")" = "previous result" ] && [ ! -e "$TMP/keep.png" ]; then ok "old output untouched"
else bad "old output untouched"; fi

echo "cli: files (exit 4)"
check_error "missing scenario file" 4 "nope.json: cannot open" "$TOOL" solve "$TMP/nope.json" -o "$TMP/x.json"
check_error "output directory missing" 4 "no/such/dir/r.json" "$TOOL" solve examples/cantilever.json -o "$TMP/no/such/dir/r.json"
mkdir "$TMP/adir"
check_error "output is a directory" 4 "adir: is a directory" "$TOOL" solve examples/twisted.json -o "$TMP/adir"
check_error "picture is a directory" 4 "adir: is a directory" "$TOOL" solve examples/twisted.json -o "$TMP/y.json" --png "$TMP/adir"
no_temp_files "$TMP" "the output directory"
no_temp_files examples "examples/"

echo "cli: deploy (linkages)"
check "deploy --help" 0 "$TOOL" deploy --help
grep -q -- '--angle' "$OUT" || bad "deploy --help lists the options"
run "$TOOL" --help
grep -q '^  deploy' "$OUT" && ok "--help lists deploy" || bad "--help lists deploy"
# deploy_outputs NAME DIR K: every output of a deployment with K steps
deploy_outputs() {
    name=$1; dir=$2; k=$3
    for f in deployed.json deployment.csv deployed.obj deployed.ply deployed.dxf deployed.glb joints.csv flat.png \
             deployed.png deployment.png; do
        [ -s "$dir/$f" ] || bad "$name: $f written"
    done
    check_file "$name: deployed.json is JSON" json_ok "$dir/deployed.json"
    check_file "$name: flat.png is a PNG" png_ok "$dir/flat.png"
    check_file "$name: deployed.png is a PNG" png_ok "$dir/deployed.png"
    rows=$(wc -l <"$dir/deployment.csv")
    if [ "$(head -1 "$dir/deployment.csv")" = "step,angle_deg,energy,stretch,bend,twist,torque,max_von_mises,iterations,stable,solver_steps,limit_point,energy_released,lowest_eigenvalue,fold_angle_deg,interpolated" ] &&
       [ "$rows" = $((k + 2)) ]; then ok "$name: CSV header and $((k + 1)) rows (start + $k steps)"
    else bad "$name: CSV header and rows ($rows lines)"; fi
    if grep -q '^v ' "$dir/deployed.obj" && grep -q '^f ' "$dir/deployed.obj"; then ok "$name: OBJ has v and f records"
    else bad "$name: OBJ records"; fi
    if [ "$(head -1 "$dir/deployed.ply")" = "ply" ] && grep -q '^property float stress' "$dir/deployed.ply"; then ok "$name: PLY header with stress"
    else bad "$name: PLY header"; fi
    check_file "$name: deployment.png is a PNG" png_ok "$dir/deployment.png"
    # the CAD exports re-read (OBJ groups, joints.csv, GLB chunks and accessors, DXF through ezdxf)
    run "${PYTHON:-/usr/bin/python3}" tests/cli/deployed_check.py "$dir"
    if [ "$rc" = 0 ]; then ok "$name: OBJ, DXF, glTF and joints.csv agree"; else bad "$name: deployed exports"; fi
    run python3 -c 'import json,sys
d = json.load(open(sys.argv[1]))
assert d["format"] == "cshell.linkage/1"
s = d["state"]
assert len(s["joint_frames"]) == len(d["joints"]) and len(s["material_d1"]) > 0 and s["energy"] >= 0' "$dir/deployed.json"
    if [ "$rc" = 0 ]; then ok "$name: deployed.json has the state"; else bad "$name: deployed.json state"; fi
}
for ex in fan_grid rhombic_grid curved_grid; do
    check "deploy $ex" 0 "$TOOL" deploy "examples/linkages/$ex.json" -o "$TMP/dep_$ex"
    K=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["deployment"]["steps"])' "examples/linkages/$ex.json")
    grep -q '^deploy: step 1/.*angle .* deg, energy .* J, torque .* N m, max von Mises .* MPa, .* iterations in .* solver steps, stable' "$ERR" ||
        bad "$ex: progress line per step"
    [ "$(grep -c '^deploy: step ' "$ERR")" = "$K" ] || bad "$ex: $K progress lines"
    deploy_outputs "$ex" "$TMP/dep_$ex" "$K"
done
# on a terminal a solve's Newton iterations show on one line redrawn in place (\r, erase to the
# end of the line) and erased before each step's line; the runs above (stderr a file) show none
if command -v script >/dev/null 2>&1; then
    TERM=xterm script -qec "'$TOOL' deploy examples/linkages/fan_grid.json --steps 2 -o '$TMP/dep_tty'" /dev/null >"$OUT" 2>"$ERR"
    if python3 -c 'import sys
s = open(sys.argv[1], encoding="utf-8", errors="replace", newline="").read()
el = "\r\x1b[K"
assert el + "deploy: step 1/2: Newton iteration 1, |g| " in s, "no progress line"
assert el + "deploy: step 1/2: angle " in s and el + "deploy: step 2/2: angle " in s, "progress not erased"
assert s.count("deploy: step 2/2: angle") == 1' "$OUT"; then ok "deploy on a terminal: an updating progress line"
    else bad "deploy on a terminal: an updating progress line"; fi
    run "$TOOL" deploy examples/linkages/fan_grid.json --steps 2 -o "$TMP/dep_notty"
    if [ "$rc" = 0 ] && ! grep -q "$(printf '\033')" "$ERR"; then ok "deploy into a file: no progress line"
    else bad "deploy into a file: no progress line"; fi
else
    echo "  skip deploy on a terminal (no script(1))"
fi
# two assembly threads: the same sums in the same order (cshell/linkage.h "Parallel assembly"), so
# the same iterations and numbers to the last digit
check "deploy curved_grid --threads 2" 0 "$TOOL" deploy examples/linkages/curved_grid.json --threads 2 -o "$TMP/dep_thr"
if cmp -s "$TMP/dep_curved_grid/deployment.csv" "$TMP/dep_thr/deployment.csv" &&
   cmp -s "$TMP/dep_curved_grid/deployed.json" "$TMP/dep_thr/deployed.json"; then ok "--threads 2: deployment.csv and deployed.json byte-identical to one thread's"
else bad "--threads 2: deployment.csv and deployed.json byte-identical to one thread's"; fi
check_error "deploy: --threads 0" 2 "option '--threads'" "$TOOL" deploy examples/linkages/curved_grid.json --threads 0 -o "$TMP/d1"
check "continue a deployed state (--delta 5)" 0 "$TOOL" deploy "$TMP/dep_fan_grid/deployed.json" --delta 5 --steps 3 -o "$TMP/dep_fan_2"
deploy_outputs "continued" "$TMP/dep_fan_2" 3
run python3 -c 'import csv,sys
a = list(csv.DictReader(open(sys.argv[1])))[-1]; b = list(csv.DictReader(open(sys.argv[2])))
assert abs(float(b[0]["angle_deg"]) - float(a["angle_deg"])) < 1e-9, "continues at the saved angle"
assert abs(float(b[0]["energy"]) - float(a["energy"])) <= 1e-9 * abs(float(a["energy"])), "same energy"
assert abs(float(b[-1]["angle_deg"]) - float(a["angle_deg"]) - 5) < 1e-9' "$TMP/dep_fan_grid/deployment.csv" "$TMP/dep_fan_2/deployment.csv"
if [ "$rc" = 0 ]; then ok "continued deployment starts at the saved angle and energy"; else bad "continued deployment start"; fi
check "deploy --down --steps 2" 0 "$TOOL" deploy examples/linkages/fan_grid.json --angle 70 --steps 2 --down -o "$TMP/dep_down"
deploy_outputs "--down" "$TMP/dep_down" 2
check_error "deploy: angle outside (0, 180)" 3 "option '--angle': 190 is outside (0, 180)" "$TOOL" deploy examples/linkages/fan_grid.json --angle 190 -o "$TMP/d1"
check_error "deploy: delta leaves (0, 180)" 3 "option '--delta'" "$TOOL" deploy examples/linkages/fan_grid.json --delta 95 -o "$TMP/d1"
check_error "deploy: --angle and --delta" 2 "at most one of '--angle' and '--delta'" "$TOOL" deploy examples/linkages/fan_grid.json --angle 50 --delta 5 -o "$TMP/d1"
check_error "deploy: --up and --down" 2 "at most one of '--up' and '--down'" "$TOOL" deploy examples/linkages/fan_grid.json --up --down -o "$TMP/d1"
check_error "deploy: missing -o" 2 "missing the output directory" "$TOOL" deploy examples/linkages/fan_grid.json
check_error "deploy: OBJ without --section" 2 "needs its cross-section" "$TOOL" deploy tests/data/elasticrods/nonuniform_linkage.obj --angle 30 -o "$TMP/d1"
check_error "deploy: --section with JSON" 2 "'--section' is for OBJ inputs" "$TOOL" deploy examples/linkages/fan_grid.json --section tests/data/elasticrods/cross_sections/Rectangle.json -o "$TMP/d1"
check_error "deploy: bad angle value" 2 "'--angle': 'ten' is not a number" "$TOOL" deploy examples/linkages/fan_grid.json --angle ten -o "$TMP/d1"
sed 's/"rods": \[/"rods": [{"joints": [0, 1], "colour": 1}, /' examples/linkages/fan_grid.json >"$TMP/lk_key.json"
check_error "deploy: unknown key" 3 "lk_key.json: rods[0].colour: unknown key" "$TOOL" deploy "$TMP/lk_key.json" -o "$TMP/d1"
printf '{"format": "cshell.linkage/1",\n "joints": [}\n' >"$TMP/lk_bad.json"
check_error "deploy: malformed JSON" 3 "lk_bad.json: line 2, column" "$TOOL" deploy "$TMP/lk_bad.json" -o "$TMP/d1"
python3 -c 'import json,sys; d = json.load(open(sys.argv[1])); del d["joints"]; json.dump(d, open(sys.argv[2], "w"))' examples/linkages/fan_grid.json "$TMP/lk_nojoints.json"
check_error "deploy: missing joints" 3 "lk_nojoints.json: joints: required field is missing" "$TOOL" deploy "$TMP/lk_nojoints.json" -o "$TMP/d1"
python3 -c 'import json,sys; d = json.load(open(sys.argv[1])); d["rods"].append({"joints": [d["rods"][0]["joints"][0]], "start": [5, 5, 0], "end": [6, 6, 0]}); json.dump(d, open(sys.argv[2], "w"))' examples/linkages/fan_grid.json "$TMP/lk_three.json"
check_error "deploy: three rods at a joint" 3 "lk_three.json: rods[12].joints[0]: joint" "$TOOL" deploy "$TMP/lk_three.json" -o "$TMP/d1"
python3 -c 'import json,sys; d = json.load(open(sys.argv[1])); d["deployment"]["angle_deg"] = 200; json.dump(d, open(sys.argv[2], "w"))' examples/linkages/fan_grid.json "$TMP/lk_angle.json"
check_error "deploy: file angle outside (0, 180)" 3 "lk_angle.json: deployment.angle_deg: 200 is outside (0, 180)" "$TOOL" deploy "$TMP/lk_angle.json" -o "$TMP/d1"
check_error "deploy: missing linkage file" 4 "nope.json: cannot open" "$TOOL" deploy "$TMP/nope.json" --angle 50 -o "$TMP/d1"
echo "not a directory" >"$TMP/afile"
check_error "deploy: output is a file" 4 "afile: not a directory" "$TOOL" deploy examples/linkages/fan_grid.json -o "$TMP/afile"
check_error "deploy: output parent missing" 4 "cannot create the output directory" "$TOOL" deploy examples/linkages/fan_grid.json -o "$TMP/no/such/dir"
no_temp_files "$TMP" "the deploy output directories"
echo "cli: cross-section files of absurd magnitudes (exit 3 at the file's field)"
OBJ=tests/data/elasticrods/nonuniform_linkage.obj
sec() { printf '{"type": "Rectangle", "young": %s, "poisson": 0.3, "params": [%s]}\n' "$1" "$2" >"$TMP/$3"; }
sec 20000 "2e+148, 2e+147" sec_huge.json      # once a SIGSEGV (heap overflow in the mesher)
check_error "deploy: 2e148 section" 3 "sec_huge.json: params: section: the area moment I_uu would be about 10^591" "$TOOL" deploy "$OBJ" --section "$TMP/sec_huge.json" --delta 0.5 --steps 1 -o "$TMP/d2"
sec 20000 "1e+150, 1e+150" sec_1e150.json     # once exit 6 "segment midpoint is a vertex"
check_error "deploy: 1e150 section" 3 "sec_1e150.json: params: section:" "$TOOL" deploy "$OBJ" --section "$TMP/sec_1e150.json" --delta 0.5 --steps 1 -o "$TMP/d2"
sec 20000 "1e-300, 1e-300" sec_tiny.json
check_error "deploy: 1e-300 section" 3 "sec_tiny.json: params: section: the area would be about 10^-600" "$TOOL" deploy "$OBJ" --section "$TMP/sec_tiny.json" --delta 0.5 --steps 1 -o "$TMP/d2"
sec 20000 "1e-05, 1e+10" sec_slender.json     # once blamed on a mesh_size the file has not, without its name
check_error "deploy: slender section" 3 "sec_slender.json: params: section: too slender to mesh" "$TOOL" deploy "$OBJ" --section "$TMP/sec_slender.json" --delta 0.5 --steps 1 -o "$TMP/d2"
sec 20000 "1e+50, 1e+50" sec_stiff.json       # once failed in the Newton options
check_error "deploy: stiffness out of range" 3 "sec_stiff.json: params: with young 20000 MPa, the axial stiffness E A" "$TOOL" deploy "$OBJ" --section "$TMP/sec_stiff.json" --delta 0.5 --steps 1 -o "$TMP/d2"
sec 5e-324 "0.02, 0.002" sec_young.json       # once blamed on the OBJ file
check_error "deploy: subnormal young" 3 "sec_young.json: young: 4.94066e-324 MPa is outside" "$TOOL" deploy "$OBJ" --section "$TMP/sec_young.json" --delta 0.5 --steps 1 -o "$TMP/d2"
check_error "solve: subnormal polygon section" 3 "sections.strip: section: the area would be about 10^-647" "$TOOL" solve fuzz/regressions/scenario/polygon_subnormal_triangle.json -o "$TMP/sub.json"

# a saved state that rests stress-free (energy at round-off, 1e-25 J) continues: the energy check of a
# restored state has a floor at round-off instead of being relative only
check "deploy: a stress-free deployment" 0 "$TOOL" deploy examples/designs/curved_lattice.json -o "$TMP/free"
check "deploy: continues from its stress-free saved state" 0 "$TOOL" deploy "$TMP/free/deployed.json" --delta -5 --steps 2 -o "$TMP/free2"

. "$(dirname "$0")/layout.sh"
. "$(dirname "$0")/import.sh"
. "$(dirname "$0")/generate.sh"
. "$(dirname "$0")/strict.sh"
. "$(dirname "$0")/optimize.sh"
. "$(dirname "$0")/optimize_examples.sh"
. "$(dirname "$0")/surface.sh"
. "$(dirname "$0")/flatten.sh"
. "$(dirname "$0")/kit.sh"
. "$(dirname "$0")/kit_ortho.sh"
. "$(dirname "$0")/output_check.sh"
. "$(dirname "$0")/analyze.sh"
. "$(dirname "$0")/inverse.sh"

echo "cli: $pass passed, $fail failed"
[ "$fail" = 0 ]
