# Exact predicates (predicates.c, fixed.c for integer points), mesh core and diagnosis (mesh*.c), BVH.
geom_sources = files()
foreach f : ['predicates.c', 'fixed.c', 'mesh.c', 'diagnose.c', 'repair.c', 'repair_weld.c',
    'repair_degenerate.c', 'repair_holes.c', 'bvh.c', 'tritri.c', 'round.c', 'round_sheets.c']
  if import('fs').exists(f)
    geom_sources += files(f)
  endif
endforeach
svam_geom = static_library('svam_geom', geom_sources,
  include_directories: inc, dependencies: [core_dep, m_dep], pic: true)
module_libs += svam_geom
geom_dep = declare_dependency(link_with: svam_geom, include_directories: inc, dependencies: [core_dep])
