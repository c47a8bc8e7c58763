# Command-line tests of `cshell kit` (rationalized designs sharing a kit of parts): help, outputs
# and their fields for two shipped designs, usage and input errors. Sourced by tests/cli/run.sh
# (uses its TOOL, TMP, run, check, check_error, check_file, json_ok, ok, bad).

echo "cli: kit"
check "kit --help" 0 "$TOOL" kit --help
grep -q -- '--linear-parts' "$OUT" && grep -q -- '--angular-parts' "$OUT" && grep -q -- '--pieces all|reuse' "$OUT" ||
    bad "kit --help lists the options"
run "$TOOL" --help
grep -q '^  kit' "$OUT" && ok "--help lists kit" || bad "--help lists kit"

EXD=examples/designs
KD0=tests/data/kit
for h in 0.1 0.15; do
    check "kit: a small lattice (mobius height $h)" 0 "$TOOL" generate lattice --nx 4 --ny 4 --dx 0.08 --dy 0.08 \
        --deploy-angle 60 --deploy-steps 4 --edit "mobius:height=$h" -o "$TMP/kit_lattice_$h.json"
done
check "kit of two designs" 0 "$TOOL" kit "$TMP/kit_lattice_0.1.json" "$TMP/kit_lattice_0.15.json" --linear-parts 6 \
    --angular-parts 4 --end-parts 2 -o "$TMP/kit"
grep -q "^kit: $TMP/kit_lattice_0.1.json: 56 elements, .* deployed joints .* % of the diagonal from the curved design\$" "$ERR" &&
    grep -q "^kit: .* elements of 2 designs onto 6 linear, 2 end and 4 angular parts: projection energy .* -> $TMP/kit\$" "$ERR" &&
    ok "kit: summary lines" || bad "kit: summary lines"
grep -q "^kit: pieces to cut: 64 (32 linear, 32 end; one per use) on 1 sheet of .* mm (sheet 1: 1.5 mm thick), .* % material use; 48 corner connectors of 4 angular parts -> $TMP/kit/parts_sheet_1.svg" "$ERR" &&
    ok "kit: pieces summary line" || bad "kit: pieces summary line"
check_file "kit: kit.json is JSON" json_ok "$TMP/kit/kit.json"
for i in 1 2; do
    check_file "kit: design$i.png is a PNG" png_ok "$TMP/kit/design$i.png"
done
run python3 -c 'import json,sys
d = json.load(open(sys.argv[1]))
assert d["format"] == "cshell.kit/1" and len(d["linear_parts"]) == 6 and len(d["angular_parts_deg"]) == 4
assert len(d["designs"]) == 2
n = {k: sum(1 for x in d["designs"] for e in x["elements"] if e["kind"] == k) for k in ("linear", "end", "angular")}
assert sum(p["count"] for p in d["linear_parts"]) == n["linear"] and sum(p["count"] for p in d["angular_parts_deg"]) == n["angular"]
assert all(p["values"][0] <= p["values"][1] for p in d["linear_parts"] if p["count"] > 0)
assert all(0 <= p["values"][0] <= 180 for p in d["angular_parts_deg"])
assert all(0 <= x["deviation"] < 0.2 and x["rest_energy"] >= 0 for x in d["designs"])' "$TMP/kit/kit.json"
if [ "$rc" = 0 ]; then ok "kit: fields of kit.json"; else bad "kit: fields of kit.json"; fi
# the cut pieces (docs/kit.md "Cut pieces and assembly lists"): one bar per use, each its part's
# length and hole, the sheets as SVG and DXF, parts.csv and one assembly list per design whose rows are
# kit.json's elements on the design's joints (tests/cli/cut_check.py kit)
run python3 tests/cli/cut_check.py kit "$TMP/kit" all
if [ "$rc" = 0 ]; then ok "kit: cut pieces, parts.csv and assembly lists ($(cat "$OUT"))"; else bad "kit: cut pieces, parts.csv and assembly lists"; fi
check "kit: cut pieces nested apart" 0 python3 tests/cli/cut_check.py apart 5 "$TMP/kit/parts_sheet_1.svg"
check "kit: parts_sheet_1.svg has no live text" 0 python3 tests/cli/cut_check.py notext "$TMP/kit/parts_sheet_1.svg"
# pieces reused from design to design, boxes on 300 x 200 mm sheets, 4 mm holes
check "kit: pieces reused on sheets" 0 "$TOOL" kit "$TMP/kit_lattice_0.1.json" "$TMP/kit_lattice_0.15.json" --linear-parts 6 \
    --angular-parts 4 --end-parts 2 --pieces reuse --packing boxes --sheet 300x200 --gap 3 --hole-diameter 4 -o "$TMP/kitreuse"
run python3 tests/cli/cut_check.py kit "$TMP/kitreuse" reuse
if [ "$rc" = 0 ]; then ok "kit --pieces reuse: pieces and lists ($(cat "$OUT"))"; else bad "kit --pieces reuse: pieces and lists"; fi
run python3 -c 'import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
cut = [r for r in rows if r["kind"] != "angular"]
assert sum(int(r["pieces"]) for r in cut) < sum(int(r["uses"]) for r in cut)
assert all(int(r["pieces"]) == max(int(r["design_1"]), int(r["design_2"])) for r in rows)' "$TMP/kitreuse/parts.csv"
if [ "$rc" = 0 ]; then ok "kit --pieces reuse: the most uses of one design"; else bad "kit --pieces reuse: the most uses of one design"; fi
run grep -q 'r="2.0000"/>' "$TMP/kitreuse/parts_sheet_1.svg"
[ "$rc" = 0 ] && ok "kit: --hole-diameter 4 cuts 4 mm holes" || bad "kit: --hole-diameter 4 cuts 4 mm holes"
check "kit: cut pieces apart by the gap" 0 python3 tests/cli/cut_check.py apart 3 "$TMP"/kitreuse/parts_sheet_*.svg
# designs of two section heights (1.5 and 3 mm, the sheet thickness): one stock plate per sheet, the
# 1.5 mm sheets first (docs/formats.md "Kit pieces"), several of each, for both packings
check "kit: a lattice of 3 mm thick beams" 0 "$TOOL" generate lattice --nx 4 --ny 4 --dx 0.08 --dy 0.08 \
    --deploy-angle 60 --deploy-steps 4 --edit "mobius:height=0.15" --thickness 3 -o "$TMP/kit_lattice_3mm.json"
for packing in shapes boxes; do
    check "kit: 1.5 and 3 mm beams, $packing on 200 x 120 mm sheets" 0 "$TOOL" kit "$TMP/kit_lattice_0.1.json" \
        "$TMP/kit_lattice_3mm.json" --linear-parts 6 --angular-parts 4 --end-parts 2 --sheet 200x120 --packing $packing \
        -o "$TMP/kit_thick_$packing"
    grep -q "^kit: pieces to cut: 64 (32 linear, 32 end; one per use) on [0-9]* sheets of 200.0 x 120.0 mm (sheets 1-[0-9]*: 1.5 mm thick, sheets [0-9]*-[0-9]*: 3 mm thick), " "$ERR" &&
        ok "kit: 1.5 and 3 mm beams, $packing: the sheets of each thickness in the summary line" ||
        bad "kit: 1.5 and 3 mm beams, $packing: the sheets of each thickness in the summary line"
    run python3 tests/cli/cut_check.py kit "$TMP/kit_thick_$packing" all
    if [ "$rc" = 0 ]; then ok "kit: 1.5 and 3 mm beams, $packing: one thickness per sheet ($(cat "$OUT"))"
    else cat "$OUT" "$ERR"; bad "kit: 1.5 and 3 mm beams, $packing: one thickness per sheet"; fi
    check "kit: 1.5 and 3 mm beams, $packing: pieces apart by the gap" 0 python3 tests/cli/cut_check.py apart 5 \
        "$TMP/kit_thick_$packing"/parts_sheet_*.svg
done
check_error "kit: a hole wider than the beams" 3 "--hole-diameter: tests/data/kit/lattice_mobius20.json: the 12 mm hole" \
    "$TOOL" kit "$KD0/lattice_mobius20.json" --hole-diameter 12 -o "$TMP/kit2"
check_error "kit: unknown --pieces" 2 "neither all nor reuse" "$TOOL" kit "$KD0/lattice_mobius20.json" --pieces some -o "$TMP/kit2"
check_error "kit: bad --sheet" 2 "WIDTHxHEIGHT" "$TOOL" kit "$KD0/lattice_mobius20.json" --sheet 300 -o "$TMP/kit2"
check "kit: a sheet too small for the pieces" 3 "$TOOL" kit "$TMP/kit_lattice_0.1.json" --sheet 60x60 -o "$TMP/kit2"
[ "$(grep -c '^cshell: ' "$ERR")" = 1 ] && grep -q "^cshell: layout: beam L[0-9]*-1 .* fits the 60 x 60 mm sheet in no orientation" "$ERR" &&
    [ ! -e "$TMP/kit2" ] && ok "kit: the piece that fits no sheet named, nothing written" || bad "kit: the piece that fits no sheet named"

# part reuse (thesis Fig. 5.15): pieces, pairwise and subset Jaccard indices of the designs' sets of
# linear and end parts, recomputed here from the elements; three designs for the subsets
check "kit of three designs" 0 "$TOOL" kit "$TMP/kit_lattice_0.1.json" "$TMP/kit_lattice_0.15.json" tests/data/kit/lattice_mobius20.json \
    --linear-parts 6 --angular-parts 4 --end-parts 2 -o "$TMP/kit3"
run python3 -c 'import itertools, json, sys
for path in sys.argv[1:]:
    d = json.load(open(path))
    r, ds = d["reuse"], d["designs"]
    sets = [{(e["kind"], e["part"]) for e in x["elements"] if e["kind"] != "angular"} for x in ds]
    jac = lambda group: len(set.intersection(*group)) / len(set.union(*group))
    n = len(ds)
    assert r["pieces"] == sum(len(x["elements"]) for x in ds)
    assert all(abs(r["pairwise_jaccard"][i][j] - jac([sets[i], sets[j]])) < 1e-15 for i in range(n) for j in range(n))
    pairs = [jac(list(p)) for p in itertools.combinations(sets, 2)]
    assert abs(r["mean_jaccard"] - sum(pairs) / len(pairs)) < 1e-15
    for s in r["subset_jaccard"]:
        m = [jac(list(g)) for g in itertools.combinations(sets, s["designs"])]
        assert abs(s["mean"] - sum(m) / len(m)) < 1e-15, (s, m)
    assert [s["designs"] for s in r["subset_jaccard"]] == list(range(2, n + 1))
    print("    %s: %d pieces, mean pairwise Jaccard %.3f, subsets %s" % (path.split("/")[-2], r["pieces"], r["mean_jaccard"],
          ["%.3f" % s["mean"] for s in r["subset_jaccard"]]))' "$TMP/kit/kit.json" "$TMP/kit3/kit.json"
if [ "$rc" = 0 ]; then ok "kit: reuse in kit.json (pieces, pairwise and subset Jaccard)"; else bad "kit: reuse in kit.json"; fi

# The two stages on two related designs (tests/data/kit: `cshell generate lattice` 4 x 4 with Moebius edits).
KD=tests/data/kit
check "kit: two stages" 0 "$TOOL" kit "$KD/lattice_mobius20.json" "$KD/lattice_mobius35.json" --linear-parts 12 \
    --angular-parts 6 --end-parts 2 --stage1-iterations 6 --stage2-iterations 3 --projection-rounds 4 --threads 2 \
    -o "$TMP/kitopt"
# (stage 1 in 4 rounds of w_c: 1, 1, 2 and 2 iterations, each round's start a line of its own)
[ "$(grep -c '^kit: stage 1 iteration [0-9]*: J .* (F .*, P .*), step .*, [0-9]* evaluations, [0-9]* reassigned, .* s$' "$ERR")" = 10 ] &&
    [ "$(grep '^kit: stage 1: projection weight ' "$ERR" | tr '\n' ' ')" = "kit: stage 1: projection weight 10000 kit: stage 1: projection weight 100000 kit: stage 1: projection weight 1e+06 " ] &&
    [ "$(grep -c '^kit: stage 2 iteration [0-9]*: J ' "$ERR")" = 4 ] &&
    grep -q '^kit: stage 1: max_iterations after 6 iterations' "$ERR" && grep -q '^kit: stage 2: .* after 3 iterations' "$ERR" &&
    ok "kit: one progress line per iteration of each stage" || bad "kit: one progress line per iteration of each stage"
check_file "kit: report.json is JSON" json_ok "$TMP/kitopt/report.json"
run python3 -c 'import json,sys,csv
r = json.load(open(sys.argv[1]))
assert r["format"] == "cshell.kit-report/1" and r["weights"] == {"target": 10000, "projection": 1000,
    "projection_rounds": 4, "projection_growth": 10}, r["weights"]
assert r["snap_steps"] == 8, r["snap_steps"]
assert r["stage1"]["iterations"] == 6 and r["stage2"]["iterations"] == 3
s1 = [x for x in csv.DictReader(open(sys.argv[2])) if x["stage"] == "1"]
w = [float(x["weight"]) for x in s1]
assert len(s1) == 10 and w == [1e3] * 2 + [1e4] * 2 + [1e5] * 3 + [1e6] * 3, w
# each round lowers J at its weight
for wr in (1e5, 1e6):
    J = [float(x["J"]) for x in s1 if float(x["weight"]) == wr]
    assert J[-1] < J[0], J
assert r["projection_energy"]["stage1"] < r["projection_energy"]["start"]
for d in r["designs"]:
    i, s, f = d["initial"], d["stage1"], d["final"]
    assert abs(i["energy_term"] - 1) < 1e-9 and i["rms_deviation"] < 2e-3, i
    assert s["F"] < i["F"] * 40 and f["rms_deviation"] > 0 and abs(f["F"] - f["energy_term"] - f["target_term"]) < 1e-9 * f["F"]
    assert abs(f["target_term"] - 1e4 * 0.5 * f["rms_deviation"] ** 2) < 1e-9 * f["target_term"]
k = json.load(open(sys.argv[3]))
assert len(k["linear_parts"]) == 12 and len(k["designs"]) == 2' "$TMP/kitopt/report.json" "$TMP/kitopt/history.csv" "$TMP/kitopt/kit.json"
if [ "$rc" = 0 ]; then ok "kit: report.json and history.csv of the stages"; else bad "kit: report.json and history.csv of the stages"; cat "$OUT"; fi
# The same on one thread: the designs' results are added in design order, so the bits agree (docs/kit.md
# "Running on a cluster"); history.csv without its seconds.
check "kit: two stages on one thread" 0 "$TOOL" kit "$KD/lattice_mobius20.json" "$KD/lattice_mobius35.json" \
    --linear-parts 12 --angular-parts 6 --end-parts 2 --stage1-iterations 6 --stage2-iterations 3 --projection-rounds 4 \
    --threads 1 -o "$TMP/kitopt1"
cmp -s "$TMP/kitopt/kit.json" "$TMP/kitopt1/kit.json" &&
    [ "$(cut -d, -f1-8 "$TMP/kitopt/history.csv")" = "$(cut -d, -f1-8 "$TMP/kitopt1/history.csv")" ] &&
    [ "$(grep -c . "$TMP/kitopt1/history.csv")" = 15 ] &&
    ok "kit: one and two threads give the same kit.json and history" ||
    bad "kit: one and two threads give the same kit.json and history"
check_error "kit: zero threads" 2 "threads" "$TOOL" kit "$EXD/annulus.json" --threads 0 -o "$TMP/kit2"
check_error "kit: zero rounds of w_c" 2 "projection-rounds" "$TOOL" kit "$EXD/annulus.json" --projection-rounds 0 -o "$TMP/kit2"
check_error "kit: w_c shrinking between rounds" 2 "projection-growth" "$TOOL" kit "$EXD/annulus.json" --projection-growth 0.5 -o "$TMP/kit2"
check_error "kit: zero snap steps" 2 "snap-steps" "$TOOL" kit "$EXD/annulus.json" --snap-steps 0 -o "$TMP/kit2"
# every move of the designs to a new q̃ at once (the snap of earlier versions): its own report value
check "kit: two stages with --snap-steps 1" 0 "$TOOL" kit "$KD/lattice_mobius20.json" "$KD/lattice_mobius35.json" \
    --linear-parts 12 --angular-parts 6 --end-parts 2 --stage1-iterations 2 --stage2-iterations 2 --snap-steps 1 \
    --threads 2 -o "$TMP/kitsnap1"
run python3 -c 'import json,sys; r = json.load(open(sys.argv[1])); assert r["snap_steps"] == 1, r["snap_steps"]' "$TMP/kitsnap1/report.json"
if [ "$rc" = 0 ]; then ok "kit: report.json states --snap-steps"; else bad "kit: report.json states --snap-steps"; fi
[ ! -e "$TMP/kit/report.json" ] && ok "kit: no report.json without a stage" || bad "kit: no report.json without a stage"

# Closed rings (the default annulus): around a ring every joint is a corner between two linear
# elements, the first too (no end elements on a ring: the 16 ends are the 8 spokes'), and the
# rationalized layout assembles stress-free (with end elements at the ring's first joint it came
# out pre-stressed, 17.6 J)
check "kit: an annulus of closed rings" 0 "$TOOL" generate annulus --nangular 8 --nrings 3 --deploy-angle 80 -o "$TMP/kit_rings.json"
check "kit of closed rings" 0 "$TOOL" kit "$TMP/kit_rings.json" -o "$TMP/kit_rings"
run python3 -c 'import json,sys
d = json.load(open(sys.argv[1]))["designs"][0]
rings = {0, 1, 2}
kinds = [(e["kind"], e["rod"]) for e in d["elements"]]
assert len(kinds) == 88 and sum(k == "end" for k, r in kinds) == 16, len(kinds)
assert not any(k == "end" and r in rings for k, r in kinds)
assert all(sum(k == "linear" and r == ring for k, r in kinds) == 8 for ring in rings)
assert d["rest_energy"] < 1e-18 and d["deviation"] < 0.05, d' "$TMP/kit_rings/kit.json"
if [ "$rc" = 0 ]; then ok "kit: closed rings: 8 corners around each ring, no end elements there, stress-free assembly"; else bad "kit: closed rings"; fi

# --project (thesis 5.8): lattice_mobius35 built from a kit of lattice_mobius20, the parts unchanged.
check "kit: a kit of lattice_mobius20" 0 "$TOOL" kit "$KD/lattice_mobius20.json" --linear-parts 10 --angular-parts 6 \
    --end-parts 2 -o "$TMP/kit20"
check "kit --project onto kit.json" 0 "$TOOL" kit --project "$KD/lattice_mobius35.json" --kit "$TMP/kit20/kit.json" \
    --stage1-iterations 3 -o "$TMP/kitproj"
[ "$(grep -c '^kit: stage 1 iteration [0-9]*: J ' "$ERR")" = 4 ] &&
    grep -q "^kit: 56 elements of 1 design onto 10 linear, 2 end and 6 angular parts: .* -> $TMP/kitproj\$" "$ERR" &&
    grep -q "^kit: $KD/lattice_mobius35.json onto $TMP/kit20/kit.json: deployed joints .* % of the diagonal from the curved design before (rationalized), .* % after (on the kit's parts)\$" "$ERR" &&
    ok "kit --project: progress and summary lines" || bad "kit --project: progress and summary lines"
for f in kit.json report.json history.csv design1.png; do
    [ -s "$TMP/kitproj/$f" ] && ok "kit --project: $f written" || bad "kit --project: $f written"
done
run python3 tests/cli/cut_check.py kit "$TMP/kitproj" all
if [ "$rc" = 0 ]; then ok "kit --project: the design's pieces from the kit's parts ($(cat "$OUT"))"; else bad "kit --project: cut pieces"; fi
run python3 -c 'import json,sys,csv
kit, out, rep = (json.load(open(p)) for p in sys.argv[1:4])
for key in ("linear_parts", "end_parts", "angular_parts_deg"):
    assert [p["values"] for p in kit[key]] == [p["values"] for p in out[key]], key  # the same numbers, to the digit
assert out["length_scale"] == kit["length_scale"] and len(out["designs"]) == 1
els = out["designs"][0]["elements"]
for key, kind in (("linear_parts", "linear"), ("end_parts", "end"), ("angular_parts_deg", "angular")):
    assert [p["count"] for p in out[key]] == [sum(1 for e in els if e["kind"] == kind and e["part"] == i) for i in range(len(out[key]))]
assert rep["format"] == "cshell.kit-report/1" and rep["kit"] == sys.argv[1] and rep["stage2"] is None
assert rep["stage1"]["iterations"] == 3 and rep["projection_energy"]["stage1"] < rep["projection_energy"]["start"]
d = rep["designs"][0]
assert d["initial"]["rms_deviation"] < 2e-3 and d["final"]["rms_deviation"] > d["initial"]["rms_deviation"], d
assert d["final"] == d["projected"] and 0 < out["designs"][0]["deviation"] < 0.2
assert len([r for r in csv.DictReader(open(sys.argv[4]))]) == 4' "$TMP/kit20/kit.json" "$TMP/kitproj/kit.json" \
    "$TMP/kitproj/report.json" "$TMP/kitproj/history.csv"
if [ "$rc" = 0 ]; then ok "kit --project: the kit's parts unchanged, the report"; else bad "kit --project: the kit's parts unchanged, the report"; cat "$OUT"; fi
# projected again onto the kit it wrote: the same parts, read back
check "kit --project onto its own kit.json (weight 0, no iterations)" 0 "$TOOL" kit --project "$KD/lattice_mobius35.json" \
    --kit "$TMP/kitproj/kit.json" --stage1-iterations 0 --projection-weight 0 -o "$TMP/kitproj0"
run python3 -c 'import json,sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
assert all(a[k] == b[k] for k in ("length_scale", "linear_parts", "end_parts", "angular_parts_deg")), "parts"
assert [e["part"] for e in a["designs"][0]["elements"]] == [e["part"] for e in b["designs"][0]["elements"]]' \
    "$TMP/kitproj/kit.json" "$TMP/kitproj0/kit.json"
if [ "$rc" = 0 ]; then ok "kit --project: its own kit.json gives the same kit and parts"; else bad "kit --project: its own kit.json gives the same kit and parts"; fi
check_error "kit --project without --kit" 2 "needs --kit" "$TOOL" kit --project "$KD/lattice_mobius35.json" -o "$TMP/kit2"
check_error "kit --kit without --project" 2 "needs --project" "$TOOL" kit "$KD/lattice_mobius35.json" --kit "$TMP/kit20/kit.json" -o "$TMP/kit2"
check_error "kit --project with part counts" 2 "linear-parts" "$TOOL" kit --project "$KD/lattice_mobius35.json" \
    --kit "$TMP/kit20/kit.json" --linear-parts 3 -o "$TMP/kit2"
check_error "kit --project with stage 2" 2 "stage2-iterations" "$TOOL" kit --project "$KD/lattice_mobius35.json" \
    --kit "$TMP/kit20/kit.json" --stage2-iterations 3 -o "$TMP/kit2"
check_error "kit --project with two designs" 2 "one design" "$TOOL" kit "$KD/lattice_mobius20.json" --project \
    "$KD/lattice_mobius35.json" --kit "$TMP/kit20/kit.json" -o "$TMP/kit2"
check_error "kit --project with an orthogonal grid" 2 "an orthogonal grid (cshell.ortho/1) onto a kit of C-shell designs" \
    "$TOOL" kit --project \
    "$(ls examples/kit/ortho/*.json | head -n 1)" --kit "$TMP/kit20/kit.json" -o "$TMP/kit2"
check_error "kit --project: missing kit" 4 "nope.json" "$TOOL" kit --project "$KD/lattice_mobius35.json" --kit "$TMP/nope.json" -o "$TMP/kit2"
sed 's/"angular_parts_deg": \[{"count": [0-9]*, "values": \[/&-/' "$TMP/kit20/kit.json" >"$TMP/kit_bad.json"
check_error "kit --project: a negative angle in the kit" 3 "angular_parts_deg[0].values: -" \
    "$TOOL" kit --project "$KD/lattice_mobius35.json" --kit "$TMP/kit_bad.json" -o "$TMP/kit2"
python3 -c 'import json,sys
d = json.load(open(sys.argv[1])); d["end_parts"] = []; d.pop("designs")
json.dump(d, open(sys.argv[2], "w"))' "$TMP/kit20/kit.json" "$TMP/kit_noend.json"
check_error "kit --project: a kit without end parts" 3 "end elements need at least one end part" \
    "$TOOL" kit --project "$KD/lattice_mobius35.json" --kit "$TMP/kit_noend.json" -o "$TMP/kit2"

check_error "kit: no designs" 2 "missing the designs" "$TOOL" kit -o "$TMP/kit2"
check_error "kit: no output" 2 "missing the output directory" "$TOOL" kit "$EXD/annulus.json"
check_error "kit: zero parts" 2 "linear-parts" "$TOOL" kit "$EXD/annulus.json" --linear-parts 0 -o "$TMP/kit2"
check_error "kit: soft corners" 2 "corner-stiffness" "$TOOL" kit "$EXD/annulus.json" --corner-stiffness 0.5 -o "$TMP/kit2"
check_error "kit: negative iterations" 2 "stage1-iterations" "$TOOL" kit "$EXD/annulus.json" --stage1-iterations -1 -o "$TMP/kit2"
check_error "kit: zero projection weight" 2 "projection-weight" "$TOOL" kit "$EXD/annulus.json" --projection-weight 0 -o "$TMP/kit2"
check_error "kit: missing design" 4 "nope.json" "$TOOL" kit "$TMP/nope.json" -o "$TMP/kit2"

# --sweep (thesis Fig. 5.14): two counts of linear parts on two designs, each a whole kit in partsM/,
# one row per count in sweep.csv from its kit.json and report.json, the trade-off in sweep.png.
check "kit --sweep of two counts" 0 "$TOOL" kit "$KD/lattice_mobius20.json" "$KD/lattice_mobius35.json" --sweep 6,3 \
    --angular-parts 4 --stage1-iterations 2 --stage2-iterations 1 --threads 2 -o "$TMP/kitsweep"
grep -q "^kit: sweep: 3 linear parts -> $TMP/kitsweep/parts3\$" "$ERR" &&
    grep -q "^kit: sweep of 2 counts of linear parts (3, 6) -> $TMP/kitsweep/sweep.csv, sweep.png\$" "$ERR" &&
    [ "$(grep -c "^kit: 112 elements of 2 designs onto [36] linear, 2 end and 4 angular parts: " "$ERR")" = 2 ] &&
    ok "kit --sweep: a line per count and the summary" || bad "kit --sweep: a line per count and the summary"
check_file "kit --sweep: sweep.png is a PNG" png_ok "$TMP/kitsweep/sweep.png"
run python3 -c 'import csv, json, sys
out = sys.argv[1]
rows = list(csv.DictReader(open(out + "/sweep.csv")))
assert [r["linear_parts"] for r in rows] == ["3", "6"], rows
for r in rows:
    k = json.load(open("%s/parts%s/kit.json" % (out, r["linear_parts"])))
    rep = json.load(open("%s/parts%s/report.json" % (out, r["linear_parts"])))
    dev = [d["deviation"] for d in k["designs"]]
    assert int(r["angular_parts"]) == len(k["angular_parts_deg"]) == 4 and int(r["end_parts"]) == len(k["end_parts"]) == 2
    assert int(r["linear_parts"]) == len(k["linear_parts"]) and int(r["pieces"]) == k["reuse"]["pieces"]
    assert float(r["mean_jaccard"]) == k["reuse"]["mean_jaccard"]
    assert float(r["max_deviation"]) == max(dev) and float(r["mean_deviation"]) == sum(dev) / len(dev)
    assert float(r["F_start"]) == sum(d["initial"]["F"] for d in rep["designs"])
    assert float(r["F_kit"]) == sum(d["final"]["F"] for d in rep["designs"])
    assert int(r["stage1_iterations"]) == rep["stage1"]["iterations"] == 2 and int(r["stage2_iterations"]) == rep["stage2"]["iterations"] == 1
    assert float(r["seconds"]) > 0 and r["status"] == "ok"
print("    %s" % "; ".join("%s parts: sum F %.4g -> %.4g, max deviation %.3g %%, Jaccard %.3g" % (r["linear_parts"],
      float(r["F_start"]), float(r["F_kit"]), 100 * float(r["max_deviation"]), float(r["mean_jaccard"])) for r in rows))' "$TMP/kitsweep"
if [ "$rc" = 0 ]; then ok "kit --sweep: sweep.csv rows are the counts' kit.json and report.json"; cat "$OUT"; else bad "kit --sweep: sweep.csv rows are the counts' kit.json and report.json"; fi
# a count of the sweep is the kit that --linear-parts gives: the second count (6), which reuses the
# first's curved deployments, has the same kit.json and report.json (but the seconds)
check "kit: the sweep's 6 parts alone" 0 "$TOOL" kit "$KD/lattice_mobius20.json" "$KD/lattice_mobius35.json" --linear-parts 6 \
    --angular-parts 4 --stage1-iterations 2 --stage2-iterations 1 --threads 2 -o "$TMP/kitsweep6"
cmp -s "$TMP/kitsweep6/kit.json" "$TMP/kitsweep/parts6/kit.json" &&
    [ "$(grep -v '"stage[12]"' "$TMP/kitsweep6/report.json")" = "$(grep -v '"stage[12]"' "$TMP/kitsweep/parts6/report.json")" ] &&
    [ "$(cut -d, -f1-8 "$TMP/kitsweep6/history.csv")" = "$(cut -d, -f1-8 "$TMP/kitsweep/parts6/history.csv")" ] &&
    ok "kit --sweep: its kit of 6 parts is --linear-parts 6's" || bad "kit --sweep: its kit of 6 parts is --linear-parts 6's"
# --resume: the count whose directory is gone is run again, the other kept (its row as it was)
cp "$TMP/kitsweep/sweep.csv" "$TMP/kitsweep.csv"
rm -r "$TMP/kitsweep/parts6"
check "kit --sweep --resume" 0 "$TOOL" kit "$KD/lattice_mobius20.json" "$KD/lattice_mobius35.json" --sweep 3,6 --resume \
    --angular-parts 4 --stage1-iterations 2 --stage2-iterations 1 --threads 2 -o "$TMP/kitsweep"
grep -q "^kit: sweep: 3 linear parts already in $TMP/kitsweep/sweep.csv (--resume)\$" "$ERR" &&
    grep -q "^kit: sweep: 6 linear parts -> $TMP/kitsweep/parts6\$" "$ERR" && ! grep -q "onto 3 linear" "$ERR" &&
    [ "$(sed -n 2p "$TMP/kitsweep.csv")" = "$(sed -n 2p "$TMP/kitsweep/sweep.csv")" ] &&
    [ "$(sed -n 3p "$TMP/kitsweep.csv" | cut -d, -f1-11)" = "$(sed -n 3p "$TMP/kitsweep/sweep.csv" | cut -d, -f1-11)" ] &&
    [ -s "$TMP/kitsweep/parts6/kit.json" ] && ok "kit --sweep --resume: runs only the missing count" ||
    bad "kit --sweep --resume: runs only the missing count"
for bad_list in "" 0 2,x 3,3 2,,3 1.5; do
    check_error "kit --sweep '$bad_list'" 2 "--sweep" "$TOOL" kit "$KD/lattice_mobius20.json" --sweep "$bad_list" -o "$TMP/kit2"
done
check_error "kit --sweep '2, 3'" 2 "' 3' is not an integer" "$TOOL" kit "$KD/lattice_mobius20.json" --sweep "2, 3" -o "$TMP/kit2"
check_error "kit --sweep: more parts than linear elements" 2 "17 linear parts for the designs' 16 linear elements" \
    "$TOOL" kit "$KD/lattice_mobius20.json" --sweep 2,17 -o "$TMP/kit2"
check_error "kit --sweep with --linear-parts" 2 "--linear-parts does not apply with --sweep" \
    "$TOOL" kit "$KD/lattice_mobius20.json" --sweep 2 --linear-parts 3 -o "$TMP/kit2"
check_error "kit --sweep of a C-shell design and a grid" 2 "one kit takes designs of one structure family" \
    "$TOOL" kit "$KD/lattice_mobius20.json" examples/kit/ortho/dome_grid.json --sweep 2,3 -o "$TMP/kit2"
check_error "kit --resume without --sweep" 2 "--resume needs --sweep" "$TOOL" kit "$KD/lattice_mobius20.json" --resume -o "$TMP/kit2"
mkdir -p "$TMP/kitsweep_bad" && echo "parts,F" >"$TMP/kitsweep_bad/sweep.csv"
check_error "kit --sweep --resume: not a sweep table" 3 "sweep.csv: line 1: not the header of a kit sweep table" \
    "$TOOL" kit "$KD/lattice_mobius20.json" --sweep 2 --resume -o "$TMP/kitsweep_bad"
