# src/render — exact plane sections of closed meshes, and SVG / PNG pictures of them.
# Depends on core and io (the PNG writer and atomic files).
render_sources = files('section.c', 'picture.c', 'bands.c')
svam_render = static_library('svam_render', render_sources,
  include_directories: inc, dependencies: [io_dep, core_dep, m_dep], pic: true)
module_libs += svam_render
render_dep = declare_dependency(link_with: svam_render, include_directories: inc,
  dependencies: [io_dep, core_dep, m_dep])
