# src/tet — the TetGen shim: the only C++ in svam (tetgen_shim.cpp); the C files hold
# the public API, the exact validation and the process isolation.
tet_deps = []
tet_sources = files('tet.c', 'tet_check.c', 'tet_run.c', 'tet_where.c')
tet_c_args = []
tetgen_found = false
if get_option('tetgen').allowed()
  have_cpp = add_languages('cpp', native: false, required: get_option('tetgen'))
  if have_cpp
    cxx = meson.get_compiler('cpp')
    tetgen_dir = get_option('tetgen_dir')
    if tetgen_dir != ''
      # A static TetGen built from Debian's source package (scripts/static.sh).
      tetgen_inc = '-I' + (tetgen_dir / 'include')
      tetlib = declare_dependency(
        dependencies: cxx.find_library('tet', dirs: [tetgen_dir / 'lib'], static: true,
          has_headers: ['tetgen.h'], header_args: [tetgen_inc], required: get_option('tetgen')),
        compile_args: [tetgen_inc])
    else
      tetlib = cxx.find_library('tet', has_headers: ['tetgen.h'], required: get_option('tetgen'))
    endif
    if tetlib.found()
      tetgen_found = true
      tet_deps += [tetlib]
      tet_sources += files('tetgen_shim.cpp')
      tet_c_args += ['-DSVAM_HAVE_TETGEN']
    endif
  endif
endif
svam_tet = static_library('svam_tet', tet_sources,
  include_directories: inc,
  c_args: tet_c_args,
  cpp_args: ['-DTETLIBRARY', '-DSVAM_HAVE_TETGEN'],
  dependencies: [geom_dep, core_dep, m_dep] + tet_deps,
  pic: true)
module_libs += svam_tet
tet_dep = declare_dependency(link_with: svam_tet, include_directories: inc,
  dependencies: [geom_dep, core_dep] + tet_deps)
