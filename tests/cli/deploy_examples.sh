#!/bin/sh
# Deploys every example design of docs/examples.md (examples/designs, buckling up) and checks
# that each lands on the documented equilibrium: exit 0 and the final maximum von Mises stress
# of the progress line within 1% of the value in docs/examples.md. A deployment that buckles
# onto another branch (a different stable state) changes the stress by far more: lattice_pruned
# reaches 344.7 MPa by the default eigen branching (the branch its continuation path follows
# without a bump, also with 48 steps) and 349.1 MPa by the hand-set bump (--branching bump).
set -u
TOOL=${1:-build/cshell}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
pass=0; fail=0
for spec in lattice_regular:0 rhombic_mobius:7.341 lattice_bff:118.9 lattice_harmonic:167.7 \
            lattice_rbf:255.8 annulus:95.17 ring_copies:123.1 lattice_pruned:344.7; do
    name=${spec%%:*}; want=${spec#*:}
    "$TOOL" deploy "examples/designs/$name.json" --up -o "$OUT/$name" >"$OUT/$name.log" 2>&1
    rc=$?
    got=$(tail -1 "$OUT/$name.log" | sed -n 's/.*max von Mises \([^ ]*\) MPa.*/\1/p')
    if [ "$rc" = 0 ] && python3 -c "import sys; g, w = float(sys.argv[1]), float(sys.argv[2]); \
sys.exit(0 if abs(g - w) <= 0.01 * w + 1e-6 else 1)" "${got:-nan}" "$want"; then
        pass=$((pass+1)); echo "  ok   $name: max von Mises $got MPa"
    else
        fail=$((fail+1)); echo "  FAIL $name: exit $rc, max von Mises ${got:-?} MPa, documented $want"; tail -3 "$OUT/$name.log"
    fi
done
echo "cli: $pass passed, $fail failed"
[ "$fail" = 0 ]
