#!/bin/sh
# Regenerates the `cshell surface` example target surfaces of this directory (cshell.surface/1,
# docs/formats.md; inputs of `cshell flatten`).
# Usage: sh examples/surfaces/make_examples.sh [path/to/cshell] [OUTDIR]
# (defaults build/cshell and the directory of this script). The CLI tests (tests/cli/surface.sh)
# run it into a temporary directory and compare every file with the shipped one.
set -eu
TOOL=${1:-build/cshell}
OUT=${2:-$(dirname "$0")}
mkdir -p "$OUT"
surf() { name=$1; shift; "$TOOL" surface "$@" --name "$name" -o "$OUT/$name.json"; }

# 1. a spherical cap on a 1 m square plan, 0.3 m high (bicubic fit, 12 x 12 control points)
surf dome dome --size 1 --height 0.3
# 2. a hyperbolic paraboloid on a 1 m square, ridges 0.25 m above and below the corners (exact)
surf saddle saddle --size 1 --height 0.25
# 3. a barrel vault of 1 m span, 0.35 m rise, 1.2 m long (exact rational arcs)
surf vault vault --size 1 --height 0.35 --length 1.2
# 4. four Gaussian bumps 0.2 m high on a 1 m square (bicubic fit, 16 x 16 control points)
surf bumps bumps --size 1 --height 0.2 --bumps 2 --bump-width 0.3 --control-points 16
