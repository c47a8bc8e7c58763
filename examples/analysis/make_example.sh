#!/bin/sh
# Regenerates the deployed state of this directory and analyses it (docs/analysis.md):
# lattice_rbf_deployed.json is examples/designs/lattice_rbf.json deployed by `cshell deploy` to its
# 75° target, with the GFRP limit stress of the material library (400 MPa) added to its material
# as "yield_stress" (the energy, hence the saved state, does not depend on it).
# Usage: sh examples/analysis/make_example.sh [path/to/cshell] [OUTDIR]
set -eu
TOOL=${1:-build/cshell}
OUT=${2:-out/analysis}
DIR=$(dirname "$0")
mkdir -p "$OUT"
"$TOOL" deploy examples/designs/lattice_rbf.json -o "$OUT/deploy"
python3 - "$OUT/deploy/deployed.json" "$DIR/lattice_rbf_deployed.json" <<'PY'
import sys
s = open(sys.argv[1]).read()
t = s.replace('"density": 1900\n', '"density": 1900,\n   "yield_stress": 400000000\n', 1)
assert t != s
open(sys.argv[2], "w").write(t)
PY
"$TOOL" analyze "$DIR/lattice_rbf_deployed.json" --load "$DIR/loads_self_weight_point.json" -o "$OUT/result" \
    --modes 3 --ramp
