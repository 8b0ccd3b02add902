svam_core = static_library('svam_core', files('common.c', 'block_pool.c'),
  include_directories: inc, dependencies: [m_dep], pic: true)
module_libs += svam_core
core_dep = declare_dependency(link_with: svam_core, include_directories: inc, dependencies: [m_dep])
