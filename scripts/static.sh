#!/usr/bin/env bash
# scripts/static.sh [BUILDDIR] — a fully static `svam` executable (no shared libraries).
# Debian ships no static TetGen, so libtet.a is built here from Debian's own tetgen
# source package (apt-get source; deb-src is enabled for that if it is not), with
# nothing downloaded from anywhere else. Result: BUILDDIR/src/cli/svam (default
# build-static).
set -euo pipefail
cd "$(dirname "$0")/.."
top=$PWD
out="${1:-build-static}"
bash scripts/deps.sh
have_pkg() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }
have_pkg dpkg-dev || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq dpkg-dev >&2

tet="$top/$out-tetgen"
if [ ! -f "$tet/lib/libtet.a" ]; then
  if ! grep -rqs "deb-src" /etc/apt/sources.list /etc/apt/sources.list.d/; then
    cat > /etc/apt/sources.list.d/svam-deb-src.sources <<'SRC'
Types: deb-src
URIs: http://deb.debian.org/debian
Suites: bookworm
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
SRC
    apt-get update -qq
  fi
  rm -rf "$tet" && mkdir -p "$tet/src" "$tet/lib" "$tet/include"
  (cd "$tet/src" && apt-get source -qq tetgen >/dev/null 2>&1)
  srcdir=$(dirname "$(find "$tet/src" -name tetgen.cxx | head -1)")
  [ -f "$srcdir/tetgen.cxx" ] || { echo "static: tetgen.cxx not found in Debian's source package" >&2; exit 1; }
  # Debian's patches (in debian/patches) are applied by apt-get source / dpkg-source.
  for f in tetgen predicates; do
    g++ -O2 -DTETLIBRARY -fPIC -c "$srcdir/$f.cxx" -o "$tet/src/$f.o"
  done
  ar rcs "$tet/lib/libtet.a" "$tet/src/tetgen.o" "$tet/src/predicates.o"
  cp "$srcdir/tetgen.h" "$tet/include/"
fi

if [ ! -d "$out" ]; then
  meson setup "$out" --buildtype=release -Ddefault_library=static -Dtests=false \
    -Dtetgen_dir="$tet" -Dc_link_args=-static -Dcpp_link_args=-static >/dev/null
fi
ninja -C "$out" src/cli/svam >/dev/null
echo "$out/src/cli/svam"
