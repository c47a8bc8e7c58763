#!/bin/sh
# cshell states on lattice_rbf at 75 deg with its defaults (docs/cli.md): the deployments up and
# down end on two mirror copies of one state (2.7158 J; mirror copies are distinct states after a
# rigid alignment), the pushes along the third and fourth softest modes reach a second shape
# (2.7642 J, three copies), and the pushes along the path (at 82.5 deg, halfway) reach, continued
# to 75 deg, two more copies of the first shape and the state that the deployments miss (2.7519 J,
# two copies: that branch ends in a fold at 85.8 deg, not at a bifurcation of the path); every
# state is stable, reloadable, pictured and summarized, and a rerun (assembled on two threads) finds the same states, bitwise. A
# budget of one continuation continues the first new state at the path angle only.
. "$(dirname "$0")/harness.sh"
D=examples/designs/lattice_rbf.json
"$TOOL" states "$D" --angle 75 -o "$OUT/a" >"$OUT/a.log" 2>&1
res $? "lattice_rbf: states at 75 deg"
"$TOOL" states "$D" --angle 75 --threads 2 -o "$OUT/b" >"$OUT/b.log" 2>&1
res $? "lattice_rbf: the rerun, assembled on two threads"
python3 - "$OUT/a/states.json" "$OUT/b/states.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
ea = [s['energy'] for s in a['states']]
print("    energies %s" % ["%.10g" % e for e in ea])
def group(e0, n):
    g = [e for e in ea if abs(e - e0) < 1e-8]
    return len(g) == n and max(g) - min(g) < 1e-9 * e0
ok = a['format'] == 'cshell.states/1' and len(ea) == 9 and ea == sorted(ea)
ok = ok and group(2.715804554, 4) and group(2.764178609, 3)
missed = [s for s in a['states'] if abs(s['energy'] - 2.75186326) < 1e-8]
ok = ok and group(2.75186326, 2) and all(s['found_by'].startswith('path state ') and
                                         s['found_by'].endswith(', continued') for s in missed)
ok = ok and all(s['lowest_eigenvalue'] > 0 for s in a['states'])
eb = [s['energy'] for s in b['states']]
ok = ok and len(eb) == len(ea) and all(abs(x - y) <= 1e-9 * y for x, y in zip(eb, ea))
ok = ok and [s['found_by'] for s in b['states']] == [s['found_by'] for s in a['states']]
sys.exit(0 if ok else 1)
PY
res $? "nine stable states (three shapes, copies), 2.7519 J among them, the same on the rerun"
# the assembly's sums are in a fixed order, so two threads give the same states to the last bit
cmp -s "$OUT/a/states.json" "$OUT/b/states.json" && cmp -s "$OUT/a/branch_up.csv" "$OUT/b/branch_up.csv" &&
    cmp -s "$OUT/a/state_1.json" "$OUT/b/state_1.json"
res $? "--threads 2: states.json, branch_up.csv and state_1.json byte-identical to one thread's"
for f in state_1.json state_9.png states.md branch_up.csv branch_down.csv branch_free.csv; do
    [ -s "$OUT/a/$f" ] || { echo "    missing $f"; false; }
done
res $? "outputs: states, pictures, summary, branch curves"
"$TOOL" deploy "$OUT/a/state_5.json" --delta 1 --steps 1 -o "$OUT/c" >"$OUT/c.log" 2>&1
res $? "a state file deploys on from its state"
"$TOOL" states "$D" --angle 75 --modes 1 --continuations 1 -o "$OUT/d" >"$OUT/d.log" 2>&1
rc=$?; [ "$rc" = 0 ] && [ "$(grep -c ', continued: ' "$OUT/d.log")" = 1 ] &&
    grep -q "^states: path state 2 at 82.5 deg pushed along mode 1 +: not continued (the budget of 1 continuation is spent)" "$OUT/d.log"
res $? "--continuations 1: one continuation, the next new path state not continued"
"$TOOL" states "$D" -o "$OUT/x" >"$OUT/x.log" 2>&1
rc=$?; [ "$rc" = 2 ] && grep -q "missing the angle" "$OUT/x.log"; res $? "states without --angle: usage error (exit $rc)"
"$TOOL" states "$D" --angle 75 --modes 17 -o "$OUT/x" >"$OUT/x.log" 2>&1
[ $? = 2 ]; res $? "states --modes 17: usage error"
"$TOOL" states "$D" --angle 75 --threads 0 -o "$OUT/x" >"$OUT/x.log" 2>&1
rc=$?; [ "$rc" = 2 ] && grep -q "option '--threads'" "$OUT/x.log"; res $? "states --threads 0: usage error (exit $rc)"
"$TOOL" states "$D" --angle 75 --path-angles 9 -o "$OUT/x" >"$OUT/x.log" 2>&1
rc=$?; [ "$rc" = 2 ] && grep -q "path-angles" "$OUT/x.log"; res $? "states --path-angles 9: usage error (exit $rc)"
finish
