#!/bin/bash
# tests/em/test_cli_coupler.sh — `svam coupler` on a coarse grid: the JSON has exactly
# the documented form, the NUM's and the layers' coupling lengths exceed every
# homogeneous case's (the ratios are printed), -o writes one PNG per case, bad usage
# is exit 2. Usage: test_cli_coupler.sh SVAM CASE.  Exit 0 pass, 1 fail, 77 skip.
set -u
svam="$1"; case_name="$2"
tmp="${SVAM_TEST_TMP:-/tmp}/em-$case_name"
rm -rf "$tmp"; mkdir -p "$tmp"
fail() { echo "FAIL $case_name: $*" >&2; exit 1; }
command -v python3 >/dev/null || { echo "python3 missing: skip"; exit 77; }

case "$case_name" in
coupler_cli_json_form_and_num_longer_than_homogeneous)
  "$svam" coupler --json --dx 0.0125 --dy 0.0125 -o "$tmp/pics" >"$tmp/out.json" 2>"$tmp/err" ||
    fail "exit $? ($(cat "$tmp/err"))"
  python3 - "$tmp/out.json" <<'PY' || exit 1
import json, sys
text = open(sys.argv[1]).read()
d = json.loads(text)
assert list(d.keys()) == ["wavelength", "cases"], d.keys()
assert d["wavelength"] == 1
names = [c["name"] for c in d["cases"]]
assert names == ["air", "eps2", "eps_e", "eps_o", "NUM", "layers"], names
for c in d["cases"]:
    assert list(c.keys()) == ["name", "eps_x", "eps_y", "coupling_length", "max_transfer"], c
    L = c["coupling_length"]
    assert L == "inf" or (isinstance(L, (int, float)) and L > 0), c
    assert 0 <= c["max_transfer"] <= 1, c
by = {c["name"]: c for c in d["cases"]}
assert by["air"]["eps_x"] == 1 and by["eps2"]["eps_x"] == 2.5
assert by["eps_e"]["eps_x"] == 4 and by["eps_o"]["eps_y"] == 6.25
assert by["NUM"]["eps_x"] == 4 and by["NUM"]["eps_y"] == 6.25
homog = ["air", "eps2", "eps_e", "eps_o"]
for k in ["NUM", "layers"]:
    ratios = {h: by[k]["coupling_length"] / by[h]["coupling_length"] for h in homog}
    print(k, "/ homogeneous:", " ".join("%s %.2f" % (h, r) for h, r in ratios.items()))
    assert min(ratios.values()) > 1, ratios
PY
  for n in air eps2 eps_e eps_o NUM layers; do
    f="$tmp/pics/coupler_$n.png"
    [ -s "$f" ] || fail "no $f"
    [ "$(head -c 8 "$f" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "$f is not a PNG"
  done
  ;;
coupler_cli_bad_usage_is_exit_2)
  for args in "--gap" "--gap -1" "--fill 1.5" "--bogus" "--eps1 nan"; do
    "$svam" coupler $args >/dev/null 2>"$tmp/err"
    rc=$?
    [ $rc -eq 2 ] || fail "'$args' gave exit $rc"
    [ -s "$tmp/err" ] || fail "'$args' printed no message"
  done
  "$svam" coupler --help | grep -q "usage: svam coupler" || fail "no usage"
  ;;
*) fail "unknown case" ;;
esac
echo "ok $case_name"
