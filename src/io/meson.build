# src/io — mesh readers (STL, OBJ, VRML), writers (STL, OBJ, VTK) and atomic file writing.
# Depends on core only.
io_sources = files('text.c', 'read.c', 'stl_read.c', 'obj_read.c', 'vrml_read.c', 'vrml_geom.c', 'writer.c',
  'mesh_write.c', 'vtk_write.c')
foreach f : ['zip.c', 'threemf_write.c', 'png_write.c']
  if import('fs').exists(f)
    io_sources += files(f)
  endif
endforeach
svam_io = static_library('svam_io', io_sources,
  include_directories: inc, dependencies: [core_dep, m_dep], pic: true)
module_libs += svam_io
io_dep = declare_dependency(link_with: svam_io, include_directories: inc, dependencies: [core_dep, m_dep])
