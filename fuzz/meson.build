# fuzz/ — libFuzzer targets, one per reader and one for svam_generate (meson option
# fuzz=true, needs clang).
# The io and core sources are compiled into each target with coverage + ASan + UBSan,
# so the rest of the build keeps its own flags. Run them with scripts/fuzz.sh.
if cc.get_id() != 'clang'
  error('fuzz=true needs clang: CC=clang meson setup build-fuzz -Dfuzz=true')
endif
fuzz_flags = ['-fsanitize=fuzzer,address,undefined', '-fno-sanitize-recover=undefined', '-g']
fuzz_lib_sources = io_sources + files('../src/core/common.c')
fuzz_targets = {}
foreach name : ['stl_binary', 'stl_ascii', 'obj', 'vrml']
  fuzz_targets += {name: executable('fuzz_' + name, ['fuzz_' + name + '.c'] + fuzz_lib_sources,
    include_directories: inc, c_args: fuzz_flags, link_args: fuzz_flags, dependencies: [m_dep],
    build_by_default: true)}
endforeach

# The exact Boolean on fuzzed closed meshes: core, geom and csg with the fuzz flags.
fuzz_csg_sources = files('../src/core/common.c', '../src/core/block_pool.c') + geom_sources + \
  csg_sources
fuzz_targets += {'csg': executable('fuzz_csg', ['fuzz_csg.c'] + fuzz_csg_sources,
  include_directories: inc, c_args: fuzz_flags, link_args: fuzz_flags, dependencies: [m_dep],
  build_by_default: true)}

# svam_generate on small scenes: every module compiled with the fuzz flags (TetGen itself,
# a system library, is not instrumented; it runs in the forked child anyway).
fuzz_all_sources = files('../src/core/common.c') + geom_sources + io_sources + voronoi_sources + \
  fem_sources + tet_sources + layers_sources + csg_sources + render_sources + svam_sources
if tetgen_found
  fuzz_targets += {'generate': executable('fuzz_generate', ['fuzz_generate.c'] + fuzz_all_sources,
    include_directories: inc,
    c_args: fuzz_flags + tet_c_args, cpp_args: fuzz_flags + ['-DTETLIBRARY', '-DSVAM_HAVE_TETGEN'],
    link_args: fuzz_flags, dependencies: [m_dep, thread_dep] + tet_deps, link_language: 'cpp',
    build_by_default: true)}
endif
