#!/bin/bash
# tests/em/test_cli_crosstalk.sh — `svam crosstalk` on a small hand-made output directory
# (two layers as boxes, two box components): K→L equals L→K within 1% — the printed
# |Z_LK − Z_KL| / |Z_LK| of two independent solves (reciprocity of the discrete operator
# through the CLI's rasterisation and ports) and the dB of both directions —, the
# transfer is a power share (≤ 0 dB), a picture is written, bad usage is exit 2. Usage: test_cli_crosstalk.sh SVAM CASE.
set -u
svam="$1"; case_name="$2"
tmp="${SVAM_TEST_TMP:-/tmp}/em-$case_name"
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
box 0 0 0 40 20 4 >"$tmp/d/material_1.stl"
box 0 20 0 40 40 4 >"$tmp/d/material_2.stl"
box 5 15 0 10 25 4 >"$tmp/d/inputs/component_1.stl"
box 28 12 0 34 21 4 >"$tmp/d/inputs/component_2.stl"
box 0 0 0 40 40 4 >"$tmp/d/inputs/outline.stl"
echo '{"options": {"eps1": 10, "eps2": 2.5}, "eps_o": 6.25}' >"$tmp/d/report.json"

case "$case_name" in
crosstalk_cli_k_to_l_equals_l_to_k)
  "$svam" crosstalk "$tmp/d" --plane z=2 --frequency 5e9 --from 0 --to 1 -o "$tmp/kl.png" \
    >"$tmp/kl" 2>"$tmp/err" || fail "exit $? ($(cat "$tmp/err"))"
  "$svam" crosstalk "$tmp/d" --plane z=2 --frequency 5e9 --from 1 --to 0 -o "$tmp/lk.png" \
    >"$tmp/lk" 2>"$tmp/err" || fail "exit $? ($(cat "$tmp/err"))"
  cat "$tmp/kl"
  for s in layers air eps_o eps2; do
    a=$(awk -v s=$s '$1 == s {print $2}' "$tmp/kl"); b=$(awk -v s=$s '$1 == s {print $2}' "$tmp/lk")
    r=$(awk -v s=$s '$1 == s {print $3}' "$tmp/kl")
    [ -n "$a" ] && [ -n "$b" ] || fail "no $s row"
    # 1% in power is 0.043 dB; the printed reciprocity is |Z_LK - Z_KL| / |Z_LK|
    awk -v a="$a" -v b="$b" -v r="$r" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 0.043 && r + 0 < 0.01 && a + 0 <= 0) }' ||
      fail "$s: K->L $a dB, L->K $b dB, reciprocity $r"
  done
  for f in kl.png lk.png; do
    [ "$(head -c 8 "$tmp/$f" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "$f is not a PNG"
  done
  ;;
crosstalk_cli_bad_usage_is_exit_2)
  for args in "" "$tmp/d --plane z=2 --frequency 5e9 --from 0 --to 0" \
              "$tmp/d --plane z=2 --frequency 5e9 --from 0 --to 7" \
              "$tmp/d --plane q=2 --frequency 5e9 --from 0 --to 1" \
              "$tmp/d --plane z=9 --frequency 5e9 --from 0 --to 1" \
              "$tmp/d --plane z=2 --frequency -1 --from 0 --to 1" \
              "$tmp/none --plane z=2 --frequency 5e9 --from 0 --to 1"; do
    "$svam" crosstalk $args >/dev/null 2>"$tmp/err"
    rc=$?
    [ $rc -eq 2 ] || fail "'$args' gave exit $rc"
    [ -s "$tmp/err" ] || fail "'$args' printed no message"
  done
  ;;
*) fail "unknown case" ;;
esac
echo "ok $case_name"
