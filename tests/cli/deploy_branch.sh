#!/bin/sh
# Branch switching at a critical point (eigen branching, the default) on the lattice_rbf example,
# whose flat state must buckle: with its own defaults (no --up / --down) it deploys through a
# reported branch switch onto the state of the hand-set bump method up to the layout's mirror
# symmetry (same energy and shape: measured 8e-16 and 5e-16), forced down with fixed steps it lands on exactly the
# bump's state (joints within 1e-12 m, measured 1e-15), and the default (up) and down states are
# mirror copies of each other, not the same state. A snap-through back from the upper of two stable
# branches is reported as a limit point. Interpolated outputs of adaptive stepping. Option errors of
# --branching, --stepping and --outputs.
. "$(dirname "$0")/harness.sh"
D=examples/designs/lattice_rbf.json
"$TOOL" deploy "$D" -o "$OUT/eigen" >"$OUT/eigen.log" 2>&1
res $? "lattice_rbf deploys with its own defaults"
grep -q 'branch switch up, lowest eigenvalue -' "$OUT/eigen.log"; res $? "the branch switch is reported (up on a tie)"
grep -q 'the other side: ' "$OUT/eigen.log"; res $? "the other side's energy is reported"
"$TOOL" deploy "$D" --up --branching bump -o "$OUT/bump" >"$OUT/bump.log" 2>&1
res $? "lattice_rbf deploys with the bump"
python3 tests/cli/same_shape.py "$OUT/eigen/deployed.json" "$OUT/bump/deployed.json" 1e-12 1e-12
res $? "default and bump states: same energy and shape"
"$TOOL" deploy "$D" --down --stepping adaptive -o "$OUT/down" >"$OUT/down.log" 2>&1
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
# With fixed stepping (the default) the two methods take the same steps: the same state, joint by joint. Adaptive
# stepping reaches it by other steps: the same shape (measured 3e-16 in energy and
# distances), moved rigidly (the pinned joint leaves a rotation about it that only rounds off).
"$TOOL" deploy "$D" --down --stepping fixed -o "$OUT/downf" >"$OUT/downf.log" 2>&1
g=$(joint_gap "$OUT/downf/deployed.json" "$OUT/bump/deployed.json")
python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) <= 1e-12 else 1)" "$g"; res $? "forced down, fixed steps = the bump's state (joints within $g m)"
python3 tests/cli/same_shape.py "$OUT/down/deployed.json" "$OUT/bump/deployed.json" 1e-12 1e-12
res $? "forced down, adaptive steps = the bump's state up to a rigid motion"
g=$(joint_gap "$OUT/down/deployed.json" "$OUT/eigen/deployed.json")
python3 tests/cli/same_shape.py "$OUT/down/deployed.json" "$OUT/eigen/deployed.json" 1e-12 1e-12 >/dev/null &&
    python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) > 1e-2 else 1)" "$g"
res $? "up and down: mirror copies (same shape, joints $g m apart)"
# A limit point. lattice_rbf has two stable states at 75 deg: its 6-step deployment ends on 2.7158 J,
# the 12-step fixed one on 2.7519 J. Deployed back to 87 deg, the upper branch folds at 85.8 deg and
# the state snaps through onto the lower one, releasing 1.83e-3 J (measured 0.00183108 J; the
# adaptive steps locate the fold; 0.025-degree fixed steps measure 0.00191839 J): reported on that
# step's line and in its CSV row only.
"$TOOL" deploy "$D" --stepping fixed --steps 12 -o "$OUT/upper" >"$OUT/upper.log" 2>&1
"$TOOL" deploy "$OUT/upper/deployed.json" --angle 87 --steps 4 --stepping adaptive -o "$OUT/back" >"$OUT/back.log" 2>&1
res $? "the upper branch deploys back to 87 deg"
grep -q '^deploy: step 4/4: .*(limit point: snapped through, 0.0018[0-9]* J released)' "$OUT/back.log"
res $? "the snap-through is reported on its step"
python3 - "$OUT/back/deployment.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
flags = [r['limit_point'] for r in rows[1:]]
rel = float(rows[4]['energy_released'])
print("    limit_point per step %s, energy released %.6g J" % (flags, rel))
sys.exit(0 if flags == ['false', 'false', 'false', 'true'] and 1.7e-3 < rel < 2.0e-3 else 1)
PY
res $? "deployment.csv: the limit point and the energy released"
# The fold test (deploy.h "Fold test"): deployed back from the upper branch in 1-degree fixed steps,
# the lowest-eigenvalue estimates fall (23.2 at 76 deg to 10.5 at 85 deg) and the step at 85 deg
# predicts the fold at 85.73 deg; 0.025-degree steps from 85 deg meet the critical point at
# 85.80 deg (lowest eigenvalue -0.017, their predictions 85.750 ... 85.782 deg on the way).
"$TOOL" deploy "$OUT/upper/deployed.json" --angle 87 --steps 12 --stepping fixed -o "$OUT/fold" >"$OUT/fold.log" 2>&1
res $? "the upper branch deploys back to 87 deg in fixed steps"
grep -q '^deploy: step 10/12: angle 85.0000 deg.*(fold ahead at 85\.[67][0-9]* deg' "$OUT/fold.log"
res $? "the fold ahead is reported on the step before it"
python3 - "$OUT/fold/deployment.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
lam = [float(r['lowest_eigenvalue']) for r in rows[1:11]]
folds = [r['fold_angle_deg'] for r in rows[1:11]]
print("    lowest eigenvalues %s, fold predicted at %s deg" % (" ".join("%.3g" % x for x in lam), folds[-1]))
ok = all(b < a for a, b in zip(lam, lam[1:])) and all(f == '' for f in folds[:-1]) and 85.6 < float(folds[-1]) < 85.85
sys.exit(0 if ok else 1)
PY
res $? "deployment.csv: falling lowest eigenvalues and the predicted fold angle"
"$TOOL" deploy "$D" --branching sideways -o "$OUT/x" >"$OUT/x.log" 2>&1
rc=$?; [ "$rc" = 2 ] && grep -q "option '--branching': 'sideways' is not 'eigen' or 'bump'" "$OUT/x.log"
res $? "--branching sideways: usage error (exit $rc)"
"$TOOL" deploy "$D" --stepping sometimes -o "$OUT/x" >"$OUT/x.log" 2>&1
rc=$?; [ "$rc" = 2 ] && grep -q "option '--stepping': 'sometimes' is not 'adaptive' or 'fixed'" "$OUT/x.log"
res $? "--stepping sometimes: usage error (exit $rc)"
# Interpolated outputs (--outputs, the default of adaptive stepping; deploy.h "Outputs"): 12 output
# states of lattice_rbf, adaptive: the rows that deployment.csv marks interpolated (measured: one,
# at 87.5 deg, the others in the branch switch's steps or solved at the far end of their step)
# have the energy of the exact outputs' run there within 1e-5 (measured 3.0e-6), the solved rows
# the same to 1e-12, the last row is solved, in fewer Newton iterations (153 against 161).
"$TOOL" deploy "$D" --stepping adaptive --steps 12 -o "$OUT/interp" >"$OUT/interp.log" 2>&1
res $? "lattice_rbf deploys with interpolated outputs"
"$TOOL" deploy "$D" --stepping adaptive --steps 12 --outputs exact -o "$OUT/exact" >"$OUT/exact.log" 2>&1
res $? "lattice_rbf deploys with exact outputs"
grep -q '^deploy: step 2/12: .*interpolated between solver steps' "$OUT/interp.log"
res $? "the interpolated state is reported on its line"
python3 - "$OUT/interp/deployment.csv" "$OUT/exact/deployment.csv" <<'PY'
import csv, sys
a, b = (list(csv.DictReader(open(p))) for p in sys.argv[1:3])
flags = [r['interpolated'] for r in a[1:]]
err = {True: 0.0, False: 0.0}
for x, y in zip(a[1:], b[1:]):
    k = x['interpolated'] == 'true'
    err[k] = max(err[k], abs(float(x['energy']) - float(y['energy'])) / abs(float(y['energy'])))
its = [sum(int(r['iterations']) for r in t) for t in (a, b)]
print("    interpolated %s; energy vs exact: interpolated rows %.3g, solved %.3g; iterations %d and %d"
      % (flags, err[True], err[False], its[0], its[1]))
ok = 'true' in flags and flags[-1] == 'false' and all(r['interpolated'] == 'false' for r in b[1:])
sys.exit(0 if ok and err[True] <= 1e-5 and err[False] <= 1e-12 and its[0] < its[1] else 1)
PY
res $? "deployment.csv: interpolated rows near the exact states, the last solved"
"$TOOL" deploy "$D" --up --branching bump --stepping adaptive -o "$OUT/bumpa" >"$OUT/bumpa.log" 2>&1 &&
    python3 tests/cli/same_shape.py "$OUT/bumpa/deployed.json" "$OUT/bump/deployed.json" 0 0 >/dev/null &&
    ! grep -q ',true$' "$OUT/bumpa/deployment.csv"
res $? "--branching bump with adaptive stepping: fixed steps, nothing interpolated, the bump's state"
"$TOOL" deploy "$D" --stepping adaptive --outputs sometimes -o "$OUT/x" >"$OUT/x.log" 2>&1
rc=$?; [ "$rc" = 2 ] && grep -q "option '--outputs': 'sometimes' is not 'interpolated' or 'exact'" "$OUT/x.log"
res $? "--outputs sometimes: usage error (exit $rc)"
finish
