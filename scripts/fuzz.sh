#!/bin/sh
# scripts/fuzz.sh — build the libFuzzer targets with clang in build-fuzz and run each for
# a bounded time. Usage: scripts/fuzz.sh [seconds per fuzzer, default 20]
# Exit status: 0 = no crash, 1 = a fuzzer found a crash (input kept in
# build-fuzz/fuzz-work/<reader>/artifacts/), 2 = build failure.
set -u
secs=${1:-20}
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root" || exit 2
if [ ! -f build-fuzz/build.ninja ]; then
    CC=clang CXX=clang++ meson setup build-fuzz -Dfuzz=true -Dtests=false \
        -Dbuildtype=debugoptimized >/dev/null || exit 2
fi
targets="stl_binary stl_ascii obj vrml csg"
# fuzz_generate exists when the build has TetGen
ninja -C build-fuzz -t targets all 2>/dev/null | grep -q '^fuzz/fuzz_generate:' && targets="$targets generate"
ninja -C build-fuzz -j2 $(for t in $targets; do printf 'fuzz/fuzz_%s ' "$t"; done) >/dev/null || exit 2
status=0
for t in $targets; do
    work="build-fuzz/fuzz-work/$t"
    mkdir -p "$work/corpus" "$work/artifacts"
    # readers: long inputs and a dictionary; generate: a few hundred bytes make a scene,
    # each run bounded by its max_seconds (2 s), so 20 s is a hang
    case "$t" in
    generate) # libFuzzer runs its whole corpus before the time limit counts: at about a
        # second a run, a corpus kept from earlier runs would outgrow the budget
        rm -rf "$work/corpus"; mkdir -p "$work/corpus"
        extra="-max_len=512 -timeout=20" ;;
    csg) # two small meshes and an operation from a few hundred bytes
        extra="-max_len=512 -timeout=20" ;;
    *) extra="-max_len=65536 -timeout=10 -dict=fuzz/$t.dict" ;;
    esac
    # shellcheck disable=SC2086
    if build-fuzz/fuzz/fuzz_"$t" -max_total_time="$secs" -rss_limit_mb=2048 $extra \
        -print_final_stats=1 -artifact_prefix="$work/artifacts/" \
        "$work/corpus" "fuzz/corpus/$t" >"$work/log" 2>&1; then
        runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$work/log" | grep -o '[0-9]*$')
        echo "fuzz_$t: ok (${runs:-?} runs in ${secs}s)"
    else
        echo "fuzz_$t: CRASH — see $work/log and $work/artifacts/"
        tail -n 30 "$work/log"
        status=1
    fi
done
exit $status
