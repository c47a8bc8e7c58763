#!/bin/sh
# Deploys a real X-shell (tests/data/elasticrods/nonuniform_linkage.obj, MIT licence) from its
# flat state to the reference average angle 1.6232 rad (93.0024 deg) and checks that it
# reaches a stable 3D equilibrium: exit 0, 40 steps in the CSV, a clear out-of-plane extent;
# and a larger generated C-shell through a snap-through.
set -u
TOOL=${1:-build/cshell}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
pass=0; fail=0
"$TOOL" deploy tests/data/elasticrods/nonuniform_linkage.obj \
    --section tests/data/elasticrods/cross_sections/Rectangle.json --angle 93.00244 --up -o "$OUT" \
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
