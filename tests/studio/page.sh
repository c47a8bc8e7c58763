#!/bin/sh
# The studio's page end to end (make test-studio): headless chromium moves the Möbius slider and
# deploys; the energy the page shows must equal `cshell deploy` of the exported design at the same
# angle; an analysis and an inverse design job run from the jobs folder. Skipped (exit 0, with a
# message) only when chromium cannot start.
# Usage: sh tests/studio/page.sh build/cshell build/studio-web
set -eu
TOOL=$1
WEB=$2
HERE=$(cd "$(dirname "$0")" && pwd)
OUT=$(mktemp -d)
PID=
trap '[ -n "$PID" ] && kill "$PID" 2>/dev/null; rm -rf "$OUT"' EXIT
. "$HERE/start.sh"
studio_start "$TOOL" "$OUT" --web "$WEB"
RES=$(node "$HERE/../../web/test/page.mjs" "$URL" "$OUT" "$HERE/../../examples/surfaces/dome.json")
echo "page: $RES"
case $RES in *'"skipped"'*) echo "page: SKIPPED: chromium cannot start"; exit 0 ;; esac
mkdir -p "${STUDIO_SHOTS:-$OUT}"
cp "$OUT"/studio_*.png "${STUDIO_SHOTS:-$OUT}/" 2>/dev/null || true
ANGLE=$(echo "$RES" | python3 -c 'import json,sys; print(repr(json.load(sys.stdin)["angle"]))')
"$TOOL" deploy "$OUT/design.json" --angle "$ANGLE" -o "$OUT/cli" 2> "$OUT/deploy.log" || true
echo "$RES" | python3 -c '
import csv, json, sys
page = json.load(sys.stdin)
rows = list(csv.DictReader(open(sys.argv[1])))
cli = float(rows[-1]["energy"])
assert not page["errors"], "page errors: %s" % page["errors"]
assert page["edits"] and page["edits"][0].startswith("mobius:"), page["edits"]
assert page["energy"] != page["first"], "the edit did not change the deployed energy"
rel = abs(page["energy"] - cli) / abs(cli)
print("page: energy shown %.12g J, cshell deploy %.12g J, relative difference %.2e" % (page["energy"], cli, rel))
assert rel < 1e-7, "the page and the tool disagree"
a = page["analysis"]
print("page: analysis job: %s; %d modes, max displacement %.4g mm" % (a["job"], a["modes"], 1e3 * a["max_displacement"]))
assert a["kind"] == "analyze" and a["modes"] == 4 and a["max_displacement"] > 0 and "done" in a["job"], a
assert a["colour"] == "displacement", a
print("page: model.3dm made in the page: %d bytes" % page["exported3dm"])
assert page["exported3dm"] > 1000, page["exported3dm"]
v = page["inverse"]
print("page: inverse design job: %s; max deviation %.4g mm" % (v["job"], 1e3 * v["max_deviation"]))
assert v["kind"] == "inverse" and v["flatten_iterations"] == 40 and v["iterations"] == 4 and v["joints"] == 36, v
assert v["colour"] == "deviation" and "done" in v["job"], v
' "$OUT/cli/deployment.csv"
kill -TERM "$PID"
if wait "$PID"; then echo "page: the studio stopped cleanly on SIGTERM"; else echo "page: exit $? after SIGTERM"; exit 1; fi
PID=
echo "page: ok"
