#!/bin/sh
# `cshell kit` on two MPI processes (docs/kit.md "Running on a cluster"): mpirun -np 2 with one thread
# each gives the same kit.json, report.json and history.csv (without its seconds) as one process on
# two threads, and only rank 0 reports. Skipped when mpirun is missing.
# Usage: sh tests/cli/kit_mpi.sh [path/to/cshell]
. "$(dirname "$0")/harness.sh"
if ! command -v mpirun >/dev/null 2>&1; then
    echo "cli: kit on MPI processes: skipped (no mpirun; scripts/deps.sh installs openmpi-bin)"
    exit 0
fi
# (Open MPI refuses root unless told; the test machine shares its two cores with other jobs)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
KD=tests/data/kit
ARGS="$KD/lattice_mobius20.json $KD/lattice_mobius35.json --linear-parts 12 --angular-parts 6 --end-parts 2
      --stage1-iterations 6 --stage2-iterations 3"

echo "cli: kit on MPI processes"
# shellcheck disable=SC2086
"$TOOL" kit $ARGS --threads 2 -o "$OUT/threads" 2>"$OUT/err"
res $? "kit on two threads"
# shellcheck disable=SC2086
# (under AddressSanitizer: Open MPI's own allocations outlive MPI_Finalize, which LeakSanitizer
# would report as leaks of the ranks; the threaded run above keeps leak detection)
ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0 \
    mpirun --oversubscribe -x ASAN_OPTIONS -np 2 "$TOOL" kit $ARGS --threads 1 -o "$OUT/ranks" 2>"$OUT/err"
rc=$?
res $rc "mpirun -np 2 cshell kit"
[ "$rc" = 0 ] || sed 's/^/       | /' "$OUT/err" | tail -20
cmp -s "$OUT/threads/kit.json" "$OUT/ranks/kit.json"
res $? "kit: two processes give the threads' kit.json"
[ "$(grep -v '"seconds"' "$OUT/threads/report.json")" = "$(grep -v '"seconds"' "$OUT/ranks/report.json")" ] &&
    [ "$(cut -d, -f1-8 "$OUT/threads/history.csv")" = "$(cut -d, -f1-8 "$OUT/ranks/history.csv")" ]
res $? "kit: ... and the same report.json and history.csv"
# rank 0 alone reports: one line per iteration (7 + 4), per stage, per design, one for the cut pieces
# and one for the kit
[ "$(grep -c '^kit: ' "$OUT/err")" = 17 ]
res $? "kit: only rank 0 reports"
finish
