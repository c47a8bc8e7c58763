# Command-line tests of what every subcommand refuses alike (repeated options, empty values, two
# outputs on one file) and of outputs that are not regular files (docs/cli.md).
# Sourced by tests/cli/run.sh (uses its TOOL, TMP, check, check_error, check_file, json_ok).

echo "cli: strict options (every subcommand)"
S="examples/cantilever.json"; L="examples/linkages/fan_grid.json"; D="examples/designs/ring.json"
check_error "solve: -o twice" 2 "solve: option '--output' given twice" "$TOOL" solve $S -o "$TMP/s1.json" -o "$TMP/s2.json"
check_error "solve: --png twice" 2 "option '--png' given twice" "$TOOL" solve $S -o "$TMP/s1.json" --png "$TMP/a.png" --png "$TMP/b.png"
check_error "solve: --tolerance twice" 2 "option '--tolerance' given twice" "$TOOL" solve $S -o "$TMP/s1.json" --tolerance 1e-6 --tolerance=1e-7
check_error "deploy: --angle twice" 2 "deploy: option '--angle' given twice" "$TOOL" deploy $L --angle 50 --angle 60 -o "$TMP/d1"
check_error "deploy: -o twice" 2 "option '--output' given twice" "$TOOL" deploy $L -o "$TMP/d1" --output "$TMP/d2"
check_error "deploy: --up twice" 2 "option '--up' given twice" "$TOOL" deploy $L --up --up -o "$TMP/d1"
check_error "layout: --widen twice" 2 "layout: option '--widen' given twice" "$TOOL" layout $D -o "$TMP/x.svg" --widen 1 --widen 2
check_error "layout: --csv twice" 2 "option '--csv' given twice" "$TOOL" layout $D -o "$TMP/x.svg" --csv "$TMP/a.csv" --csv "$TMP/b.csv"
check_error "generate: -o twice" 2 "generate: option '--output' given twice" "$TOOL" generate lattice -o "$TMP/g1.json" -o "$TMP/g2.json"
check_error "solve: empty -o" 2 "solve: option '--output': the value is empty" "$TOOL" solve $S -o ''
check_error "solve: empty --png=" 2 "option '--png': the value is empty" "$TOOL" solve $S -o "$TMP/s1.json" --png=
check_error "deploy: empty -o" 2 "deploy: option '--output': the value is empty" "$TOOL" deploy $L -o ''
check_error "deploy: empty --section" 2 "option '--section': the value is empty" "$TOOL" deploy tests/data/elasticrods/nonuniform_linkage.obj --section '' --angle 30 -o "$TMP/d1"
check_error "layout: empty --csv" 2 "layout: option '--csv': the value is empty" "$TOOL" layout $D -o "$TMP/x.svg" --csv ''
check_error "generate: empty -o" 2 "generate: option '--output': the value is empty" "$TOOL" generate lattice -o ''
check_error "solve: -o and --png on one file" 2 "options '-o' and '--png' name the same file" "$TOOL" solve $S -o "$TMP/same" --png "$TMP/same"
mkdir -p "$TMP/sub"
check_error "solve: the same file through another path" 2 "name the same file" "$TOOL" solve $S -o "$TMP/sub/../same" --png "$TMP/same"
[ ! -e "$TMP/same" ] && ok "solve: nothing written when two outputs collide" || bad "solve: nothing written when two outputs collide"
check_error "layout: -o and --csv on one file" 2 "options '-o' and '--csv' name the same file" "$TOOL" layout $D -o "$TMP/c.svg" --csv "$TMP/c.svg"
check_error "layout: --csv over the design" 2 "option '--csv' would overwrite the design" "$TOOL" layout $D -o "$TMP/c.svg" --csv "$D"
check_error "solve: --png over the scenario" 2 "option '--png' would overwrite the scenario" "$TOOL" solve $S -o "$TMP/s1.json" --png ./$S

echo "cli: outputs that are not regular files"
check "solve -o /dev/null" 0 "$TOOL" solve $S -o /dev/null
[ -c /dev/null ] && ok "/dev/null is still a character device" || bad "/dev/null replaced"
check_error "solve -o /dev/full" 4 "/dev/full: write failed: No space left on device" "$TOOL" solve $S -o /dev/full
check_error "solve --png /dev/full" 4 "/dev/full: write failed: No space left on device" "$TOOL" solve $S -o /dev/null --png /dev/full
check_error "layout --csv /dev/full" 4 "/dev/full: write failed: No space left on device" "$TOOL" layout $D -o "$TMP/full.svg" --csv /dev/full
ln -s /dev/full "$TMP/disk_full.svg"
check_error "layout: a full disk under the SVG writer" 4 "disk_full.svg: write failed: No space left on device" "$TOOL" layout $D -o "$TMP/disk_full.svg"
[ -c /dev/full ] && [ -L "$TMP/disk_full.svg" ] && ok "/dev/full and the link to it are untouched" || bad "/dev/full or its link replaced"
rm -f "$TMP/disk_full.svg"
run "$TOOL" solve $S -o /dev/stdout
if [ "$rc" = 0 ] && python3 -c 'import json,sys; json.load(sys.stdin)' <"$OUT"; then ok "-o /dev/stdout (a file) writes the result there"
else bad "-o /dev/stdout"; fi
rc=$("$TOOL" solve $S -o /dev/stdout 2>/dev/null | python3 -c 'import json,sys; json.load(sys.stdin)' && echo 0)
[ "$rc" = 0 ] && ok "-o /dev/stdout (a pipe) writes the result into it" || bad "-o /dev/stdout (a pipe)"
mkfifo "$TMP/fifo"
check_error "FIFO without a reader: an error, no hang" 4 "a FIFO that no process reads" "$TOOL" solve $S -o "$TMP/fifo"
cat "$TMP/fifo" >"$TMP/from_fifo.json" &
reader=$!
check "FIFO with a reader" 0 "$TOOL" solve $S -o "$TMP/fifo"
wait $reader
check_file "the reader got the result" json_ok "$TMP/from_fifo.json"
[ -p "$TMP/fifo" ] && ok "the FIFO is still a FIFO" || bad "the FIFO was replaced"
rm -f "$TMP/fifo"
python3 -c 'import socket,sys; s = socket.socket(socket.AF_UNIX); s.bind(sys.argv[1])' "$TMP/sock"
check_error "socket: refused" 4 "sock: is a socket, not a regular file: refusing to replace it" "$TOOL" solve $S -o "$TMP/sock"
[ -S "$TMP/sock" ] && ok "the socket is still a socket" || bad "the socket was replaced"
rm -f "$TMP/sock"
if [ "$(id -u)" = 0 ] && mknod "$TMP/nulldev" c 1 3 2>/dev/null && mknod "$TMP/blockdev" b 7 200 2>/dev/null; then
    check "a character device node: written in place" 0 "$TOOL" solve $S -o "$TMP/nulldev" --png "$TMP/nulldev.png"
    [ -c "$TMP/nulldev" ] && ok "the device node is still a device" || bad "the device node was replaced by a file"
    check_error "a block device node: refused" 4 "blockdev: is a block device, not a regular file" "$TOOL" solve $S -o "$TMP/blockdev"
    [ -b "$TMP/blockdev" ] && ok "the block device is still a block device" || bad "the block device was replaced"
    rm -f "$TMP/nulldev" "$TMP/blockdev" "$TMP/nulldev.png"
else
    ok "device nodes of our own skipped (not root, or no mknod here)"
fi
echo "old" >"$TMP/real.json"
ln -s real.json "$TMP/link.json"
check "output through a symbolic link" 0 "$TOOL" solve $S -o "$TMP/link.json"
if [ -L "$TMP/link.json" ] && json_ok "$TMP/real.json"; then ok "the link stays, the file it names is replaced"
else bad "output through a symbolic link"; fi
rm -f "$TMP/link.json" "$TMP/real.json"

echo "cli: absurd geometry and sizes"
far() { python3 -c 'import json,sys; d = json.load(open(sys.argv[1])); exec(sys.argv[3]); json.dump(d, open(sys.argv[2], "w"))' "$D" "$@"; }
far "$TMP/far6.json" 'd["nodes"][5][1] = 1e6'
check_error "layout: a node 1e6 m away" 3 "far6.json: nodes[5]: [-0.106066, 1e+06] is 1e+06 m from its nearest neighbour on a curve (node 12), more than 1000 times the design's median node spacing" "$TOOL" layout "$TMP/far6.json" -o "$TMP/far.svg"
far "$TMP/far15.json" 'd["nodes"][5][1] = 1e15'
check_error "layout: a node 1e15 m away" 3 "far15.json: nodes[5]: [-0.106066, 1e+15] is more than 1e+09 times the design's median node spacing" "$TOOL" layout "$TMP/far15.json" -o "$TMP/far.svg"
check_error "deploy: a node 1e6 m away" 3 "far6.json: nodes[5]" "$TOOL" deploy "$TMP/far6.json" -o "$TMP/far_out"
far "$TMP/off.json" 'd["offsets"][3][0] = 9.2e18'
check_error "layout: an offset of 9.2e18 m" 3 "off.json: offsets[3][0]: 9.2e+18 m is more than 1000 times the design's median node spacing" "$TOOL" layout "$TMP/off.json" -o "$TMP/far.svg"
check_error "layout: --widen 1e6" 2 "layout: option '--widen': the widening 1e+06 mm is more than 10 times the beam width (8 mm)" "$TOOL" layout $D -o "$TMP/far.svg" --widen 1e6
check "layout: --widen at 10 beam widths" 0 "$TOOL" layout $D -o "$TMP/wide.svg" --widen 80 --hole-diameter 3
check_error "layout: hole wider than the beam (exit 2)" 2 "layout: option '--hole-diameter': the 9 mm hole does not fit in the beam" "$TOOL" layout $D -o "$TMP/far.svg" --hole-diameter 9
check_error "layout: a gap wider than the sheet" 2 "option '--gap': the gap 700 mm must be >= 0 and at most the sheet width (600 mm)" "$TOOL" layout $D -o "$TMP/far.svg" --gap 700
[ ! -e "$TMP/far.svg" ] && ok "layout: nothing written for absurd geometry" || bad "layout: nothing written for absurd geometry"
check_error "generate: 10000 x 10000 lattice" 2 "generate: lattice: lattice: 10000 x 10000 grid points give 100000000 nodes and 199980000 segments; a layout has at most 10000 nodes and 20000 segments" "$TOOL" generate lattice --nx 10000 --ny 10000 -o "$TMP/huge.json"
check_error "generate: annulus beyond the bound" 2 "annulus: 1000 joints on each of 100 rings give 100000 nodes" "$TOOL" generate annulus --nangular 1000 --nrings 100 -o "$TMP/huge.json"
check_error "generate: ring beyond the bound" 2 "ring: 1000 copies" "$TOOL" generate ring --copies 1000 -o "$TMP/huge.json"

echo "cli: messages name the cause"
check_error "deploy: a scenario is neither linkage nor design" 3 "cantilever.json: format: unsupported format 'cshell.scenario/1' (expected 'cshell.linkage/1' or 'cshell.design/1')" "$TOOL" deploy $S -o "$TMP/d1"
sed 's/"value": \[0, 0, -3\]/"value": [0, 0, -1e150]/' $S >"$TMP/f150.json"
check_error "solve --png: a force of 1e150 N" 3 "f150.json: rods[0].loads[0].value: |F| = 1e+150 N is too large for rod 'strip': more than 1000 times its smallest axial stiffness" "$TOOL" solve "$TMP/f150.json" -o "$TMP/f150.result.json" --png "$TMP/f150.png"
[ ! -e "$TMP/f150.result.json" ] && [ ! -e "$TMP/f150.png" ] && ok "solve: nothing written for a load too large" || bad "solve: outputs written for a load too large"
sed 's/"value": \[0, 0, -3\]/"value": [0, 0, -1e200]/' $S >"$TMP/f200.json"
check_error "solve: a force of 1e200 N is not 'ok after 0 iterations'" 3 "rods[0].loads[0].value: |F| = 1e+200 N is too large" "$TOOL" solve "$TMP/f200.json" -o "$TMP/x.json"
sed 's/"to": \[1, 0, 0\]/"to": [1e300, 0, 0]/' $S >"$TMP/end300.json"
check_error "solve: a rod end at 1e300" 3 "end300.json: rods[0].line: vertex 1 of rod 'strip' has x = 2.5e+298 m, beyond the ±1e+100 m allowed for coordinates" "$TOOL" solve "$TMP/end300.json" -o "$TMP/x.json"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 1 -110\n' >"$TMP/neg.obj"
check_error "deploy: OBJ relative index as written" 3 "neg.obj:5: vertex index -110 is out of range (3 vertices before this line)" "$TOOL" deploy "$TMP/neg.obj" --section tests/data/elasticrods/cross_sections/Rectangle.json --angle 30 -o "$TMP/d1"
