#!/bin/sh
# `cshell deploy` killed at random moments (SIGINT, SIGTERM, SIGKILL) over an existing OUTDIR:
# afterwards OUTDIR holds exactly the complete old set or the complete new set (byte for byte),
# no temporary file is left, and a SIGKILL's staging directory is removed by the next run
# (docs/cli.md, "Interrupted runs").
# Usage: sh tests/cli/deploy_interrupt.sh [path/to/cshell] [kills]
set -u
TOOL=${1:-build/cshell}
KILLS=${2:-24}
case $TOOL in /*) ;; *) TOOL=$(pwd)/$TOOL ;; esac
TMP=$(mktemp -d "${TMPDIR:-/tmp}/cshell_kill.XXXXXX") || exit 1
trap 'rm -rf "$TMP"' EXIT INT TERM
echo "cli: deploy killed at random moments ($KILLS kills)"
OPENBLAS_NUM_THREADS=1 python3 - "$TOOL" "$TMP" "$KILLS" <<'EOF'
import filecmp, os, random, signal, subprocess, sys, time

tool, tmp, kills = sys.argv[1], sys.argv[2], int(sys.argv[3])
linkage = "examples/linkages/fan_grid.json"
names = ["deployed.json", "deployment.csv", "deployed.obj", "deployed.ply", "deployed.dxf", "deployed.glb", "joints.csv",
         "flat.png", "deployed.png", "deployment.png"]
fails = 0

def bad(msg):
    global fails
    fails += 1
    print("  FAIL " + msg)

def deploy(angle, out, wait=True):
    # SIGINT back to its default: a shell may have started us with it ignored
    p = subprocess.Popen([tool, "deploy", linkage, "--angle", str(angle), "--steps", "4", "-o", out],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    return p.wait() if wait else p

old, new, out = os.path.join(tmp, "old"), os.path.join(tmp, "new"), os.path.join(tmp, "out")
t0 = time.monotonic()
if deploy(60, old) != 0 or deploy(50, new) != 0:
    print("  FAIL reference deployments"); sys.exit(1)
duration = (time.monotonic() - t0) / 2

def same_set(ref):
    if sorted(os.listdir(out)) != sorted(names): return False
    return all(filecmp.cmp(os.path.join(out, n), os.path.join(ref, n), shallow=False) for n in names)

def copy_set(src, dst):
    os.makedirs(dst, exist_ok=True)
    for n in names:
        with open(os.path.join(src, n), "rb") as a, open(os.path.join(dst, n), "wb") as b: b.write(a.read())

rng = random.Random(20240917)
sigs = [signal.SIGINT, signal.SIGTERM, signal.SIGKILL]
seen = {"old": 0, "new": 0}
killed = set()  # pids of SIGKILLed runs: their staging directories may stay until a later run
for k in range(kills):
    sig = sigs[k % 3]
    if os.path.isdir(out):  # a fresh copy of the old set (SIGKILL's staging directories stay)
        for m in os.listdir(out): os.unlink(os.path.join(out, m))
    copy_set(old, out)
    p = deploy(50, out, wait=False)
    time.sleep(rng.uniform(0.0, 1.5) * duration)
    try: os.kill(p.pid, sig)
    except ProcessLookupError: pass
    rc = p.wait()
    state = "old" if same_set(old) else "new" if same_set(new) else None
    if state is None:
        bad("kill %d (%s, exit %d): OUTDIR is neither the old nor the new set: %s" % (k, sig.name, rc, sorted(os.listdir(out))))
        continue
    seen[state] += 1
    if sig == signal.SIGKILL: killed.add(p.pid)
    left = [n for n in os.listdir(tmp) if ".tmp-" in n and not any(".tmp-%d-" % q in n for q in killed)]
    if left:
        bad("kill %d (%s): temporary entries left: %s" % (k, sig.name, left))
    if rc >= 0 and rc != 0:
        bad("kill %d (%s): exit %d" % (k, sig.name, rc))
print("  ok   %d kills: OUTDIR was the old set %d times, the new set %d times" % (kills, seen["old"], seen["new"]))
if seen["old"] == 0: bad("no kill landed before the swap (timing)")
# the next complete run removes the staging directories SIGKILL left
stale = [n for n in os.listdir(tmp) if n.startswith(".out.tmp-")]
if deploy(50, out) != 0 or not same_set(new): bad("a complete run after the kills")
left = [n for n in os.listdir(tmp) if ".tmp-" in n]
if left: bad("staging directories left after the next run: %s" % left)
else: print("  ok   the next run removed %d staging directories of killed runs" % len(stale))
sys.exit(1 if fails else 0)
EOF
