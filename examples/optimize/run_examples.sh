#!/bin/sh
# Runs the design-optimization examples of this directory (docs/optimize.md#examples): the
# lattice_rbf design of examples/designs fitted to each target surface made by make_targets.py.
# Usage: sh examples/optimize/run_examples.sh [path/to/cshell] [OUTDIR]
# (defaults build/cshell and out/optimize); OUTDIR/NAME/ gets each run's outputs (report.md,
# pictures, optimized.json, ...). Under a minute per example on two shared cores (docs/optimize.md). Not part of
# `make test`: tests/cli/optimize_examples.sh only checks that the targets are up to date.
set -eu
TOOL=${1:-build/cshell}
OUT=${2:-out/optimize}
HERE=$(dirname "$0")
DESIGN=$(dirname "$HERE")/designs/lattice_rbf.json
mkdir -p "$OUT"
for name in dome saddle three_bumps; do
    echo "== $name"
    # an optimization that stops early (exit 5, e.g. the saddle's collapsed trust radius) still
    # writes its best design: go on with the next example
    "$TOOL" optimize "$DESIGN" --target "$HERE/$name.obj" -o "$OUT/$name" --max-iterations 100 ||
        echo "== $name: exit $?"
done
