# Sourced by the studio's tests: studio_start TOOL OUT [OPTIONS...] starts `cshell studio --port 0`
# in the background (PID), waits for its URL line and sets URL; the log goes to OUT/log.
studio_start() {
    tool=$1 out=$2
    shift 2
    "$tool" studio --port 0 "$@" > "$out/url" 2> "$out/log" &
    PID=$!
    n=0
    while ! grep -q http "$out/url" 2>/dev/null; do
        n=$((n + 1)); [ $n -lt 100 ] || { cat "$out/log"; echo "studio: did not start"; exit 1; }
        sleep 0.1
    done
    URL=$(sed 's/^cshell studio: //' "$out/url")
}
