# src/voronoi — owned by the voronoi module: Delaunay, BRIO sort, Voronoi cells.
# cells.c builds the complex, cells_check.c checks it exactly against the components,
# cells_driver.c runs sampling, Delaunay, cells and checks; clean*.c simplify the complex.
voronoi_sources = files('sort.c', 'delaunay.c', 'sample.c', 'cells.c', 'cells_check.c',
  'cells_driver.c', 'clean.c', 'clean_guard.c', 'clean_flip.c', 'clean_out.c')
svam_voronoi = static_library('svam_voronoi', voronoi_sources,
  include_directories: inc, dependencies: [geom_dep, core_dep, m_dep], pic: true)
module_libs += svam_voronoi
voronoi_dep = declare_dependency(link_with: [svam_voronoi, svam_geom], include_directories: inc,
  dependencies: [geom_dep, core_dep, m_dep])
