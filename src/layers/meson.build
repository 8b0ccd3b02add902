# src/layers — owned by the layers module: interval volumes (marching tetrahedra over
# bands of a P1 field) and the two material solids.
layers_sources = files('levels.c', 'neighbors.c', 'extract.c', 'manifold.c', 'build.c', 'thickness.c', 'equalize.c')
svam_layers = static_library('svam_layers', layers_sources,
  include_directories: inc, dependencies: [geom_dep, core_dep, m_dep], pic: true)
module_libs += svam_layers
layers_dep = declare_dependency(link_with: svam_layers, include_directories: inc, dependencies: [geom_dep, core_dep, m_dep])
