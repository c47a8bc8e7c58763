#!/bin/sh
# The main job on the bundled example: solve the cantilever scenario, write its result
# file and picture into out/, and say where they are.
# Usage: sh scripts/demo.sh [path/to/cshell]
set -eu
TOOL=${1:-build/cshell}
mkdir -p out
"$TOOL" solve examples/cantilever.json -o out/cantilever.result.json --png out/cantilever.png
echo "demo: result  $(pwd)/out/cantilever.result.json"
echo "demo: picture $(pwd)/out/cantilever.png"
