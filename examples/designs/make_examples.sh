#!/bin/sh
# Regenerates the `cshell generate` example designs of this directory (docs/examples.md).
# Usage: sh examples/designs/make_examples.sh [path/to/cshell] [OUTDIR]
# (defaults build/cshell and the directory of this script). The CLI tests
# (tests/cli/generate.sh) run it into a temporary directory and compare every file with the
# shipped one. Every design has deployment defaults: `cshell deploy FILE -o OUT --up`.
set -eu
TOOL=${1:-build/cshell}
OUT=${2:-$(dirname "$0")}
mkdir -p "$OUT"
gen() { name=$1; shift; "$TOOL" generate "$@" --name "$name" -o "$OUT/$name.json"; }

# 1. regular 7 x 7 lattice, 80 mm cells: a flat mechanism (shears in the plane)
gen lattice_regular lattice --nx 7 --ny 7 --dx 0.08 --dy 0.08 --deploy-angle 60 --deploy-steps 6
# 2. rhombic lattice under a Moebius transform (conformal: right angles kept, curves bent)
gen rhombic_mobius rhombic --nx 9 --ny 9 --dx 0.06 --dy 0.06 --control-points 2 \
    --edit mobius:height=0.1,rx=30,ry=15 --deploy-angle 70 --deploy-steps 6
# 3. lattice flattened by BFF onto a hexagon (corners at six boundary nodes)
gen lattice_bff lattice --nx 7 --ny 7 --dx 0.07 --dy 0.07 --control-points 2 \
    --edit bff:corners=0,3,6,48,45,42 --deploy-angle 75 --deploy-steps 6
# 4. lattice mapped harmonically onto a pentagon (a house: equal quarters of the perimeter
#    between the corners, so that the lattice corners land on its vertices)
gen lattice_harmonic lattice --nx 7 --ny 7 --dx 0.07 --dy 0.07 --control-points 2 \
    --edit 'harmonic:polygon=-0.25,-0.25;0.25,-0.25;0.15,0.24;0,0.44;-0.15,0.24,weights=cotan' \
    --deploy-angle 75 --deploy-steps 6
# 5. lattice pushed apart by a Gaussian RBF point at its centre
gen lattice_rbf lattice --nx 7 --ny 7 --dx 0.07 --dy 0.07 --control-points 2 \
    --edit rbf:strength=0.05,extent=0.12 --deploy-angle 75 --deploy-steps 6
# 6. annulus: 16 joints per ring, 4 rings (arcs and radial curves) cut at a seam, free ends there
#    (--seam, the default, said explicitly: --closed would give closed rings, which deploy but
#    cannot be cut yet)
gen annulus annulus --seam --nangular 16 --nrings 4 --r-inner 0.12 --r-outer 0.3 --deploy-angle 75 --deploy-steps 6
# 7. ring of 6 copied curves turning by 120 deg, crossed by their mirror images
gen ring_copies ring --copies 6 --r-inner 0.08 --r-outer 0.3 --twist 120 --power 1.3 --control-points 2 \
    --deploy-delta -15 --deploy-steps 6
# 8. pruned topology: an RBF point opens the centre, drop-long cuts the stretched segments,
#    remove takes two corners off
gen lattice_pruned lattice --nx 8 --ny 8 --dx 0.06 --dy 0.06 --control-points 2 \
    --edit rbf:strength=0.06,extent=0.08 --edit drop-long:length=0.075 --edit remove:nodes=0,7 \
    --deploy-angle 75 --deploy-steps 6
