#!/bin/sh
# Run each reader's fuzzer (built by `make fuzz` in BUILD) for its share of SECONDS.
# Usage: sh scripts/fuzz.sh BUILD SECONDS READER...
# Seeds: the shipped inputs of each reader (examples/, tests/data/, bench/data/), the small
# ones of fuzz/corpus/<reader>/ (fast to run) and every input kept in
# fuzz/regressions/<reader>/, copied into BUILD/corpus/<reader>/, where the
# corpus grows from run to run. A finding (crash, leak, sanitizer report, abort of a harness
# check) stops the run with exit 1; its input is in BUILD/findings/<reader>/ and belongs, once
# fixed, in fuzz/regressions/<reader>/ (replayed by `make test`). Inputs slower than 60 s are
# listed (timeout-*) but do not fail the run: on a loaded machine a legitimate input can be.
# Each fuzzer runs in libFuzzer's fork mode (one child process at a time), which survives
# timeouts and out-of-memory inputs.
set -eu
BUILD=$1; SECONDS_TOTAL=$2; shift 2
n=$#
per=$((SECONDS_TOTAL / n)); [ "$per" -ge 1 ] || per=1

seeds() {
    case $1 in
        scenario) ls examples/*.json ;;
        linkage) ls examples/linkages/*.json ;;
        design) ls examples/designs/*.json bench/data/*.json ;;
        obj) ls tests/data/elasticrods/*.obj ;;
        section_json) ls tests/data/elasticrods/cross_sections/*.json ;;
        surface) ls examples/surfaces/*.json ;;
        loads) ls examples/analysis/loads_*.json ;;
        kit) ;;
        mesh2d | trimesh_obj | trimesh_ply) ;;
    esac
}
# Largest input each fuzzer makes: the shipped seeds' sizes (the largest OBJ is 13 kB).
max_len() { case $1 in obj | trimesh_obj) echo 16384 ;; mesh2d | section_json) echo 512 ;; *) echo 8192 ;; esac; }

status=0
for r in "$@"; do
    corpus=$BUILD/corpus/$r findings=$BUILD/findings/$r
    mkdir -p "$corpus" "$findings"
    for f in $(seeds "$r"); do cp "$f" "$corpus/"; done
    for d in fuzz/corpus/"$r" fuzz/regressions/"$r"; do
        [ -d "$d" ] || continue
        for f in "$d"/*; do if [ -f "$f" ]; then cp "$f" "$corpus/"; fi; done
    done
    echo "fuzz: $r for $per s (corpus $(ls "$corpus" | wc -l) inputs)"
    if ! "$BUILD/fuzz_$r" -fork=1 -ignore_timeouts=1 -ignore_ooms=1 -max_total_time="$per" -timeout=60 \
        -rss_limit_mb=3072 -max_len="$(max_len "$r")" -artifact_prefix="$findings/" "$corpus" \
        >"$BUILD/fuzz_$r.log" 2>&1; then
        status=1
        tail -n 40 "$BUILD/fuzz_$r.log"
        echo "fuzz: $r: FINDING, input in $findings/ (log $BUILD/fuzz_$r.log)"
    else
        grep -E '^#[0-9]+: cov' "$BUILD/fuzz_$r.log" | tail -n 1
        slow=$(ls "$findings" | grep -c '^timeout-' || true)
        if [ "$slow" != 0 ]; then echo "fuzz: $r: $slow inputs slower than 60 s in $findings/"; fi
    fi
done
exit $status
