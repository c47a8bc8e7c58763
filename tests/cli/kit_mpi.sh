#!/bin/sh
# `cshell kit` on two MPI processes (docs/kit.md "Running on a cluster"): mpirun -np 2 with one thread
# each gives the same kit.json, report.json and history.csv (without its seconds) as one process on
# two threads, and only rank 0 reports. Skipped when mpirun is missing.
# Usage: sh tests/cli/kit_mpi.sh [path/to/cshell]
set -u
TOOL=${1:-build/cshell}
case $TOOL in /*) ;; *) TOOL=$(pwd)/$TOOL ;; esac
if ! command -v mpirun >/dev/null 2>&1; then
    echo "cli: kit on MPI processes: skipped (no mpirun; scripts/deps.sh installs openmpi-bin)"
    exit 0
fi
TMP=$(mktemp -d "${TMPDIR:-/tmp}/cshell_mpi.XXXXXX") || exit 1
trap 'rm -rf "$TMP"' EXIT INT TERM
pass=0; fail=0
ok()  { pass=$((pass+1)); echo "  ok   $1"; }
bad() { fail=$((fail+1)); echo "  FAIL $1"; sed 's/^/       | /' "$TMP/err" | head -20; }
# (Open MPI refuses root unless told; the test machine shares its two cores with other jobs)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
KD=tests/data/kit
ARGS="$KD/lattice_mobius20.json $KD/lattice_mobius35.json --linear-parts 12 --angular-parts 6 --end-parts 2
      --stage1-iterations 6 --stage2-iterations 3"

echo "cli: kit on MPI processes"
# shellcheck disable=SC2086
"$TOOL" kit $ARGS --threads 2 -o "$TMP/threads" 2>"$TMP/err"
rc=$?
if [ "$rc" = 0 ]; then ok "kit on two threads"; else bad "kit on two threads (exit $rc)"; fi
# shellcheck disable=SC2086
mpirun --oversubscribe -np 2 "$TOOL" kit $ARGS --threads 1 -o "$TMP/ranks" 2>"$TMP/err"
rc=$?
if [ "$rc" = 0 ]; then ok "mpirun -np 2 cshell kit"; else bad "mpirun -np 2 cshell kit (exit $rc)"; fi
cmp -s "$TMP/threads/kit.json" "$TMP/ranks/kit.json" && ok "kit: two processes give the threads' kit.json" ||
    bad "kit: two processes give the threads' kit.json"
[ "$(grep -v '"seconds"' "$TMP/threads/report.json")" = "$(grep -v '"seconds"' "$TMP/ranks/report.json")" ] &&
    [ "$(cut -d, -f1-8 "$TMP/threads/history.csv")" = "$(cut -d, -f1-8 "$TMP/ranks/history.csv")" ] &&
    ok "kit: ... and the same report.json and history.csv" || bad "kit: ... and the same report.json and history.csv"
# rank 0 alone reports: one line per iteration (7 + 4), per stage, per design and one for the kit
[ "$(grep -c '^kit: ' "$TMP/err")" = 16 ] && ok "kit: only rank 0 reports" || bad "kit: only rank 0 reports"
echo "kit_mpi: $pass passed, $fail failed"
[ "$fail" = 0 ]
