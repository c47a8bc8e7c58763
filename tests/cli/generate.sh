# Command-line tests of `cshell generate` (topology families, edits, the opening-angle summary,
# the shipped examples of examples/designs/make_examples.sh). Sourced by tests/cli/run.sh
# (uses its TOOL, TMP, run, check, check_error, check_file, ok, bad).

echo "cli: generate"
check "generate --help" 0 "$TOOL" generate --help
grep -q -- '--edit' "$OUT" || bad "generate --help lists the options"
run "$TOOL" --help
grep -q '^  generate' "$OUT" && ok "--help lists generate" || bad "--help lists generate"

# gen_ok NAME ARGS...: generate exits 0, prints the opening-angle summary and histogram, and
# the design loads in `cshell layout`
gen_ok() {
    name=$1; shift
    out=$TMP/gen_$name.json
    check "generate $name" 0 "$TOOL" generate "$@" -o "$out"
    if grep -q '^generate: opening angles: [0-9]* joints, min [0-9.]*, max [0-9.]*, range [0-9.]*, mean [0-9.]* deg$' "$ERR" &&
       grep -q '^generate:   \[ *[0-9.]*, *[0-9.]*) deg  *[0-9]' "$ERR" &&
       grep -q "^generate: .* nodes (.* joints, .* free ends), .* curves, .* segments, k = .* -> $out\$" "$ERR"
    then ok "$name: opening-angle summary, histogram and summary line"
    else bad "$name: opening-angle summary lines"; fi
    check "$name: loads in layout" 0 "$TOOL" layout "$out" -o "$TMP/gen_$name.svg"
}

gen_ok lattice lattice
gen_ok lattice_params lattice --nx 4 --ny 5 --dx 0.05 --dy 0.07 --rotation 30 --origin 0.1,-0.2 --control-points 2 \
    --edges-per-segment 6 --young 3 --poisson 0.35 --density 1180 --width 8 --thickness 2 --name lat \
    --description "a lattice" --deploy-angle 70 --deploy-steps 3 --bins 36
run python3 -c 'import json,sys
d = json.load(open(sys.argv[1]))
assert d["format"] == "cshell.design/1" and d["name"] == "lat" and d["description"] == "a lattice"
assert d["control_points"] == 2 and d["edges_per_segment"] == 6
assert len(d["nodes"]) == 20 and len(d["curves"]) == 9 and len(d["offsets"]) == 31
assert d["materials"]["beam"] == {"E": 3e9, "nu": 0.35, "density": 1180}
assert d["sections"]["beam"] == {"type": "rectangle", "width": 0.008, "height": 0.002}
assert d["deployment"] == {"angle_deg": 70, "steps": 3}
assert abs(d["nodes"][0][0] - 0.1) < 1e-12 and abs(d["nodes"][0][1] + 0.2) < 1e-12' "$TMP/gen_lattice_params.json"
if [ "$rc" = 0 ]; then ok "lattice: parameters in the file"; else bad "lattice: parameters in the file"; fi
gen_ok rhombic rhombic --nx 7 --ny 5
gen_ok annulus annulus --nangular 10 --nrings 3 --r-inner 0.1 --r-outer 0.25 --seam-stub 0.2
gen_ok annulus_rhombic annulus --rhombic --nangular 12 --nrings 4 --control-points 2
gen_ok annulus_noseam annulus --seam-stub 0
gen_ok ring ring --copies 5 --r-inner 0.05 --r-outer 0.2 --twist 100 --power 1.5
gen_ok mobius rhombic --edit mobius:height=0.1,rx=20,ry=-10
gen_ok mobius_centre lattice --edit mobius:height=0.05,rx=10,ry=0,radius=0.4,cx=0.1,cy=0
gen_ok harmonic lattice --edit 'harmonic:polygon=-0.3,-0.3;0.3,-0.3;0.2,0.3;-0.2,0.3'
gen_ok harmonic_meanvalue lattice --edit 'harmonic:polygon=-0.3,-0.3;0.3,-0.3;0.2,0.3;-0.2,0.3,weights=meanvalue'
gen_ok bff_disk lattice --edit bff
gen_ok bff_shape rhombic --nx 7 --ny 7 --edit bff:shape=disk
gen_ok bff_corners lattice --nx 7 --ny 7 --edit bff:corners=0,6,48,42,angles=60,120,60,120
gen_ok bff_hexagon lattice --nx 7 --ny 7 --edit bff:corners=0,3,6,48,45,42
check_error "generate: bff triangle straightens a lattice corner" 2 "the generated design does not load" "$TOOL" generate lattice --nx 7 --ny 7 --edit bff:corners=0,6,48 -o "$TMP/gen_tri.json"
gen_ok bff_scale lattice --edit bff:scale=0.1,gradient=1,0
gen_ok rbf lattice --edit rbf:strength=-0.03,extent=0.1,x=0.05,y=0
gen_ok drop_long lattice --edit rbf:strength=0.05,extent=0.1 --edit drop-long:length=0.12
gen_ok remove lattice --edit remove:nodes=0,5,30,35
gen_ok composed lattice --nx 8 --ny 8 --control-points 2 --edit bff:corners=0,7,63,56 \
    --edit mobius:height=0.1,rx=15 --edit rbf:strength=0.02,extent=0.1 --edit remove:nodes=0
# polar-rectangle edits of the annulus and composition by cutting (src/design/compose.c)
# (rings cut at a seam, and closed: gen_ok cuts the design)
gen_ok polar_rbf annulus --seam --polar-edit rbf:strength=0.1,extent=0.3,theta=180,rho=0
gen_ok polar_closed annulus --nangular 16 --control-points 2 --polar-edit twist:angle=30 --polar-edit profile:power=1.5 \
    --polar-edit rbf:strength=-0.05,extent=0.5,theta=10,rho=1.2 --edit mobius:height=0.05,rx=10
gen_ok polar_all annulus --seam --nangular 16 --control-points 2 --polar-edit twist:angle=30 --polar-edit profile:power=1.5 \
    --polar-edit rbf:strength=-0.05,extent=0.5,theta=10,rho=1.2 --edit mobius:height=0.05,rx=10
gen_ok polar_rhombic annulus --rhombic --polar-edit twist:angle=20
gen_ok polar_identity annulus --seam --polar-edit profile:power=1
run "$TOOL" generate annulus --seam -o "$TMP/gen_annulus_plain.json"
run python3 -c 'import json,sys
a, b = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert len(a["nodes"]) == len(b["nodes"]) and a["curves"] == b["curves"]
assert max(abs(p - q) for u, v in zip(a["nodes"], b["nodes"]) for p, q in zip(u, v)) < 1e-12
assert max(abs(p - q) for u, v in zip(a["offsets"], b["offsets"]) for p, q in zip(u, v)) < 1e-12' "$TMP/gen_polar_identity.json" "$TMP/gen_annulus_plain.json"
if [ "$rc" = 0 ]; then ok "polar-edit profile:power=1 = the plain annulus"; else bad "polar-edit profile:power=1 = the plain annulus"; fi
run "$TOOL" generate lattice --nx 4 --ny 5 --origin 0.3,0 -o "$TMP/gen_right.json"
gen_ok compose_lattices lattice --nx 4 --ny 5 --origin 0,0 --compose-with "$TMP/gen_right.json" --cut 0.3,0,0,1
run python3 -c 'import json,sys
d = json.load(open(sys.argv[1]))
assert len(d["nodes"]) == 35 and len(d["curves"]) == 12 and sorted(len(c) for c in d["curves"]) == [5] * 7 + [7] * 5' "$TMP/gen_compose_lattices.json"
if [ "$rc" = 0 ]; then ok "compose: 4x5 + 4x5 = a 7x5 lattice"; else bad "compose: 4x5 + 4x5 = a 7x5 lattice"; fi
run "$TOOL" generate lattice --nx 4 --ny 13 --dx 0.04 --dy 0.05 --origin 0,-0.3 -o "$TMP/gen_half.json"
gen_ok compose_annulus annulus --polar-edit rbf:strength=0.1,extent=0.4,theta=180,rho=0 --compose-with "$TMP/gen_half.json" --cut 0,0,0,1
run python3 -c 'import json,sys
d = json.load(open(sys.argv[1]))
assert len(d["nodes"]) == 72 and len(d["curves"]) == 18 and sum(len(c) == 13 for c in d["curves"]) == 8' "$TMP/gen_compose_annulus.json"
if [ "$rc" = 0 ]; then ok "compose: half annulus + lattice counts"; else bad "compose: half annulus + lattice counts"; fi
check "deploy a generated design" 0 "$TOOL" deploy "$TMP/gen_lattice_params.json" --up -o "$TMP/gen_dep"
[ -s "$TMP/gen_dep/deployed.png" ] && ok "generated design: deployed.png" || bad "generated design: deployed.png"

# the same command gives the same bytes
run "$TOOL" generate rhombic --edit mobius:height=0.1,rx=20 -o "$TMP/gen_a.json"
run "$TOOL" generate rhombic --edit mobius:height=0.1,rx=20 -o "$TMP/gen_b.json"
if cmp -s "$TMP/gen_a.json" "$TMP/gen_b.json"; then ok "generate is deterministic"; else bad "generate is deterministic"; fi

echo "cli: generate: shipped examples (examples/designs/make_examples.sh)"
run sh examples/designs/make_examples.sh "$TOOL" "$TMP/gen_examples"
if [ "$rc" = 0 ]; then ok "make_examples.sh runs"; else bad "make_examples.sh runs (exit $rc)"; fi
nex=0
for f in "$TMP"/gen_examples/*.json; do
    [ -e "$f" ] || continue
    nex=$((nex + 1))
    base=$(basename "$f")
    shipped=examples/designs/$base
    if [ ! -f "$shipped" ]; then bad "$base: shipped in examples/designs"
    elif cmp -s "$f" "$shipped"; then ok "$base: regenerated file equals the shipped one"
    else
        # not the same bytes (another libm or BLAS): the same design within 1e-9 m
        run python3 -c 'import json,sys
a, b = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
def same(x, y):
    if isinstance(x, dict): return isinstance(y, dict) and x.keys() == y.keys() and all(same(x[k], y[k]) for k in x)
    if isinstance(x, list): return isinstance(y, list) and len(x) == len(y) and all(map(same, x, y))
    if isinstance(x, float) or isinstance(y, float): return abs(x - y) <= 1e-9
    return x == y
assert same(a, b)' "$f" "$shipped"
        if [ "$rc" = 0 ]; then ok "$base: regenerated file loads identically (within 1e-9)"; else bad "$base: differs from the shipped one"; fi
    fi
    check "$base: loads in layout" 0 "$TOOL" layout "$shipped" -o "$TMP/gen_ex.svg"
done
[ "$nex" -ge 8 ] && ok "at least eight examples ($nex)" || bad "at least eight examples ($nex)"

echo "cli: generate: usage errors (exit 2)"
G="$TOOL generate"
o="-o $TMP/gen_err.json"
check_error "generate: missing family" 2 "missing the family" $G $o
check_error "generate: unknown family" 2 "unknown family 'lattise'" $G lattise $o
check_error "generate: two families" 2 "unexpected argument 'ring'" $G lattice ring $o
check_error "generate: missing -o" 2 "missing the design file" $G lattice
check_error "generate: unknown option" 2 "unknown option '--nz'" $G lattice --nz 3 $o
check_error "generate: option of another family" 2 "option '--nrings' does not apply to family 'lattice'" $G lattice --nrings 3 $o
check_error "generate: option of another family (ring)" 2 "option '--nx' does not apply to family 'ring'" $G ring --nx 3 $o
check_error "generate: --nx too small" 2 "option '--nx': '1' is not an integer in [2, 10000]" $G lattice --nx 1 $o
check_error "generate: --dx negative" 2 "option '--dx': '-1' is not a positive number" $G lattice --dx -1 $o
check_error "generate: --poisson range" 2 "option '--poisson': 0.5 is outside (-1, 0.5)" $G lattice --poisson 0.5 $o
check_error "generate: --origin" 2 "option '--origin': '1' is not X,Y" $G lattice --origin 1 $o
check_error "generate: --seam-stub" 2 "option '--seam-stub': 0.5 is outside [0, 0.5)" $G annulus --seam-stub 0.5 $o
check_error "generate: radii" 2 "option '--r-outer'" $G annulus --r-inner 0.3 --r-outer 0.2 $o
check_error "generate: odd rhombic annulus" 2 "option '--nangular': 11 must be even" $G annulus --rhombic --nangular 11 $o
check_error "generate: ring twist" 2 "option '--twist'" $G ring --copies 2 --twist 45 $o
check_error "generate: option twice" 2 "option '--nx' given twice" $G lattice --nx 3 --nx 4 $o
check_error "generate: deploy angle and delta" 2 "at most one of '--deploy-angle' and '--deploy-delta'" $G lattice --deploy-angle 60 --deploy-delta 5 $o
check_error "generate: deploy up and down" 2 "at most one of '--deploy-up' and '--deploy-down'" $G lattice --deploy-up --deploy-down $o
check_error "generate: unknown edit" 2 "option '--edit' 'twist:a=1': unknown edit 'twist'" $G lattice --edit twist:a=1 $o
check_error "generate: unknown edit key" 2 "unknown key 'hieght' for mobius" $G lattice --edit mobius:hieght=1 $o
check_error "generate: edit key twice" 2 "key 'rx' given twice" $G lattice --edit mobius:rx=1,rx=2 $o
check_error "generate: edit value" 2 "key 'strength': 'lots' is not a number" $G lattice --edit rbf:strength=lots,extent=1 $o
check_error "generate: missing edit key" 2 "missing key 'extent'" $G lattice --edit rbf:strength=1 $o
check_error "generate: not key=value" 2 "'height' is not key=value" $G lattice --edit mobius:height $o
check_error "generate: clockwise polygon" 2 "must be counter-clockwise" $G lattice --edit 'harmonic:polygon=0,0;0,1;1,1' $o
check_error "generate: bad polygon vertex" 2 "vertex 1 '1' is not X,Y" $G lattice --edit 'harmonic:polygon=0,0;1;1,1' $o
check_error "generate: bad weights" 2 "key 'weights': 'uniform'" $G lattice --edit 'harmonic:polygon=0,0;1,0;1,1,weights=uniform' $o
check_error "generate: harmonic on an annulus" 2 "needs a triangulated layout" $G annulus --edit 'harmonic:polygon=0,0;1,0;1,1' $o
check_error "generate: folding rbf" 2 "edit 0 (rbf) folds the layout: cell" $G lattice --nx 9 --ny 12 --dx 0.06 --dy 0.08 --edit rbf:strength=-0.05,extent=0.15 $o
check_error "generate: bff corner inside" 2 "node 14 is not on the boundary" $G lattice --edit bff:corners=0,5,14 $o
check_error "generate: bff angles" 2 "the turning angles sum to 300" $G lattice --edit bff:corners=0,5,35,angles=100,100,100 $o
check_error "generate: bff two targets" 2 "give one of 'shape', 'corners' and 'scale'" $G lattice --edit bff:scale=0,corners=0,5,35 $o
check_error "generate: drop-long length" 2 "key 'length': -1 must be > 0" $G lattice --edit drop-long:length=-1 $o
check_error "generate: drop everything" 2 "removed every segment" $G lattice --edit drop-long:length=0.01 $o
check_error "generate: remove out of range" 2 "key 'nodes': node 99 does not exist (nodes 0 to 35)" $G lattice --edit remove:nodes=1,99 $o
check_error "generate: remove bad index" 2 "key 'nodes': 'x' is not a node index" $G lattice --edit remove:nodes=1,x $o
check_error "generate: polar edit kind" 2 "option '--polar-edit' 'swirl:a=1': unknown edit 'swirl'" $G annulus --polar-edit swirl:a=1 $o
check_error "generate: polar edit key" 2 "unknown key 'pow' for profile (keys: power)" $G annulus --polar-edit profile:pow=1 $o
check_error "generate: polar edit missing key" 2 "missing key 'extent'" $G annulus --polar-edit rbf:strength=1 $o
check_error "generate: polar edit power" 2 "key 'power' must be > 0" $G annulus --polar-edit profile:power=0 $o
check_error "generate: polar edit on a lattice" 2 "option '--polar-edit' does not apply to family 'lattice'" $G lattice --polar-edit profile:power=1 $o
check_error "generate: polar edit fold" 2 "the edits fold the rectangle" $G annulus --polar-edit rbf:strength=3,extent=0.3,theta=60,rho=0.5 $o
check_error "generate: compose without cut" 2 "option '--compose-with' needs '--cut X,Y,DX,DY'" $G lattice --compose-with "$TMP/gen_right.json" $o
check_error "generate: cut without compose" 2 "options '--cut' and '--cut-tol' need '--compose-with'" $G lattice --cut 0,0,0,1 $o
check_error "generate: bad cut" 2 "option '--cut': '0,0,0,0' is not X,Y,DX,DY" $G lattice --compose-with "$TMP/gen_right.json" --cut 0,0,0,0 $o
check_error "generate: compose, no shared node" 2 "share no node on the cut line" $G lattice --compose-with "$TMP/gen_right.json" --cut 0,0,0,1 $o
check_error "generate: compose, spacings" 2 "the spacings along the cut do not match" $G lattice --nx 4 --ny 9 --dy 0.05 --origin 0,0 --compose-with "$TMP/gen_right.json" --cut 0.3,0,0,1 $o
check_error "generate: compose, k" 2 "different control points per segment" $G lattice --nx 4 --ny 5 --origin 0,0 --control-points 2 --compose-with "$TMP/gen_right.json" --cut 0.3,0,0,1 $o
[ ! -e "$TMP/gen_err.json" ] && ok "generate: no file after an error" || bad "generate: no file after an error"

echo "cli: generate: closed rings (annulus, --closed)"
# the default, or --closed, gives closed rings (each curve repeats its first node at its end);
# --seam / --seam-stub gives the rings cut at a seam (the beams then have two ends); the closed design deploys
# with deploy's defaults (no flags), its energy and torque smooth once past the first step (where
# the flat state's critical mode is taken: the branch switch and its snap-through); the cut
# layout cuts each closed ring as one beam of two loops (more in tests/cli/layout.sh)
check "generate annulus --closed" 0 $G annulus --closed --nangular 8 --nrings 3 --deploy-angle 80 --deploy-steps 5 -o "$TMP/closed.json"
run python3 -c 'import json, sys
a = json.load(open(sys.argv[1]))
rings = [c for c in a["curves"] if c[0] == c[-1]]
assert len(rings) == 3 and all(len(c) == 9 for c in rings) and len(a["offsets"]) == 3 * 8 + 8 * 2' "$TMP/closed.json"
if [ "$rc" = 0 ]; then ok "annulus --closed: closed rings (first node repeated)"; else bad "annulus --closed: closed rings"; fi
check "generate annulus --seam" 0 $G annulus --seam --nangular 8 --nrings 3 -o "$TMP/seam.json"
check "generate annulus (default)" 0 $G annulus --nangular 8 --nrings 3 --deploy-angle 80 --deploy-steps 5 -o "$TMP/closed2.json"
run python3 -c 'import json, sys
d, c, e = (json.load(open(a)) for a in sys.argv[1:4])
assert not any(c[0] == c[-1] for c in d["curves"]) and len(d["nodes"]) == 3 * 8 + 6
assert c["curves"] == e["curves"] and c["nodes"] == e["nodes"] and c["offsets"] == e["offsets"]' "$TMP/seam.json" "$TMP/closed.json" "$TMP/closed2.json"
if [ "$rc" = 0 ]; then ok "annulus: closed rings by default (= --closed), --seam cuts them with stubs"; else bad "annulus: closed rings by default, --seam cuts them"; fi
check "deploy the closed annulus with its defaults" 0 "$TOOL" deploy "$TMP/closed.json" -o "$TMP/closed_dep"
run python3 -c 'import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
E = [float(r["energy"]) for r in rows]; T = [float(r["torque"]) for r in rows]
assert len(rows) == 6 and all(r["stable"] == "true" for r in rows[1:]), rows
assert E[0] < 1e-20 and all(E[i + 1] > E[i] for i in range(5)), E
# past the first step: energy and torque change smoothly (second differences small against the
# first; a jump to another branch would change them by their own size)
for v in (E, T):
    d1 = [v[i + 1] - v[i] for i in range(1, 5)]; d2 = [d1[i + 1] - d1[i] for i in range(3)]
    assert max(abs(x) for x in d2) < 0.4 * max(abs(x) for x in d1), (v, d1, d2)' "$TMP/closed_dep/deployment.csv"
if [ "$rc" = 0 ]; then ok "closed annulus: energy rising, energy and torque smooth"; else bad "closed annulus: energy and torque smooth"; fi
check "optimize the closed annulus (onto its deployed state, 2 iterations)" 0 "$TOOL" optimize "$TMP/closed.json" \
    --target "$TMP/closed_dep/deployed.json" --max-iterations 2 -o "$TMP/closed_opt"
run python3 -c 'import json, sys
d = json.load(open(sys.argv[1]))
assert sum(c[0] == c[-1] for c in d["curves"]) == 3
assert open(sys.argv[2]).read().count("<path id=\"inner_A") == 3' "$TMP/closed_opt/optimized.json" "$TMP/closed_opt/cut.svg"
if [ "$rc" = 0 ]; then ok "optimize: the rings stay closed, cut.svg cuts them (an inner loop each)"; else bad "optimize: closed rings"; fi
check "layout: closed rings" 0 "$TOOL" layout "$TMP/closed.json" -o "$TMP/closed.svg"
[ "$(grep -c '<path id="inner_A' "$TMP/closed.svg")" = 3 ] && ok "layout: 3 rings, an inner loop each" || bad "layout: 3 rings, an inner loop each"
check_error "generate: --closed and --seam" 2 "options '--closed' and '--seam' (or '--seam-stub') exclude each other" $G annulus --closed --seam $o
check_error "generate: --closed and --seam-stub" 2 "exclude each other" $G annulus --closed --seam-stub 0.1 $o
check_error "generate: --closed and --rhombic" 2 "option '--closed': the rhombic annulus has spirals, not rings" $G annulus --closed --rhombic $o

echo "cli: generate: the side the design buckles to"
# a small buckling lattice (the rbf edit of examples/designs/lattice_rbf.json): --deploy-down is
# stored as the file's perturbation (-1/1000 of the layout's diagonal) and deploy follows it (with
# its default fixed steps: adaptive steps locate its critical point earlier, where the mode
# oriented up leads to the mirror image, a known limitation noted in include/cshell/deploy.h).
for side in up down; do
    check "generate --deploy-$side" 0 $G lattice --nx 5 --ny 5 --dx 0.07 --dy 0.07 --control-points 2 \
        --edit rbf:strength=0.05,extent=0.12 --deploy-angle 80 --deploy-steps 3 --deploy-$side -o "$TMP/side_$side.json"
    check "deploy the --deploy-$side design with its defaults" 0 "$TOOL" deploy "$TMP/side_$side.json" -o "$TMP/side_$side"
done
run python3 -c 'import json, math, sys
up, down = (json.load(open(sys.argv[1] + "/side_%s.json" % s)) for s in ("up", "down"))
p = up["deployment"]["perturbation"]
xy = up["nodes"]
d = math.hypot(*(max(q[c] for q in xy) - min(q[c] for q in xy) for c in (0, 1)))
assert abs(p - 1e-3 * d) < 1e-12 and down["deployment"]["perturbation"] == -p, (p, d, down["deployment"])
# joint 0 (a corner; its position the first entries of the state q) sits below the pinned centre
# when the interior buckles up, above it when down, by the same height (mirror images)
zu, zd = (json.load(open(sys.argv[1] + "/side_%s/deployed.json" % s))["state"]["q"][2] for s in ("up", "down"))
assert zu < -0.01 and abs(zu + zd) < 1e-6 * abs(zu), (zu, zd)' "$TMP"
if [ "$rc" = 0 ]; then ok "generate --deploy-up/--deploy-down: mirror deployments"; else bad "generate --deploy-up/--deploy-down: mirror deployments"; fi
echo "cli: generate: files (exit 4)"
run "$TOOL" generate lattice -o "$TMP/no/such/dir/d.json"
if [ "$rc" = 4 ] && [ "$(grep -c '^cshell: ' "$ERR")" = 1 ] && grep -q '^cshell: .*no/such/dir/d.json' "$ERR"; then ok "generate: output directory missing: exit 4, one error line"
else bad "generate: output directory missing (exit $rc)"; fi
no_temp_files "$TMP" "the generate outputs"
