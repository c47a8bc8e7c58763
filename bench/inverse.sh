#!/bin/sh
# Benchmark of the whole inverse-design pipeline (docs/inverse.md): `cshell inverse` on the 10 x 10
# dome of examples/inverse/dome.json with its defaults (planarization, spline design, 100
# iterations of design optimization towards the surface, outputs), single-threaded (one BLAS and
# OpenMP thread); the goal: under 2 minutes. Prints the wall and CPU time (the CPU time is the
# figure that does not depend on what else runs on the machine) and the stages' times.
# Usage: sh bench/inverse.sh [path/to/cshell]
set -u
TOOL=${1:-build/cshell}
TMP=$(mktemp -d "${TMPDIR:-/tmp}/cshell_bench.XXXXXX") || exit 1
trap 'rm -rf "$TMP"' EXIT INT TERM
start=$(date +%s.%N)
OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 /usr/bin/env time -f '%U %S' -o "$TMP/cpu" "$TOOL" inverse examples/inverse/dome.json \
    -o "$TMP/out" 2>"$TMP/err"
rc=$?
end=$(date +%s.%N)
if [ "$rc" != 0 ]; then echo "inverse: dome 10 x 10  failed (exit $rc)"; tail -3 "$TMP/err"; exit 1; fi
plan=$(sed -n 's/^flatten: newton-cg: .* evaluations, \([0-9.]*\) s).*/\1/p' "$TMP/err")
opt=$(python3 -c 'import json,sys; r = json.load(open(sys.argv[1])); print("%.1f s, %d iterations, J %.4g -> %.4g, rms deviation %.3g %% -> %.3g %% of the diagonal" % (r["seconds"], r["iterations"], r["initial"]["objective"], r["final"]["objective"], 100 * r["initial"]["rms_deviation"], 100 * r["final"]["rms_deviation"]))' "$TMP/out/report.json")
awk -v s="$start" -v e="$end" -v cpu="$(cat "$TMP/cpu")" -v p="$plan" -v o="$opt" 'BEGIN {
    split(cpu, c, " ");
    printf "inverse: dome 10 x 10  %.1f s wall, %.1f s CPU (planarization %s s; design optimization %s)\n", e - s, c[1] + c[2], p, o }'
