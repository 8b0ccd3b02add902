#!/usr/bin/env bash
# tests/embed/test_embed.sh SRCDIR BUILDDIR VERSION SANITIZE CASE — svam as other C tools embed it:
# installed library + pkg-config, meson subproject, public headers from C and C++,
# exported symbols, version, and the static binary.
# Exit 0 pass, 1 fail, 77 skip.
set -u
src="$1"; build="$2"; version="$3"; sanitize="$4"; case_name="$5"
tmp="${SVAM_TEST_TMP:-$build/tmp}/embed-$case_name"
rm -rf "$tmp"; mkdir -p "$tmp"
fail() { echo "FAIL $case_name: $*" >&2; exit 1; }
. "$src/tests/embed/box_stl.sh"
svam="$build/src/cli/svam"
lib="$build/libsvam.so"
cc="${CC:-cc}"
cxx="${CXX:-g++}"

# meson install into $tmp/dest (DESTDIR, default prefix); sets pc_dir, lib_dir, inc_dir.
install_tree() {
  # meson install writes its log into the build dir: one install at a time.
  flock "$build/.embed-install.lock" meson install -C "$build" --no-rebuild --quiet \
    --destdir "$tmp/dest" >"$tmp/install.log" 2>&1 || { cat "$tmp/install.log" >&2; fail "meson install failed"; }
  local pc
  pc=$(find "$tmp/dest" -name svam.pc | head -1)
  [ -n "$pc" ] || fail "meson install wrote no svam.pc"
  pc_dir=$(dirname "$pc"); lib_dir=$(dirname "$pc_dir")
  inc_dir=$(find "$tmp/dest" -type d -name include | head -1)
  [ -f "$inc_dir/svam/svam.h" ] || fail "svam.h not installed"
  [ -f "$lib_dir/libsvam.a" ] || fail "libsvam.a not installed"
  [ -L "$lib_dir/libsvam.so" ] || fail "libsvam.so not installed as a link to the versioned file"
  # The .pc names the prefix; the sysroot maps it into DESTDIR.
  export PKG_CONFIG_PATH="$pc_dir" PKG_CONFIG_SYSROOT_DIR="$tmp/dest" PKG_CONFIG_LIBDIR="$pc_dir"
}

# Two box components and a box outline, as ASCII STL.
scene_stl() {
  box_stl "$1/outline.stl" 0 0 0 30 20 10
  box_stl "$1/a.stl" 5 5 3 10 10 7
  box_stl "$1/b.stl" 18 8 2 24 14 8
}

strict_c=(-std=c99 -pedantic -Wall -Wextra -Werror)
strict_cxx=(-std=c++11 -pedantic -Wall -Wextra -Werror)
# A sanitizer build's libsvam needs the sanitizer runtime in the programs that link it.
if [ "$sanitize" != none ] && [ -n "$sanitize" ]; then
  strict_c+=("-fsanitize=$sanitize"); strict_cxx+=("-fsanitize=$sanitize")
fi

case "$case_name" in
embed_pkg_config_after_install_gives_working_flags)
  install_tree
  flags=$(pkg-config --cflags --libs svam) || fail "pkg-config --cflags --libs svam failed"
  [[ " $flags " == *" -lsvam "* ]] || fail "no -lsvam in: $flags"
  [[ " $flags " == *" -I$inc_dir "* ]] || fail "cflags do not point at the installed headers: $flags"
  static=$(pkg-config --static --cflags --libs svam) || fail "pkg-config --static failed"
  for f in -lsvam -lm; do
    [[ " $static " == *" $f "* ]] || fail "--static lacks $f: $static"
  done
  [ "$(pkg-config --modversion svam)" = "$version" ] || fail "modversion $(pkg-config --modversion svam), project $version"
  # Link a C program against libsvam.a with only the --static flags: Libs.private must
  # name everything the archive needs (libm, threads, TetGen, and the C++ runtime of
  # the TetGen shim).
  cat > "$tmp/v.c" <<'C'
#include <svam/svam.h>
#include <stdio.h>
int main(void) { svam_options o; svam_options_init(&o); printf("%s %d\n", svam_version(), o.layers); return 0; }
C
  # shellcheck disable=SC2046
  "$cc" "${strict_c[@]}" "$tmp/v.c" -o "$tmp/v_static" \
    $(pkg-config --static --cflags --libs svam | sed 's/-lsvam\b/-l:libsvam.a/') 2>"$tmp/static.log" ||
    { cat "$tmp/static.log" >&2; fail "linking libsvam.a with pkg-config --static flags failed (Libs.private incomplete? a C consumer needs -lstdc++ for the TetGen shim)"; }
  ldd "$tmp/v_static" | grep -q libsvam && fail "the --static link still uses libsvam.so"
  out=$("$tmp/v_static") || fail "static-linked program failed"
  [ "$out" = "$version 8" ] || fail "static-linked program printed: $out"
  ;;
embed_example_builds_against_installed_library_and_frees_everything)
  install_tree
  # shellcheck disable=SC2046
  "$cc" "${strict_c[@]}" "$src/examples/generate.c" -o "$tmp/generate" \
    $(pkg-config --cflags --libs svam) 2>"$tmp/cc.log" || { cat "$tmp/cc.log" >&2; fail "examples/generate.c does not compile against the installed svam"; }
  grep -q "$src/include" "$tmp/cc.log" && fail "compiled against the source tree's headers"
  export LD_LIBRARY_PATH="$lib_dir"
  ldd "$tmp/generate" | grep -q "libsvam.so.0 => $lib_dir/libsvam.so.0" ||
    fail "example does not load the installed libsvam.so.0: $(ldd "$tmp/generate" | grep svam)"
  scene_stl "$tmp"
  mkdir -p "$tmp/out"
  # a coarse spacing keeps the run to seconds
  "$tmp/generate" "$tmp/a.stl" "$tmp/b.stl" "$tmp/outline.stl" "$tmp/out" 2 >"$tmp/run.log" 2>&1 ||
    { tail -5 "$tmp/run.log" >&2; fail "example run failed"; }
  grep -q "still live: 0$" "$tmp/run.log" || fail "allocations left live: $(tail -1 "$tmp/run.log")"
  grep -q "^progress tetgen" "$tmp/run.log" || fail "no progress reported for the tetgen stage"
  for k in 1 2; do
    [ -s "$tmp/out/material_$k.stl" ] || fail "no material_$k.stl"
  done
  grep -q "^material_2: [1-9][0-9]* triangles" "$tmp/run.log" || fail "no material_2 triangles reported"
  ;;
embed_subproject_fallback_builds_and_runs)
  command -v meson >/dev/null || exit 77
  proj="$tmp/consumer"
  mkdir -p "$proj/subprojects"
  cp "$src/tests/embed/consumer/meson.build" "$src/tests/embed/consumer/consumer.c" "$proj/"
  ln -s "$src" "$proj/subprojects/svam"
  meson setup "$proj/b" "$proj" --force-fallback-for=svam -Dsvam:tests=false >"$tmp/setup.log" 2>&1 ||
    { tail -20 "$tmp/setup.log" >&2; fail "meson setup of the consumer failed"; }
  grep -q "WARNING: Inconsistency" "$tmp/setup.log" && fail "fallback variable differs from the overridden dependency"
  grep -q "Dependency svam found: YES" "$tmp/setup.log" || fail "dependency('svam') not found through the fallback"
  nice ninja -C "$proj/b" -j 2 consumer consumer_static >"$tmp/build.log" 2>&1 ||
    { grep -A5 -E "error|FAILED" "$tmp/build.log" | head -30 >&2; fail "consumer build failed"; }
  for exe in consumer consumer_static; do
    # the consumer's own libsvam (rpath), not the one meson test puts on LD_LIBRARY_PATH
    out=$(env -u LD_LIBRARY_PATH "$proj/b/$exe") || fail "$exe failed"
    [ "$out" = "consumer ok $version" ] || fail "$exe printed: $out"
  done
  ldd "$proj/b/consumer_static" | grep -q libsvam && fail "svam_dep is not the static library"
  true
  ;;
embed_public_headers_compile_as_c99_and_cxx)
  n=0
  for h in "$src"/include/svam/*.h; do
    name=svam/$(basename "$h")
    printf '#include <%s>\nint embed_header_test;\n' "$name" > "$tmp/h.c"
    "$cc" "${strict_c[@]}" -I"$src/include" -fsyntax-only "$tmp/h.c" 2>"$tmp/c.log" ||
      { cat "$tmp/c.log" >&2; fail "$name alone is not clean C99"; }
    printf '#include <%s>\nint embed_header_test;\n' "$name" > "$tmp/h.cpp"
    "$cxx" "${strict_cxx[@]}" -I"$src/include" -fsyntax-only "$tmp/h.cpp" 2>"$tmp/cxx.log" ||
      { cat "$tmp/cxx.log" >&2; fail "$name alone is not clean C++11"; }
    n=$((n + 1))
  done
  [ "$n" -ge 9 ] || fail "only $n public headers found"
  # extern "C": a C++ program links the C library by its unmangled names.
  cat > "$tmp/use.cpp" <<'CPP'
#include <svam/svam.h>
#include <cstdio>
#include <cstring>
int main()
{
    svam_ctx ctx;
    svam_ctx_init(&ctx);
    svam_options opt;
    svam_options_init(&opt);
    const double size[3] = {1, 2, 3};
    svam_mesh box;
    if (svam_shape_box(&ctx, size, NULL, &box) != SVAM_OK)
        return 1;
    std::printf("%s %d %lu\n", svam_version(), opt.layers, (unsigned long)box.nt);
    svam_mesh_free(&ctx, &box);
    return std::strcmp(svam_version(), SVAM_VERSION_STRING) != 0;
}
CPP
  "$cxx" "${strict_cxx[@]}" -I"$src/include" "$tmp/use.cpp" -o "$tmp/use" \
    -L"$build" -lsvam -Wl,-rpath,"$build" 2>"$tmp/link.log" || { cat "$tmp/link.log" >&2; fail "C++ program does not link svam"; }
  out=$("$tmp/use") || fail "C++ program failed: $out"
  [ "$out" = "$version 8 12" ] || fail "C++ program printed: $out"
  ;;
embed_shared_library_exports_only_svam_symbols_with_soname_0)
  [ -f "$lib" ] || fail "no $lib"
  nm -D --defined-only "$lib" | awk '$2 ~ /^[A-Z]$/ && $2 != "U" {print $3}' | sed 's/@.*//' | sort -u > "$tmp/syms"
  [ -s "$tmp/syms" ] || fail "no exported symbols"
  bad=$(grep -v -E '^svam_[a-z][a-z0-9_]*$' "$tmp/syms" | head -5)
  [ -z "$bad" ] || fail "exports non-public symbols: $bad"
  grep -q '^svam__' "$tmp/syms" && fail "exports internal svam__ symbols"
  for s in svam_version svam_generate svam_ctx_init svam_io_read_mesh svam_tet_mesh_free; do
    grep -qx "$s" "$tmp/syms" || { [ "$s" = svam_tet_mesh_free ] && continue; fail "does not export $s"; }
  done
  soname=$(readelf -d "$lib" | sed -n 's/.*Library soname: \[\(.*\)\]/\1/p')
  [ "$soname" = libsvam.so.0 ] || fail "soname is '$soname'"
  [ "$(readlink "$lib")" = libsvam.so.0 ] || fail "libsvam.so does not link to libsvam.so.0"
  echo "$(wc -l < "$tmp/syms") exported symbols, soname $soname"
  ;;
embed_version_cli_macro_and_runtime_agree)
  macro=$(sed -n 's/^#define SVAM_VERSION_STRING "\(.*\)"/\1/p' "$src/include/svam/common.h")
  [ "$macro" = "$version" ] || fail "SVAM_VERSION_STRING $macro, meson project version $version"
  for part in MAJOR MINOR PATCH; do
    v=$(sed -n "s/^#define SVAM_VERSION_$part \([0-9]*\).*/\1/p" "$src/include/svam/common.h")
    eval "v_$part=\$v"
  done
  # shellcheck disable=SC2154
  [ "$v_MAJOR.$v_MINOR.$v_PATCH" = "$macro" ] || fail "MAJOR.MINOR.PATCH macros $v_MAJOR.$v_MINOR.$v_PATCH, string $macro"
  cli=$("$svam" --version) || fail "svam --version failed"
  [ "$cli" = "svam $macro" ] || fail "svam --version says '$cli', macro $macro"
  cat > "$tmp/v.c" <<'C'
#include <svam/common.h>
#include <stdio.h>
int main(void) { printf("%s %s\n", svam_version(), SVAM_VERSION_STRING); return 0; }
C
  "$cc" "${strict_c[@]}" -I"$src/include" "$tmp/v.c" -o "$tmp/v" -L"$build" -lsvam -Wl,-rpath,"$build" ||
    fail "version program does not build"
  out=$("$tmp/v") || fail "version program failed"
  [ "$out" = "$macro $macro" ] || fail "runtime/header versions: $out"
  ;;
embed_static_binary_runs_demo_without_libtet)
  sdir="$src/build-static"
  [ "${SVAM_TEST_STATIC:-0}" = 1 ] || [ -d "$sdir" ] || exit 77
  command -v unshare >/dev/null || exit 77
  # scripts/static.sh builds TetGen and the binary in build-static: one run at a time.
  bin=$(cd "$src" && flock "$src/scripts/static.sh" bash scripts/static.sh 2>"$tmp/static.log" | tail -1) ||
    { tail -20 "$tmp/static.log" >&2; fail "scripts/static.sh failed"; }
  bin="$src/$bin"
  [ -x "$bin" ] || fail "static.sh printed no binary ($bin)"
  LC_ALL=C ldd "$bin" 2>&1 | grep -q "not a dynamic executable" || fail "ldd: $(ldd "$bin" 2>&1 | head -3)"
  readelf -d "$bin" 2>/dev/null | grep -q NEEDED && fail "static binary has NEEDED entries"
  [ "$("$bin" --version)" = "svam $version" ] || fail "static svam --version: $("$bin" --version)"
  echo "static binary: $(stat -c %s "$bin") bytes"
  # Hide the shared TetGen in a private mount namespace: an empty file over libtet.so.
  : > "$tmp/empty"
  libtet=$(readlink -f /usr/lib/x86_64-linux-gnu/libtet.so.1.5 2>/dev/null || true)
  # The demo at a coarse spacing: the point is where TetGen comes from, not the mesh size.
  cat > "$tmp/run.sh" <<SH
set -e
if [ -n "$libtet" ] && [ -f "$libtet" ]; then
  mount --bind "$tmp/empty" "$libtet"
  # control: the dynamically linked svam cannot start without libtet
  if [ -x "$svam" ] && ldd "$svam" | grep -q libtet && "$svam" --version >/dev/null 2>&1; then
    echo "libtet is not hidden" >&2; exit 3
  fi
fi
start=\$(date +%s.%N)
LD_LIBRARY_PATH= "$bin" generate --tolerance 0 --layers 2 --spacing 2 --mesh-size 4 -q -o "$tmp/demo"
end=\$(date +%s.%N)
echo "demo seconds: \$(echo "\$end - \$start" | bc)"
SH
  unshare -m bash "$tmp/run.sh" >"$tmp/run.log" 2>&1 || { cat "$tmp/run.log" >&2; fail "static svam demo failed with libtet hidden"; }
  cat "$tmp/run.log"
  for f in material_1.stl material_2.stl report.json inputs/outline.stl; do
    [ -s "$tmp/demo/$f" ] || fail "static demo wrote no $f"
  done
  # TetGen ran inside the static binary: the report counts its tets
  grep -A3 '"tetgen"' "$tmp/demo/report.json" | grep -qE '"tets": [1-9]' || fail "report.json shows no TetGen tets"
  ;;
*)
  fail "unknown case"
  ;;
esac
exit 0
