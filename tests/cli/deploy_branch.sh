#!/bin/sh
# Branch switching at a critical point (eigen branching, the default) on the lattice_rbf example,
# whose flat state must buckle: with its own defaults (no --up / --down) it deploys through a
# reported branch switch onto the state of the hand-set bump method up to the layout's mirror
# symmetry (same energy and shape: measured 8e-16 and 5e-16), forced down it lands on exactly the
# bump's state (joints within 1e-12 m, measured 1e-15), and the default (up) and down states are
# mirror copies of each other, not the same state. Option errors of --branching.
set -u
TOOL=${1:-build/cshell}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
pass=0; fail=0
res() { if [ "$1" = 0 ]; then pass=$((pass+1)); echo "  ok   $2"; else fail=$((fail+1)); echo "  FAIL $2"; fi; }
D=examples/designs/lattice_rbf.json
"$TOOL" deploy "$D" -o "$OUT/eigen" >"$OUT/eigen.log" 2>&1
res $? "lattice_rbf deploys with its own defaults"
grep -q 'branch switch up, lowest eigenvalue -' "$OUT/eigen.log"; res $? "the branch switch is reported (up on a tie)"
grep -q 'the other side: ' "$OUT/eigen.log"; res $? "the other side's energy is reported"
"$TOOL" deploy "$D" --up --branching bump -o "$OUT/bump" >"$OUT/bump.log" 2>&1
res $? "lattice_rbf deploys with the bump"
python3 tests/cli/same_shape.py "$OUT/eigen/deployed.json" "$OUT/bump/deployed.json" 1e-12 1e-12
res $? "default and bump states: same energy and shape"
"$TOOL" deploy "$D" --down -o "$OUT/down" >"$OUT/down.log" 2>&1
res $? "lattice_rbf deploys forced down"
grep -q 'branch switch down' "$OUT/down.log"; res $? "forced down: branch switch down"
# joint_gap A B: the largest distance between the same joint in two states (m)
joint_gap() {
    python3 - "$1" "$2" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
qa, qb = a['state']['q'], b['state']['q']
print(max(abs(qa[9 * j + c] - qb[9 * j + c]) for j in range(len(a['joints'])) for c in range(3)))
PY
}
g=$(joint_gap "$OUT/down/deployed.json" "$OUT/bump/deployed.json")
python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) <= 1e-12 else 1)" "$g"; res $? "forced down = the bump's state (joints within $g m)"
g=$(joint_gap "$OUT/down/deployed.json" "$OUT/eigen/deployed.json")
python3 tests/cli/same_shape.py "$OUT/down/deployed.json" "$OUT/eigen/deployed.json" 1e-12 1e-12 >/dev/null &&
    python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) > 1e-2 else 1)" "$g"
res $? "up and down: mirror copies (same shape, joints $g m apart)"
"$TOOL" deploy "$D" --branching sideways -o "$OUT/x" >"$OUT/x.log" 2>&1
rc=$?; [ "$rc" = 2 ] && grep -q "option '--branching': 'sideways' is not 'eigen' or 'bump'" "$OUT/x.log"
res $? "--branching sideways: usage error (exit $rc)"
echo "cli: $pass passed, $fail failed"
[ "$fail" = 0 ]
