# Shared set-up of the standalone CLI scripts (sourced; run from the repository root):
# TOOL (the script's first argument, default build/cshell), a scratch folder OUT removed on
# exit, and the pass/fail counters with res STATUS NAME and finish (summary line and exit status).
set -u
TOOL=${1:-build/cshell}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
pass=0; fail=0
res() { if [ "$1" = 0 ]; then pass=$((pass+1)); echo "  ok   $2"; else fail=$((fail+1)); echo "  FAIL $2"; fi; }
finish() { echo "cli: $pass passed, $fail failed"; [ "$fail" = 0 ]; }
