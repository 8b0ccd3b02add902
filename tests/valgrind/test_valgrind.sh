#!/usr/bin/env bash
# tests/valgrind/test_valgrind.sh VALGRIND SVAM SUPPRESSIONS — `svam generate` on the
# built-in demo under memcheck. Each process (svam and TetGen's forked child) writes its
# own log; the test passes when svam exits 0, the outputs are written, every log reports
# zero errors and svam's own log needed no suppression (the suppressions file only
# covers what the child inherits from svam across fork, see tetgen_child.supp).
set -u
valgrind="$1"; svam="$2"; supp="$3"
tmp="${SVAM_TEST_TMP:-/tmp}/valgrind-demo"
rm -rf "$tmp"; mkdir -p "$tmp"
fail() { echo "FAIL valgrind demo: $*" >&2; exit 1; }

# --error-exitcode makes a child with errors exit 99, which svam reports as a TetGen
# failure: child errors fail the run even before the logs are read.
"$valgrind" --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite,indirect \
  --show-leak-kinds=definite,indirect --child-silent-after-fork=no --suppressions="$supp" \
  --log-file="$tmp/memcheck.%p.log" "$svam" generate -q --tolerance 0 -o "$tmp/out"
rc=$?
logs=("$tmp"/memcheck.*.log)
[ -e "${logs[0]}" ] || fail "valgrind wrote no log"
for log in "${logs[@]}"; do
  if ! grep -q "ERROR SUMMARY: 0 errors" "$log"; then
    cat "$log" >&2; fail "memcheck errors in $(basename "$log")"
  fi
done
[ "$rc" = 0 ] || { cat "${logs[@]}" >&2; fail "exit $rc"; }
[ "${#logs[@]}" -ge 2 ] || fail "only ${#logs[@]} log: TetGen's child was not checked"
# svam's own log is the one whose parent is this shell; the children's parent is svam.
own=$(grep -l "Parent PID: $$\$" "${logs[@]}")
[ -n "$own" ] || fail "no log has this shell as parent"
grep -q "All heap blocks were freed" "$own" || { cat "$own" >&2; fail "svam left heap blocks at exit"; }
grep -q "ERROR SUMMARY: 0 errors from 0 contexts (suppressed: 0 from 0)" "$own" \
  || { cat "$own" >&2; fail "svam's own run needed a suppression"; }
for f in material_1.stl material_2.stl report.json; do
  [ -s "$tmp/out/$f" ] || fail "missing output $f"
done
echo "memcheck clean in ${#logs[@]} processes"
