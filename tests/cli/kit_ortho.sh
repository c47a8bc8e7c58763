# Command-line tests of `cshell kit` on orthogonal gridshells (cshell.ortho/1 inputs): outputs and
# their fields for the two shipped grids, the refused stages and input errors. Sourced by
# tests/cli/run.sh (uses its TOOL, TMP, run, check, check_error, check_file, json_ok, png_ok, ok, bad).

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
check_error "kit (orthogonal): no stages" 2 "the stages take C-shell designs" "$TOOL" kit "$EXO/dome_grid.json" \
    --stage1-iterations 3 -o "$TMP/kito2"
sed -e 's/"height": 0.02/"height": 0.0005/' -e "s|../../surfaces/dome.json|$(pwd)/examples/surfaces/dome.json|" \
    "$EXO/dome_grid.json" > "$TMP/lying.json"
check_error "kit (orthogonal): a lying lamella" 3 "lying.json: section: 'lamella' is stiffer about v than about u" \
    "$TOOL" kit "$TMP/lying.json" -o "$TMP/kito3"
sed -e 's|../../surfaces/dome.json|no_such_surface.json|' "$EXO/dome_grid.json" > "$TMP/no_surface.json"
check_error "kit (orthogonal): a missing surface" 4 "no_such_surface.json: cannot open" "$TOOL" kit "$TMP/no_surface.json" -o "$TMP/kito4"
