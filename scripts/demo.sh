#!/bin/sh
# The main jobs on bundled examples, outputs in out/:
#  1. deploy a C-shell design from flat to its deployed angle (state, curve, meshes, pictures),
#  2. write its laser-cutting file and beam list,
#  3. solve a single-rod scenario (a cantilever strip).
# Usage: sh scripts/demo.sh [path/to/cshell]
set -eu
TOOL=${1:-build/cshell}
mkdir -p out
"$TOOL" deploy examples/designs/lattice_rbf.json --up -o out/lattice_rbf
"$TOOL" layout examples/designs/lattice_rbf.json -o out/lattice_rbf/cut.svg --csv out/lattice_rbf/beams.csv
"$TOOL" solve examples/cantilever.json -o out/cantilever.result.json --png out/cantilever.png
echo "demo: deployed C-shell  $(pwd)/out/lattice_rbf/ (deployed.png, flat.png, deployed.json, deployment.csv, deployed.obj/.ply)"
echo "demo: cut file          $(pwd)/out/lattice_rbf/cut.svg, beams.csv"
echo "demo: rod result        $(pwd)/out/cantilever.result.json, out/cantilever.png"
