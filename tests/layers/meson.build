test_layers = executable('test_layers', files('test_layers.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  dependencies: [layers_dep, geom_dep, core_dep, m_dep])
module_tests += {'layers': [test_layers, [
  'layers_smoke',
]]}
