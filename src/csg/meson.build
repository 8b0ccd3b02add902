# src/csg — owned by the csg module. List this module's sources here.
csg_sources = files()
if csg_sources.length() > 0
  svam_csg = static_library('svam_csg', csg_sources,
    include_directories: inc, dependencies: [geom_dep, core_dep, m_dep], pic: true)
  module_libs += svam_csg
  csg_dep = declare_dependency(link_with: svam_csg, include_directories: inc, dependencies: [geom_dep, core_dep, m_dep])
else
  csg_dep = declare_dependency(include_directories: inc, dependencies: [geom_dep, core_dep, m_dep])
endif
