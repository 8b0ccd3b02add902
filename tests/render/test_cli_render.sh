#!/bin/bash
# tests/render/test_cli_render.sh — `svam slice` and `svam export` on a small hand-made
# output directory (boxes as ASCII STL soups, welded by the commands).
# Usage: test_cli_render.sh SVAM CASE.  Exit 0 pass, 1 fail, 77 skip.
set -u
svam="$1"; case_name="$2"
tmp="${SVAM_TEST_TMP:-/tmp}/render-$case_name"
rm -rf "$tmp"; mkdir -p "$tmp/d/inputs"
fail() { echo "FAIL $case_name: $*" >&2; exit 1; }

box() {  # box X0 Y0 Z0 X1 Y1 Z1: a closed outward ASCII STL soup on stdout
  local x0=$1 y0=$2 z0=$3 x1=$4 y1=$5 z1=$6
  local -a X=("$x0" "$x1") Y=("$y0" "$y1") Z=("$z0" "$z1")
  local f v
  echo "solid box"
  for f in "0 1 3" "0 3 2" "4 6 7" "4 7 5" "0 4 5" "0 5 1" "2 3 7" "2 7 6" "0 2 6" "0 6 4" \
           "1 5 7" "1 7 3"; do
    echo " facet normal 0 0 0"; echo "  outer loop"
    for v in $f; do
      echo "   vertex ${X[$(((v >> 2) & 1))]} ${Y[$(((v >> 1) & 1))]} ${Z[$((v & 1))]}"
    done
    echo "  endloop"; echo " endfacet"
  done
  echo "endsolid box"
}

box 0 0 0 10 10 4 >"$tmp/d/material_1.stl"
box 10 0 0 20 10 4 >"$tmp/d/material_2.stl"
box 2 2 1 4 4 3 >"$tmp/d/inputs/component_1.stl"
box 0 0 0 20 10 4 >"$tmp/d/inputs/outline.stl"

case "$case_name" in
slice_cli_writes_one_picture_per_plane)
  "$svam" slice "$tmp/d" --plane z=2 --plane x=5 -o "$tmp/cut.png" --size 400 || fail "png run"
  for f in cut_z2.png cut_x5.png; do
    [ -s "$tmp/$f" ] || fail "missing $f"
    [ "$(head -c 4 "$tmp/$f" | tail -c 3)" = "PNG" ] || fail "$f is not a PNG"
  done
  ls "$tmp" | grep -q tmp- && fail "temporary files left behind"
  "$svam" slice "$tmp/d" --plane z=2 -o "$tmp/cut.svg" || fail "svg run"
  [ "$(grep -c '<path' "$tmp/cut.svg")" = 4 ] || fail "expected 4 paths: $(grep -c '<path' "$tmp/cut.svg")"
  grep -q 'id="outline" fill="none"' "$tmp/cut.svg" || fail "no outline line"
  grep -q 'id="component"' "$tmp/cut.svg" || fail "no component"
  "$svam" slice "$tmp/d" --plane z=2 -o "$tmp/again.svg" || fail "svg rerun"
  cmp -s "$tmp/cut.svg" "$tmp/again.svg" || fail "SVG not byte-identical"
  ;;
slice_cli_colours_each_layer_of_a_generated_section_by_its_index)
  # two 2 mm cubes in 4 layers (generate, no outline): the section through their middle
  # shows bands 0..3 around each; --colour layer gives them 4 distinct colours, one SVG
  # path per index, material 1 on the even ones; plain colours give 2
  cube() {  # cube X0: an OBJ cube [X0, X0+2] x [0, 2] x [0, 2]
    local x1=$(($1 + 2))
    printf 'v %s 0 0\nv %s 0 0\nv %s 2 0\nv %s 2 0\nv %s 0 2\nv %s 0 2\nv %s 2 2\nv %s 2 2\n' \
      "$1" "$x1" "$x1" "$1" "$1" "$x1" "$x1" "$1"
    printf 'f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 4 8 7\nf 4 7 3\nf 1 5 8\nf 1 8 4\nf 2 3 7\nf 2 7 6\n'
  }
  cube 0 >"$tmp/a.obj"; cube 6 >"$tmp/b.obj"
  "$svam" generate --tolerance 0 --layers 4 -q "$tmp/a.obj" "$tmp/b.obj" -o "$tmp/g" 2>"$tmp/err" \
    || fail "generate: $(cat "$tmp/err")"
  "$svam" slice "$tmp/g" --plane z=1 --colour layer -o "$tmp/l.svg" >"$tmp/out" || fail "slice --colour layer"
  grep -q "layers 0..3, .*; 0 loops of unknown layer" "$tmp/out" || fail "legend: $(cat "$tmp/out")"
  ids=$(grep -o '<path id="material_[12]_[0-9]*"' "$tmp/l.svg" | sed 's/.*_\([12]\)_\([0-9]*\)"/\1 \2/' | sort -k2n | tr '\n' ',')
  [ "$ids" = "1 0,2 1,1 2,2 3," ] || fail "paths by material and index: $ids"
  n=$(grep -o '<path id="material_[^"]*" [^>]*fill="#[0-9a-f]*"' "$tmp/l.svg" | grep -o 'fill="#[0-9a-f]*"' | sort -u | wc -l)
  [ "$n" = 4 ] || fail "$n distinct layer colours, not 4"
  "$svam" slice "$tmp/g" --plane z=1 --colour layer -o "$tmp/l.png" >/dev/null || fail "png run"
  "$svam" slice "$tmp/g" --plane z=1 -o "$tmp/m.svg" || fail "plain run"
  n=$(grep -o 'fill="#[0-9a-f]*"' "$tmp/m.svg" | sort -u | wc -l)
  [ "$n" = 3 ] || fail "plain colours: $n fills (background and two materials expected)"
  "$svam" slice "$tmp/g" --plane z=1 --colour depth -o "$tmp/x.svg" 2>/dev/null; rc=$?
  [ "$rc" = 2 ] || fail "bad --colour: exit $rc"
  ;;
slice_cli_bad_usage_is_exit_2)
  "$svam" slice "$tmp/d" --plane w=2 -o "$tmp/c.svg" 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "bad plane: exit $rc"
  grep -q -- "--plane" "$tmp/err" || fail "message does not name --plane"
  "$svam" slice "$tmp/d" --plane z=2 -o "$tmp/c.jpg" 2>/dev/null; rc=$?
  [ "$rc" = 2 ] || fail "bad extension: exit $rc"
  "$svam" slice "$tmp/nothere" --plane z=2 -o "$tmp/c.svg" 2>"$tmp/err"; rc=$?
  [ "$rc" = 2 ] || fail "missing dir: exit $rc"
  grep -q "material_1.stl" "$tmp/err" || fail "message does not name the file"
  [ -e "$tmp/c.svg" ] && fail "wrote output after an error"
  true
  ;;
export_cli_writes_one_object_on_two_extruders)
  "$svam" export "$tmp/d" -o "$tmp/c.3mf" || fail "export"
  "$svam" export "$tmp/d" -o "$tmp/c2.3mf" || fail "export again"
  cmp -s "$tmp/c.3mf" "$tmp/c2.3mf" || fail "3MF not byte-identical"
  "$svam" export "$tmp/d" -o "$tmp/comp.3mf" --with-components || fail "export with components"
  command -v unzip >/dev/null || exit 77
  unzip -t "$tmp/c.3mf" >/dev/null || fail "unzip -t"
  cfg=$(unzip -p "$tmp/comp.3mf" Metadata/Slic3r_PE_model.config)
  [ "$(grep -c '<volume ' <<<"$cfg")" = 3 ] || fail "expected 3 volumes"
  for e in 1 2 3; do
    grep -q "key=\"extruder\" value=\"$e\"" <<<"$cfg" || fail "no part on extruder $e"
  done
  [ "$(unzip -p "$tmp/c.3mf" 3D/3dmodel.model | grep -c '<object ')" = 1 ] || fail "not one object"
  command -v prusa-slicer >/dev/null || exit 77
  timeout 300 prusa-slicer --export-gcode --nozzle-diameter 0.4,0.4 -o "$tmp/c.gcode" \
    "$tmp/c.3mf" >"$tmp/slicer.log" 2>&1 || { cat "$tmp/slicer.log" >&2; fail "prusa-slicer"; }
  grep -q '^T0' "$tmp/c.gcode" || fail "no T0"
  grep -q '^T1' "$tmp/c.gcode" || fail "no T1"
  ;;
*) fail "unknown case" ;;
esac
exit 0
