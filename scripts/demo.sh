#!/usr/bin/env bash
# scripts/demo.sh [OUTDIR] — build svam and generate the SVAM of the built-in demo circuit.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
[ -d build ] || meson setup build --buildtype=release >/dev/null
ninja -C build >/dev/null
out="${1:-out/demo}"
./build/src/cli/svam generate -o "$out"
echo "demo written to $out/ (material_1.stl, material_2.stl, report.json, inputs/)"
