project('svam', ['c'],
  version: '0.1.0',
  license: 'MIT',
  meson_version: '>= 0.63',
  default_options: ['c_std=c99', 'warning_level=3', 'buildtype=release', 'b_ndebug=if-release'])

cc = meson.get_compiler('c')
# Exact predicates silently break under FMA contraction: never contract anywhere.
add_project_arguments('-ffp-contract=off', '-fno-fast-math', language: 'c')
m_dep = cc.find_library('m', required: false)
thread_dep = dependency('threads')

inc = include_directories('include', 'src')

# Each module is a static library of its own so that a module's tests build even when
# another module is being edited; libsvam is the whole of them.
module_libs = []
subdir('src/core')
subdir('src/geom')
subdir('src/io')
subdir('src/voronoi')
subdir('src/fem')
subdir('src/tet')
subdir('src/layers')
subdir('src/csg')
subdir('src/render')
subdir('src/em')
subdir('src/svam')

symbol_map = meson.current_source_dir() / 'src' / 'svam.map'
libsvam = both_libraries('svam',
  link_whole: module_libs,
  link_args: ['-Wl,--version-script=' + symbol_map],
  link_depends: files('src/svam.map'),
  dependencies: [m_dep, thread_dep, tet_deps],
  version: meson.project_version(),
  soversion: '0',
  install: true)
svam_dep = declare_dependency(link_with: libsvam.get_static_lib(), include_directories: inc,
  dependencies: [m_dep, thread_dep, tet_deps])
meson.override_dependency('svam', declare_dependency(link_with: libsvam,
  include_directories: include_directories('include')))

install_subdir('include/svam', install_dir: get_option('includedir'))
pkg = import('pkgconfig')
pkg.generate(libsvam, name: 'svam', description: 'spatially-variant anisotropic metamaterials for 3D volumetric circuits',
  libraries_private: tetgen_found ? ['-lstdc++'] : [])

subdir('src/cli')
if get_option('tests')
  subdir('tests')
endif
subdir('bench')
if get_option('fuzz')
  subdir('fuzz')
endif

# svam as a subproject: dependency('svam', fallback: ['svam', 'svam_subproject_dep']) — the
# same dependency object as the override above, so meson sees no inconsistency.
svam_subproject_dep = dependency('svam')
