# The svam command: main.c dispatches to one file per subcommand (cmd_*.c).
cli_sources = files('main.c')
foreach f : ['cmd_check.c', 'cmd_cells.c', 'cmd_boolean.c', 'cmd_generate.c', 'cmd_export.c', 'cmd_slice.c', 'cli_util.c']
  if import('fs').exists(f)
    cli_sources += files(f)
  endif
endforeach
svam_exe = executable('svam', cli_sources,
  include_directories: inc,
  dependencies: [svam_dep],
  link_language: tetgen_found ? 'cpp' : 'c',
  install: true)
