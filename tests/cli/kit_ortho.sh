# Command-line tests of `cshell kit` on orthogonal gridshells (cshell.ortho/1 inputs): outputs and
# their fields for the two shipped grids, the two stages on them, a kit mixing structure families
# and input errors. Sourced by tests/cli/run.sh (uses its TOOL, TMP, run, check, check_error,
# check_file, json_ok, png_ok, ok, bad).

echo "cli: kit (orthogonal grids)"
EXO=examples/kit/ortho
check "kit of two orthogonal grids" 0 "$TOOL" kit "$EXO/dome_grid.json" "$EXO/saddle_grid.json" --linear-parts 4 \
    --end-parts 2 --angular-parts 3 -o "$TMP/kito"
grep -q "^kit: $EXO/dome_grid.json: orthogonal grid, 132 elements, 0 corners at the mid-parameter point; F 1.001 -> .* from the parts (energy term .*, fit .*), joints .* % of the diagonal from the surface (rms)\$" "$ERR" &&
    grep -q "^kit: 264 elements of 2 orthogonal grids onto 4 linear, 2 end and 3 angular parts: projection energy .* -> $TMP/kito\$" "$ERR" &&
    ok "kit (orthogonal): summary lines" || bad "kit (orthogonal): summary lines"
check_file "kit (orthogonal): kit.json is JSON" json_ok "$TMP/kito/kit.json"
for i in 1 2; do
    check_file "kit (orthogonal): design$i.png is a PNG" png_ok "$TMP/kito/design$i.png"
done
run python3 -c 'import json,sys
d = json.load(open(sys.argv[1]))
assert d["format"] == "cshell.kit/1" and len(d["linear_parts"]) == 4 and len(d["end_parts"]) == 2 and len(d["angular_parts_deg"]) == 3
n = {k: sum(1 for x in d["designs"] for e in x["elements"] if e["kind"] == k) for k in ("linear", "end", "angular")}
assert n == {"linear": 96, "end": 48, "angular": 120}, n
assert sum(p["count"] for p in d["linear_parts"]) == 96 and sum(p["count"] for p in d["angular_parts_deg"]) == 120
for x in d["designs"]:
    assert x["structure"] == "orthogonal" and abs(x["F_start"] - 1) < 0.05, x["F_start"]
    assert abs(x["F"] - x["energy_term"] - x["target_term"]) < 1e-9 * x["F"]
    assert abs(x["target_term"] - 1e4 * 0.5 * x["deviation"] ** 2) < 1e-9 * x["target_term"]
    assert 0 < x["deviation"] < 0.01 and x["energy"] > 0' "$TMP/kito/kit.json"
if [ "$rc" = 0 ]; then ok "kit (orthogonal): fields of kit.json"; else bad "kit (orthogonal): fields of kit.json"; fi
check "kit (orthogonal): replaces its output directory" 0 "$TOOL" kit "$EXO/dome_grid.json" "$EXO/saddle_grid.json" \
    --linear-parts 4 --end-parts 2 --angular-parts 3 -o "$TMP/kito"
# The two stages on the grids (thesis §5.7, as for C-shells): stage 1 alone, then stage 1 and stage 2
# from the same start, which must agree up to stage 2 and keep stage 1's assignment.
check "kit (orthogonal): stage 1" 0 "$TOOL" kit "$EXO/dome_grid.json" "$EXO/saddle_grid.json" --linear-parts 4 \
    --end-parts 2 --angular-parts 3 --stage1-iterations 4 --threads 2 -o "$TMP/kito_s1"
check "kit (orthogonal): two stages" 0 "$TOOL" kit "$EXO/dome_grid.json" "$EXO/saddle_grid.json" --linear-parts 4 \
    --end-parts 2 --angular-parts 3 --stage1-iterations 4 --stage2-iterations 3 --threads 2 -o "$TMP/kito_s2"
[ "$(grep -c '^kit: stage 1 iteration [0-9]*: J .* (F .*, P .*), step .*, [0-9]* evaluations, [0-9]* reassigned, .* s$' "$ERR")" = 5 ] &&
    [ "$(grep -c '^kit: stage 2 iteration [0-9]*: J ' "$ERR")" = 4 ] &&
    grep -q '^kit: stage 1: max_iterations after 4 iterations' "$ERR" && grep -q '^kit: stage 2: .* after 3 iterations' "$ERR" &&
    grep -q "^kit: $EXO/dome_grid.json: orthogonal grid, 132 elements, .* from the parts" "$ERR" &&
    ok "kit (orthogonal): one progress line per iteration of each stage" ||
    bad "kit (orthogonal): one progress line per iteration of each stage"
check_file "kit (orthogonal): report.json is JSON" json_ok "$TMP/kito_s2/report.json"
run python3 -c 'import json,sys,csv
a, b = (json.load(open(sys.argv[i] + "/report.json")) for i in (1, 2))
ka, kb = (json.load(open(sys.argv[i] + "/kit.json")) for i in (1, 2))
h = list(csv.DictReader(open(sys.argv[2] + "/history.csv")))
assert b["format"] == "cshell.kit-report/1" and b["weights"] == {"target": 10000, "projection": 1000}
assert b["stage1"]["iterations"] == 4 and b["stage2"]["iterations"] == 3 and a["stage2"] is None
J1 = [float(x["J"]) for x in h if x["stage"] == "1"]
J2 = [float(x["J"]) for x in h if x["stage"] == "2"]
assert len(J1) == 5 and len(J2) == 4 and J1[-1] < 0.8 * J1[0] and J2[-1] < 0.95 * J2[0], (J1, J2)
assert all(y <= x for x, y in zip(J1, J1[1:])) and all(y <= x for x, y in zip(J2, J2[1:]))
assert all(float(x["P"]) == 0 for x in h if x["stage"] == "2")
assert b["projection_energy"]["stage1"] < b["projection_energy"]["start"]
rel = lambda x, y: abs(x - y) <= 1e-9 * abs(y)
for da, db, xb in zip(a["designs"], b["designs"], kb["designs"]):
    assert db["structure"] == "orthogonal" and db["file"] == xb["file"]
    i, p, f = db["initial"], db["projected"], db["final"]
    assert abs(i["energy_term"] - 1) < 1e-12 and rel(i["F"], xb["F_start"]), i
    assert da["stage1"] == db["stage1"] and rel(da["final"]["F"], p["F"])
    assert rel(f["F"], xb["F"]) and rel(f["rms_deviation"], xb["deviation"])
    assert rel(f["F"], f["energy_term"] + f["target_term"]) and rel(f["target_term"], 1e4 * 0.5 * f["rms_deviation"] ** 2)
    assert f["rest_energy"] == f["energy"] and rel(f["energy"], f["energy_term"] * db["energy0"])
assert rel(sum(d["final"]["F"] for d in b["designs"]), J2[-1])
# stage 2 keeps the assignment and orientations of stage 1; only the parts move
assert [x["elements"] for x in ka["designs"]] == [x["elements"] for x in kb["designs"]]
assert ka["linear_parts"] != kb["linear_parts"]
print("    stage 1: J %.6g -> %.6g; stage 2: F %.6g -> %.6g" % (J1[0], J1[-1], J2[0], J2[-1]))' "$TMP/kito_s1" "$TMP/kito_s2"
if [ "$rc" = 0 ]; then sed 's/^/  /' "$OUT"; ok "kit (orthogonal): report.json, history.csv and kit.json of the stages"
else bad "kit (orthogonal): report.json, history.csv and kit.json of the stages"; fi
check_error "kit (orthogonal): no kit of C-shells and grids" 2 "one kit takes designs of one structure family" \
    "$TOOL" kit "$EXO/dome_grid.json" tests/data/kit/lattice_mobius20.json -o "$TMP/kito2"
check_error "kit (orthogonal): ... in either order" 2 "one kit takes designs of one structure family" \
    "$TOOL" kit tests/data/kit/lattice_mobius20.json "$EXO/dome_grid.json" -o "$TMP/kito2"
sed -e 's/"height": 0.02/"height": 0.0005/' -e "s|../../surfaces/dome.json|$(pwd)/examples/surfaces/dome.json|" \
    "$EXO/dome_grid.json" > "$TMP/lying.json"
check_error "kit (orthogonal): a lying lamella" 3 "lying.json: section: 'lamella' is stiffer about v than about u" \
    "$TOOL" kit "$TMP/lying.json" -o "$TMP/kito3"
sed -e 's|../../surfaces/dome.json|no_such_surface.json|' "$EXO/dome_grid.json" > "$TMP/no_surface.json"
check_error "kit (orthogonal): a missing surface" 4 "no_such_surface.json: cannot open" "$TOOL" kit "$TMP/no_surface.json" -o "$TMP/kito4"
