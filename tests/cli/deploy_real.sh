#!/bin/sh
# Deploys a real X-shell (tests/data/elasticrods/nonuniform_linkage.obj, MIT licence) from its
# flat state to the reference average angle 1.6232 rad (93.0024 deg) with its own defaults (no
# --up / --down: eigen branching picks the side) and checks that it reaches a stable 3D
# equilibrium: exit 0, 40 steps in the CSV, a clear out-of-plane extent, the state of the bump
# method up to its mirror image; and a larger generated C-shell through a snap-through.
set -u
TOOL=${1:-build/cshell}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
pass=0; fail=0
"$TOOL" deploy tests/data/elasticrods/nonuniform_linkage.obj \
    --section tests/data/elasticrods/cross_sections/Rectangle.json --angle 93.00244 -o "$OUT" \
    >"$OUT/log" 2>&1
rc=$?
if [ "$rc" = 0 ]; then pass=$((pass+1)); echo "  ok   nonuniform_linkage.obj deploys to 93 deg"; else
    fail=$((fail+1)); echo "  FAIL nonuniform_linkage.obj deploy (exit $rc)"; tail -5 "$OUT/log"; fi
rows=$(($(wc -l < "$OUT/deployment.csv" 2>/dev/null || echo 0) - 1))
if [ "$rows" = 41 ]; then pass=$((pass+1)); echo "  ok   deployment curve has 40 steps + start"; else
    fail=$((fail+1)); echo "  FAIL deployment curve rows: $rows"; fi
# Out-of-plane extent of the deployed swept solid, relative to its in-plane extent.
if python3 - "$OUT/deployed.obj" <<'PY'
import sys
v = [list(map(float, l.split()[1:4])) for l in open(sys.argv[1]) if l.startswith('v ')]
ext = [max(p[k] for p in v) - min(p[k] for p in v) for k in range(3)]
print("    deployed extent x %.3f y %.3f z %.3f" % tuple(ext))
sys.exit(0 if ext[2] > 0.2 * max(ext[0], ext[1]) else 1)
PY
then pass=$((pass+1)); echo "  ok   deployed state is 3D"; else fail=$((fail+1)); echo "  FAIL deployed state is flat"; fi
if grep -q 'branch switch' "$OUT/log"; then pass=$((pass+1)); echo "  ok   the snap-through is passed by a branch switch"; else
    fail=$((fail+1)); echo "  FAIL no branch switch reported"; fi
# The release of the held rest-length state (joints free at the start angle) is a solve of its own,
# reported before the first step: many iterations, a stable state below the held energy (2.285 J).
if grep -E '^deploy: equilibrium at the start angle 10\.82[0-9]* deg: energy 0\.[0-9]+ J, [0-9]{2,} iterations \([0-9]+ shifted\), stable$' \
    "$OUT/log" >/dev/null && [ "$(grep -n 'equilibrium at the start' "$OUT/log" | cut -d: -f1)" -lt "$(grep -n 'step 1/40' "$OUT/log" | cut -d: -f1)" ]; then
    pass=$((pass+1)); echo "  ok   the start equilibrium's solve is reported before step 1"; else
    fail=$((fail+1)); echo "  FAIL no start equilibrium line"; grep 'start' "$OUT/log"; fi
# Pinned values of these deployments (straight strips relaxed by the rest-length solve, stacked
# joints; established with this version): energy to 1e-6 relative, three joints to 1e-5 m.
check_state() { # deployed.json energy "j x y z;j x y z;..." label [mirror]
    python3 - "$@" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); q = d['state']['q']; e = d['state']['energy']
want_e, tol_e = float(sys.argv[2]), float(sys.argv[5])
ok = abs(e - want_e) <= tol_e * want_e
# mirror: the model is mirror symmetric (z -> -z), and which of the two mirror branches round-off
# picks differs between machines (CPU, libm, BLAS kernels): either one matches
signs = (1.0, -1.0) if len(sys.argv) > 7 else (1.0,)
worst = float('inf')
for sz in signs:
    w = 0.0
    for item in sys.argv[3].split(';'):
        j, x, y, z = item.split(); j = int(j)
        p = q[9 * j:9 * j + 3]
        p = [p[0], p[1], sz * p[2]]
        w = max(w, max(abs(a - float(b)) for a, b in zip(p, (x, y, z))))
    worst = min(worst, w)
ok = ok and worst <= float(sys.argv[6])
print("    %s: energy %.10g J (want %.10g), joints off by %.2e m" % (sys.argv[4], e, want_e, worst))
sys.exit(0 if ok else 1)
PY
}
if check_state "$OUT/deployed.json" 12.313653390 \
    "0 0.270588929379 0.455055948342 -2.281470535451;30 0.929041435771 0.208013364957 -1.549966780967;96 -0.929109316600 -0.955374944734 -2.164251245638" \
    "straight rest, stacked" 1e-6 1e-5; then
    pass=$((pass+1)); echo "  ok   nonuniform_linkage.obj pinned energy and joints"; else
    fail=$((fail+1)); echo "  FAIL nonuniform_linkage.obj pinned energy and joints"; fi
# The hand-set bump (--up, which with these stacked rods lands on the same state as --down): the
# mirror image of the default's state. Its stacking (rod A above rod B at every joint) is not mirror
# symmetric, so the two differ slightly: measured 5.6e-11 in energy (the default's lower) and 2.1e-8 m
# in the sorted distances between joints (a shape measure blind to rigid motions and mirroring).
"$TOOL" deploy tests/data/elasticrods/nonuniform_linkage.obj \
    --section tests/data/elasticrods/cross_sections/Rectangle.json --angle 93.00244 --up --branching bump \
    -o "$OUT/bump" >"$OUT/bump.log" 2>&1
if check_state "$OUT/bump/deployed.json" 12.313653391 \
    "0 0.250443105058 0.536985271061 2.281482589169;30 0.922315888911 0.178059150871 1.554418979670;96 -0.883391804537 -1.070741140670 2.171104331034" \
    "bump branching" 1e-6 1e-5; then
    pass=$((pass+1)); echo "  ok   nonuniform_linkage.obj pinned energy and joints of the bump method"; else
    fail=$((fail+1)); echo "  FAIL nonuniform_linkage.obj bump method"; tail -3 "$OUT/bump.log"; fi
if python3 tests/cli/same_shape.py "$OUT/deployed.json" "$OUT/bump/deployed.json" 1e-9 1e-8; then
    pass=$((pass+1)); echo "  ok   default and bump states: same energy and shape (mirror images)"; else
    fail=$((fail+1)); echo "  FAIL default and bump states differ"; fi
# The reference X-shell implementation's model (rods through the joint points): against the
# ElasticRods C++ tool (straight rest rods, its rest-length solve, 40 steps to 1.6231562 rad, built
# with the Bergou 2010 bending form that cshell uses), energy 12.311915 J and joints 0, 30, 96 as
# below: measured 4.2e-5 relative and 2.0e-5 of the 8.76 m diagonal (cshell lands on that branch or
# on its mirror image, as the machine's round-off picks). The
# model is mirror symmetric, but the assembled strips leave the plane before the snap-through, so
# both sides of its critical mode lead to one branch (the second side stops after one step).
"$TOOL" deploy tests/data/elasticrods/nonuniform_linkage.obj \
    --section tests/data/elasticrods/cross_sections/Rectangle.json --angle 93.00244 --stacking none \
    -o "$OUT/ref" >"$OUT/ref.log" 2>&1
if check_state "$OUT/ref/deployed.json" 12.311915076 \
    "0 0.261193289535 0.496110314596 2.281437038307;30 0.925357090385 0.193068444440 1.552320577167;96 -0.907140727703 -1.013340730803 2.167627656728" \
    "unstacked, against the reference tool" 2e-4 5e-4 mirror; then
    pass=$((pass+1)); echo "  ok   nonuniform_linkage.obj matches the reference implementation"; else
    fail=$((fail+1)); echo "  FAIL nonuniform_linkage.obj against the reference implementation"; tail -3 "$OUT/ref.log"; fi
# A 12 x 12 C-shell lattice pushed apart by an RBF point (264 curved segments, 10 edges each):
# at 85.1 deg its branch ends in a fold and it snaps through, which shifted Newton steps alone
# crawled through (1000 iterations, exit 5) before the line search could lengthen them.
"$TOOL" generate lattice --nx 12 --ny 12 --dx 0.07 --dy 0.07 --control-points 2 --edges-per-segment 10 \
    --edit rbf:strength=0.085,extent=0.2 --deploy-angle 75 --deploy-steps 40 -o "$OUT/big.json" \
    >"$OUT/gen.log" 2>&1
"$TOOL" deploy "$OUT/big.json" --up -o "$OUT/big" >"$OUT/big.log" 2>&1
rc=$?
rows=$(($(wc -l < "$OUT/big/deployment.csv" 2>/dev/null || echo 0) - 1))
if [ "$rc" = 0 ] && [ "$rows" = 41 ]; then pass=$((pass+1)); echo "  ok   12 x 12 RBF lattice deploys through its snap-through"; else
    fail=$((fail+1)); echo "  FAIL 12 x 12 RBF lattice deploy (exit $rc, $rows rows)"; tail -3 "$OUT/big.log"; fi
echo "cli: $pass passed, $fail failed"
[ "$fail" = 0 ]
