# src/layers — owned by the layers module. List this module's sources here.
layers_sources = files()
if layers_sources.length() > 0
  svam_layers = static_library('svam_layers', layers_sources,
    include_directories: inc, dependencies: [geom_dep, core_dep, m_dep], pic: true)
  module_libs += svam_layers
  layers_dep = declare_dependency(link_with: svam_layers, include_directories: inc, dependencies: [geom_dep, core_dep, m_dep])
else
  layers_dep = declare_dependency(include_directories: inc, dependencies: [geom_dep, core_dep, m_dep])
endif
