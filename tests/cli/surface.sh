# Command-line tests of `cshell surface` (named target surfaces, surface files, the OBJ export,
# the shipped examples of examples/surfaces/make_examples.sh). Sourced by tests/cli/run.sh (uses
# its TOOL, TMP, run, check, check_error, check_file, json_ok, ok, bad).

echo "cli: surface"
check "surface --help" 0 "$TOOL" surface --help
grep -q -- '--control-points' "$OUT" && grep -q 'vault' "$OUT" || bad "surface --help lists the kinds and options"
run "$TOOL" --help
grep -q '^  surface' "$OUT" && ok "--help lists surface" || bad "--help lists surface"

for kind in dome saddle vault bumps; do
    check "surface $kind" 0 "$TOOL" surface "$kind" -o "$TMP/surf_$kind.json" --obj "$TMP/surf_$kind.obj" --obj-cells 8
    grep -q "^surface: $kind: .* control points, degree .*, area .* m^2, control box .* -> $TMP/surf_$kind.json\$" "$ERR" &&
        grep -q "^surface: mesh 81 vertices, 128 triangles (8 x 8 cells) -> $TMP/surf_$kind.obj\$" "$ERR" &&
        ok "$kind: summary lines" || bad "$kind: summary lines"
    check_file "$kind: surface is JSON" json_ok "$TMP/surf_$kind.json"
    if [ "$(grep -c '^vt ' "$TMP/surf_$kind.obj")" = 81 ] && [ "$(grep -c '^f ' "$TMP/surf_$kind.obj")" = 128 ]; then
        ok "$kind: OBJ with 81 vt and 128 faces"; else bad "$kind: OBJ with 81 vt and 128 faces"; fi
done
run python3 -c 'import json,sys
d = json.load(open(sys.argv[1]))
assert d["format"] == "cshell.surface/1" and d["name"] == "vault" and d["degree_u"] == 2 and d["degree_v"] == 1
assert len(d["control_points"]) == 2 and len(d["control_points"][0]) == 5 and len(d["weights"][0]) == 5
assert d["knots_u"] == [0, 0, 0, 0.5, 0.5, 1, 1, 1] and d["description"].startswith("cshell surface vault")' "$TMP/surf_vault.json"
if [ "$rc" = 0 ]; then ok "vault: fields of the file"; else bad "vault: fields of the file"; fi

# the exported mesh is a target of `cshell optimize` (it reads back as a surface)
check "surface file re-exported" 0 "$TOOL" surface "$TMP/surf_dome.json" --obj "$TMP/surf_dome2.obj" --obj-cells 8
cmp -s "$TMP/surf_dome.obj" "$TMP/surf_dome2.obj" && ok "re-exported mesh is the same" || bad "re-exported mesh is the same"
check "surface file copied" 0 "$TOOL" surface "$TMP/surf_dome.json" -o "$TMP/surf_dome_copy.json"
check "the copy exported" 0 "$TOOL" surface "$TMP/surf_dome_copy.json" --obj "$TMP/surf_dome3.obj" --obj-cells 8
cmp -s "$TMP/surf_dome.obj" "$TMP/surf_dome3.obj" && ok "the copy gives the same mesh" || bad "the copy gives the same mesh"

check_error "surface: missing kind" 2 "missing the kind" "$TOOL" surface -o "$TMP/x.json"
check_error "surface: unknown kind" 2 "unknown kind 'tower'" "$TOOL" surface tower -o "$TMP/x.json"
check_error "surface: missing output" 2 "missing the surface file" "$TOOL" surface dome
check_error "surface: option of another kind" 2 "option '--bumps' does not apply to kind dome" "$TOOL" surface dome --bumps 3 -o "$TMP/x.json"
check_error "surface: option on a file" 2 "option '--height' does not apply to a surface file" "$TOOL" surface "$TMP/surf_dome.json" --height 1 --obj "$TMP/x.obj"
check_error "surface: nothing to write" 2 "nothing to write" "$TOOL" surface "$TMP/surf_dome.json"
check_error "surface: --obj-cells without --obj" 2 "needs '--obj'" "$TOOL" surface dome --obj-cells 4 -o "$TMP/x.json"
check_error "surface: dome too high" 2 "dome: height 0.8 is above the half diagonal" "$TOOL" surface dome --height 0.8 -o "$TMP/x.json"
check_error "surface: negative size" 2 "option '--size'" "$TOOL" surface saddle --size -1 -o "$TMP/x.json"
check_error "surface: too few control points" 2 "option '--control-points'" "$TOOL" surface dome --control-points 3 -o "$TMP/x.json"
check_error "surface: same file twice" 2 "name the same file" "$TOOL" surface dome -o "$TMP/x.json" --obj "$TMP/x.json"
check_error "surface: overwrite the input" 2 "would overwrite" "$TOOL" surface "$TMP/surf_dome.json" -o "$TMP/surf_dome.json"
printf '{"format": "cshell.surface/1", "degree_u": 1, "degree_v": 1, "knots_u": [0, 0, 1, 1], "knots_v": [0, 0, 1, 0.5],\n "control_points": [[[0, 0, 0], [1, 0, 0]], [[0, 1, 0], [1, 1, 1]]]}\n' >"$TMP/bad_surface.json"
check_error "surface: bad knot" 3 "bad_surface.json: knots_v[3]: 0.5 is below the knot before it (1)" "$TOOL" surface "$TMP/bad_surface.json" --obj "$TMP/x.obj"
check_error "surface: missing file" 4 "nope.json: cannot open" "$TOOL" surface "$TMP/nope.json" --obj "$TMP/x.obj"
check_error "surface: unwritable output" 4 "no/such" "$TOOL" surface dome -o "$TMP/no/such/x.json"
[ ! -e "$TMP/x.json" ] && ok "no output after the errors" || bad "no output after the errors"

echo "cli: surface: shipped examples (examples/surfaces/make_examples.sh)"
run sh examples/surfaces/make_examples.sh "$TOOL" "$TMP/surf_examples"
if [ "$rc" = 0 ]; then ok "make_examples.sh runs"; else bad "make_examples.sh runs (exit $rc)"; fi
for f in examples/surfaces/*.json; do
    base=$(basename "$f")
    if cmp -s "$f" "$TMP/surf_examples/$base"; then ok "$base: regenerated file equals the shipped one"
    else bad "$base: regenerated file equals the shipped one"; fi
done
