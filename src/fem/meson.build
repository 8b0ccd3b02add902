# src/fem — owned by the fem module. List this module's sources here.
fem_sources = files('pool.c', 'kernels.c', 'csr.c', 'assemble.c', 'ic0.c', 'amg.c', 'amg_cycle.c', 'solve.c', 'order.c', 'estimate.c')
if fem_sources.length() > 0
  svam_fem = static_library('svam_fem', fem_sources,
    include_directories: inc, dependencies: [core_dep, m_dep, thread_dep], pic: true)
  module_libs += svam_fem
  fem_dep = declare_dependency(link_with: svam_fem, include_directories: inc, dependencies: [core_dep, m_dep, thread_dep])
else
  fem_dep = declare_dependency(include_directories: inc, dependencies: [core_dep, m_dep, thread_dep])
endif
