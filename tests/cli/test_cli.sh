#!/usr/bin/env bash
# tests/cli/test_cli.sh SVAM_BINARY CASE — the svam command as users and slicers see it.
# Exit 0 pass, 1 fail, 77 skip (a checker such as prusa-slicer is missing).
set -u
svam="$1"; case_name="$2"
tmp="${SVAM_TEST_TMP:-/tmp}/cli-$case_name"
rm -rf "$tmp"; mkdir -p "$tmp"
fail() { echo "FAIL $case_name: $*" >&2; exit 1; }

demo() {  # a demo run shared by several cases (4 layers keeps it quick)
  "$svam" generate --tolerance 0 --layers 4 -q -o "$tmp/demo" || fail "demo run failed"
}
one_line() {  # $tmp/err holds exactly one line, naming $2 (a grep pattern); $1 says what ran
  [ "$(wc -l < "$tmp/err")" = 1 ] || fail "$1: not one line: $(cat "$tmp/err")"
  grep -q -- "$2" "$tmp/err" || fail "$1: message: $(cat "$tmp/err")"
}
save_outputs() { cp "$tmp/demo/material_1.stl" "$tmp/before_1.stl"; cp "$tmp/demo/report.json" "$tmp/before.json"; }
# after a run into $tmp/demo that could not write (exit status $1): exit 3, one line
# saying $2, the outputs save_outputs kept unchanged, no temporaries left
check_write_failure() {
  [ "$1" = 3 ] || fail "exit $1: $(cat "$tmp/err")"
  one_line "write failure" "$2"
  cmp "$tmp/before_1.stl" "$tmp/demo/material_1.stl" || fail "material_1 changed"
  cmp "$tmp/before.json" "$tmp/demo/report.json" || fail "report changed"
  ls "$tmp/demo" | grep -q -e tmp- -e bak- && fail "temporary files left behind: $(ls "$tmp/demo")"
  true
}

cube_obj() {  # cube_obj FILE X0 Y0 Z0 SIDE: a closed cube with outward triangles
  local x0=$2 y0=$3 z0=$4 s=$5
  local x1=$((x0 + s)) y1=$((y0 + s)) z1=$((z0 + s))
  cat >"$1" <<OBJ
v $x0 $y0 $z0
v $x1 $y0 $z0
v $x1 $y1 $z0
v $x0 $y1 $z0
v $x0 $y0 $z1
v $x1 $y0 $z1
v $x1 $y1 $z1
v $x0 $y1 $z1
f 1 3 2
f 1 4 3
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 4 8 7
f 4 7 3
f 1 5 8
f 1 8 4
f 2 3 7
f 2 7 6
OBJ
}

case "$case_name" in
cli_version_matches_library)
  out=$("$svam" --version) || fail "--version failed"
  [[ "$out" =~ ^svam\ [0-9]+\.[0-9]+\.[0-9]+$ ]] || fail "unexpected version line: $out"
  ;;
cli_generate_demo_writes_meshes_report_and_inputs)
  demo
  for f in material_1.stl material_2.stl report.json inputs/outline.stl inputs/component_1.stl; do
    [ -s "$tmp/demo/$f" ] || fail "missing $f"
  done
  ls "$tmp/demo" | grep -q tmp- && fail "temporary files left behind"
  grep -q '"stretch"' "$tmp/demo/report.json" || fail "report has no stretch factor"
  grep -q '"f_c_hz"' "$tmp/demo/report.json" || fail "report has no f_c"
  ;;
cli_generate_outputs_pass_svam_check)
  # The OBJ outputs carry the exact double coordinates the pipeline checked; the binary
  # STLs are their float32 rounding (see the README on float32).
  "$svam" generate --tolerance 0 --layers 4 -q --format obj -o "$tmp/demo" || fail "demo run failed"
  "$svam" check "$tmp/demo/material_1.obj" "$tmp/demo/material_2.obj" || fail "svam check finds defects"
  ;;
cli_generate_outputs_pass_admesh)
  command -v admesh >/dev/null || exit 77
  demo
  for k in 1 2; do
    out=$(admesh "$tmp/demo/material_$k.stl" 2>&1)
    # topology after float32 rounding: nothing to stitch, flip or fill. (Slivers thinner
    # than a float step may round to "degenerate facets"; see README, float32.)
    echo "$out" | grep -qE "Edges fixed +: +0" || fail "admesh had to fix edges of material_$k"
    echo "$out" | grep -qE "Backwards edges +: +0" || fail "admesh found backwards edges in material_$k"
    echo "$out" | grep -qE "Facets added +: +0" || fail "admesh had to add facets to material_$k"
  done
  ;;
cli_prusa_slicer_accepts_material_meshes)
  command -v prusa-slicer >/dev/null || exit 77
  demo
  for k in 1 2; do
    # slice each material on its own; a slicer refuses broken meshes
    timeout 300 prusa-slicer --export-gcode --center 100,100 -o "$tmp/m$k.gcode" \
      "$tmp/demo/material_$k.stl" >"$tmp/slicer$k.log" 2>&1 || { cat "$tmp/slicer$k.log" >&2; fail "prusa-slicer refused material_$k"; }
    [ -s "$tmp/m$k.gcode" ] || fail "no G-code for material_$k"
    grep -q "^G1" "$tmp/m$k.gcode" || fail "G-code for material_$k has no moves"
  done
  ;;
cli_generate_is_byte_identical_when_rerun)
  "$svam" generate --tolerance 0 --layers 4 -q -o "$tmp/a" || fail "run a"
  "$svam" generate --tolerance 0 --layers 4 -q -o "$tmp/b" || fail "run b"
  cmp "$tmp/a/material_1.stl" "$tmp/b/material_1.stl" || fail "material_1 differs"
  cmp "$tmp/a/material_2.stl" "$tmp/b/material_2.stl" || fail "material_2 differs"
  ;;
cli_bad_option_is_one_line_and_exit_2)
  "$svam" generate --tolerance 0 --layers zero -o "$tmp/x" 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "exit $rc"
  [ "$(wc -l < "$tmp/err")" = 1 ] || fail "not one line: $(cat "$tmp/err")"
  grep -q -- "--layers" "$tmp/err" || fail "message does not name --layers"
  "$svam" generate --fill 2 -o "$tmp/x" 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "fill 2: exit $rc"
  grep -q "fill" "$tmp/err" || fail "message does not name the fill factor"
  [ -e "$tmp/x/material_1.stl" ] && fail "wrote output after a bad option"
  for bad in -0.1 nan inf; do
    "$svam" generate --tolerance "$bad" -o "$tmp/x" 2>"$tmp/err"; rc=$?
    [ "$rc" = 2 ] || fail "tolerance $bad: exit $rc"
    grep -q "tolerance" "$tmp/err" || fail "tolerance $bad: message does not name it: $(cat "$tmp/err")"
  done
  "$svam" generate --tolerance -o "$tmp/x" 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "--tolerance without a value: exit $rc"
  [ -e "$tmp/x/material_1.stl" ] && fail "wrote output after a bad option"
  true
  ;;
cli_every_generate_option_refuses_a_bad_value_naming_it_and_writes_nothing)
  # each option given a value it cannot take: exit 2, one line naming the option, no
  # output directory; then the rarer output paths on two cubes: OBJ, doubles, the field
  # rule of the levels, no final check, verbose
  cube_obj "$tmp/a.obj" 0 0 0 2
  cube_obj "$tmp/c.obj" 6 0 0 2
  while read -r opt val; do
    "$svam" generate "$opt" "$val" "$tmp/a.obj" "$tmp/c.obj" -o "$tmp/bad" 2>"$tmp/err"; rc=$?
    [ "$rc" = 2 ] || fail "$opt $val: exit $rc: $(cat "$tmp/err")"
    [ "$(wc -l < "$tmp/err")" = 1 ] || fail "$opt $val: not one line: $(cat "$tmp/err")"
    grep -q -e "$opt" -e "${opt#--}" "$tmp/err" || fail "$opt $val: not named in: $(cat "$tmp/err")"
    [ ! -e "$tmp/bad" ] || fail "$opt $val: left $tmp/bad"
  done <<'OPTS'
--max-seconds -1
--max-memory lots
--max-tets 10
--levels stairs
--format ply
--repair everything
--quality q
--min-wall x
--frequency 5GHz
--mesh-size -
--spacing abc
--box-scale two
--eps1 air
OPTS
  "$svam" generate --no-such-option "$tmp/a.obj" -o "$tmp/bad" 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] && grep -q -- "--no-such-option" "$tmp/err" || fail "unknown option: exit $rc: $(cat "$tmp/err")"
  "$svam" generate "$tmp/a.obj" "$tmp/c.obj" -o 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "-o without a value: exit $rc"
  "$svam" generate --tolerance 0 --layers 2 --levels field --format obj --doubles --no-check -v \
    "$tmp/a.obj" "$tmp/c.obj" -o "$tmp/obj" 2>"$tmp/err" || fail "obj run: $(cat "$tmp/err")"
  for k in 1 2; do
    [ -s "$tmp/obj/material_$k.obj" ] || fail "no material_$k.obj"
    "$svam" check "$tmp/obj/material_$k.obj" >/dev/null || fail "material_$k.obj is not a valid solid"
  done
  grep -q '"levels": "field"' "$tmp/obj/report.json" || fail "report does not say the field rule: $(grep levels "$tmp/obj/report.json")"
  ;;
cli_cells_check_and_boolean_refuse_bad_usage_with_exit_2_and_take_their_options)
  # each refusal exits 2 with a message and writes nothing; then the options themselves
  cube_obj "$tmp/a.obj" 0 0 0 2
  cube_obj "$tmp/c.obj" 6 0 0 2
  cube_obj "$tmp/d.obj" 1 1 1 2
  expect2() { "$@" >"$tmp/out" 2>"$tmp/err"; rc=$?; [ "$rc" = 2 ] || fail "$*: exit $rc: $(cat "$tmp/err")"; [ -s "$tmp/err" ] || fail "$*: no message"; }
  expect2 "$svam" cells --spacing -1 "$tmp/a.obj" "$tmp/c.obj" -o "$tmp/cells"
  expect2 "$svam" cells --box-scale x "$tmp/a.obj" "$tmp/c.obj" -o "$tmp/cells"
  expect2 "$svam" cells --max-sites 0 "$tmp/a.obj" "$tmp/c.obj" -o "$tmp/cells"
  expect2 "$svam" cells --bogus "$tmp/a.obj" "$tmp/c.obj" -o "$tmp/cells"
  expect2 "$svam" cells "$tmp/a.obj" "$tmp/c.obj"
  expect2 "$svam" cells "$tmp/a.obj" "$tmp/nothere.obj" -o "$tmp/cells"
  [ ! -e "$tmp/cells" ] || fail "a refused svam cells wrote $tmp/cells"
  expect2 "$svam" check
  expect2 "$svam" check --bogus "$tmp/a.obj"
  expect2 "$svam" check --repair all "$tmp/a.obj"
  expect2 "$svam" check --repair nonsense -o "$tmp/r.obj" "$tmp/a.obj"
  expect2 "$svam" check -o "$tmp/r.obj" "$tmp/a.obj" "$tmp/c.obj"
  expect2 "$svam" boolean "$tmp/a.obj" xor "$tmp/d.obj" -o "$tmp/x.obj"
  expect2 "$svam" boolean "$tmp/a.obj" union "$tmp/d.obj"
  expect2 "$svam" boolean "$tmp/a.obj" union "$tmp/d.obj" -o "$tmp/x.obj" --grid-step nan
  [ ! -e "$tmp/x.obj" ] && [ ! -e "$tmp/r.obj" ] || fail "a refused command wrote its output"
  "$svam" cells --spacing 0.5 --box-scale 4 --max-sites 200000 "$tmp/a.obj" "$tmp/c.obj" -o "$tmp/cells" \
    >/dev/null 2>"$tmp/err" || fail "cells with options: $(cat "$tmp/err")"
  [ -n "$(ls "$tmp/cells")" ] || fail "cells wrote nothing"
  "$svam" check --json --no-intersections -- "$tmp/a.obj" >"$tmp/j" || fail "check --json --no-intersections"
  grep -q '"solid":true' "$tmp/j" || fail "check --json: $(cat "$tmp/j")"
  "$svam" boolean "$tmp/a.obj" difference "$tmp/d.obj" -o "$tmp/x.obj" --grid-step 0.001 --no-check-inputs \
    >/dev/null || fail "boolean difference with a grid step"
  "$svam" check "$tmp/x.obj" >/dev/null || fail "the difference is not a valid solid"
  ;;
cli_missing_input_names_the_file_and_exit_2)
  "$svam" generate --shape "$tmp/nope.stl" "$tmp/nothere.stl" -o "$tmp/x" 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "exit $rc"
  grep -q "nothere.stl" "$tmp/err" || fail "message does not name the file: $(cat "$tmp/err")"
  ;;
cli_failed_run_leaves_earlier_outputs_untouched)
  demo
  cp "$tmp/demo/material_1.stl" "$tmp/before.stl"
  # an open component: drop the last triangle of a binary STL (count and size updated)
  python3 - "$tmp/demo/inputs/component_1.stl" "$tmp/open.stl" <<'PY' || fail "python"
import struct, sys
d = open(sys.argv[1], "rb").read()
n = struct.unpack("<I", d[80:84])[0]
open(sys.argv[2], "wb").write(d[:80] + struct.pack("<I", n - 1) + d[84:84 + 50 * (n - 1)])
PY
  "$svam" generate --shape "$tmp/demo/inputs/outline.stl" "$tmp/open.stl" \
    "$tmp/demo/inputs/component_2.stl" -o "$tmp/demo" 2>"$tmp/err"; rc=$?
  [ "$rc" = 1 ] || fail "exit $rc: $(cat "$tmp/err")"
  grep -q "component 1 (open.stl)" "$tmp/err" || fail "message does not name the component: $(cat "$tmp/err")"
  grep -q "boundary edges" "$tmp/err" || fail "message does not say the mesh is open"
  cmp "$tmp/before.stl" "$tmp/demo/material_1.stl" || fail "earlier output changed"
  ;;
cli_generate_from_files_with_obj_format_and_vtk)
  demo
  "$svam" generate --tolerance 0 --layers 2 -q --format obj --vtk "$tmp/field.vtk" --shape "$tmp/demo/inputs/outline.stl" \
    "$tmp/demo/inputs/component_1.stl" "$tmp/demo/inputs/component_3.stl" -o "$tmp/two" || fail "generate from files"
  [ -s "$tmp/two/material_1.obj" ] || fail "no OBJ"
  grep -q "^v " "$tmp/two/material_1.obj" || fail "OBJ has no vertices"
  grep -q "SCALARS u" "$tmp/field.vtk" || fail "VTK has no u"
  grep -q "cell" "$tmp/field.vtk" || fail "VTK has no cell id"
  ;;
cli_generate_3mf_slices_on_two_extruders)
  "$svam" generate --tolerance 0 --layers 4 -q --format 3mf -o "$tmp/demo" || fail "demo run failed"
  if command -v unzip >/dev/null; then unzip -tq "$tmp/demo/circuit.3mf" >/dev/null || fail "unzip -t"; fi
  command -v prusa-slicer >/dev/null || exit 77
  # exactly as a user would: no option but the file (the 3MF carries the printer)
  (cd "$tmp/demo" && timeout 300 prusa-slicer --export-gcode circuit.3mf) >"$tmp/slicer.log" 2>&1 \
    || { cat "$tmp/slicer.log" >&2; fail "prusa-slicer refused the 3MF"; }
  g=$(ls "$tmp/demo"/*.gcode 2>/dev/null | head -1)  # named after the object
  [ -s "$g" ] || fail "no G-code written"
  grep -q "^T0" "$g" || fail "no T0 in the G-code"
  grep -q "^T1" "$g" || fail "no T1 in the G-code"
  # both extruders print filament (material 1 on T0, material 2 on T1, ~equal volumes)
  used=$(sed -n 's/^; filament used \[mm\] = //p' "$g" | head -1)
  a=${used%%,*}; b=${used#*, }
  awk -v a="$a" -v b="$b" 'BEGIN { exit !(a > 0 && b > 0 && a / b > 0.5 && a / b < 2) }' \
    || fail "filament used per extruder: '$used' (want both > 0, in a ratio near 1)"
  ;;
cli_frequency_beyond_the_min_wall_is_exit_1_naming_both_and_writes_nothing)
  "$svam" generate --frequency 50e9 -o "$tmp/f" 2>"$tmp/err"; rc=$?
  [ "$rc" = 1 ] || fail "--frequency 50e9: exit $rc: $(cat "$tmp/err")"
  one_line frequency "50 GHz needs layers <= 0.474 mm.*< 0.4 mm min wall"
  [ ! -e "$tmp/f/report.json" ] || fail "a report was written"
  "$svam" generate --levels sideways -o "$tmp/f" 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "--levels sideways: exit $rc"
  one_line levels "levels wants equal or field"
  ;;
cli_limits_stop_with_exit_1_naming_the_limit_and_write_nothing)
  "$svam" generate --max-memory 1 -o "$tmp/x" 2>"$tmp/err"; rc=$?
  [ "$rc" = 1 ] || fail "max-memory: exit $rc: $(cat "$tmp/err")"
  one_line max-memory "memory limit (max_memory_mb) of 1 MiB.*would need about [0-9]* sites"
  "$svam" generate --max-seconds 0.000001 -o "$tmp/x" 2>"$tmp/err"; rc=$?
  [ "$rc" = 1 ] || fail "max-seconds: exit $rc: $(cat "$tmp/err")"
  one_line max-seconds "time limit (max_seconds) of 1e-06 s reached during .*, after [0-9.e-]* s"
  [ -z "$(ls -A "$tmp/x" 2>/dev/null)" ] || fail "files written: $(ls -A "$tmp/x")"
  for bad in "--max-seconds -1" "--max-seconds nan" "--max-seconds" "--max-memory 1.5" "--max-memory -3"; do
    "$svam" generate $bad 2>"$tmp/err"; rc=$?
    [ "$rc" = 2 ] || fail "$bad: exit $rc"
    one_line "$bad" "${bad%% *}"
  done
  "$svam" generate --help | grep -q -- "--max-memory MB" || fail "--help has no --max-memory"
  "$svam" generate --help | grep -q -- "--max-seconds S" || fail "--help has no --max-seconds"
  ;;
cli_output_under_a_regular_file_is_exit_3_naming_it)
  touch "$tmp/file"
  "$svam" generate --tolerance 0 --layers 2 -q -o "$tmp/file/out" 2>"$tmp/err"; rc=$?
  [ "$rc" = 3 ] || fail "exit $rc: $(cat "$tmp/err")"
  one_line "-o file/out" "$tmp/file exists and is not a directory"
  ;;
cli_read_only_output_directory_is_exit_3_and_keeps_earlier_outputs)
  # root writes through chmod: make the directory read-only with a private bind mount
  unshare -m true 2>/dev/null || exit 77
  demo
  save_outputs
  unshare -m bash -c 'mount --bind "$1" "$1" && mount -o remount,ro,bind "$1" || exit 77
    exec "$2" generate --tolerance 0 --layers 4 -q -o "$1"' _ "$tmp/demo" "$svam" 2>"$tmp/err"; rc=$?
  [ "$rc" = 77 ] && exit 77
  check_write_failure "$rc" "$tmp/demo/material_1.stl: cannot create a temporary file: Read-only file system"
  ;;
cli_full_device_is_exit_3_and_keeps_earlier_outputs)
  # material_2.stl is a link to /dev/full: svam writes a device in place, and it fills up
  [ -c /dev/full ] || exit 77
  demo
  save_outputs
  rm "$tmp/demo/material_2.stl"; ln -s /dev/full "$tmp/demo/material_2.stl"
  "$svam" generate --tolerance 0 --layers 4 -q -o "$tmp/demo" 2>"$tmp/err"; rc=$?
  check_write_failure "$rc" "$tmp/demo/material_2.stl: write failed: No space left on device"
  ;;
cli_usage_lists_commands_and_unknown_command_is_exit_2)
  "$svam" --help >"$tmp/out" || fail "--help failed"
  for c in generate check cells boolean export slice; do
    grep -qE "^  $c " "$tmp/out" || fail "--help does not list $c"
  done
  "$svam" 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "no command: exit $rc"
  grep -q "^usage: svam COMMAND" "$tmp/err" || fail "no command: no usage on stderr"
  "$svam" frobnicate 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "unknown command: exit $rc"
  [ "$(cat "$tmp/err")" = "svam: unknown command 'frobnicate' (try svam --help)" ] \
    || fail "unknown command message: $(cat "$tmp/err")"
  ;;
cli_boolean_of_two_cubes_has_exact_volumes_and_valid_results)
  # [0,2]^3 and [1,3]^3: intersection 1, union 8 + 8 - 1 = 15, difference 8 - 1 = 7,
  # exact because the corners lie on the snapping grid.
  cube_obj "$tmp/a.obj" 0 0 0 2; cube_obj "$tmp/b.obj" 1 1 1 2
  for spec in intersect:1 union:15 difference:7; do
    op=${spec%%:*}; vol=${spec#*:}
    "$svam" boolean "$tmp/a.obj" "$op" "$tmp/b.obj" -o "$tmp/$op.obj" >"$tmp/out" 2>"$tmp/err" \
      || fail "$op: $(cat "$tmp/err")"
    grep -q "^$tmp/$op.obj: [0-9]* triangles" "$tmp/out" || fail "$op: no summary: $(cat "$tmp/out")"
    "$svam" check "$tmp/$op.obj" >"$tmp/check" 2>&1 || fail "$op: svam check: $(cat "$tmp/check")"
    grep -q "valid solid" "$tmp/check" || fail "$op: result is not a valid solid"
    grep -qE "shells 1, volume $vol\$" "$tmp/check" || fail "$op: expected one shell of volume $vol: $(cat "$tmp/check")"
  done
  ;;
cli_boolean_bad_operation_or_open_input_is_a_clear_error)
  cube_obj "$tmp/a.obj" 0 0 0 2; cube_obj "$tmp/b.obj" 1 1 1 2
  "$svam" boolean "$tmp/a.obj" xor "$tmp/b.obj" -o "$tmp/x.obj" 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "xor: exit $rc"
  grep -q "unknown operation 'xor'" "$tmp/err" || fail "xor: message: $(cat "$tmp/err")"
  "$svam" boolean "$tmp/a.obj" union "$tmp/b.obj" --grid-step -1 -o "$tmp/x.obj" 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "grid step: exit $rc"
  grep -q -- "--grid-step '-1' is not a positive number" "$tmp/err" || fail "grid step: message: $(cat "$tmp/err")"
  "$svam" boolean "$tmp/a.obj" union "$tmp/nothere.obj" -o "$tmp/x.obj" 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "missing input: exit $rc"
  grep -q "nothere.obj" "$tmp/err" || fail "missing input: message does not name the file"
  grep -v "^f 2 7 6" "$tmp/b.obj" >"$tmp/open.obj"   # one triangle short: three boundary edges
  "$svam" boolean "$tmp/a.obj" union "$tmp/open.obj" -o "$tmp/x.obj" 2>"$tmp/err"; rc=$?
  [ "$rc" = 1 ] || fail "open input: exit $rc: $(cat "$tmp/err")"
  [ "$(wc -l <"$tmp/err")" = 1 ] || fail "open input: not one line: $(cat "$tmp/err")"
  grep -q "input B is open" "$tmp/err" || fail "open input: message does not say it is open: $(cat "$tmp/err")"
  [ -e "$tmp/x.obj" ] && fail "an output was written after an error"
  true
  ;;
cli_cells_of_two_cubes_partition_the_box_into_valid_solids)
  cube_obj "$tmp/a.obj" 0 0 0 1; cube_obj "$tmp/b.obj" 3 0 0 1
  "$svam" cells "$tmp/a.obj" "$tmp/b.obj" -o "$tmp/cells" >"$tmp/out" 2>"$tmp/err" || fail "cells: $(cat "$tmp/err")"
  grep -q "^svam cells: 2 cells" "$tmp/out" || fail "summary: $(cat "$tmp/out")"
  for k in 0 1; do
    "$svam" check "$tmp/cells/cell_$k.stl" >"$tmp/check" 2>&1 || fail "cell_$k: svam check: $(cat "$tmp/check")"
    grep -q "valid solid" "$tmp/check" || fail "cell_$k is not a valid solid"
  done
  # the cells partition the box: their volumes add up to the box's (rounding aside),
  # and each cell holds its component (unit cube) whole.
  python3 - "$tmp/cells/cells.json" <<'PY' || fail "cells.json: volumes do not partition the box"
import json, sys
c = json.load(open(sys.argv[1]))
b = c["box"]
box = (b[3] - b[0]) * (b[4] - b[1]) * (b[5] - b[2])
vols = [cell["volume"] for cell in c["cells"]]
assert len(vols) == 2 and all(v > 1 for v in vols), vols
assert abs(sum(vols) - box) <= 1e-9 * box, (sum(vols), box)
per = [cell["sites"] for cell in c["cells"]]
assert all(k > 0 for k in per) and sum(per) <= c["sites"], (per, c["sites"])
PY
  ;;
cli_cells_of_two_rotated_waveguides_are_valid_after_float32_rounding)
  # Two 20x4x2 mm rectangular waveguides, rotated about skew axes: their raw cells held
  # walls that float32 rounding (binary STL) folded into degenerate triangles, and `svam
  # cells` wrote them with exit 0. Every cell written must pass the exact check.
  python3 - "$tmp" <<'PY' || fail "cannot write the waveguides"
import math, sys
def box(fn, c, s, ax, ang):
    n = math.sqrt(sum(a * a for a in ax)); x, y, z = (a / n for a in ax)
    C, S = math.cos(ang), math.sin(ang); t = 1 - C
    R = [[t*x*x + C, t*x*y - S*z, t*x*z + S*y], [t*x*y + S*z, t*y*y + C, t*y*z - S*x],
         [t*x*z - S*y, t*y*z + S*x, t*z*z + C]]
    with open(fn, 'w') as f:
        for k in range(8):
            p = [(s[i] / 2) * (1 if (k >> i) & 1 else -1) for i in range(3)]
            f.write('v %.17g %.17g %.17g\n' % tuple(sum(R[i][j] * p[j] for j in range(3)) + c[i]
                                                   for i in range(3)))
        for a, b, c2, d in [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2),
                            (1, 3, 7, 5)]:
            f.write('f %d %d %d\nf %d %d %d\n' % (a + 1, b + 1, c2 + 1, a + 1, c2 + 1, d + 1))
box(sys.argv[1] + '/a.obj', [0, 0, 0], [20, 4, 2], [0.6229016948897019, 0.7417869892607294,
    0.7951935655656966], 2.827350851331151)
box(sys.argv[1] + '/b.obj', [0, 14, 1], [20, 4, 2], [0.7398985747399307, 0.922324996665417,
    0.029005228283614737], 1.3968679631343162)
PY
  "$svam" cells "$tmp/a.obj" "$tmp/b.obj" -o "$tmp/cells" >"$tmp/out" 2>"$tmp/err"; rc=$?
  [ "$rc" = 0 ] || fail "cells: exit $rc: $(cat "$tmp/err")"
  for k in 0 1; do
    "$svam" check "$tmp/cells/cell_$k.stl" >"$tmp/check" 2>&1 || fail "cell_$k: $(head -1 "$tmp/check")"
  done
  ;;
cli_cells_bad_option_or_missing_input_is_exit_2)
  cube_obj "$tmp/a.obj" 0 0 0 1; cube_obj "$tmp/b.obj" 3 0 0 1
  "$svam" cells --spacing -0.5 "$tmp/a.obj" "$tmp/b.obj" -o "$tmp/cells" 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "negative spacing: exit $rc"
  grep -q "^usage: svam cells" "$tmp/err" || fail "negative spacing: no usage"
  "$svam" cells "$tmp/a.obj" "$tmp/b.obj" 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "no -o: exit $rc"
  "$svam" cells "$tmp/a.obj" "$tmp/nothere.obj" -o "$tmp/cells" 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "missing input: exit $rc"
  grep -q "nothere.obj" "$tmp/err" || fail "missing input: message does not name the file"
  [ -e "$tmp/cells" ] && fail "an output directory was made after an error"
  true
  ;;
cli_check_repair_orients_a_flipped_cube_and_bad_repairs_are_exit_2)
  cube_obj "$tmp/c.obj" 0 0 0 2
  sed 's/^f 1 3 2$/f 1 2 3/' "$tmp/c.obj" >"$tmp/flip.obj"   # one bottom triangle inside out
  "$svam" check "$tmp/flip.obj" >"$tmp/out" 2>&1; rc=$?
  [ "$rc" = 1 ] || fail "flipped cube: exit $rc"
  grep -q "NOT a valid solid: 3 misoriented edges" "$tmp/out" || fail "flipped cube: $(head -1 "$tmp/out")"
  "$svam" check --repair orient -o "$tmp/fixed.obj" "$tmp/flip.obj" >"$tmp/out" 2>&1 || fail "repair: $(cat "$tmp/out")"
  "$svam" check "$tmp/fixed.obj" >"$tmp/out" 2>&1 || fail "repaired cube: $(cat "$tmp/out")"
  grep -q "valid solid" "$tmp/out" || fail "repaired cube is not a valid solid"
  grep -qE "shells 1, volume 8\$" "$tmp/out" || fail "repaired cube: $(cat "$tmp/out")"
  while IFS='|' read -r args says; do
    # shellcheck disable=SC2086
    "$svam" check $args 2>"$tmp/err" >/dev/null; rc=$?
    [ "$rc" = 2 ] || fail "check $args: exit $rc"
    [ "$(cat "$tmp/err")" = "svam check: $says" ] || fail "check $args: $(cat "$tmp/err")"
  done <<EOF2
--repair frob -o $tmp/x.obj $tmp/c.obj|unknown repair 'frob' (try svam check --help)
--repair weld=-1 -o $tmp/x.obj $tmp/c.obj|weld tolerance '-1' is not a positive number
--repair all $tmp/c.obj|--repair and -o OUT go together, with one FILE
--repair all -o $tmp/x.obj $tmp/c.obj $tmp/flip.obj|--repair and -o OUT go together, with one FILE
--json|no FILE given (try svam check --help)
--bogus $tmp/c.obj|unknown or incomplete option '--bogus' (try --help)
EOF2
  [ -e "$tmp/x.obj" ] && fail "a repair was written after a usage error"
  true
  ;;
cli_check_repair_all_unites_overlapping_cubes_and_fills_a_hole)
  cube_obj "$tmp/a.obj" 0 0 0 2
  cube_obj "$tmp/b.obj" 1 1 1 2
  { cat "$tmp/a.obj"; sed -e 's/^f \([0-9]*\) \([0-9]*\) \([0-9]*\)$/echo "f $((\1+8)) $((\2+8)) $((\3+8))"/e' "$tmp/b.obj"; } >"$tmp/two.obj"
  "$svam" check "$tmp/two.obj" >"$tmp/out" 2>&1; rc=$?
  [ "$rc" = 1 ] || fail "overlapping cubes: exit $rc"
  "$svam" check --repair all -o "$tmp/u.stl" "$tmp/two.obj" >"$tmp/out" 2>&1 || fail "repair all: $(cat "$tmp/out")"
  grep -q "^union: 2 shells with [0-9]* crossing triangle pairs -> 1 shells, volume 16 -> 15 " "$tmp/out" || fail "union line: $(cat "$tmp/out")"
  "$svam" check "$tmp/u.stl" >"$tmp/out" 2>&1 || fail "united: $(cat "$tmp/out")"
  grep -qE "shells 1, volume 15\$" "$tmp/out" || fail "united: $(cat "$tmp/out")"
  grep -v '^f 1 3 2$' "$tmp/a.obj" >"$tmp/open.obj"   # one triangle missing
  "$svam" check --json --repair holes -o "$tmp/closed.obj" "$tmp/open.obj" >"$tmp/out" 2>&1 || fail "holes: $(cat "$tmp/out")"
  grep -q '"holes_filled":1,.*"holes":\[{"edges":3,"area":2,' "$tmp/out" || fail "holes json: $(cat "$tmp/out")"
  "$svam" check "$tmp/closed.obj" >"$tmp/out" 2>&1 || fail "filled: $(cat "$tmp/out")"
  grep -qE "volume 8\$" "$tmp/out" || fail "filled: $(cat "$tmp/out")"
  ;;
cli_check_repair_that_cannot_close_is_exit_1_and_writes_nothing)
  cube_obj "$tmp/a.obj" 0 0 0 2
  grep -v -e '^f 1 3 2$' -e '^f 1 4 3$' "$tmp/a.obj" >"$tmp/open.obj"   # a square hole
  "$svam" check --repair all,holes=3 -o "$tmp/x.stl" "$tmp/open.obj" >/dev/null 2>"$tmp/err"; rc=$?
  [ "$rc" = 1 ] || fail "hole above the limit: exit $rc"
  grep -q "1 holes are larger than holes=3, the largest 4 edges" "$tmp/err" || fail "hole message: $(cat "$tmp/err")"
  [ -e "$tmp/x.stl" ] && fail "an output was written for a mesh still open"
  "$svam" check --repair weld=5 -o "$tmp/x.stl" "$tmp/open.obj" >/dev/null 2>"$tmp/err"; rc=$?
  [ "$rc" = 1 ] || fail "oversized weld: exit $rc"
  grep -q "weld tolerance 5 would" "$tmp/err" || fail "weld message: $(cat "$tmp/err")"
  [ -e "$tmp/x.stl" ] && fail "an output was written for a refused weld"
  "$svam" check --repair holes=2 -o "$tmp/x.stl" "$tmp/open.obj" >/dev/null 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "holes=2: exit $rc"
  cube_obj "$tmp/b.obj" 2 2 0 2   # shares only the edge x = y = 2 with a.obj
  { cat "$tmp/a.obj"; sed -e 's/^f \([0-9]*\) \([0-9]*\) \([0-9]*\)$/echo "f $((\1+8)) $((\2+8)) $((\3+8))"/e' "$tmp/b.obj"; } >"$tmp/fan.obj"
  "$svam" check --repair all -o "$tmp/x.stl" "$tmp/fan.obj" >/dev/null 2>"$tmp/err"; rc=$?
  [ "$rc" = 1 ] || fail "non-manifold edge: exit $rc"
  grep -q "touches itself along an edge" "$tmp/err" || fail "non-manifold message: $(cat "$tmp/err")"
  [ -e "$tmp/x.stl" ] && fail "an output was written for a non-manifold mesh"
  true
  ;;
cli_generate_repair_unites_a_component_and_reports_it)
  cube_obj "$tmp/a.obj" 0 0 0 2
  cube_obj "$tmp/b.obj" 1 1 1 2
  { cat "$tmp/a.obj"; sed -e 's/^f \([0-9]*\) \([0-9]*\) \([0-9]*\)$/echo "f $((\1+8)) $((\2+8)) $((\3+8))"/e' "$tmp/b.obj"; } >"$tmp/two.obj"
  cube_obj "$tmp/c.obj" 6 0 0 2
  "$svam" generate --tolerance 0 --layers 2 -q "$tmp/two.obj" "$tmp/c.obj" -o "$tmp/g" 2>"$tmp/err"; rc=$?
  [ "$rc" = 1 ] || fail "without --repair: exit $rc"
  grep -q "self-intersecting" "$tmp/err" || fail "without --repair: $(cat "$tmp/err")"
  "$svam" generate --tolerance 0 --repair union --layers 2 -q "$tmp/two.obj" "$tmp/c.obj" -o "$tmp/g" 2>"$tmp/err" || fail "with --repair: $(cat "$tmp/err")"
  grep -q "component 1 (.*two.obj) repaired: united 2 shells (.* crossing pairs) into 1, volume 16 -> 15" "$tmp/g/report.json" || fail "report: $(cat "$tmp/g/report.json")"
  "$svam" check "$tmp/g/material_1.stl" >/dev/null 2>&1 || fail "material_1 is not a valid solid"
  ;;
cli_generate_verbose_says_in_one_line_what_was_repaired_or_welded)
  # nothing asked and nothing welded: no repair line; --repair: one line for the run;
  # an STL soup: one line saying what the weld did
  cube_obj "$tmp/a.obj" 0 0 0 2
  cube_obj "$tmp/b.obj" 1 1 1 2
  { cat "$tmp/a.obj"; sed -e 's/^f \([0-9]*\) \([0-9]*\) \([0-9]*\)$/echo "f $((\1+8)) $((\2+8)) $((\3+8))"/e' "$tmp/b.obj"; } >"$tmp/two.obj"
  cube_obj "$tmp/c.obj" 6 0 0 2
  "$svam" check --repair orient -o "$tmp/c.stl" "$tmp/c.obj" >/dev/null 2>&1 || fail "writing c.stl"
  "$svam" generate --tolerance 0 --layers 2 -v "$tmp/a.obj" "$tmp/c.obj" -o "$tmp/g" 2>"$tmp/err" || fail "plain run: $(cat "$tmp/err")"
  grep -q -e "^repair" -e "^inputs:" "$tmp/err" && fail "plain run talks of repairs: $(cat "$tmp/err")"
  "$svam" generate --tolerance 0 --layers 2 -v --repair all "$tmp/a.obj" "$tmp/c.obj" -o "$tmp/g" 2>"$tmp/err" || fail "--repair all: $(cat "$tmp/err")"
  [ "$(grep -c -e "^repair" -e "^inputs:" "$tmp/err")" = 1 ] || fail "--repair all, not one line: $(cat "$tmp/err")"
  grep -q "^repair: nothing to repair (every component is a valid solid)$" "$tmp/err" || fail "--repair all: $(cat "$tmp/err")"
  "$svam" generate --tolerance 0 --layers 2 -v --repair union "$tmp/two.obj" "$tmp/c.obj" -o "$tmp/g" 2>"$tmp/err" || fail "--repair union: $(cat "$tmp/err")"
  [ "$(grep -c -e "^repair" -e "^inputs:" "$tmp/err")" = 1 ] || fail "--repair union, not one line: $(cat "$tmp/err")"
  grep -q "^repair: 1 of 2 components repaired" "$tmp/err" || fail "--repair union: $(cat "$tmp/err")"
  "$svam" generate --tolerance 0 --layers 2 -v "$tmp/a.obj" "$tmp/c.stl" -o "$tmp/g" 2>"$tmp/err" || fail "STL run: $(cat "$tmp/err")"
  [ "$(grep -c -e "^repair" -e "^inputs:" "$tmp/err")" = 1 ] || fail "STL run, not one line: $(cat "$tmp/err")"
  grep -q "^inputs: welded 28 coincident vertices and dropped 0 unused ones in 1 meshes$" "$tmp/err" || fail "STL run: $(cat "$tmp/err")"
  ;;
cli_touching_components_name_both_files_the_point_and_how_to_proceed)
  # a 2 mm cube and one face to face with it at x = 2: generate and cells refuse them in
  # one line naming both files, a point of the common face, and the two ways on; the
  # first way (the union the message spells out) then generates
  cube_obj "$tmp/a.obj" 0 0 0 2
  cube_obj "$tmp/b.obj" 2 0 0 2
  cube_obj "$tmp/c.obj" 8 0 0 2
  for cmd in generate cells; do
    "$svam" $cmd "$tmp/a.obj" "$tmp/b.obj" -o "$tmp/g" 2>"$tmp/err"; rc=$?
    [ "$rc" = 1 ] || fail "$cmd: exit $rc: $(cat "$tmp/err")"
    line=$(head -n 1 "$tmp/err")
    for w in "components 1 (" "a.obj) and 2 (" "b.obj) overlap or touch near (" "merge them into one component file" \
             "a.obj union " "b.obj -o MERGED.stl" "move them apart"; do
      [[ "$line" == *"$w"* ]] || fail "$cmd: no '$w' in: $line"
    done
    pt=$(echo "$line" | sed -n 's/.* near (\([^)]*\)).*/\1/p')
    echo "$pt" | awk -F', ' '{ exit !(NF == 3 && $1 == 2 && $2 >= 0 && $2 <= 2 && $3 >= 0 && $3 <= 2) }' \
      || fail "$cmd: point '$pt' is not on the common face x = 2"
  done
  [ "$(wc -l < "$tmp/err")" = 3 ] || fail "cells: not the message and one line per file: $(cat "$tmp/err")"
  [ -z "$(ls -A "$tmp/g" 2>/dev/null)" ] || fail "a refused run wrote $(ls "$tmp/g")"
  [ ! -e "$tmp/g" ] || fail "a refused generate left its new output directory behind"
  mkdir "$tmp/kept"; "$svam" generate "$tmp/a.obj" "$tmp/b.obj" -o "$tmp/kept" 2>/dev/null
  [ -d "$tmp/kept" ] || fail "a refused generate removed an output directory it did not make"
  "$svam" boolean "$tmp/a.obj" union "$tmp/b.obj" -o "$tmp/ab.stl" >/dev/null || fail "the union the message gives failed"
  "$svam" generate --tolerance 0 --layers 2 -q "$tmp/ab.stl" "$tmp/c.obj" -o "$tmp/g" 2>"$tmp/err" \
    || fail "the merged component does not generate: $(cat "$tmp/err")"
  ;;
cli_few_laplace_unknowns_are_a_warning_naming_the_number)
  # two cubes meshed with no refinement at all (no quality bound, tets of any size,
  # --tolerance 0): the FEM has a few tens of unknowns, and report.json says so with the
  # number it reports; the default mesh has thousands and no such warning
  cube_obj "$tmp/a.obj" 0 0 0 2
  cube_obj "$tmp/c.obj" 6 0 0 2
  "$svam" generate --tolerance 0 --quality 0 --mesh-size 1000 --layers 2 -q "$tmp/a.obj" "$tmp/c.obj" \
    -o "$tmp/few" 2>"$tmp/err" || fail "coarse run: $(cat "$tmp/err")"
  n=$(grep -o '"unknowns": [0-9]*' "$tmp/few/report.json" | grep -o '[0-9]*$')
  [ -n "$n" ] && [ "$n" -lt 200 ] || fail "coarse run has $n unknowns"
  grep -q "\"only $n Laplace unknowns for 2 components" "$tmp/few/report.json" \
    || fail "no warning naming $n unknowns: $(grep -A3 warnings "$tmp/few/report.json")"
  "$svam" generate --tolerance 0 --layers 2 -q "$tmp/a.obj" "$tmp/c.obj" -o "$tmp/fine" 2>"$tmp/err" \
    || fail "default run: $(cat "$tmp/err")"
  n=$(grep -o '"unknowns": [0-9]*' "$tmp/fine/report.json" | grep -o '[0-9]*$')
  [ "$n" -ge 200 ] || fail "default run has only $n unknowns"
  grep -q "Laplace unknowns" "$tmp/fine/report.json" && fail "default run warns of few unknowns"
  true
  ;;
*)
  fail "unknown case" ;;
esac
echo "ok $case_name"
