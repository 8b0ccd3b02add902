# src/csg — exact Booleans (plane-based, per-triangle BSP, exact ray classification).
csg_sources = files('exact.c', 'csg.c', 'candidates.c', 'bsp.c', 'classify.c', 'output.c', 'check.c', 'box_pairs.c',
  'self_union.c')
svam_csg = static_library('svam_csg', csg_sources,
  include_directories: inc, dependencies: [geom_dep, core_dep, m_dep], pic: true)
module_libs += svam_csg
csg_dep = declare_dependency(link_with: svam_csg, include_directories: inc, dependencies: [geom_dep, core_dep, m_dep])
