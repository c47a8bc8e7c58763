# Command-line tests of `cshell kit` on orthogonal gridshells (cshell.ortho/1 inputs): outputs and
# their fields for the two shipped grids, their cut pieces and assembly lists, the two stages on them, a kit mixing structure families
# and input errors. Sourced by tests/cli/run.sh (uses its TOOL, TMP, run, check, check_error,
# check_file, json_ok, png_ok, ok, bad).

echo "cli: kit (orthogonal grids)"
EXO=examples/kit/ortho
check "kit of two orthogonal grids" 0 "$TOOL" kit "$EXO/dome_grid.json" "$EXO/saddle_grid.json" --linear-parts 4 \
    --end-parts 2 --angular-parts 3 -o "$TMP/kito"
grep -q "^kit: $EXO/dome_grid.json: orthogonal grid, 132 elements, 0 corners at the mid-parameter point; F 1.001 -> .* from the parts (energy term .*, fit .*), joints .* % of the diagonal from the surface (rms)\$" "$ERR" &&
    grep -q "^kit: 264 elements of 2 orthogonal grids onto 4 linear, 2 end and 3 angular parts: projection energy .* -> $TMP/kito\$" "$ERR" &&
    ok "kit (orthogonal): summary lines" || bad "kit (orthogonal): summary lines"
grep -q "^kit: pieces to cut: 144 (96 linear, 48 end; one per use) on 1 sheet of .* mm (sheet 1: 3 mm thick), .* 120 corner connectors of 3 angular parts -> $TMP/kito/parts_sheet_1.svg" "$ERR" &&
    ok "kit (orthogonal): pieces summary line" || bad "kit (orthogonal): pieces summary line"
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
# The cut pieces (docs/kit.md "Cut pieces and assembly lists"): straight bars as wide as the lamellas
# are high, of the kit's part lengths with the hole at the joint, one per linear and end element.
run python3 tests/cli/cut_check.py kit "$TMP/kito" all
if [ "$rc" = 0 ]; then sed 's/^/  /' "$OUT"; ok "kit (orthogonal): cut pieces, parts.csv and assembly lists are kit.json's"
else cat "$OUT" "$ERR"; bad "kit (orthogonal): cut pieces, parts.csv and assembly lists are kit.json's"; fi
run python3 -c 'import csv,json,sys
d = json.load(open(sys.argv[1] + "/kit.json"))
rows = {r["part"]: r for r in csv.DictReader(open(sys.argv[1] + "/parts.csv"))}
h = [1e3 * json.load(open(x["file"]))["sections"]["lamella"]["height"] for x in d["designs"]]
assert h == [20, 20], h
n = 0
for kind, letter in (("linear", "L"), ("end", "E")):
    for i, p in enumerate(d[kind + "_parts"]):
        r, v = rows[letter + str(i + 1)], [1e3 * x for x in p["values"]]
        L, hole, w = float(r["cut_length_mm"]), float(r["hole_mm"]), float(r["width_mm"])
        want = (v[0] + v[1], v[0]) if kind == "linear" else (v[0] + w / 2, w / 2)
        assert w == 20 and abs(L - want[0]) <= 1e-12 * L and abs(hole - want[1]) <= 1e-12 * L, (r, v)
        n += int(r["pieces"])
els = [sum(1 for e in x["elements"] if e["kind"] != "angular") for x in d["designs"]]
rows = [sum(1 for _ in csv.DictReader(open("%s/assembly_design%d.csv" % (sys.argv[1], k + 1)))) for k in range(2)]
assert n == sum(els) == 144 and rows == els == [72, 72], (n, els, rows)' "$TMP/kito"
if [ "$rc" = 0 ]; then ok "kit (orthogonal): bars of the parts' lengths, 20 mm wide, one per element"
else cat "$ERR"; bad "kit (orthogonal): bars of the parts' lengths, 20 mm wide, one per element"; fi
check "kit (orthogonal): reused pieces on small sheets" 0 "$TOOL" kit "$EXO/dome_grid.json" "$EXO/saddle_grid.json" \
    --linear-parts 4 --end-parts 2 --angular-parts 3 --pieces reuse --sheet 400x300 -o "$TMP/kito_reuse"
check "kit (orthogonal): reused pieces are kit.json's" 0 python3 tests/cli/cut_check.py kit "$TMP/kito_reuse" reuse
check "kit (orthogonal): reused pieces apart" 0 python3 tests/cli/cut_check.py apart 5 "$TMP"/kito_reuse/parts_sheet_*.svg
# The sheet thickness (docs/formats.md "Kit pieces"): the lamellas' 3 mm in parts.csv, the SVG's desc
# and the DXF's NOTE text above the sheet; a grid of 4 mm lamellas beside it gives its pieces its own
# sheets, after the 3 mm ones (cut_check: one thickness per sheet, the thinnest first); cut_check
# refuses a sheet or parts.csv that states another thickness, and a sheet of pieces of two.
grep -q '<desc id="sheet_thickness">sheet thickness 3 mm</desc>' "$TMP/kito/parts_sheet_1.svg" &&
    grep -A1 -x '1' "$TMP/kito/parts_sheet_1.dxf" | grep -qx 'sheet thickness 3 mm' &&
    [ "$(cut -d, -f9 "$TMP/kito/parts.csv" | sort | uniq -c | tr -s ' ' | tr '\n' ';')" = " 3 ; 6 3; 1 thickness_mm;" ] &&
    ok "kit (orthogonal): the 3 mm lamellas' sheet in parts.csv, the SVG and the DXF" ||
    bad "kit (orthogonal): the 3 mm lamellas' sheet in parts.csv, the SVG and the DXF"
python3 -c 'import json,os,sys
d = json.load(open(sys.argv[1]))
d["surface"] = os.path.abspath(os.path.join(os.path.dirname(sys.argv[1]), d["surface"]))
d["sections"]["lamella"]["width"] = 0.004
json.dump(d, open(sys.argv[2], "w"))' "$EXO/saddle_grid.json" "$TMP/saddle4.json"
check "kit (orthogonal): grids of 3 and 4 mm lamellas" 0 "$TOOL" kit "$EXO/dome_grid.json" "$TMP/saddle4.json" \
    --linear-parts 4 --end-parts 2 --angular-parts 3 -o "$TMP/kito_thick"
grep -q "^kit: pieces to cut: 144 (96 linear, 48 end; one per use) on 2 sheets of .* x .* mm (sheet 1: 3 mm thick, sheet 2: 4 mm thick), .* % material use; " "$ERR" &&
    grep -q '>sheet thickness 3 mm<' "$TMP/kito_thick/parts_sheet_1.svg" &&
    grep -q '>sheet thickness 4 mm<' "$TMP/kito_thick/parts_sheet_2.svg" && [ ! -e "$TMP/kito_thick/parts_sheet_3.svg" ] &&
    ok "kit (orthogonal): a 3 mm strip and a 4 mm strip, in the summary line" ||
    bad "kit (orthogonal): a 3 mm strip and a 4 mm strip, in the summary line"
run python3 tests/cli/cut_check.py kit "$TMP/kito_thick" all
if [ "$rc" = 0 ]; then ok "kit (orthogonal): 3 and 4 mm pieces are their designs', on sheets of one thickness ($(cat "$OUT"))"
else cat "$OUT" "$ERR"; bad "kit (orthogonal): 3 and 4 mm pieces are their designs', on sheets of one thickness"; fi
# a 4 mm piece moved onto the 3 mm sheet (its SVG group and names; a CUT outline and a hole of the DXF)
cp -r "$TMP/kito_thick" "$TMP/kito_mixed"
python3 -c 'import re, sys
d = sys.argv[1] + "/parts_sheet_%d."
svg = [open(d % k + "svg").read() for k in (1, 2)]
g = re.findall(r"<g id=\"beam_([^\"]*)\">.*?</g>\n", svg[1], re.S)[-1]
moved = [re.search(r"<g id=\"beam_%s\">.*?</g>\n" % g, svg[1], re.S).group(0)]
moved += re.findall(r"<path id=\"label_%s(?:_joint_[^\"]*)?\" d=\"[^\"]*\"/>\n" % g, svg[1])
for m in moved:
    svg[1] = svg[1].replace(m, "")
layer = lambda name: re.search(r"<g id=\"%s\"[^>]*>\n" % name, svg[0]).end()
svg[0] = svg[0][:layer("cut")] + moved[0] + svg[0][layer("cut"):]
svg[0] = svg[0][:layer("engrave")] + "".join(moved[1:]) + svg[0][layer("engrave"):]
dxf = [open(d % k + "dxf").read() for k in (1, 2)]
ent = [re.search(r"0\nPOLYLINE\n8\nCUT\n.*?0\nSEQEND\n8\nCUT\n", dxf[1], re.S).group(0),
       re.search(r"0\nCIRCLE\n8\nCUT\n(?:[^\n]*\n){8}", dxf[1]).group(0)]
for e in ent:
    dxf[1] = dxf[1].replace(e, "", 1)
end = dxf[0].rindex("0\nENDSEC\n")
dxf[0] = dxf[0][:end] + "".join(ent) + dxf[0][end:]
for k in (0, 1):
    open(d % (k + 1) + "svg", "w").write(svg[k])
    open(d % (k + 1) + "dxf", "w").write(dxf[k])' "$TMP/kito_mixed"
run python3 tests/cli/cut_check.py kit "$TMP/kito_mixed" all
[ "$rc" = 1 ] && grep -q "parts_sheet_1: pieces of sheet thicknesses \[3.0, 4.0\] mm, want one" "$OUT" &&
    ok "cut_check: a sheet of 3 and 4 mm pieces fails" || bad "cut_check: a sheet of 3 and 4 mm pieces fails"
cp -r "$TMP/kito" "$TMP/kito_t2"
sed -i 's/sheet thickness 3 mm</sheet thickness 2 mm</' "$TMP/kito_t2/parts_sheet_1.svg"
run python3 tests/cli/cut_check.py kit "$TMP/kito_t2" all
[ "$rc" = 1 ] && grep -q "dxf: notes" "$OUT" && ok "cut_check: a sheet stating another thickness fails" ||
    bad "cut_check: a sheet stating another thickness fails"
cp "$TMP/kito/parts_sheet_1.svg" "$TMP/kito_t2/"
sed -i '2s/,20,3,/,20,4,/' "$TMP/kito_t2/parts.csv"
run python3 tests/cli/cut_check.py kit "$TMP/kito_t2" all
[ "$rc" = 1 ] && grep -q "L1: sheet thickness 4 mm" "$OUT" && ok "cut_check: parts.csv stating another thickness fails" ||
    bad "cut_check: parts.csv stating another thickness fails"
check_error "kit (orthogonal): a hole wider than the lamellas are high" 3 \
    "--hole-diameter: $EXO/dome_grid.json: the 30 mm hole does not fit" \
    "$TOOL" kit "$EXO/dome_grid.json" --hole-diameter 30 -o "$TMP/kito5"
check_error "kit (orthogonal): a bad --pieces" 2 "'--pieces': 'some' is neither all nor reuse" \
    "$TOOL" kit "$EXO/dome_grid.json" --pieces some -o "$TMP/kito5"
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
assert b["format"] == "cshell.kit-report/1" and b["weights"] == {"target": 10000, "projection": 1000,
    "projection_rounds": 1, "projection_growth": 10}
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
# --sweep on the grids (docs/kit.md "Sweeping the number of parts"): two counts, each a whole kit of
# the grids in partsM/, one row per count from its kit.json and report.json; the deviation columns
# are the grids' rms joint distances to their surfaces over the diagonal.
check "kit (orthogonal): --sweep of two counts" 0 "$TOOL" kit "$EXO/dome_grid.json" "$EXO/saddle_grid.json" --sweep 4,2 \
    --end-parts 2 --angular-parts 3 --stage1-iterations 2 --stage2-iterations 1 --threads 2 -o "$TMP/kitosweep"
grep -q "^kit: sweep: 2 linear parts -> $TMP/kitosweep/parts2\$" "$ERR" &&
    grep -q "^kit: sweep of 2 counts of linear parts (2, 4) -> $TMP/kitosweep/sweep.csv, sweep.png\$" "$ERR" &&
    ok "kit (orthogonal) --sweep: a line per count and the summary" || bad "kit (orthogonal) --sweep: a line per count and the summary"
check_file "kit (orthogonal) --sweep: sweep.png is a PNG" png_ok "$TMP/kitosweep/sweep.png"
run python3 -c 'import csv, json, sys
out = sys.argv[1]
rows = list(csv.DictReader(open(out + "/sweep.csv")))
assert [r["linear_parts"] for r in rows] == ["2", "4"], rows
for r in rows:
    k = json.load(open("%s/parts%s/kit.json" % (out, r["linear_parts"])))
    rep = json.load(open("%s/parts%s/report.json" % (out, r["linear_parts"])))
    dev = [d["deviation"] for d in k["designs"]]
    assert [d["structure"] for d in k["designs"]] == ["orthogonal"] * 2
    assert dev == [d["final"]["rms_deviation"] for d in rep["designs"]], dev
    assert int(r["angular_parts"]) == len(k["angular_parts_deg"]) == 3 and int(r["end_parts"]) == len(k["end_parts"]) == 2
    assert int(r["linear_parts"]) == len(k["linear_parts"]) and int(r["pieces"]) == k["reuse"]["pieces"]
    assert float(r["mean_jaccard"]) == k["reuse"]["mean_jaccard"]
    assert float(r["max_deviation"]) == max(dev) and float(r["mean_deviation"]) == sum(dev) / len(dev)
    assert float(r["F_start"]) == sum(d["initial"]["F"] for d in rep["designs"]) == sum(d["F_start"] for d in k["designs"])
    assert float(r["F_kit"]) == sum(d["final"]["F"] for d in rep["designs"]) == sum(d["F"] for d in k["designs"])
    assert int(r["stage1_iterations"]) == rep["stage1"]["iterations"] == 2
    assert int(r["stage2_iterations"]) == rep["stage2"]["iterations"] <= 1
    assert float(r["seconds"]) > 0 and r["status"] == "ok"
print("    %s" % "; ".join("%s parts: sum F %.4g -> %.4g, max deviation %.3g %%, Jaccard %.3g" % (r["linear_parts"],
      float(r["F_start"]), float(r["F_kit"]), 100 * float(r["max_deviation"]), float(r["mean_jaccard"])) for r in rows))' "$TMP/kitosweep"
if [ "$rc" = 0 ]; then ok "kit (orthogonal) --sweep: sweep.csv rows are the counts' kit.json and report.json"; cat "$OUT"
else cat "$ERR"; bad "kit (orthogonal) --sweep: sweep.csv rows are the counts' kit.json and report.json"; fi
check_error "kit (orthogonal) --sweep: more parts than linear elements" 2 "--sweep: 97 linear parts for the designs' 96 linear elements" \
    "$TOOL" kit "$EXO/dome_grid.json" "$EXO/saddle_grid.json" --sweep 2,97 -o "$TMP/kitosweep2"
# --project (thesis 5.8) on grids: the saddle grid built from a kit of the dome grid, stage 1 with the
# kit's parts fixed, then snapped onto them; the kit's numbers unchanged to the digit.
check "kit (orthogonal): a kit of the dome grid" 0 "$TOOL" kit "$EXO/dome_grid.json" --linear-parts 4 --end-parts 2 \
    --angular-parts 3 -o "$TMP/kito_dome"
check "kit (orthogonal): --project onto it" 0 "$TOOL" kit --project "$EXO/saddle_grid.json" --kit "$TMP/kito_dome/kit.json" \
    --stage1-iterations 3 -o "$TMP/kito_proj"
[ "$(grep -c '^kit: stage 1 iteration [0-9]*: J ' "$ERR")" = 4 ] &&
    grep -q "^kit: $EXO/saddle_grid.json: orthogonal grid, 132 elements, .* from the parts" "$ERR" &&
    grep -q "^kit: 132 elements of 1 orthogonal grid onto 4 linear, 2 end and 3 angular parts: .* -> $TMP/kito_proj\$" "$ERR" &&
    ok "kit (orthogonal) --project: progress and summary lines" || bad "kit (orthogonal) --project: progress and summary lines"
check "kit (orthogonal) --project: the grid's pieces are the kit's parts" 0 python3 tests/cli/cut_check.py kit "$TMP/kito_proj" all
run python3 -c 'import json,sys,csv
kit, out, rep = (json.load(open(p)) for p in sys.argv[1:4])
for key in ("linear_parts", "end_parts", "angular_parts_deg"):
    assert [p["values"] for p in kit[key]] == [p["values"] for p in out[key]], key  # the same numbers, to the digit
assert out["length_scale"] == kit["length_scale"] and len(out["designs"]) == 1
x = out["designs"][0]
assert x["structure"] == "orthogonal" and x["elements"] != kit["designs"][0]["elements"]
els = x["elements"]
for key, kind in (("linear_parts", "linear"), ("end_parts", "end"), ("angular_parts_deg", "angular")):
    assert [p["count"] for p in out[key]] == [sum(1 for e in els if e["kind"] == kind and e["part"] == i) for i in range(len(out[key]))]
assert rep["format"] == "cshell.kit-report/1" and rep["kit"] == sys.argv[1] and rep["stage2"] is None
assert rep["stage1"]["iterations"] == 3 and rep["projection_energy"]["stage1"] < rep["projection_energy"]["start"]
d = rep["designs"][0]
assert d["structure"] == "orthogonal" and d["final"] == d["projected"], d
assert d["final"]["F"] == x["F"] and d["final"]["rms_deviation"] == x["deviation"]
assert d["initial"]["rms_deviation"] < d["final"]["rms_deviation"] < 0.05, d
assert len(list(csv.DictReader(open(sys.argv[4])))) == 4
print("    F %.4g -> %.4g, rms distance to the surface %.3g %% -> %.3g %%" % (d["initial"]["F"], d["final"]["F"],
      100 * d["initial"]["rms_deviation"], 100 * d["final"]["rms_deviation"]))' "$TMP/kito_dome/kit.json" \
    "$TMP/kito_proj/kit.json" "$TMP/kito_proj/report.json" "$TMP/kito_proj/history.csv"
if [ "$rc" = 0 ]; then ok "kit (orthogonal) --project: the kit's parts unchanged, the report"; cat "$OUT"
else cat "$ERR"; bad "kit (orthogonal) --project: the kit's parts unchanged, the report"; fi
# projected again onto the grid kit it wrote (read back with its grids' fields): the same parts
check "kit (orthogonal) --project onto its own kit.json (weight 0, no iterations)" 0 "$TOOL" kit --project \
    "$EXO/saddle_grid.json" --kit "$TMP/kito_proj/kit.json" --stage1-iterations 0 --projection-weight 0 -o "$TMP/kito_proj0"
run python3 -c 'import json,sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
assert all(a[k] == b[k] for k in ("length_scale", "linear_parts", "end_parts", "angular_parts_deg")), "parts"
assert a["designs"][0]["elements"] == b["designs"][0]["elements"]' "$TMP/kito_proj/kit.json" "$TMP/kito_proj0/kit.json"
if [ "$rc" = 0 ]; then ok "kit (orthogonal) --project: its own kit.json gives the same kit and parts"
else cat "$ERR"; bad "kit (orthogonal) --project: its own kit.json gives the same kit and parts"; fi
check_error "kit (orthogonal): --project of a grid onto a C-shell kit" 2 \
    "saddle_grid.json --kit fuzz/corpus/kit/small.json: an orthogonal grid (cshell.ortho/1) onto a kit of C-shell designs" \
    "$TOOL" kit --project "$EXO/saddle_grid.json" --kit "fuzz/corpus/kit/small.json" -o "$TMP/kito2"
check_error "kit (orthogonal): --project of a C-shell design onto a grid kit" 2 \
    "lattice_mobius35.json --kit $TMP/kito_dome/kit.json: a C-shell design onto a kit of orthogonal grids" \
    "$TOOL" kit --project tests/data/kit/lattice_mobius35.json --kit "$TMP/kito_dome/kit.json" -o "$TMP/kito2"
check_error "kit (orthogonal) --project with stage 2" 2 "stage2-iterations" "$TOOL" kit --project "$EXO/saddle_grid.json" \
    --kit "$TMP/kito_dome/kit.json" --stage2-iterations 3 -o "$TMP/kito2"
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
