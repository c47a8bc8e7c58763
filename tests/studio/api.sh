#!/bin/sh
# The studio's API (tests/studio/api_test.py) against `cshell studio` on a free port, with a small
# web folder beside a file it must not serve, and the .3dm export (web/test/export_3dm.mjs); then
# SIGTERM must stop it with exit 0.
# Usage: sh tests/studio/api.sh build/cshell
set -eu
TOOL=$1
HERE=$(cd "$(dirname "$0")" && pwd)
OUT=$(mktemp -d)
PID=
trap '[ -n "$PID" ] && kill "$PID" 2>/dev/null; rm -rf "$OUT"' EXIT
mkdir -p "$OUT/web" "$OUT/outside"
echo '<html>studio-test</html>' > "$OUT/web/index.html"
echo 'inside' > "$OUT/web/inside.txt"
echo 'do not serve' > "$OUT/secret.txt"
cp "$OUT/secret.txt" "$OUT/outside/secret.txt"
ln -s ../secret.txt "$OUT/web/link_out.txt"
ln -s inside.txt "$OUT/web/link_in.txt"
ln -s ../outside "$OUT/web/dir_out"
. "$HERE/start.sh"
studio_start "$TOOL" "$OUT" --web "$OUT/web" --max-body 1
python3 "$HERE/api_test.py" "$URL" "$TOOL" "$OUT"
# the Rhino .3dm export read back with rhino3dm (web/node_modules: `make studio` installs it)
if command -v node >/dev/null 2>&1 && [ -d "$HERE/../../web/node_modules/rhino3dm" ]; then
    node "$HERE/../../web/test/export_3dm.mjs" "$URL" "$OUT"
else
    echo "3dm: SKIPPED: no node or no web/node_modules (make studio)"
fi
kill -TERM "$PID"
if wait "$PID"; then echo "api: the studio stopped cleanly on SIGTERM"; else echo "api: exit $? after SIGTERM"; tail -40 "$OUT/log"; exit 1; fi
PID=
# usage errors and a missing web folder
"$TOOL" studio --port 70000 2> "$OUT/err" && exit 1 || [ $? -eq 2 ]
grep -q "port" "$OUT/err"
"$TOOL" studio --port 0 --web "$OUT/none" 2> "$OUT/err" && exit 1 || [ $? -eq 4 ]
grep -q "make studio" "$OUT/err"
echo "api: ok"
