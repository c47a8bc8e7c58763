#!/bin/sh
# cshell states on lattice_rbf at 75 deg (docs/cli.md): the deployments up and down end on two
# mirror copies of one state (2.7158 J; mirror copies are distinct states after a rigid alignment),
# the pushes along the third softest mode reach a second shape (2.7642 J, once from each copy);
# every state is stable, reloadable, pictured and summarized, and a rerun finds the same states.
. "$(dirname "$0")/harness.sh"
D=examples/designs/lattice_rbf.json
"$TOOL" states "$D" --angle 75 --modes 3 -o "$OUT/a" >"$OUT/a.log" 2>&1
res $? "lattice_rbf: states at 75 deg"
"$TOOL" states "$D" --angle 75 --modes 3 -o "$OUT/b" >"$OUT/b.log" 2>&1
res $? "lattice_rbf: the rerun"
python3 - "$OUT/a/states.json" "$OUT/b/states.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
ea = [s['energy'] for s in a['states']]
print("    energies %s" % ["%.10g" % e for e in ea])
ok = a['format'] == 'cshell.states/1' and len(ea) == 4 and ea == sorted(ea)
ok = ok and abs(ea[0] - 2.715804554) < 1e-8 and abs(ea[1] - ea[0]) < 1e-9 * ea[0]
ok = ok and abs(ea[2] - 2.764178609) < 1e-8 and abs(ea[3] - ea[2]) < 1e-9 * ea[2]
ok = ok and all(s['lowest_eigenvalue'] > 0 for s in a['states'])
ok = ok and [s['energy'] for s in b['states']] == ea
sys.exit(0 if ok else 1)
PY
res $? "four stable states (two shapes, mirror copies), the same on the rerun"
for f in state_1.json state_4.png states.md branch_up.csv branch_down.csv branch_free.csv; do
    [ -s "$OUT/a/$f" ] || { echo "    missing $f"; false; }
done
res $? "outputs: states, pictures, summary, branch curves"
"$TOOL" deploy "$OUT/a/state_3.json" --delta 1 --steps 1 -o "$OUT/c" >"$OUT/c.log" 2>&1
res $? "a state file deploys on from its state"
"$TOOL" states "$D" -o "$OUT/x" >"$OUT/x.log" 2>&1
rc=$?; [ "$rc" = 2 ] && grep -q "missing the angle" "$OUT/x.log"; res $? "states without --angle: usage error (exit $rc)"
"$TOOL" states "$D" --angle 75 --modes 17 -o "$OUT/x" >"$OUT/x.log" 2>&1
[ $? = 2 ]; res $? "states --modes 17: usage error"
finish
