test_csg = executable('test_csg', files('test_csg.c', 'shapes.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  dependencies: [csg_dep, geom_dep, core_dep, m_dep])
module_tests += {'csg': [test_csg, [
  'csg_two_offset_cubes_volume_identities',
]]}
