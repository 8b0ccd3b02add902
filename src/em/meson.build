# src/em — 2D full-wave FDFD (H out of the plane, anisotropic cells, stretched-coordinate
# absorbers, direct block solver), the paper's slab coupler and its exact supermodes.
# Depends on core only.
em_sources = files('slabs.c', 'bessel.c', 'fdfd.c', 'blocks.c', 'modes.c', 'coupler.c')
svam_em = static_library('svam_em', em_sources,
  include_directories: inc, dependencies: [core_dep, m_dep], pic: true)
module_libs += svam_em
em_dep = declare_dependency(link_with: svam_em, include_directories: inc,
  dependencies: [core_dep, m_dep])
