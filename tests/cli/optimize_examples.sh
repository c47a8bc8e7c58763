# Command-line tests of the design-optimization examples (examples/optimize, docs/optimize.md):
# make_targets.py writes the same bytes as the shipped target surfaces (the runs themselves,
# examples/optimize/run_examples.sh, take about a minute and are not part of the tests).
# Sourced by tests/cli/run.sh (uses its TOOL, TMP, run, check, ok, bad).

echo "cli: optimize examples"
EXD=$(dirname "$0")/../../examples/optimize
run python3 "$EXD/make_targets.py" "$TMP/targets"
if [ "$rc" = 0 ]; then ok "make_targets.py runs"; else bad "make_targets.py runs (exit $rc)"; fi
for name in dome saddle three_bumps; do
    if cmp -s "$TMP/targets/$name.obj" "$EXD/$name.obj"; then ok "$name.obj: make_targets.py writes the shipped file"
    else bad "$name.obj: make_targets.py output differs from the shipped file"; fi
done
