# fuzz/ — libFuzzer targets, one per reader (meson option fuzz=true, needs clang).
# The io and core sources are compiled into each target with coverage + ASan + UBSan,
# so the rest of the build keeps its own flags. Run them with scripts/fuzz.sh.
if cc.get_id() != 'clang'
  error('fuzz=true needs clang: CC=clang meson setup build-fuzz -Dfuzz=true')
endif
fuzz_flags = ['-fsanitize=fuzzer,address,undefined', '-fno-sanitize-recover=undefined', '-g']
fuzz_lib_sources = io_sources + files('../src/core/common.c')
fuzz_targets = {}
foreach name : ['stl_binary', 'stl_ascii', 'obj']
  fuzz_targets += {name: executable('fuzz_' + name, ['fuzz_' + name + '.c'] + fuzz_lib_sources,
    include_directories: inc, c_args: fuzz_flags, link_args: fuzz_flags, dependencies: [m_dep],
    build_by_default: true)}
endforeach
