#!/bin/sh
# bench/real_scenes.sh — svam generate on every real-circuit scene (tests/real/scene.c) and
# a line per scene: exit status, wall time, tetrahedra, whether both materials pass
# svam check, the volume balance (V1 + V2 + V(components inside) - V(outline)) / V(outline)
# (against the outline on the clip's grid, report.json volumes.outline_on_grid)
# and material 1's share of the volume; the message of a failed run.
# Usage: bench/real_scenes.sh [BUILD_DIR [-- GENERATE_OPTIONS...]]
#   (default build; options default to none, i.e. svam's defaults; e.g.
#    bench/real_scenes.sh build -- --layers 4 --mesh-size 2 for the CI's coarse runs)
# Needs the corpus (scripts/corpus.sh) and the build's tests/real/scene_maker.
set -u
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
[ $# -gt 0 ] && shift
[ "${1:-}" = "--" ] && shift
case "$build" in /*) ;; *) build="$root/$build" ;; esac
svam="$build/src/cli/svam"
maker="$build/tests/real/scene_maker"
scenes="$root/build-corpus/scenes"
[ -f "$root/build-corpus/READY" ] || sh "$root/scripts/corpus.sh" || exit 1
"$maker" "$root/tests/data/real/PROVENANCE" "$root/build-corpus/extracted" "$scenes" >/dev/null || exit 1
printf '%-28s %4s %8s %9s %-7s %10s %6s  %s\n' scene exit seconds tets valid balance fill message
for dir in "$scenes"/r*/; do
    name=$(basename "$dir")
    cmd=$(sed -n 's/^command svam generate//p' "$dir/scene.txt")
    vin=$(sed -n 's/^v_inside //p' "$dir/scene.txt")
    vout=$(sed -n 's/^v_outline //p' "$dir/scene.txt")
    rm -rf "$dir/out"
    t0=$(date +%s.%N)
    # shellcheck disable=SC2086
    "$svam" generate "$@" -v $cmd >"$dir/generate.log" 2>&1
    rc=$?
    t1=$(date +%s.%N)
    secs=$(echo "$t1 - $t0" | bc)
    tets=$(grep -o '[0-9]* tets' "$dir/generate.log" | head -n 1 | cut -d' ' -f1)
    valid=- balance=- fill=- msg=
    if [ $rc -eq 0 ]; then
        j1=$("$svam" check --json "$dir/out/material_1.stl" | head -n 1)
        j2=$("$svam" check --json "$dir/out/material_2.stl" | head -n 1)
        eval "$(python3 -c '
import json, sys
a, b = json.loads(sys.argv[1]), json.loads(sys.argv[2])
vin, vout = float(sys.argv[3]), float(sys.argv[4])
try:  # the clip moved the outline onto its grid: the materials fill that outline
    vout = json.load(open(sys.argv[5]))["volumes"]["outline_on_grid"]
except (OSError, KeyError, ValueError):
    pass
v1, v2 = a["volume"], b["volume"]
print("valid=%s" % ("yes" if a["solid"] and b["solid"] else "NO"))
print("balance=%.2e" % ((v1 + v2 + vin - vout) / vout))
print("fill=%.4f" % (v1 / (v1 + v2)))
d = [x["defect"] for x in (a, b) if x["defect"]]
print("msg=%s" % repr("; ".join(d)))' "$j1" "$j2" "$vin" "$vout" "$dir/out/report.json")"
    else
        msg=$(grep -m 1 -E 'svam generate:|error' "$dir/generate.log" | cut -c1-200)
    fi
    printf '%-28s %4s %8.1f %9s %-7s %10s %6s  %s\n' "$name" "$rc" "$secs" "${tets:--}" "$valid" \
        "$balance" "$fill" "$msg"
done
