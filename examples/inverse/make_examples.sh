#!/bin/sh
# The target surfaces of `cshell inverse` (docs/inverse.md), made with `cshell surface`, and, with
# --run, each run through `cshell inverse` with its defaults into OUTDIR/<name>/.
# Usage: sh examples/inverse/make_examples.sh [path/to/cshell] [DIR] [--run OUTDIR]
# (defaults build/cshell and the directory of this script).
set -eu
TOOL=${1:-build/cshell}
DIR=${2:-$(dirname "$0")}
mkdir -p "$DIR"
surf() { name=$1; shift; "$TOOL" surface "$@" --name "$name" -o "$DIR/$name.json"; }

# 1. a spherical cap on a 1 m square plan, 0.3 m high
surf dome dome --size 1 --height 0.3
# 2. a hyperbolic paraboloid on a 1 m square, ridges 0.1 m above and below the corners
surf saddle saddle --size 1 --height 0.1
# 3. four Gaussian bumps 0.15 m high on a 1 m square
surf bumps bumps --size 1 --height 0.15 --bumps 2 --bump-width 0.3 --control-points 16
# 4. the failure case: a cap 0.65 m high on the same plan (almost a hemisphere), reachable with the
#    default 10 x 10 grid but not with a 16 x 16 one (too much Gaussian curvature for it)
surf steep_dome dome --size 1 --height 0.65

if [ "${3:-}" = --run ]; then
    for name in dome saddle bumps steep_dome; do
        "$TOOL" inverse "$DIR/$name.json" -o "$4/$name" || echo "$name: exit $?"
    done
    "$TOOL" inverse "$DIR/steep_dome.json" --rows 16 --cols 16 -o "$4/steep_dome_16" || echo "steep_dome 16 x 16: exit $?"
fi
