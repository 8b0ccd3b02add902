#!/usr/bin/env bash
# scripts/test.sh — build svam and run the whole test suite:
#   1. a release build (warnings are errors) and every test,
#   2. the same suite built with AddressSanitizer + UndefinedBehaviorSanitizer, then the
#      threaded tests (fem's worker pool, concurrent TetGen runs, svam_generate from
#      several threads) built with ThreadSanitizer,
#   3. line and branch coverage of src/ (scripts/coverage.sh), printed and counted as one
#      check that passes when both figures are at least their floors,
#   4. each libFuzzer target for a bounded time (SVAM_FUZZ_SECONDS, default 15 s each);
#   before them, the fully static binary (scripts/static.sh) that the embed suite runs.
# Ends with the line "N passed, N failed" counted over all of them.
set -uo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh --test || { echo "deps: installation failed"; echo "0 passed, 1 failed"; exit 1; }
# The real-component corpus (Debian packages, extracted at test time into build-corpus/):
# without it the suite "real" skips, so it is fetched here.
bash scripts/corpus.sh || echo "corpus: not available: the real-scene tests (suite real) will skip"

passed=0; failed=0
count_log() {   # add up meson's per-test results from a testlog.json
  local log="$1/meson-logs/testlog.json"
  if [ -f "$log" ]; then
    local ok bad
    ok=$(grep -c '"result": "OK"' "$log" || true)
    bad=$(grep -c -E '"result": "(FAIL|TIMEOUT|ERROR|UNEXPECTEDPASS)"' "$log" || true)
    passed=$((passed + ok)); failed=$((failed + bad))
  fi
}
run_suite() {   # run_suite BUILDDIR [meson setup args...]; $SUITE_ARGS: extra meson test args
  local dir="$1"; shift
  if [ ! -d "$dir" ]; then
    meson setup "$dir" --werror "$@" >"$dir.setup.log" 2>&1 || { cat "$dir.setup.log"; failed=$((failed + 1)); return; }
  fi
  if ! ninja -C "$dir" -j 2 >"$dir.build.log" 2>&1; then
    tail -40 "$dir.build.log"; echo "build failed: $dir"; failed=$((failed + 1)); return
  fi
  rm -f "$dir/meson-logs/testlog.json"
  # shellcheck disable=SC2086
  meson test -C "$dir" --num-processes 2 --print-errorlogs ${SUITE_ARGS:-} ${SVAM_TEST_ARGS:-} || true
  count_log "$dir"
}

# The static binary first, so that the embed suite can run it with libtet hidden.
if [ "${SVAM_SKIP_STATIC:-0}" != 1 ]; then
  if bash scripts/static.sh build-static >build-static.log 2>&1; then
    export SVAM_TEST_STATIC=1
  else
    tail -20 build-static.log; echo "static build failed"; failed=$((failed + 1))
  fi
fi
run_suite build-test --buildtype=release
if [ "${SVAM_SKIP_SANITIZERS:-0}" != 1 ]; then
  # the sanitizer build also takes the portable 64x64-bit products of the predicates
  # suite converge (the demo meshed at several tolerances) runs in the release build only
  SUITE_ARGS="--no-suite converge" ASAN_OPTIONS=detect_leaks=1 run_suite build-asan --buildtype=debugoptimized -Db_sanitize=address,undefined -Db_lundef=false -Dc_args=-DSVAM_PORTABLE_INT128
fi
if [ "${SVAM_SKIP_SANITIZERS:-0}" != 1 ]; then
  # ThreadSanitizer: only the tests that run threads (about a minute). TetGen's forked
  # child runs no threads of its own, which TSan allows after a fork.
  tsan_tests="fem_solves_are_byte_identical_whatever_the_thread_count
    fem_amg_on_a_grid_with_exact_zero_couplings_matches_jacobi_on_any_thread_count
    fem_transpose_of_the_stiffness_matrix_is_itself_on_any_thread_count
    tet_concurrent_runs_from_threads_give_identical_meshes
    generate_is_deterministic_and_reentrant_across_threads"
  if [ -d build-tsan ] || meson setup build-tsan --werror --buildtype=debugoptimized \
      -Db_sanitize=thread -Db_lundef=false >build-tsan.setup.log 2>&1; then
    if ninja -C build-tsan -j 2 tests/fem/test_fem tests/tet/test_tet tests/svam/test_pipeline \
        >build-tsan.build.log 2>&1; then
      rm -f build-tsan/meson-logs/testlog.json
      # shellcheck disable=SC2086
      TSAN_OPTIONS="halt_on_error=1 exitcode=66" meson test -C build-tsan --no-rebuild \
        --num-processes 2 --print-errorlogs $tsan_tests || true
      count_log build-tsan
    else
      tail -40 build-tsan.build.log; echo "build failed: build-tsan"; failed=$((failed + 1))
    fi
  else
    cat build-tsan.setup.log; failed=$((failed + 1))
  fi
fi
if [ "${SVAM_SKIP_COVERAGE:-0}" != 1 ]; then
  if bash scripts/coverage.sh build-cov; then passed=$((passed + 1)); else failed=$((failed + 1)); fi
fi
if [ "${SVAM_SKIP_FUZZ:-0}" != 1 ] && [ -f scripts/fuzz.sh ]; then
  if bash scripts/fuzz.sh "${SVAM_FUZZ_SECONDS:-15}"; then passed=$((passed + 1)); else failed=$((failed + 1)); fi
fi
echo "$passed passed, $failed failed"
[ "$failed" = 0 ]
