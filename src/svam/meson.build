# src/svam — the pipeline that ties the modules together.
svam_sources = files('pipeline.c', 'limits.c', 'report.c', 'report_layers.c', 'layer_levels.c',
  'demo.c', 'shapes.c', 'adapt.c', 'repair_inputs.c', 'plc.c', 'plc_names.c')
svam_pipeline = static_library('svam_pipeline', svam_sources,
  include_directories: inc,
  dependencies: [io_dep, geom_dep, voronoi_dep, tet_dep, fem_dep, layers_dep, csg_dep, core_dep, m_dep, thread_dep],
  pic: true)
module_libs += svam_pipeline
