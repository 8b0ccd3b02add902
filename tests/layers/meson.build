# TetGen (through the tet module) supplies an unstructured mesh for one test only; the
# layers library itself does not depend on it.
# The project's mesh checker is used when geom provides it (it is being written in
# parallel); without it the tests still count edges and fans by index themselves.
layers_test_args = []
if import('fs').exists('../../src/geom/diagnose.c') and import('fs').exists('../../src/geom/predicates.c') and import('fs').exists('../../src/geom/tritri.c')
  layers_test_args += '-DSVAM_TEST_HAVE_DIAGNOSE'
endif
test_layers = executable('test_layers', files('test_layers.c', 'layers_grid.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  c_args: layers_test_args,
  dependencies: [layers_dep, tet_dep, geom_dep, core_dep, m_dep],
  link_language: tetgen_found ? 'cpp' : 'c')
module_tests += {'layers': [test_layers, [
  'layers_fraction_formula_matches_truncated_powers',
  'layers_linear_field_gives_slabs_with_analytic_volumes',
  'layers_fill_03_gives_material1_fraction_03',
  'layers_distance_field_gives_closed_spherical_shells',
  'layers_random_field_matches_formula_and_closes',
  'layers_cube_minus_inner_cube_domain_is_closed_and_exact',
  'layers_levels_through_vertices_still_give_valid_solids',
  'layers_random_ties_over_many_seeds_stay_closed_and_manifold',
  'layers_points_rounding_onto_a_vertex_become_that_vertex',
  'layers_domain_touching_along_edge_and_vertex_is_split_per_shell',
  'layers_odd_layer_count_ends_with_a_half_period',
  'layers_isosurface_of_linear_field_is_a_flat_open_square',
  'layers_neighbors_are_symmetric_and_boundary_count_is_right',
  'layers_neighbors_equal_brute_force_on_shuffled_and_coned_grids',
  'layers_neighbors_allocation_failure_leaks_nothing',
  'layers_rejects_bad_options_and_input',
  'layers_empty_mesh_and_cancellation',
  'layers_random_field_on_tetgen_delaunay_mesh',
  'layers_output_is_deterministic',
  'layers_allocation_failure_at_every_step_leaks_nothing',
  'layers_clearance_keeps_every_level_crossing_away_from_mesh_vertices',
  'layers_clearance_leaves_values_far_from_levels_alone',
]]}

test_thickness = executable('test_thickness', files('test_thickness.c', 'layers_grid.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  dependencies: [layers_dep, geom_dep, core_dep, m_dep])
module_tests += {'layers_thickness': [test_thickness, [
  'thickness_of_slabs_is_their_width_by_weighted_volume_when_every_tet_is_traced',
  'thickness_of_slabs_is_their_width_by_weighted_volume_when_the_tets_are_sampled',
]]}
