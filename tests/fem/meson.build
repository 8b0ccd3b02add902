test_fem = executable('test_fem', files('test_fem.c', 'fem_meshes.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  dependencies: [fem_dep, m_dep, thread_dep])
module_tests += {'fem': [test_fem, [
  'fem_stiffness_of_the_unit_tet_is_the_reference_element_matrix',
  'fem_stiffness_is_bitwise_symmetric_with_sorted_edge_pattern_and_positive_diagonal',
  'fem_constants_are_in_the_null_space_and_rows_sum_to_zero',
  'fem_inverted_or_out_of_range_tets_are_reported_as_bad_mesh',
  'fem_gradient_of_a_linear_field_is_exact',
  'fem_patch_test_reproduces_a_linear_field_with_every_preconditioner',
  'fem_spherical_capacitor_l2_error_falls_fourfold_per_halving',
  'fem_every_preconditioner_gives_the_same_solution',
  'fem_solves_are_byte_identical_whatever_the_thread_count',
  'fem_amg_on_a_grid_with_exact_zero_couplings_matches_jacobi_on_any_thread_count',
  'fem_dropping_exact_zeros_keeps_every_nonzero_and_the_diagonal_in_row_order',
  'fem_transpose_of_the_stiffness_matrix_is_itself_on_any_thread_count',
  'fem_ic0_breakdown_shifts_the_diagonal_or_falls_back_to_jacobi',
  'fem_progress_callback_cancels_the_solve_without_leaks',
  'fem_iteration_cap_reports_not_converged_with_the_residual',
  'fem_allocation_failure_at_every_step_returns_nomem_and_leaks_nothing',
  'fem_amg_v_cycle_is_a_symmetric_positive_operator',
  'fem_amg_v_cycle_is_symmetric_positive_on_a_grid_with_exact_zero_couplings',
  'fem_vertices_in_no_tet_are_not_unknowns_and_get_zero',
  'fem_a_mesh_piece_without_dirichlet_vertices_gets_zero',
  'fem_pcg_refuses_a_non_positive_diagonal_with_every_preconditioner',
]]}

test_estimate = executable('test_estimate', files('test_estimate.c', 'fem_meshes.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  dependencies: [fem_dep, m_dep, thread_dep])
foreach c : [
  'fem_interpolation_error_of_a_linear_field_is_zero',
  'fem_recovered_hessian_of_a_quadratic_is_exact_inside_a_regular_lattice',
  'fem_estimated_level_set_error_tracks_the_spherical_capacitor',
  'fem_interpolation_error_allocation_failures_return_nomem_and_leak_nothing']
  test(c, test_estimate, args: [c], env: test_env, suite: 'fem', timeout: 600)
endforeach
