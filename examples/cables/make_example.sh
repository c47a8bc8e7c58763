#!/bin/sh
# Regenerates the cable-actuated example of docs/analysis.md "Deployment by cables":
# curved_grid_cabled.json is examples/linkages/curved_grid.json with the two cables of
# curved_grid_cables.json inline (cshell.linkage/1 "cables") and a deployment that shortens them
# by 45% ("deployment": {"shortening": 0.45}), deployed.
# Usage: sh examples/cables/make_example.sh [path/to/cshell] [OUTDIR]
set -eu
TOOL=${1:-build/cshell}
OUT=${2:-out/cables}
DIR=$(dirname "$0")
mkdir -p "$OUT"
python3 - "$DIR/../linkages/curved_grid.json" "$DIR/curved_grid_cables.json" "$DIR/curved_grid_cabled.json" <<'PY'
import json, sys
linkage = json.load(open(sys.argv[1]))
cables = json.load(open(sys.argv[2]))["cables"]
linkage["name"] = "curved_grid_cabled"
linkage["description"] += "; two intrinsic cables across its diagonals (examples/cables)"
linkage["cables"] = cables
linkage["deployment"] = {"steps": 9, "shortening": 0.45}
open(sys.argv[3], "w").write(json.dumps(linkage, indent=1) + "\n")
PY
"$TOOL" deploy "$DIR/curved_grid_cabled.json" -o "$OUT/deploy"
