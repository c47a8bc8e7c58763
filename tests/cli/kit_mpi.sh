#!/bin/sh
# `cshell kit` on two MPI processes (docs/kit.md "Running on a cluster"): mpirun -np 2 with one thread
# each gives the same kit.json, report.json and history.csv (without its seconds) as one process on
# two threads, and only rank 0 reports; for two C-shell designs and for two orthogonal grids. Each
# process sets up and rebuilds only its own design or grid (--verbose: a line per process naming its
# designs and its solves, which add up to the threaded run's), the pictures and cut pieces are the
# threads' too, and three processes (one of them without a design) give the same, as does --project
# of one design (one grid) on two processes; for grids also --sweep on two processes (every count's
# files and sweep.csv but its seconds).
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
# (into $OUT/DIR_threads with its stderr in DIR_threads.err, $OUT/DIR_ranks): the same kit.json,
# report.json and history.csv, and the processes' stderr LINES lines "kit: ..." besides --verbose's
# "kit: process ..." (rank 0 alone reports)
both() {
    name=$1; dir=$2; lines=$3; shift 3
    "$TOOL" kit "$@" --threads 2 -o "$OUT/${dir}_threads" 2>"$OUT/${dir}_threads.err"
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
    [ "$(grep -v '^kit: process ' "$OUT/err" | grep -c '^kit: ')" = "$lines" ]
    res $? "$name: only rank 0 reports"
}

# solves FILE: the equilibrium solves (set-up + stages) of the --verbose process lines in FILE, summed
solves() {
    sed -n 's/^kit: process .*; \([0-9]*\) equilibrium solves in the set-up, \([0-9]*\) in the stages; .*$/\1 \2/p' "$1" |
        awk '{ s += $1 + $2 } END { print s + 0 }'
}

echo "cli: kit on MPI processes"
# one line per iteration (7 + 4), per stage, per design, one for the cut pieces and one for the kit
KD=tests/data/kit
M20=$KD/lattice_mobius20.json M35=$KD/lattice_mobius35.json
both "kit" kit 17 "$M20" "$M35" --linear-parts 12 --angular-parts 6 --end-parts 2 --stage1-iterations 6 \
    --stage2-iterations 3 --verbose
t=$OUT/kit_threads r=$OUT/kit_ranks
same=0
for f in "$t"/*; do
    case ${f##*/} in report.json|history.csv) ;; *) cmp -s "$f" "$r/${f##*/}" || same=1 ;; esac
done
[ -f "$t/design2.png" ] && [ -f "$t/parts.csv" ] && [ "$same" = 0 ]
res $? "kit: two processes draw the threads' pictures and cut pieces (every other file bitwise)"
grep -qx "kit: process 0 of 2: designs 1..1 of 2 set up and rebuilt here ($M20); [0-9]* equilibrium solves in the set-up, [0-9]* in the stages; set-up [0-9.e+-]* s, rebuild [0-9.e+-]* s (the designs' jobs)" "$OUT/err" &&
    grep -qx "kit: process 1 of 2: designs 2..2 of 2 set up and rebuilt here ($M35); [0-9]* equilibrium solves in the set-up, [0-9]* in the stages; set-up [0-9.e+-]* s, rebuild [0-9.e+-]* s (the designs' jobs)" "$OUT/err" &&
    [ "$(grep -c '^kit: process ' "$OUT/err")" = 2 ]
res $? "kit: each process sets up only its own design (--verbose)"
te=$OUT/kit_threads.err
grep -q "^kit: process 0 of 1: designs 1..2 of 2 set up and rebuilt here ($M20, $M35); " "$te" &&
    [ "$(solves "$te")" -gt 0 ] && [ "$(solves "$te")" = "$(solves "$OUT/err")" ]
res $? "kit: the processes' solves add up to one process's ($(solves "$OUT/err") of $(solves "$te"))"
# three processes for two designs (blocks 0, 1 and 1 designs): rank 0 holds none and still writes
ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0 \
    mpirun --oversubscribe -x ASAN_OPTIONS -np 3 "$TOOL" kit "$M20" "$M35" --linear-parts 12 --angular-parts 6 \
    --end-parts 2 --stage1-iterations 6 --stage2-iterations 3 --threads 1 --verbose -o "$OUT/kit_three" 2>"$OUT/err"
res $? "kit: mpirun -np 3 cshell kit (two designs)"
grep -qx "kit: process 0 of 3: no designs of 2 here" "$OUT/err" && cmp -s "$t/kit.json" "$OUT/kit_three/kit.json" &&
    cmp -s "$t/design2.png" "$OUT/kit_three/design2.png" &&
    [ "$(grep -v '"seconds"' "$t/report.json")" = "$(grep -v '"seconds"' "$OUT/kit_three/report.json")" ]
res $? "kit: ... rank 0 without a design writes the threads' kit.json, report.json and pictures"
# --project of one design on two processes: rank 1 holds every design (the one), rank 0 none
"$TOOL" kit --project "$M35" --kit "$t/kit.json" --stage1-iterations 3 --threads 1 -o "$OUT/proj_threads" 2>/dev/null
res $? "kit --project on one process"
ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0 \
    mpirun --oversubscribe -x ASAN_OPTIONS -np 2 "$TOOL" kit --project "$M35" --kit "$t/kit.json" --stage1-iterations 3 \
    --threads 1 -o "$OUT/proj_ranks" 2>"$OUT/err"
res $? "kit --project: mpirun -np 2 (one design: rank 1 holds all, rank 0 none)"
p=$OUT/proj_threads q=$OUT/proj_ranks
cmp -s "$p/kit.json" "$q/kit.json" && cmp -s "$p/design1.png" "$q/design1.png" &&
    [ "$(grep -v '"seconds"' "$p/report.json")" = "$(grep -v '"seconds"' "$q/report.json")" ]
res $? "kit --project: ... the same kit.json, picture and report.json"
# the same for the stages on two orthogonal grids (the structure family of cs_kit_ortho_design):
# 4 + 3 iterations, 2 stages, 2 grids, the cut pieces, the kit
EXO=examples/kit/ortho
both "kit of grids" grid 13 "$EXO/dome_grid.json" "$EXO/saddle_grid.json" --linear-parts 4 --end-parts 2 \
    --angular-parts 3 --stage1-iterations 3 --stage2-iterations 2 --verbose
t=$OUT/grid_threads r=$OUT/grid_ranks
same=0
for f in "$t"/*; do
    case ${f##*/} in report.json|history.csv) ;; *) cmp -s "$f" "$r/${f##*/}" || same=1 ;; esac
done
[ -f "$t/design2.png" ] && [ -f "$t/parts_sheet_1.dxf" ] && [ "$same" = 0 ]
res $? "kit of grids: two processes draw the threads' pictures and cut pieces (every other file bitwise)"
# each process lays out both grids (their elements) but solves only its own
grep -qx "kit: process 0 of 2: designs 1..1 of 2 set up and rebuilt here ($EXO/dome_grid.json); [0-9]* equilibrium solves in the set-up, [0-9]* in the stages; set-up [0-9.e+-]* s, rebuild [0-9.e+-]* s (the designs' jobs)" "$OUT/err" &&
    grep -qx "kit: process 1 of 2: designs 2..2 of 2 set up and rebuilt here ($EXO/saddle_grid.json); [0-9]* equilibrium solves in the set-up, [0-9]* in the stages; set-up [0-9.e+-]* s, rebuild [0-9.e+-]* s (the designs' jobs)" "$OUT/err" &&
    [ "$(grep -c '^kit: process ' "$OUT/err")" = 2 ]
res $? "kit of grids: each process sets up only its own grid (--verbose)"
te=$OUT/grid_threads.err
[ "$(solves "$te")" -gt 0 ] && [ "$(solves "$te")" = "$(solves "$OUT/err")" ]
res $? "kit of grids: the processes' solves add up to one process's ($(solves "$OUT/err") of $(solves "$te"))"
# three processes for two grids: rank 0 holds none and still writes the threads' outputs
ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0 \
    mpirun --oversubscribe -x ASAN_OPTIONS -np 3 "$TOOL" kit "$EXO/dome_grid.json" "$EXO/saddle_grid.json" \
    --linear-parts 4 --end-parts 2 --angular-parts 3 --stage1-iterations 3 --stage2-iterations 2 --threads 1 --verbose \
    -o "$OUT/grid_three" 2>"$OUT/err"
res $? "kit of grids: mpirun -np 3 cshell kit (two grids)"
grep -qx "kit: process 0 of 3: no designs of 2 here" "$OUT/err" && cmp -s "$t/kit.json" "$OUT/grid_three/kit.json" &&
    cmp -s "$t/design1.png" "$OUT/grid_three/design1.png" && cmp -s "$t/design2.png" "$OUT/grid_three/design2.png" &&
    [ "$(grep -v '"seconds"' "$t/report.json")" = "$(grep -v '"seconds"' "$OUT/grid_three/report.json")" ]
res $? "kit of grids: ... rank 0 without a grid writes the threads' kit.json, report.json and pictures"
# --sweep of the grids on two processes: every count's kit and the table (but its seconds) as the threads'
"$TOOL" kit "$EXO/dome_grid.json" "$EXO/saddle_grid.json" --sweep 3,4 --end-parts 2 --angular-parts 3 --threads 2 \
    -o "$OUT/gsweep_threads" 2>/dev/null
res $? "kit of grids --sweep 3,4 on two threads"
ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0 \
    mpirun --oversubscribe -x ASAN_OPTIONS -np 2 "$TOOL" kit "$EXO/dome_grid.json" "$EXO/saddle_grid.json" --sweep 3,4 \
    --end-parts 2 --angular-parts 3 --threads 1 -o "$OUT/gsweep_ranks" 2>"$OUT/err"
res $? "kit of grids --sweep 3,4: mpirun -np 2"
p=$OUT/gsweep_threads q=$OUT/gsweep_ranks
same=0
for m in 3 4; do
    for f in "$p/parts$m"/*; do cmp -s "$f" "$q/parts$m/${f##*/}" || same=1; done
done
[ -f "$p/parts4/kit.json" ] && [ "$same" = 0 ] && [ "$(cut -d, -f1-11,13 "$p/sweep.csv")" = "$(cut -d, -f1-11,13 "$q/sweep.csv")" ] &&
    [ "$(wc -l <"$q/sweep.csv")" = 3 ] && [ "$(grep -c '^kit: sweep: ' "$OUT/err")" = 2 ] && [ "$(grep -c '^kit: sweep of 2 counts ' "$OUT/err")" = 1 ]
res $? "kit of grids --sweep: two processes give the threads' kits and sweep.csv (but its seconds), rank 0 reports"
# --project of one grid onto the dome's kit on two processes: rank 1 holds it, rank 0 none
"$TOOL" kit "$EXO/dome_grid.json" --linear-parts 4 --end-parts 2 --angular-parts 3 -o "$OUT/gdome" 2>/dev/null
res $? "kit of the dome grid"
"$TOOL" kit --project "$EXO/saddle_grid.json" --kit "$OUT/gdome/kit.json" --stage1-iterations 2 --threads 1 \
    -o "$OUT/gproj_threads" 2>/dev/null
res $? "kit (orthogonal) --project on one process"
ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0 \
    mpirun --oversubscribe -x ASAN_OPTIONS -np 2 "$TOOL" kit --project "$EXO/saddle_grid.json" --kit "$OUT/gdome/kit.json" \
    --stage1-iterations 2 --threads 1 -o "$OUT/gproj_ranks" 2>"$OUT/err"
res $? "kit (orthogonal) --project: mpirun -np 2 (one grid: rank 1 holds it, rank 0 none)"
p=$OUT/gproj_threads q=$OUT/gproj_ranks
cmp -s "$p/kit.json" "$q/kit.json" && cmp -s "$p/design1.png" "$q/design1.png" && cmp -s "$p/parts.csv" "$q/parts.csv" &&
    [ "$(grep -v '"seconds"' "$p/report.json")" = "$(grep -v '"seconds"' "$q/report.json")" ]
res $? "kit (orthogonal) --project: ... the same kit.json, picture, parts.csv and report.json"
finish
