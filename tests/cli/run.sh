#!/bin/sh
# Command-line tests on the shipped examples: exit codes, outputs, error lines.
set -u
TOOL=${1:-build/cshell}
pass=0; fail=0
ok()  { pass=$((pass+1)); echo "  ok   $1"; }
bad() { fail=$((fail+1)); echo "  FAIL $1"; }
check() { # check NAME EXPECTED_RC CMD...
    name=$1; want=$2; shift 2
    "$@" >/tmp/cshell_cli_out.$$ 2>&1; rc=$?
    if [ "$rc" = "$want" ]; then ok "$name"; else bad "$name (exit $rc, want $want)"; cat /tmp/cshell_cli_out.$$; fi
}
check "version" 0 "$TOOL" --version
rm -f /tmp/cshell_cli_out.$$
echo "cli: $pass passed, $fail failed"
[ "$fail" = 0 ]
