#!/bin/sh
# The same design with three cross-sections of equal area (thesis §3.8, Fig. 3.18: rectangular,
# ellipsoidal and L-shaped beams; docs/analysis.md "Cross-sections compared"):
# examples/designs/lattice_rbf.json (GFRP-like, 10 x 1.5 mm rectangle, 15 mm²) with its section
# replaced by an ellipse of the same aspect ratio and an L, both of 15 mm², each deployed by
# `cshell deploy` to the design's 75° and analysed by `cshell analyze` on the supports of
# loads_self_weight_point.json under its self-weight alone and under the 5 N point load alone
# (the 3 lowest modes with the self-weight). The material and mass per length are the same, so
# the frequencies and displacements compare the sections' stiffness directly.
# Writes OUTDIR/<section>/{deploy,self_weight,point}/ and the table OUTDIR/sections.md (also on
# stdout).
# Usage: sh examples/analysis/compare_sections.sh [path/to/cshell] [OUTDIR]
set -eu
TOOL=${1:-build/cshell}
OUT=${2:-out/sections}
DIR=$(dirname "$0")
mkdir -p "$OUT"
# name, then the section object: the ellipse 2a x 2b with π a b = 15 mm² and b/a = 0.15 (the
# rectangle's), the L 10 x 3 mm with legs of t = (13 − √109)/2 mm, t (10 + 3 − t) = 15 mm²
for spec in 'rectangle {"type": "rectangle", "width": 0.01, "height": 0.0015}' \
            'ellipse {"type": "ellipse", "width": 0.011283791670955, "height": 0.0016925687506432}' \
            'L {"type": "L", "width": 0.01, "height": 0.003, "thickness": 0.0012798467455447}'; do
    name=${spec%% *}
    section=${spec#* }
    mkdir -p "$OUT/$name"
    python3 - "$DIR/../designs/lattice_rbf.json" "$OUT/$name/design.json" "$section" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d["sections"] = {"beam": json.loads(sys.argv[3])}
json.dump(d, open(sys.argv[2], "w"), indent=1)
PY
    "$TOOL" deploy "$OUT/$name/design.json" -o "$OUT/$name/deploy" 2>"$OUT/$name/deploy.log"
    # the library's GFRP limit stress (400 MPa) as the yield stress, as make_example.sh does
    python3 - "$OUT/$name/deploy/deployed.json" "$OUT/$name/deployed.json" <<'PY'
import sys
s = open(sys.argv[1]).read()
t = s.replace('"density": 1900\n', '"density": 1900,\n   "yield_stress": 400000000\n', 1)
assert t != s
open(sys.argv[2], "w").write(t)
PY
    python3 - "$DIR/loads_self_weight_point.json" "$OUT/$name" <<'PY'
import json, sys
base = json.load(open(sys.argv[1]))
for kind, drop in (("self_weight", "joint_loads"), ("point", "self_weight")):
    d = dict(base, name=kind)
    del d[drop]
    json.dump(d, open(f"{sys.argv[2]}/loads_{kind}.json", "w"), indent=1)
PY
    "$TOOL" analyze "$OUT/$name/deployed.json" --load "$OUT/$name/loads_self_weight.json" \
        -o "$OUT/$name/self_weight" --modes 3 2>"$OUT/$name/self_weight.log"
    "$TOOL" analyze "$OUT/$name/deployed.json" --load "$OUT/$name/loads_point.json" \
        -o "$OUT/$name/point" 2>"$OUT/$name/point.log"
done
python3 - "$OUT" <<'PY'
import csv, json, sys
out = sys.argv[1]
rows = []
for name in ("rectangle", "ellipse", "L"):
    last = list(csv.DictReader(open(f"{out}/{name}/deploy/deployment.csv")))[-1]
    joints = list(csv.DictReader(open(f"{out}/{name}/deploy/joints.csv")))
    z = [float(j["z"]) for j in joints]
    sw = json.load(open(f"{out}/{name}/self_weight/report.json"))
    pt = json.load(open(f"{out}/{name}/point/report.json"))
    # the rise: the joints' height range; its sign: the corners (joint 0) above the centre (24) or below
    rows.append([name, "%.4g" % ((max(z) - min(z)) * 1e3), "%.4g" % ((z[0] - z[24]) * 1e3),
                 "%.4g" % float(last["energy"]), "%.4g" % float(last["torque"]),
                 "%.4g" % (float(last["max_von_mises"]) / 1e6),
                 "%.4g" % (sw["displacement"]["max"] * 1e3), "%.4g" % (pt["displacement"]["max"] * 1e3),
                 "%.4g" % (pt["stress"]["max_von_mises"] / 1e6), "%.4g" % pt["utilization"]["max"],
                 ", ".join("%.4g" % f for f in sw["modes_hz"])])
head = ["section", "rise (mm)", "corner above centre (mm)", "deployment energy (J)", "torque (N m)", "max von Mises deployed (MPa)",
        "self-weight max displacement (mm)", "5 N point load max displacement (mm)",
        "max von Mises under the point load (MPa)", "max utilization (point load)", "lowest modes (Hz)"]
lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + ["| " + " | ".join(r) + " |" for r in rows]
text = "\n".join(lines) + "\n"
open(f"{out}/sections.md", "w").write(text)
sys.stdout.write(text)
PY
