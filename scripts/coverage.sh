#!/usr/bin/env bash
# scripts/coverage.sh [BUILDDIR] — line and branch coverage of src/ by the test suite.
# Builds with gcov instrumentation (debugoptimized, default build-cov/), runs every suite
# except blender, embed and valgrind (they test Blender, the static binary and memcheck's
# verdict, not more of the library's code paths), then prints gcovr's figures per file
# and per module, ending with one line:
#   coverage: lines 91.2% (12345/13533), branches 70.1% (4567/6512) of src/
# Exit status: 0 when the report was produced and both figures are at least their floor,
# 1 otherwise (failing tests are reported by the release and sanitizer runs of
# scripts/test.sh, not here). The floors, SVAM_COVERAGE_MIN_LINES (default 94.0) and
# SVAM_COVERAGE_MIN_BRANCHES (85.5), sit just under the figures of ee649bb (lines 94.9%,
# branches 86.4%) so that coverage cannot fall silently; raise them as it grows.
set -uo pipefail
cd "$(dirname "$0")/.."
dir="${1:-build-cov}"
have_pkg() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }
if ! command -v gcovr >/dev/null; then
  have_pkg gcovr || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends gcovr >&2
fi
command -v gcovr >/dev/null || { echo "coverage: gcovr is missing"; exit 1; }

if [ ! -d "$dir" ]; then
  meson setup "$dir" --buildtype=debugoptimized -Db_coverage=true >"$dir.setup.log" 2>&1 \
    || { cat "$dir.setup.log"; echo "coverage: setup failed"; exit 1; }
fi
ninja -C "$dir" -j 2 >"$dir.build.log" 2>&1 \
  || { tail -40 "$dir.build.log"; echo "coverage: build failed"; exit 1; }
# Counters accumulate across runs: start from zero so the figures are this run's alone.
find "$dir" -name '*.gcda' -delete
meson test -C "$dir" --num-processes 2 --no-suite blender --no-suite embed \
  --no-suite valgrind --no-suite converge ${SVAM_TEST_ARGS:-} \
  >"$dir.test.log" 2>&1 || echo "coverage: some tests failed (see $dir.test.log)"

# (TetGen's forked child leaves with _exit, which writes no counters: the lines only it
# runs, in src/tet/tetgen_shim.cpp and tet_run.c's child_main, count as not covered.)
# Branches the compiler adds for exceptions and for its own checks say nothing about the
# code: --exclude-unreachable-branches and --exclude-throw-branches leave them out.
summary="$dir/coverage.json"
if ! timeout 900 gcovr -r . --object-directory "$dir" --filter 'src/' \
    --exclude-unreachable-branches --exclude-throw-branches --gcov-ignore-parse-errors -j 2 \
    --json-summary "$summary" >"$dir.gcovr.log" 2>&1; then
  tail -20 "$dir.gcovr.log"; echo "coverage: gcovr failed"; exit 1
fi
# Threads (src/fem's workers, the tests that run svam_generate in several threads at once)
# race on the plain counters, and gcov can then derive a negative count for a branch or
# two, which gcovr refuses: those lines are left out (atomic counters would avoid it but
# make every instrumented program ~4x slower).
bad=$(grep -c "Exception during parsing" "$dir.gcovr.log" || true)
[ "$bad" = 0 ] || echo "coverage: $bad gcov line(s) could not be parsed and were left out (see $dir.gcovr.log)"
# One row per file, least covered lines first, then the total line.
python3 - "$summary" "${SVAM_COVERAGE_MIN_LINES:-94.0}" "${SVAM_COVERAGE_MIN_BRANCHES:-85.5}" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
def pct(c, t): return 100.0 * c / t if t else 100.0
print("%-32s %17s %17s" % ("file", "lines", "branches"))
for f in sorted(s["files"], key=lambda f: pct(f["line_covered"], f["line_total"])):
    print("%-32s %6.1f%% %9s %6.1f%% %9s" % (f["filename"],
        pct(f["line_covered"], f["line_total"]), "%d/%d" % (f["line_covered"], f["line_total"]),
        pct(f["branch_covered"], f["branch_total"]), "%d/%d" % (f["branch_covered"], f["branch_total"])))
mods = {}
for f in s["files"]:
    m = mods.setdefault(f["filename"].split("/")[1], [0, 0, 0, 0])
    for i, k in enumerate(("line_covered", "line_total", "branch_covered", "branch_total")):
        m[i] += f[k]
for name, m in sorted(mods.items()):
    print("module %-10s lines %5.1f%% %11s   branches %5.1f%% %11s" % (name, pct(m[0], m[1]),
        "%d/%d" % (m[0], m[1]), pct(m[2], m[3]), "%d/%d" % (m[2], m[3])))
lines, branches = pct(s["line_covered"], s["line_total"]), pct(s["branch_covered"], s["branch_total"])
print("coverage: lines %.1f%% (%d/%d), branches %.1f%% (%d/%d) of src/" % (
    lines, s["line_covered"], s["line_total"], branches, s["branch_covered"], s["branch_total"]))
min_lines, min_branches = float(sys.argv[2]), float(sys.argv[3])
if lines < min_lines or branches < min_branches:
    print("coverage: below the floor (lines %.1f%%, branches %.1f%%)" % (min_lines, min_branches))
    sys.exit(1)
PY
