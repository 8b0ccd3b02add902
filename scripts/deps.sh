#!/usr/bin/env bash
# scripts/deps.sh [--test] — install what svam needs with apt-get, only what is missing.
#   (no flag)  build tools: meson, ninja, gcc/g++, pkg-config, TetGen 1.5 (libtet1.5-dev)
#   --test     also the independent checkers and tools the test suite uses:
#              clang + libFuzzer runtime, admesh, prusa-slicer, blender, unzip,
#              dpkg-dev (to unpack Debian's tetgen source for the static build),
#              gcovr (coverage), valgrind (memcheck)
set -euo pipefail
need=()
have_pkg() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }
for p in meson ninja-build gcc g++ pkg-config libtet1.5-dev; do have_pkg "$p" || need+=("$p"); done
if [ "${1:-}" = "--test" ]; then
  for p in clang libclang-rt-14-dev admesh prusa-slicer blender unzip dpkg-dev gcovr valgrind; do have_pkg "$p" || need+=("$p"); done
fi
if [ "${#need[@]}" -gt 0 ]; then
  echo "deps: installing ${need[*]}" >&2
  if [ "$(id -u)" != 0 ]; then SUDO=sudo; else SUDO=; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need[@]}" >&2
fi
