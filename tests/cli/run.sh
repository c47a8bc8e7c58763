#!/bin/sh
# Command-line tests on the shipped examples: exit codes, outputs, error lines.
# Usage: sh tests/cli/run.sh [path/to/cshell]
set -u
TOOL=${1:-build/cshell}
case $TOOL in /*) ;; *) TOOL=$(pwd)/$TOOL ;; esac
TMP=$(mktemp -d "${TMPDIR:-/tmp}/cshell_cli.XXXXXX") || exit 1
trap 'rm -rf "$TMP"' EXIT INT TERM
OUT=$TMP/stdout; ERR=$TMP/stderr
pass=0; fail=0
ok()  { pass=$((pass+1)); echo "  ok   $1"; }
bad() { fail=$((fail+1)); echo "  FAIL $1"; sed 's/^/       | /' "$OUT" "$ERR" | head -20; }

# run CMD...: run it, keeping stdout, stderr and the exit status in $rc
run() { "$@" >"$OUT" 2>"$ERR"; rc=$?; }

# check NAME EXPECTED_RC CMD...
check() {
    name=$1; want=$2; shift 2
    run "$@"
    if [ "$rc" = "$want" ]; then ok "$name"; else bad "$name (exit $rc, want $want)"; fi
}

# check_error NAME EXPECTED_RC TEXT CMD...: the exit code, and stderr has exactly one error
# line "cshell: ..." (besides progress lines "solve: ...") and it contains TEXT
check_error() {
    name=$1; want=$2; text=$3; shift 3
    run "$@"
    errors=$(grep -c '^cshell: ' "$ERR")
    others=$(grep -v -c -e '^cshell: ' -e '^solve: ' "$ERR")
    if [ "$rc" != "$want" ]; then bad "$name (exit $rc, want $want)"
    elif [ "$errors" != 1 ] || [ "$others" != 0 ]; then bad "$name ($errors error lines and $others other lines on stderr, want 1 and 0)"
    elif ! grep '^cshell: ' "$ERR" | grep -qF -- "$text"; then bad "$name (error line lacks '$text')"
    else ok "$name"; fi
}

json_ok() { python3 -c 'import json,sys; json.load(open(sys.argv[1]))' "$1" 2>/dev/null; }
png_ok()  { [ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ]; }
# check_file NAME TEST FILE: a predicate on an output file
check_file() { if "$2" "$3"; then ok "$1"; else bad "$1 ($3)"; fi; }
no_temp_files() {
    left=$(find "$1" -name '.*.tmp-*' | head -5)
    if [ -z "$left" ]; then ok "no temporary files left in $2"; else bad "temporary files left: $left"; fi
}

echo "cli: help and version"
check "--version" 0 "$TOOL" --version
grep -q '^cshell [0-9]' "$OUT" || bad "--version prints 'cshell <version>'"
check "--help" 0 "$TOOL" --help
grep -q 'exit codes' "$OUT" || bad "--help lists the exit codes"
check "solve --help" 0 "$TOOL" solve --help
grep -q -- '--max-iterations' "$OUT" || bad "solve --help lists the options"

echo "cli: every example solves"
for ex in examples/*.json; do
    base=$(basename "$ex" .json)
    check "solve $base" 0 "$TOOL" solve "$ex" -o "$TMP/$base.result.json" --png "$TMP/$base.png"
    grep -q "^solve: rod '.*': ok after" "$ERR" || bad "$base: progress line on stderr"
    check_file "$base: result is JSON" json_ok "$TMP/$base.result.json"
    check_file "$base: picture is a PNG" png_ok "$TMP/$base.png"
done
run python3 -c 'import json,sys
d = json.load(open(sys.argv[1]))
assert d["format"] == "cshell.result/1"
r = d["rods"][0]
for k in ("name", "status", "iterations", "stable", "gradient_norm", "energy", "points",
          "theta", "frames", "reactions", "max_von_mises", "von_mises"):
    assert k in r, k
assert len(r["points"]) == len(r["von_mises"]) == len(r["theta"]) + 1 == len(r["frames"]) + 1
assert r["status"] == "ok" and r["stable"] is True' "$TMP/cantilever.result.json"
if [ "$rc" = 0 ]; then ok "result fields"; else bad "result fields"; fi

echo "cli: result on stdout, overrides"
run "$TOOL" solve examples/cantilever.json -o -
if [ "$rc" = 0 ] && python3 -c 'import json,sys; json.load(sys.stdin)' <"$OUT"; then ok "-o - writes the result to stdout"
else bad "-o - writes the result to stdout"; fi
check "not converged: exit 5" 5 "$TOOL" solve examples/cantilever.json -o "$TMP/nc.json" --max-iterations 1
grep -q "warning: rod 'strip' did not converge" "$ERR" || bad "not converged: warning line"
run python3 -c 'import json,sys; assert json.load(open(sys.argv[1]))["rods"][0]["status"] == "not_converged"' "$TMP/nc.json"
if [ "$rc" = 0 ]; then ok "not converged: result written with its status"; else bad "not converged: result status"; fi
cat >"$TMP/unstable.json" <<'EOF'
{"format": "cshell.scenario/1",
 "materials": {"m": {"E": 1e9, "nu": 0.3}},
 "sections": {"s": {"type": "rectangle", "width": 0.01, "height": 0.002}},
 "rods": [{"name": "spinning", "line": {"from": [0, 0, 0], "to": [1, 0, 0], "edges": 10},
           "material": "m", "section": "s",
           "supports": [{"type": "pin", "vertex": 0}, {"type": "pin", "vertex": 10}]}]}
EOF
check "free rotation: not stable, exit 1" 1 "$TOOL" solve "$TMP/unstable.json" -o "$TMP/u.json"
grep -q "warning: rod 'spinning': the equilibrium is not stable" "$ERR" || bad "not stable: warning line"
check_file "not stable: result written" json_ok "$TMP/u.json"
check "--tolerance=1e-6 --verbose" 0 "$TOOL" solve examples/twisted.json -o "$TMP/t.json" --tolerance=1e-6 --verbose
grep -q '^newton ' "$ERR" || bad "--verbose prints Newton iterations"

echo "cli: usage errors (exit 2)"
check_error "no command" 2 "missing command" "$TOOL"
check_error "unknown command" 2 "unknown command 'solv'" "$TOOL" solv
check_error "unknown option" 2 "unknown option '--frobnicate'" "$TOOL" solve examples/cantilever.json -o "$TMP/x.json" --frobnicate
check_error "unknown global option" 2 "unknown option '--verbose'" "$TOOL" --verbose
check_error "missing -o" 2 "missing the result file" "$TOOL" solve examples/cantilever.json
check_error "missing scenario" 2 "missing the scenario file" "$TOOL" solve -o "$TMP/x.json"
check_error "two scenarios" 2 "unexpected argument" "$TOOL" solve examples/cantilever.json examples/twisted.json -o "$TMP/x.json"
check_error "option without value" 2 "needs a value" "$TOOL" solve examples/cantilever.json -o
check_error "partial integer" 2 "'12x' is not an integer" "$TOOL" solve examples/cantilever.json -o "$TMP/x.json" --max-iterations 12x
check_error "negative tolerance" 2 "'-1' is not a positive number" "$TOOL" solve examples/cantilever.json -o "$TMP/x.json" --tolerance -1
check_error "value for a flag" 2 "takes no value" "$TOOL" solve examples/cantilever.json -o "$TMP/x.json" --verbose=yes
check_error "output over the scenario" 2 "would overwrite the scenario" "$TOOL" solve examples/cantilever.json -o examples/cantilever.json

echo "cli: invalid input (exit 3)"
printf '{"format": "cshell.scenario/1",\n "rods": [}\n' >"$TMP/malformed.json"
check_error "malformed JSON" 3 "malformed.json: line 2, column" "$TOOL" solve "$TMP/malformed.json" -o "$TMP/x.json"
printf '{"format": "cshell.linkage/1"}\n' >"$TMP/format.json"
check_error "wrong format" 3 "format: unsupported format 'cshell.linkage/1'" "$TOOL" solve "$TMP/format.json" -o "$TMP/x.json"
sed 's/"vertex": 40/"vertex": 57/' examples/cantilever.json >"$TMP/range.json"
check_error "vertex out of range" 3 "range.json: rods[0].loads[0].vertex: 57 is out of range (rod 'strip' has 41 vertices)" "$TOOL" solve "$TMP/range.json" -o "$TMP/x.json"
sed 's/"density"/"densty"/' examples/cantilever.json >"$TMP/typo.json"
check_error "unknown key" 3 "materials.spring_steel.densty: unknown key (did you mean 'density'?)" "$TOOL" solve "$TMP/typo.json" -o "$TMP/x.json"
sed 's/"nu": 0.3/"nu": 0.7/' examples/cantilever.json >"$TMP/nu.json"
check_error "nu out of range" 3 "materials.spring_steel.nu: 0.7 is outside (-1, 0.5)" "$TOOL" solve "$TMP/nu.json" -o "$TMP/x.json"
echo "previous result" >"$TMP/keep.json"
check_error "failure keeps the old output" 3 "rods[0]" "$TOOL" solve "$TMP/range.json" -o "$TMP/keep.json" --png "$TMP/keep.png"
if [ "$(cat "$TMP/keep.json")" = "previous result" ] && [ ! -e "$TMP/keep.png" ]; then ok "old output untouched"
else bad "old output untouched"; fi

echo "cli: files (exit 4)"
check_error "missing scenario file" 4 "nope.json: cannot open" "$TOOL" solve "$TMP/nope.json" -o "$TMP/x.json"
check_error "output directory missing" 4 "no/such/dir/r.json" "$TOOL" solve examples/cantilever.json -o "$TMP/no/such/dir/r.json"
mkdir "$TMP/adir"
check_error "output is a directory" 4 "adir: is a directory" "$TOOL" solve examples/twisted.json -o "$TMP/adir"
check_error "picture is a directory" 4 "adir: is a directory" "$TOOL" solve examples/twisted.json -o "$TMP/y.json" --png "$TMP/adir"
no_temp_files "$TMP" "the output directory"
no_temp_files examples "examples/"

echo "cli: $pass passed, $fail failed"
[ "$fail" = 0 ]
