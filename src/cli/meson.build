# The svam command: main.c dispatches to one file per subcommand (cmd_*.c); a
# subcommand is compiled in when its file exists.
cli_sources = files('main.c')
cli_args = []
foreach name : ['check', 'cells', 'boolean', 'generate', 'export', 'slice', 'coupler', 'crosstalk']
  if import('fs').exists('cmd_' + name + '.c')
    cli_sources += files('cmd_' + name + '.c')
    cli_args += '-DSVAM_CLI_HAVE_' + name.to_upper()
  endif
endforeach
if import('fs').exists('cli_util.c')
  cli_sources += files('cli_util.c')
endif
svam_exe = executable('svam', cli_sources,
  include_directories: inc,
  c_args: cli_args,
  dependencies: [svam_dep],
  link_language: tetgen_found ? 'cpp' : 'c',
  install: true)
