# src/io — owned by the io module. List this module's sources here.
io_sources = files()
if io_sources.length() > 0
  svam_io = static_library('svam_io', io_sources,
    include_directories: inc, dependencies: [core_dep, m_dep], pic: true)
  module_libs += svam_io
  io_dep = declare_dependency(link_with: svam_io, include_directories: inc, dependencies: [core_dep, m_dep])
else
  io_dep = declare_dependency(include_directories: inc, dependencies: [core_dep, m_dep])
endif
