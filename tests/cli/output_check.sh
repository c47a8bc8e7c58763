# The output directory checked before any computation (cs_atomic_dir_check, docs/cli.md "Output
# directories"): every command that writes a directory after a long run fails at once on one it
# could not replace (a file, one holding a subdirectory, a missing parent) with exit code 4 and one
# error line, before any progress line (check_error allows none but `solve:` lines; `states` and
# `optimize` print theirs on stdout, checked empty) and leaving no staging directory. Sourced by
# tests/cli/run.sh (uses its TOOL, TMP, OUT, run, check, check_error, ok, bad, no_temp_files).

echo "cli: output directories checked before the computation"
OC=$TMP/outcheck
mkdir -p "$OC/holds/sub" "$OC/sweep/parts2/sub"
echo "a file" >"$OC/afile"
"$TOOL" generate lattice --nx 4 --ny 4 --dx 0.08 --dy 0.08 --deploy-angle 60 --deploy-steps 4 \
    --edit "mobius:height=0.1" -o "$OC/lattice.json" >/dev/null 2>&1
"$TOOL" kit "$OC/lattice.json" --linear-parts 3 --angular-parts 2 --end-parts 1 -o "$OC/kit" >/dev/null 2>&1
"$TOOL" kit examples/kit/ortho/dome_grid.json --linear-parts 4 --end-parts 2 --angular-parts 3 -o "$OC/kitg" >/dev/null 2>&1
[ -f "$OC/kit/kit.json" ] && [ -f "$OC/kitg/kit.json" ] && ok "output check: the kits to project onto" ||
    bad "output check: the kits to project onto"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >"$OC/target.obj"

# out_fails NAME CMD... (-o last): the three bad directories, each refused at once
out_fails() {
    what=$1; shift
    check_error "$what: -o a file" 4 "afile: not a directory" "$@" "$OC/afile"
    [ ! -s "$OUT" ] || bad "$what: -o a file: nothing on stdout"
    check_error "$what: -o holding a subdirectory" 4 "holds the directory 'sub'" "$@" "$OC/holds"
    [ ! -s "$OUT" ] || bad "$what: -o holding a subdirectory: nothing on stdout"
    check_error "$what: -o in a missing directory" 4 "cannot create the output directory" "$@" "$OC/no/such"
    [ ! -s "$OUT" ] || bad "$what: -o in a missing directory: nothing on stdout"
}
out_fails "kit" "$TOOL" kit "$OC/lattice.json" --linear-parts 3 --angular-parts 2 --end-parts 1 --stage1-iterations 5 -o
out_fails "kit (orthogonal)" "$TOOL" kit examples/kit/ortho/dome_grid.json examples/kit/ortho/saddle_grid.json \
    --linear-parts 4 --stage1-iterations 5 -o
out_fails "kit --project" "$TOOL" kit --project "$OC/lattice.json" --kit "$OC/kit/kit.json" -o
out_fails "kit (orthogonal) --project" "$TOOL" kit --project examples/kit/ortho/saddle_grid.json --kit "$OC/kitg/kit.json" -o
out_fails "states" "$TOOL" states examples/designs/lattice_rbf.json --angle 75 -o
out_fails "optimize" "$TOOL" optimize examples/designs/lattice_rbf.json --target "$OC/target.obj" -o
out_fails "inverse" "$TOOL" inverse examples/inverse/dome.json --rows 5 --cols 5 -o

# --sweep: its directory must be a directory or creatable; in it the tables must be writable and every
# parts<M>/ to compute replaceable, while one that --resume keeps is left alone
check_error "kit --sweep: -o a file" 4 "afile: not a directory" "$TOOL" kit "$OC/lattice.json" --sweep 2,3 -o "$OC/afile"
check_error "kit --sweep: -o in a missing directory" 4 "cannot create the output directory" \
    "$TOOL" kit "$OC/lattice.json" --sweep 2,3 -o "$OC/no/such"
check_error "kit --sweep: a parts<M>/ holding a subdirectory" 4 "parts2: holds the directory 'sub'" \
    "$TOOL" kit "$OC/lattice.json" --sweep 2,3 -o "$OC/sweep"
check_error "kit (orthogonal) --sweep: a parts<M>/ holding a subdirectory" 4 "parts2: holds the directory 'sub'" \
    "$TOOL" kit examples/kit/ortho/dome_grid.json --sweep 3,2 -o "$OC/sweep"
mkdir "$OC/sweep/sweep.png"
check_error "kit --sweep: sweep.png a directory" 4 "sweep.png" "$TOOL" kit "$OC/lattice.json" --sweep 4 -o "$OC/sweep"
rmdir "$OC/sweep/sweep.png"
# a count --resume keeps (its row in sweep.csv, its kit.json there) is not replaced, so not checked
printf '%s\n%s\n' "linear_parts,angular_parts,end_parts,pieces,F_start,F_kit,max_deviation,mean_deviation,mean_jaccard,stage1_iterations,stage2_iterations,seconds,status" \
    "2,5,2,32,,,0.01,0.01,1,0,0,1,ok" >"$OC/sweep/sweep.csv"
echo '{}' >"$OC/sweep/parts2/kit.json"
check "kit --sweep --resume: the kept count's directory is not checked" 0 \
    "$TOOL" kit "$OC/lattice.json" --sweep 2 --resume -o "$OC/sweep"
grep -q "^kit: sweep: 2 linear parts already in $OC/sweep/sweep.csv (--resume)\$" "$ERR" &&
    [ -d "$OC/sweep/parts2/sub" ] && ok "kit --sweep --resume: kept parts2/ as it was" || bad "kit --sweep --resume: kept parts2/ as it was"
check_error "kit --sweep --resume: a count to compute is checked" 4 "parts2: holds the directory 'sub'" \
    "$TOOL" kit "$OC/lattice.json" --sweep 2 --resume --end-parts 1 -o "$OC/sweep"
no_temp_files "$OC" "the checked directories"
