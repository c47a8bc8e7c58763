#!/bin/sh
# `cshell kit` on two MPI processes (docs/kit.md "Running on a cluster"): mpirun -np 2 with one thread
# each gives the same kit.json, report.json and history.csv (without its seconds) as one process on
# two threads, and only rank 0 reports; for two C-shell designs and for two orthogonal grids.
# Skipped when mpirun is missing.
# Usage: sh tests/cli/kit_mpi.sh [path/to/cshell]
. "$(dirname "$0")/harness.sh"
if ! command -v mpirun >/dev/null 2>&1; then
    echo "cli: kit on MPI processes: skipped (no mpirun; scripts/deps.sh installs openmpi-bin)"
    exit 0
fi
# (Open MPI refuses root unless told; the test machine shares its two cores with other jobs)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
KD=tests/data/kit

# both NAME DIR LINES ARGS...: `cshell kit ARGS` on two threads and on two processes of one thread
# (into $OUT/DIR_threads, $OUT/DIR_ranks): the same kit.json, report.json and history.csv, and the
# processes' stderr LINES lines "kit: ..." (rank 0 alone reports)
both() {
    name=$1; dir=$2; lines=$3; shift 3
    "$TOOL" kit "$@" --threads 2 -o "$OUT/${dir}_threads" 2>"$OUT/err"
    res $? "$name on two threads"
    # (under AddressSanitizer: Open MPI's own allocations outlive MPI_Finalize, which LeakSanitizer
    # would report as leaks of the ranks; the threaded run above keeps leak detection)
    ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0 \
        mpirun --oversubscribe -x ASAN_OPTIONS -np 2 "$TOOL" kit "$@" --threads 1 -o "$OUT/${dir}_ranks" 2>"$OUT/err"
    rc=$?
    res $rc "$name: mpirun -np 2 cshell kit"
    [ "$rc" = 0 ] || sed 's/^/       | /' "$OUT/err" | tail -20
    t=$OUT/${dir}_threads r=$OUT/${dir}_ranks
    cmp -s "$t/kit.json" "$r/kit.json"
    res $? "$name: two processes give the threads' kit.json"
    [ "$(grep -v '"seconds"' "$t/report.json")" = "$(grep -v '"seconds"' "$r/report.json")" ] &&
        [ "$(cut -d, -f1-8 "$t/history.csv")" = "$(cut -d, -f1-8 "$r/history.csv")" ]
    res $? "$name: ... and the same report.json and history.csv"
    [ "$(grep -c '^kit: ' "$OUT/err")" = "$lines" ]
    res $? "$name: only rank 0 reports"
}

echo "cli: kit on MPI processes"
# one line per iteration (7 + 4), per stage, per design, one for the cut pieces and one for the kit
KD=tests/data/kit
both "kit" kit 17 "$KD/lattice_mobius20.json" "$KD/lattice_mobius35.json" --linear-parts 12 --angular-parts 6 \
    --end-parts 2 --stage1-iterations 6 --stage2-iterations 3
# the same for the stages on two orthogonal grids (the structure family of cs_kit_ortho_design):
# 4 + 3 iterations, 2 stages, 2 grids, the kit
EXO=examples/kit/ortho
both "kit of grids" grid 12 "$EXO/dome_grid.json" "$EXO/saddle_grid.json" --linear-parts 4 --end-parts 2 \
    --angular-parts 3 --stage1-iterations 3 --stage2-iterations 2
finish
