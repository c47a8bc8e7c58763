#!/bin/sh
# Deploys a real X-shell (tests/data/elasticrods/nonuniform_linkage.obj, MIT licence) from its
# flat state to the reference average angle 1.6232 rad (93.0024 deg) and checks that it
# reaches a stable 3D equilibrium: exit 0, 40 steps in the CSV, a clear out-of-plane extent.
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
echo "cli: $pass passed, $fail failed"
[ "$fail" = 0 ]
