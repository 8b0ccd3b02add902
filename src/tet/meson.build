# src/tet — the TetGen shim: the only C++ in svam.
tet_deps = []
tet_sources = []
tetgen_found = false
if get_option('tetgen').allowed()
  add_languages('cpp', native: false, required: get_option('tetgen'))
  cxx = meson.get_compiler('cpp')
  tetlib = cxx.find_library('tet', has_headers: ['tetgen.h'], required: get_option('tetgen'))
  if tetlib.found()
    tetgen_found = true
    tet_deps += [tetlib]
  endif
endif
tet_dep = declare_dependency(include_directories: inc, dependencies: [geom_dep, core_dep] + tet_deps)
