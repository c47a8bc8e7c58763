#!/bin/sh
# Deployment by cables (cshell deploy --shorten, --cables; thesis 6.1) on the example of
# docs/analysis.md "Deployment by cables": examples/linkages/curved_grid.json with the two diagonal
# cables of examples/cables/curved_grid_cables.json, shortened by 45%. Checks: the run, the console
# and deployment.csv columns; the inline-cables linkage (curved_grid_cabled.json, its own
# "deployment": {"shortening"}) gives the same final state; by virtual work the cables' tensions
# balance the torque of the torque-driven deployment to the same angle, over the cables' lever arm
# -dl/dabar (central differences of two torque-driven runs; measured agreement 2.4e-5 and the joints
# 1.5e-5 m apart, the cables' pull beyond the mechanism); the saved state reloads with its shortened cables; errors and exit codes.
. "$(dirname "$0")/harness.sh"
L=examples/linkages/curved_grid.json
C=examples/cables/curved_grid_cables.json
"$TOOL" deploy "$L" --cables "$C" --shorten 0.45 --steps 9 -o "$OUT/c" >"$OUT/c.log" 2>&1
res $? "curved_grid deploys by its cables"
grep -q 'step 9/9: angle 37\.66[0-9]* deg.*cables shortened 45%, max tension 0\.0253' "$OUT/c.log"
res $? "the last progress line: angle, shortening and tension"
head -1 "$OUT/c/deployment.csv" | grep -q ',shortening,shortening_force,tension_0,tension_1$'
res $? "deployment.csv has the cable columns"
python3 - "$OUT/c/deployment.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
a = [float(r["angle_deg"]) for r in rows]
t0 = [float(r["tension_0"]) for r in rows]
t1 = [float(r["tension_1"]) for r in rows]
ok = len(rows) == 10 and all(x > y for x, y in zip(a, a[1:])) and t0[0] == 0 and all(t > 0 for t in t0[1:])
ok = ok and all(abs(x - y) <= 1e-8 * x for x, y in zip(t0[1:], t1[1:]))  # symmetric cables
sys.exit(0 if ok else 1)
PY
res $? "the angle closes at every step, both (symmetric) cables taut with equal tensions"
"$TOOL" deploy examples/cables/curved_grid_cabled.json -o "$OUT/inline" >"$OUT/inline.log" 2>&1
res $? "the inline-cables linkage deploys by its own shortening"
python3 tests/cli/same_shape.py "$OUT/c/deployed.json" "$OUT/inline/deployed.json" 1e-12 1e-12
res $? "inline cables and --cables: the same state"
# virtual_work RUN POLYLINES: the torque-driven deployments to RUN's last angle and ±0.01° (into
# RUN_t0, RUN_t1, RUN_t-1), then the torque against the cables' Σ T dℓ/dᾱ, each cable's ℓ the length
# of its polyline through the joints listed ("9-22,3-28": two straight cables; "9-22-28-3": one
# threaded over 22 and 28), by central differences; and the joints of RUN against the torque state
virtual_work() {
    abar=$(python3 -c "import csv; print(list(csv.DictReader(open('$OUT/$1/deployment.csv')))[-1]['angle_deg'])")
    for d in 0 1 -1; do
        t=$(python3 -c "print($abar + $d * 0.01)")
        "$TOOL" deploy "$L" --angle "$t" --steps 9 -o "$OUT/$1_t$d" >"$OUT/$1_t$d.log" 2>&1 || echo "torque run $d failed"
    done
    python3 - "$OUT" "$1" "$2" <<'PY'
import csv, json, math, sys
o, run, lines = sys.argv[1], sys.argv[2], [[int(j) for j in p.split("-")] for p in sys.argv[3].split(",")]
def joints(d):
    q = json.load(open(f"{o}/{d}/deployed.json"))["state"]["q"]
    return [q[9 * j:9 * j + 3] for j in range(32)]
def length(p, line):
    return sum(math.dist(p[a], p[b]) for a, b in zip(line, line[1:]))
tau = float(list(csv.DictReader(open(f"{o}/{run}_t0/deployment.csv")))[-1]["torque"])
last = list(csv.DictReader(open(f"{o}/{run}/deployment.csv")))[-1]
T = [float(last[f"tension_{k}"]) for k in range(len(lines))]
h = 0.01 * math.pi / 180
pp, pm = joints(f"{run}_t1"), joints(f"{run}_t-1")
work = sum(t * (length(pp, line) - length(pm, line)) / (2 * h) for t, line in zip(T, lines))
err = abs(work + tau) / abs(tau)
dev = max(math.dist(p, q) for p, q in zip(joints(run), joints(f"{run}_t0")))
print(f"  {run}: torque {tau:.9g} N m, cables' sum T dl/dabar {work:.9g} N m: rel. error {err:.2e}; joints {dev:.2e} m apart")
sys.exit(0 if err <= 1e-4 and dev <= 5e-5 else 1)
PY
}
virtual_work c "9-22,3-28"
res $? "virtual work: the torque-driven state's torque is the cables' sum of T dl/dabar"
python3 - "$OUT/c/deployed.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
L = [c["rest_length"] for c in d["cables"]]
sys.exit(0 if len(L) == 2 and abs(L[0] - 0.55 * 0.582198563436) <= 1e-9 else 1)
PY
res $? "deployed.json holds the cables at 55% of their flat spans"
"$TOOL" deploy "$OUT/c/deployed.json" --shorten 0.02 --steps 2 -o "$OUT/again" >"$OUT/again.log" 2>&1
res $? "the saved state deploys on by its cables"
grep -q 'step 2/2: angle 3[0-7]\.' "$OUT/again.log"; res $? "... closing further"
# one cable threaded over corners 22 and 28 (examples/cables/curved_grid_threaded.json): one
# tension along it, by virtual work the torque-driven state's torque over the polyline's lever arm
T3=examples/cables/curved_grid_threaded.json
"$TOOL" deploy "$L" --cables "$T3" --shorten 0.3 --steps 6 -o "$OUT/thr" >"$OUT/thr.log" 2>&1
res $? "curved_grid deploys by one threaded cable"
grep -q 'step 6/6: angle 46\.21[0-9]* deg.*cables shortened 30%, max tension 0\.0206' "$OUT/thr.log"
res $? "... the last progress line: angle, shortening and tension"
virtual_work thr "9-22-28-3"
res $? "virtual work: the torque is the threaded cable's T dl/dabar over its polyline"
python3 - "$OUT/thr/deployed.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))["cables"]
sys.exit(0 if len(c) == 1 and c[0]["via"] == [22, 28] and c[0]["from"] == 9 and c[0]["to"] == 3 else 1)
PY
res $? "deployed.json holds the threaded cable with its via points"
"$TOOL" deploy "$OUT/thr/deployed.json" --shorten 0.02 --steps 1 -o "$OUT/thr2" >"$OUT/thr2.log" 2>&1
res $? "the saved state deploys on by its threaded cable"
# errors
"$TOOL" deploy "$L" --cables "$C" --shorten 1.5 -o "$OUT/e" >"$OUT/e.log" 2>&1
[ $? = 2 ] && grep -q "shorten" "$OUT/e.log"; res $? "--shorten outside (0, 1): exit 2"
"$TOOL" deploy "$L" --cables "$C" --shorten 0.1 --angle 50 -o "$OUT/e" >"$OUT/e.log" 2>&1
[ $? = 2 ]; res $? "--shorten with --angle: exit 2"
"$TOOL" deploy "$L" --shorten 0.1 -o "$OUT/e" >"$OUT/e.log" 2>&1
[ $? = 3 ] && grep -q "has no cables" "$OUT/e.log"; res $? "--shorten without cables: exit 3"
"$TOOL" deploy "$L" --cables "$OUT/none.json" --shorten 0.1 -o "$OUT/e" >"$OUT/e.log" 2>&1
[ $? = 4 ]; res $? "unreadable cables file: exit 4"
# refused NAME CABLES PATTERN: a cables file with that list is refused with exit 3 and a line matching PATTERN
refused() {
    printf '{"format": "cshell.cables/1", "cables": [%s]}' "$2" >"$OUT/bad.json"
    "$TOOL" deploy "$L" --cables "$OUT/bad.json" --shorten 0.1 -o "$OUT/e" >"$OUT/e.log" 2>&1
    [ $? = 3 ] && grep -q "$3" "$OUT/e.log"; res $? "$1: exit 3, named"
}
refused "a joint out of range" '{"from": 9, "to": 99, "stiffness": 1}' "bad.json: cables: cable 0: to: joint 99 out of range"
refused "a negative stiffness" '{"from": 9, "to": 2, "stiffness": -1}' "bad.json: cables\[0\]\.stiffness"
refused "a joint-edge vertex" '{"from": {"segment": 0, "vertex": 0}, "to": 2, "stiffness": 1}' "on a joint edge"
refused "a short anchor" '{"from": 9, "to": {"anchor": [0, 0]}, "stiffness": 1}' "bad.json: cables\[0\]\.to\.anchor"
refused "an anchor as a via point" '{"from": 9, "via": [22, {"anchor": [0, 0, 1]}], "to": 3, "stiffness": 1}' \
    "bad.json: cables\[0\]\.via\[1\]: a via point must be a joint or a rod vertex"
refused "a point passed twice" '{"from": 9, "via": [22, 9], "to": 3, "stiffness": 1}' \
    "bad.json: cables: cable 0: via\[1\] is the same point as from"
finish
