# src/voronoi — owned by the voronoi module. List this module's sources here.
voronoi_sources = files()
if voronoi_sources.length() > 0
  svam_voronoi = static_library('svam_voronoi', voronoi_sources,
    include_directories: inc, dependencies: [geom_dep, core_dep, m_dep], pic: true)
  module_libs += svam_voronoi
  voronoi_dep = declare_dependency(link_with: svam_voronoi, include_directories: inc, dependencies: [geom_dep, core_dep, m_dep])
else
  voronoi_dep = declare_dependency(include_directories: inc, dependencies: [geom_dep, core_dep, m_dep])
endif
