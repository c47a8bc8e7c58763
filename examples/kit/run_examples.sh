#!/bin/sh
# The ten-design kit examples (docs/kit.md "Ten designs, one kit"): ten related 4 x 4 lattices made
# with `cshell generate` and Moebius edits (a "Conformals" set, thesis Appendix B.4), each kit of
# 2, 5, 8, 12 and 25 linear parts (with 6 angular and 2 end parts) computed by `cshell kit --sweep`
# with the two stages, an eleventh design (n01) projected onto each kit (`cshell kit --project`, thesis
# 5.8), and the tables of docs/kit.md printed from the runs (summarize.py).
# Usage: sh examples/kit/run_examples.sh [OUTDIR] [STAGE1 STAGE2 [PARTS...]]
#   OUTDIR default out/kit_examples; STAGE1, STAGE2: iterations of the two stages (default 200 and
#   50, the thesis-sized runs, whose results docs/kit.md gives); PARTS: the
#   linear part counts (default 2 5 8 12 25). Run from the repository root after `make`.
#   CSHELL=path overrides the tool (default build/cshell); PROJECT=N the stage 1 iterations of the
#   projections (default 20); RESUME=1 keeps the kits of an earlier run (`cshell kit --sweep
#   --resume`: the counts OUTDIR/sweep.csv has); DESIGNS="A.json B.json" the designs of the kits
#   (default the ten; a quick check of the script on fewer).
set -eu
OUT=${1:-out/kit_examples}
S1=${2:-200}; S2=${3:-50}
if [ $# -gt 3 ]; then shift 3; PARTS=$*; else PARTS="2 5 8 12 25"; fi
TOOL=${CSHELL:-build/cshell}
DIR=examples/kit/designs
SP=${PROJECT:-20}
mkdir -p "$OUT" "$DIR"

# The designs: one lattice under ten Moebius transforms (sphere rotated by rx about x, ry about y).
i=0
for rot in 12,0 16,6 20,10 24,4 28,12 32,8 36,10 20,-10 28,-6 36,-12; do
    i=$((i + 1)); rx=${rot%,*}; ry=${rot#*,}
    name=$(printf 'c%02d' "$i")
    if [ ! -s "$DIR/$name.json" ]; then
        "$TOOL" generate lattice --nx 4 --ny 4 --dx 0.08 --dy 0.08 --deploy-angle 60 --deploy-steps 4 \
            --edit "mobius:height=0.1,rx=$rx,ry=$ry" --name "$name" -o "$DIR/$name.json" 2>/dev/null
    fi
done
# The new design projected onto the kits: the same lattice under a rotation not in the set.
if [ ! -s "$DIR/n01.json" ]; then
    "$TOOL" generate lattice --nx 4 --ny 4 --dx 0.08 --dy 0.08 --deploy-angle 60 --deploy-steps 4 \
        --edit "mobius:height=0.1,rx=30,ry=2" --name n01 -o "$DIR/n01.json" 2>/dev/null
fi
DESIGNS=${DESIGNS:-$(ls "$DIR"/c*.json)}

# One kit per count (`cshell kit --sweep`): OUTDIR/partsM/, with OUTDIR/sweep.csv (a row per count,
# its seconds) and OUTDIR/sweep.png (thesis Fig. 5.14).
LIST=$(echo $PARTS | tr ' ' ',')
echo "kit: $PARTS linear parts, stages of $S1 and $S2 iterations -> $OUT/partsM ($OUT/sweep.log)" >&2
# exit 1 or 5 (a deployment unstable, an equilibrium not converged) still writes the outputs: keep going
"$TOOL" kit $DESIGNS --sweep "$LIST" ${RESUME:+--resume} --angular-parts 6 --end-parts 2 --stage1-iterations "$S1" \
    --stage2-iterations "$S2" -o "$OUT" 2>"$OUT/sweep.log" || echo "kit: exit $? ($OUT/sweep.log)" >&2
for m in $PARTS; do
    [ -s "$OUT/parts$m/kit.json" ] || continue
    echo "kit: n01 projected onto the kit of $m linear parts, stage 1 of $SP iterations -> $OUT/project$m" >&2
    start=$(date +%s)
    "$TOOL" kit --project "$DIR/n01.json" --kit "$OUT/parts$m/kit.json" --stage1-iterations "$SP" \
        -o "$OUT/project$m" 2>"$OUT/project$m.log" || echo "kit: exit $? ($OUT/project$m.log)" >&2
    echo "$(($(date +%s) - start))" >"$OUT/project$m.seconds"
done
python3 examples/kit/summarize.py "$OUT" $PARTS
