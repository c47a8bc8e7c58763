# Command-line tests of `cshell optimize` (design optimization towards a target).
# Sourced by tests/cli/run.sh (uses its TOOL, TMP, run, check, check_error, check_file, json_ok, png_ok).

echo "cli: optimize"
check "optimize --help" 0 "$TOOL" optimize --help
grep -q -- '--w-target' "$OUT" && grep -q -- '--resume' "$OUT" || bad "optimize --help lists the options"

DESIGN=examples/designs/lattice_rbf.json
# a dome over the design's deployed footprint (about 0.44 m wide, z in [-0.16, 0.11] m)
python3 - "$TMP/dome.obj" <<'PY'
import sys
n, L = 12, 0.3
with open(sys.argv[1], "w") as o:
    for i in range(n + 1):
        for j in range(n + 1):
            x, y = -L + 2 * L * i / n, -L + 2 * L * j / n
            o.write("v %.9g %.9g %.9g\n" % (x, y, -0.05 + 0.15 * (1 - (x * x + y * y) / 0.09)))
    for i in range(n):
        for j in range(n):
            a = i * (n + 1) + j + 1
            o.write("f %d %d %d\nf %d %d %d\n" % (a, a + n + 1, a + n + 2, a, a + n + 2, a + 1))
PY

check_error "optimize: missing target" 2 "missing the target" "$TOOL" optimize "$DESIGN" -o "$TMP/o"
check_error "optimize: unknown method" 2 "is not newton-cg" "$TOOL" optimize "$DESIGN" --target "$TMP/dome.obj" -o "$TMP/o" --method bfgs
check_error "optimize: --resume with ipopt" 2 "Newton-CG runs only" "$TOOL" optimize "$DESIGN" --target "$TMP/dome.obj" -o "$TMP/o" --method ipopt --resume
check_error "optimize: unreadable target" 4 "nothere.obj" "$TOOL" optimize "$DESIGN" --target "$TMP/nothere.obj" -o "$TMP/o"
printf 'v 0 0 0\nv 1 0 0\nf 1 2 3\n' > "$TMP/bad.obj"
check_error "optimize: malformed target" 3 "bad.obj" "$TOOL" optimize "$DESIGN" --target "$TMP/bad.obj" -o "$TMP/o"
check_error "optimize: target linkage with other joints" 3 "same joints" "$TOOL" optimize "$DESIGN" --target examples/designs/ring.json -o "$TMP/o"
check_error "optimize: --resume without a checkpoint" 4 "checkpoint.bin" "$TOOL" optimize "$DESIGN" --target "$TMP/dome.obj" -o "$TMP/none" --resume
check_error "optimize: --max-stress without a yield stress" 2 "yield_stress" "$TOOL" optimize "$DESIGN" --target "$TMP/dome.obj" -o "$TMP/o" --max-stress 0.5
check_error "optimize: --max-stress out of range" 2 "max-stress" "$TOOL" optimize "$DESIGN" --target "$TMP/dome.obj" -o "$TMP/o" --max-stress 0

# four iterations uninterrupted, and two + a resumed two
opt_ok() {
    check "optimize $1" 0 "$TOOL" optimize "$DESIGN" --target "$TMP/dome.obj" -o "$TMP/$1" --max-iterations "$2" $3
    for f in optimized.json report.json report.md history.csv checkpoint.bin cut.svg cut.dxf beams.csv \
             deployed.obj deployed.dxf deployed.glb joints.csv; do
        [ -s "$TMP/$1/$f" ] || bad "$1: $f written"
    done
    # (not through run: the checks below read the optimize run's stderr)
    if "${PYTHON:-/usr/bin/python3}" tests/cli/deployed_check.py "$TMP/$1" >"$TMP/exports.log" 2>&1; then
        ok "$1: deployed-state exports agree"
    else bad "$1: deployed-state exports"; cat "$TMP/exports.log"; fi
    for f in objective initial_deviation initial_stress optimized_deviation optimized_stress; do
        check_file "$1: $f.png is a PNG" png_ok "$TMP/$1/$f.png"
    done
}
opt_ok full 4 ""
grep -q '^optimize: iteration 4: J' "$ERR" || bad "optimize: one progress line per iteration"
grep -q '^| max deviation' "$ERR" || bad "optimize: the report table on stderr"
run python3 - "$TMP/full/report.json" "$TMP/full/history.csv" <<'PY'
import csv, json, sys
r = json.load(open(sys.argv[1]))
assert r["format"] == "cshell.optimize-report/1"
for k in ("objective", "energy", "max_deviation", "rms_deviation", "max_von_mises"):
    assert r["initial"][k] > 0 and r["final"][k] > 0, k
assert r["final"]["objective"] < 0.9 * r["initial"]["objective"], (r["initial"]["objective"], r["final"]["objective"])
assert r["iterations"] == 4 and r["equilibrium_solves"] >= 2 and r["seconds"] > 0
rows = list(csv.DictReader(open(sys.argv[2])))
assert len(rows) == 5 and rows[-1]["iteration"] == "4"
assert abs(float(rows[-1]["objective"]) - r["final"]["objective"]) <= 1e-9 * r["final"]["objective"]
PY
[ "$rc" = 0 ] && ok "optimize: report.json and history.csv agree, J decreased by 10 %" || bad "optimize: report.json ($rc)"
check "optimize: the optimized design deploys" 0 "$TOOL" deploy "$TMP/full/optimized.json" -o "$TMP/full_deployed" --steps 3

opt_ok part 2 ""
check "optimize --resume" 0 "$TOOL" optimize "$DESIGN" --target "$TMP/dome.obj" -o "$TMP/part" --max-iterations 4 --resume
grep -q 'resuming after iteration 2' "$ERR" || bad "optimize --resume: says where it resumes"
run python3 - "$TMP/full/report.json" "$TMP/part/report.json" "$TMP/part/history.csv" <<'PY'
import csv, json, sys
a, b = (json.load(open(p))["final"]["objective"] for p in sys.argv[1:3])
assert a == b, (a, b)  # the same run, bitwise
assert len(list(csv.DictReader(open(sys.argv[3])))) == 5
PY
[ "$rc" = 0 ] && ok "optimize: the resumed run ends exactly where the uninterrupted one does" || bad "optimize: resume ($rc)"

# a 6-fold symmetric design towards a 6-fold symmetric target (another ring): one copy varies, the
# optimized design keeps its "symmetry" (checked again when it is read); without it, the key goes
"$TOOL" generate ring --copies 6 --r-inner 0.08 --r-outer 0.3 --twist 135 --power 1.3 --control-points 2 \
    --deploy-delta -15 --deploy-steps 6 -o "$TMP/ring135.json" 2>/dev/null || bad "optimize: generate the ring target"
check "optimize: symmetric design" 0 "$TOOL" optimize examples/designs/ring_copies.json --target "$TMP/ring135.json" -o "$TMP/sym" --max-iterations 6
grep -q '6-fold symmetry: 26 variables' "$ERR" && grep -q '"symmetry"' "$TMP/sym/optimized.json" ||
    bad "optimize: the symmetric run varies 26 variables and keeps the symmetry"
check "optimize --no-symmetry" 0 "$TOOL" optimize examples/designs/ring_copies.json --target "$TMP/ring135.json" -o "$TMP/nosym" --max-iterations 6 --no-symmetry
grep -q '"symmetry"' "$TMP/nosym/optimized.json" && bad "optimize --no-symmetry: the symmetry key is dropped"
check "optimize: the symmetric optimized design deploys" 0 "$TOOL" deploy "$TMP/sym/optimized.json" -o "$TMP/sym_deployed" --steps 3

# Ctrl-C: the run stops after the iteration in progress and writes the best design so far (exit 0)
run python3 - "$TOOL" "$DESIGN" "$TMP/dome.obj" "$TMP/intr" <<'PY'
import json, os, signal, subprocess, sys, time
tool, design, target, out = sys.argv[1:5]
p = subprocess.Popen([tool, "optimize", design, "--target", target, "-o", out, "--max-iterations", "1000"],
                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                     preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
# wait for the second progress line, then interrupt
lines = []
for line in p.stderr:
    lines.append(line)
    if line.startswith("optimize: iteration 2:"):
        p.send_signal(signal.SIGINT)
        break
rest = p.stderr.read()
rc = p.wait()
assert rc == 0, (rc, rest[-500:])
assert "interrupted" in rest, rest[-500:]
r = json.load(open(os.path.join(out, "report.json")))
assert r["status"] == "stopped" and 2 <= r["iterations"] < 1000, (r["status"], r["iterations"])
assert os.path.getsize(os.path.join(out, "optimized.json")) > 0
PY
[ "$rc" = 0 ] && ok "optimize: Ctrl-C stops after the iteration and writes the outputs" || bad "optimize: Ctrl-C ($rc)"

# a stress limit of half the yield stress (the start's largest stress is 1.35 times a yield stress of
# 200 MPa; measured after 2 iterations: 1.17 with the limit, 1.04 without it: the limit only binds
# later, docs/optimize.md#stress-limit)
python3 - "$DESIGN" "$TMP/yield.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d["materials"]["beam"]["yield_stress"] = 2e8
json.dump(d, open(sys.argv[2], "w"))
PY
check "optimize --max-stress" 0 "$TOOL" optimize "$TMP/yield.json" --target "$TMP/dome.obj" -o "$TMP/stress" --max-iterations 2 --max-stress 0.5
grep -q '^| max von Mises / yield stress | 1.3' "$ERR" && grep -q '^Stress limit: the p-norm (p = 8)' "$TMP/stress/report.md" ||
    bad "optimize --max-stress: the ratio in the table and the limit in report.md"
run python3 - "$TMP/stress/report.json" "$TMP/full/report.json" <<'PY'
import json, sys
r, free = (json.load(open(p)) for p in sys.argv[1:3])
assert r["max_stress_fraction"] == 0.5 and r["stress_exponent"] == 8 and r["yield_stress"] == 2e8
assert abs(r["initial"]["max_stress_ratio"] - r["initial"]["max_von_mises"] / 2e8) <= 1e-12, r["initial"]
assert r["final"]["max_stress_ratio"] < 0.95 * r["initial"]["max_stress_ratio"], r["final"]  # measured 0.87
assert free["max_stress_fraction"] is None and free["final"]["max_stress_ratio"] is None
PY
[ "$rc" = 0 ] && ok "optimize --max-stress: report.json has the limit and the stress ratios" || bad "optimize --max-stress: report.json ($rc)"

check "optimize --time-limit" 0 "$TOOL" optimize "$DESIGN" --target "$TMP/dome.obj" -o "$TMP/timed" --time-limit 0.001
grep -q '"status": "time_limit"' "$TMP/timed/report.json" || bad "optimize --time-limit: status time_limit in report.json"
no_temp_files "$TMP" "optimize outputs"
