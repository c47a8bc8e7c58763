# Command-line tests of `cshell analyze` (the shipped example of examples/analysis/: the loaded
# equilibrium, its reports and pictures, the balance of the reactions, modes, the load ramp, the
# torque hold; refused inputs) and of the material library in a linkage file. Sourced by
# tests/cli/run.sh (uses its TOOL, TMP, run, check, check_error, check_file, json_ok, png_ok, ok, bad).

echo "cli: analyze"
EX=examples/analysis
check "analyze --help" 0 "$TOOL" analyze --help
grep -q -- '--ramp' "$OUT" && grep -q -- '--modes' "$OUT" || bad "analyze --help lists --ramp and --modes"
run "$TOOL" --help
grep -q '^  analyze' "$OUT" && ok "--help lists analyze" || bad "--help lists analyze"

check "analyze the example with modes and ramp" 0 "$TOOL" analyze "$EX/lattice_rbf_deployed.json" \
    --load "$EX/loads_self_weight_point.json" -o "$TMP/an" --modes 2 --ramp
for f in report.json loaded.json; do check_file "analyze: $f is JSON" json_ok "$TMP/an/$f"; done
for f in displacement.png utilization.png buckling.png mode_1.png mode_2.png; do
    check_file "analyze: $f is a PNG" png_ok "$TMP/an/$f"; done
[ "$(grep -c '^f ' "$TMP/an/mode_1.obj")" -gt 100 ] && ok "analyze: mode_1.obj has faces" || bad "analyze: mode_1.obj has faces"
grep -q '^analyze: equilibrium: stable' "$ERR" && ok "analyze: progress line" || bad "analyze: progress line"
# figures measured on the shipped example (docs/analysis.md): the reactions balance the applied
# load (self-weight 1.698 N and 5 N at the centre) to 1e-8, the displacement is 3.952 mm, the
# utilization 0.6385 (the deployed prestress dominates), the ramp stops at the stress limit
run python3 -c 'import json,sys
d = json.load(open(sys.argv[1]))
assert d["format"] == "cshell.analysis-report/1" and d["equilibrium"]["stable"]
b = d["balance"]; L = b["applied_load"][2]; R = b["reaction_sum"][2]
assert abs(L + 6.6982935) < 1e-6 and abs(R + L) < 1e-8 * abs(L), (L, R)
assert abs(d["displacement"]["max"] - 3.95245e-3) < 1e-7, d["displacement"]["max"]
assert abs(d["utilization"]["max"] - 0.6385) < 1e-3 and len(d["utilization"]["rods"]) == 14
assert len(d["supports"]) == 4 and d["supports"][3]["type"] == "sliding"
assert len(d["modes_hz"]) == 2 and 20 < d["modes_hz"][0] < 22, d["modes_hz"]
assert d["ramp"]["end"] == "stress" and 30 < d["ramp"]["critical_load_factor"] < 31.5, d["ramp"]' "$TMP/an/report.json"
if [ "$rc" = 0 ]; then ok "analyze: report figures"; else bad "analyze: report figures"; fi
grep -q '| max utilization | 0.6385 (rod 4) |' "$TMP/an/report.md" && ok "analyze: report.md" || bad "analyze: report.md"
# the sliding support's normal is +z, an axis: exact, joint 48 keeps its deployed height bit for bit
run python3 -c 'import json,sys
a = json.load(open(sys.argv[1]))["state"]["q"]; b = json.load(open(sys.argv[2]))["state"]["q"]
assert a[9 * 48 + 2] == b[9 * 48 + 2] and a[9 * 48] != b[9 * 48], (a[9 * 48:9 * 48 + 3], b[9 * 48:9 * 48 + 3])' \
    "$TMP/an/loaded.json" "$EX/lattice_rbf_deployed.json"
if [ "$rc" = 0 ]; then ok "analyze: the sliding joint stays on its plane"; else bad "analyze: the sliding joint stays on its plane"; fi
# the roller on a tilted plane (examples/analysis/loads_tilted_roller.json: its normal 30° from
# vertical): exact too, joint 48 slides on its plane to round-off, the support pushes along the
# normal only, and the reactions still balance the load
check "analyze: a roller on a tilted plane" 0 "$TOOL" analyze "$EX/lattice_rbf_deployed.json" \
    --load "$EX/loads_tilted_roller.json" -o "$TMP/ant" --modes 1
run python3 -c 'import json,math,sys
r = json.load(open(sys.argv[1])); a = json.load(open(sys.argv[2]))["state"]["q"]; b = json.load(open(sys.argv[3]))["state"]["q"]
n = [0.5, 0, math.sqrt(3) / 2]
u = [a[9 * 48 + c] - b[9 * 48 + c] for c in range(3)]
p = math.sqrt(sum(b[9 * 48 + c] ** 2 for c in range(3)))
assert abs(sum(n[c] * u[c] for c in range(3))) <= 1e-12 * p and math.sqrt(sum(x * x for x in u)) > 1e-5, u
f = r["supports"][3]["force"]; fn = sum(n[c] * f[c] for c in range(3))
cross = [f[1] * n[2] - f[2] * n[1], f[2] * n[0] - f[0] * n[2], f[0] * n[1] - f[1] * n[0]]
assert r["supports"][3]["type"] == "sliding" and fn > 0.1 and max(map(abs, cross)) <= 1e-12 * fn, (f, cross)
b = r["balance"]; L = b["applied_load"]; R = b["reaction_sum"]
assert max(abs(R[c] + L[c]) for c in range(3)) < 1e-8 * abs(L[2]), (L, R)
assert len(r["modes_hz"]) == 1 and r["equilibrium"]["stable"]' "$TMP/ant/report.json" "$TMP/ant/loaded.json" "$EX/lattice_rbf_deployed.json"
if [ "$rc" = 0 ]; then ok "analyze: the tilted roller stays on its plane, its reaction along the normal"; else bad "analyze: the tilted roller stays on its plane, its reaction along the normal"; fi
# a couple at a free rod vertex (segment 10, vertex 4: the middle of 8 edges between two joints)
# changes the state but not the force balance; next to a joint edge it is refused, naming the entry
python3 - "$EX/loads_self_weight_point.json" "$TMP/couple.json" "$TMP/couple_bad.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d["vertex_loads"] = [{"segment": 10, "vertex": 4, "couple": [0.2, -0.1, 0.05]}]
json.dump(d, open(sys.argv[2], "w"))
d["vertex_loads"][0]["vertex"] = 1
json.dump(d, open(sys.argv[3], "w"))
PY
check "analyze: a couple at a rod vertex" 0 "$TOOL" analyze "$EX/lattice_rbf_deployed.json" --load "$TMP/couple.json" -o "$TMP/anc"
run python3 -c 'import json,sys
a = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2]))
L = a["balance"]["applied_load"][2]; R = a["balance"]["reaction_sum"][2]
assert abs(L - b["balance"]["applied_load"][2]) < 1e-12 and abs(R + L) < 1e-8 * abs(L), (L, R)
assert abs(a["displacement"]["max"] - b["displacement"]["max"]) > 1e-5, (a["displacement"]["max"], b["displacement"]["max"])' \
    "$TMP/anc/report.json" "$TMP/an/report.json"
if [ "$rc" = 0 ]; then ok "analyze: the couple moves the shell, the forces still balance"; else bad "analyze: the couple moves the shell, the forces still balance"; fi
check_error "analyze: a couple next to a joint edge" 3 "couple_bad.json: vertex_loads[0].couple: the edge 0 of vertex 1 of segment 10 is on a joint edge" \
    "$TOOL" analyze "$EX/lattice_rbf_deployed.json" --load "$TMP/couple_bad.json" -o "$TMP/anc2"
# the loaded state reads back as a linkage file (its energy without the loads)
check "analyze: loaded.json deploys on" 0 "$TOOL" analyze "$TMP/an/loaded.json" --load "$EX/loads_self_weight_point.json" -o "$TMP/an2"

# the torque hold: the deployment held by its actuation torque is softer than the locked one
sed 's/"locked"/"torque"/' "$EX/loads_self_weight_point.json" >"$TMP/torque.json"
check "analyze: torque hold" 0 "$TOOL" analyze "$EX/lattice_rbf_deployed.json" --load "$TMP/torque.json" -o "$TMP/an3"
run python3 -c 'import json,sys
a = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2]))
assert b["equilibrium"]["hold_torque"] < 0 and a["equilibrium"]["hold_torque"] is None
assert b["displacement"]["max"] > a["displacement"]["max"], (a["displacement"]["max"], b["displacement"]["max"])' \
    "$TMP/an/report.json" "$TMP/an3/report.json"
if [ "$rc" = 0 ]; then ok "analyze: torque hold is softer"; else bad "analyze: torque hold is softer"; fi

# refused inputs: one error line naming the file and field
printf '{"format": "cshell.loads/1", "joint_loads": [{"joint": 49, "force": [0, 0, 1]}]}\n' >"$TMP/far.json"
check_error "analyze: joint out of range" 3 "far.json: joint_loads[0].joint: 49 is out of range (the linkage has 49 joints)" \
    "$TOOL" analyze "$EX/lattice_rbf_deployed.json" --load "$TMP/far.json" -o "$TMP/an4"
printf '{"format": "cshell.loads/1", "supports": [{"joint": 0, "type": "roller"}]}\n' >"$TMP/roller.json"
check_error "analyze: unknown support type" 3 "roller.json: supports[0].type: 'roller' is not one of" \
    "$TOOL" analyze "$EX/lattice_rbf_deployed.json" --load "$TMP/roller.json" -o "$TMP/an4"
check_error "analyze: no state" 3 "no saved state" "$TOOL" analyze examples/linkages/rhombic_grid.json \
    --load "$EX/loads_self_weight_point.json" -o "$TMP/an4"
check_error "analyze: missing --load" 2 "missing the load file" "$TOOL" analyze "$EX/lattice_rbf_deployed.json" -o "$TMP/an4"
check_error "analyze: bad --modes" 2 "modes" "$TOOL" analyze "$EX/lattice_rbf_deployed.json" --load "$TMP/far.json" --modes 0 -o "$TMP/an4"
check_error "analyze: missing load file" 4 "nothere.json" "$TOOL" analyze "$EX/lattice_rbf_deployed.json" --load "$TMP/nothere.json" -o "$TMP/an4"

# the material library: {"name": "PETG"} in a linkage file; deploy warns when the stress exceeds
# PETG's 50 MPa yield stress
python3 - "$TMP/petg.json" <<'PY'
import json, sys
d = json.load(open("examples/linkages/rhombic_grid.json"))
for k in d["materials"]:
    d["materials"][k] = {"name": "PETG"}
json.dump(d, open(sys.argv[1], "w"))
PY
run "$TOOL" deploy "$TMP/petg.json" --delta 20 --steps 4 -o "$TMP/petg"
if [ "$rc" = 0 ] && json_ok "$TMP/petg/deployed.json"; then ok "deploy: library material PETG"; else bad "deploy: library material PETG"; fi
python3 - "$TMP/petg_weak.json" <<'PY'
import json, sys
d = json.load(open("examples/linkages/curved_grid.json"))
for k in d["materials"]:
    d["materials"][k] = {"name": "PETG", "yield_stress": 1000}
json.dump(d, open(sys.argv[1], "w"))
PY
run "$TOOL" deploy "$TMP/petg_weak.json" --delta 10 --steps 2 -o "$TMP/petg_weak"
if [ "$rc" = 0 ] && grep -q "^cshell: warning: $TMP/petg_weak.json: rod 0: von Mises stress .* times the yield stress" "$ERR"; then
    ok "deploy: utilization warning (yield stress overridden to 1 kPa)"; else bad "deploy: utilization warning (yield stress overridden to 1 kPa)"; fi
python3 - "$TMP/bad_mat.json" <<'PY'
import json, sys
d = json.load(open("examples/linkages/rhombic_grid.json"))
for k in d["materials"]:
    d["materials"][k] = {"name": "kryptonite"}
json.dump(d, open(sys.argv[1], "w"))
PY
check_error "deploy: unknown library material" 3 "unknown library material 'kryptonite' (known: GFRP, POM-C, PETG" \
    "$TOOL" deploy "$TMP/bad_mat.json" --delta 20 -o "$TMP/bad_mat"

# the cross-section comparison (thesis Fig. 3.18; docs/analysis.md "Cross-sections compared"):
# the table's figures as measured, and the observations it supports: the L the most stressed and
# costly to deploy, the ellipse's (flatter) state the stiffest and least stressed
run sh "$EX/compare_sections.sh" "$TOOL" "$TMP/sections"
if [ "$rc" = 0 ] && [ "$(grep -c '^| \(rectangle\|ellipse\|L\) |' "$TMP/sections/sections.md")" = 3 ]; then
    ok "compare_sections.sh: table of three sections"; else bad "compare_sections.sh: table of three sections"; fi
run python3 - "$TMP/sections" <<'PY'
import json, sys
r = {n: (json.load(open(f"{sys.argv[1]}/{n}/self_weight/report.json")), json.load(open(f"{sys.argv[1]}/{n}/point/report.json")))
     for n in ("rectangle", "ellipse", "L")}
doc = {"rectangle": (0.9515e-3, 3.406e-3, 19.52), "ellipse": (0.2602e-3, 1.064e-3, 32.05), "L": (1.063e-3, 4.084e-3, 19.72)}
for n, (sw, pt) in r.items():
    assert sw["equilibrium"]["stable"] and pt["equilibrium"]["stable"], n
    got = (sw["displacement"]["max"], pt["displacement"]["max"], sw["modes_hz"][0])
    assert all(abs(g - d) < 1e-3 * d for g, d in zip(got, doc[n])), (n, got)
stress = {n: pt["stress"]["max_von_mises"] for n, (sw, pt) in r.items()}
assert stress["L"] > stress["rectangle"] > stress["ellipse"], stress
assert r["ellipse"][1]["displacement"]["max"] < r["rectangle"][1]["displacement"]["max"] < r["L"][1]["displacement"]["max"]
PY
if [ "$rc" = 0 ]; then ok "compare_sections.sh: figures and ordering"; else bad "compare_sections.sh: figures and ordering"; fi
