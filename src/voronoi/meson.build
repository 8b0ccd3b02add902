# src/voronoi — owned by the voronoi module: Delaunay, BRIO sort, Voronoi cells.
voronoi_sources = files('sort.c', 'delaunay.c')
voronoi_sources += files('clean.c')
foreach f : ['cells.c', 'sample.c']
  if import('fs').exists(f)
    voronoi_sources += files(f)
  endif
endforeach
svam_voronoi = static_library('svam_voronoi', voronoi_sources,
  include_directories: inc, dependencies: [geom_dep, core_dep, m_dep], pic: true)
module_libs += svam_voronoi
voronoi_dep = declare_dependency(link_with: [svam_voronoi, svam_geom], include_directories: inc,
  dependencies: [geom_dep, core_dep, m_dep])
