test_tet = executable('test_tet', files('test_tet.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  dependencies: [tet_dep, m_dep, thread_dep], link_language: tetgen_found ? 'cpp' : 'c')
module_tests += {'tet': [test_tet, [
  'tet_cube_volumes_sum_to_one_and_tets_are_positive',
  'tet_internal_facet_splits_regions_of_half_volume_with_marked_faces',
  'tet_interface_faces_are_shared_by_tets_of_both_regions',
  'tet_box_with_cubic_hole_has_box_minus_hole_volume',
  'tet_max_volume_bounds_every_tet',
  'tet_region_volume_bound_applies_only_in_its_region',
  'tet_quality_bound_adds_tets_and_bounds_radius_edge_ratio',
  'tet_preserve_boundary_keeps_the_input_triangles',
  'tet_in_process_run_gives_the_isolated_result',
  'tet_two_cells_with_a_component_each_mesh_like_the_svam',
  'tet_free_vertices_inside_are_used_and_outside_are_kept_unreferenced',
  'tet_self_intersecting_plc_is_refused',
  'tet_open_surface_is_refused',
  'tet_fewer_than_four_points_are_refused',
  'tet_coplanar_points_are_refused',
  'tet_hole_point_outside_or_on_a_facet_is_refused',
  'tet_hole_point_outside_an_l_shaped_domain_but_inside_its_box_is_refused',
  'tet_nan_coordinate_is_refused',
  'tet_index_out_of_range_is_refused',
  'tet_degenerate_duplicate_facets_and_vertices_are_refused',
  'tet_bad_options_and_region_attributes_are_refused',
  'tet_crash_in_the_child_is_reported_as_tetgen_error',
  'tet_tetgen_error_on_unvalidated_input_is_contained',
  'tet_limits_refuse_meshes_that_are_too_big_or_too_slow',
  'tet_progress_callback_cancels_the_run',
  'tet_allocation_failure_at_every_step_leaks_nothing',
  'tet_concurrent_runs_from_threads_give_identical_meshes',
  'tet_delaunay_of_points_in_a_cube_fills_the_cube',
  'tet_delaunay_leaves_duplicate_points_unreferenced',
]]}

# The conversion of TetGen's face list, on hand-made raw results (no TetGen run).
test_tet_faces = executable('test_tet_faces', files('test_tet_faces.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  dependencies: [tet_dep, m_dep, thread_dep], link_language: tetgen_found ? 'cpp' : 'c')
module_tests += {'tet_faces': [test_tet_faces, [
  'tet_faces_stale_flipped_pair_is_replaced_by_the_tets_faces',
  'tet_faces_a_face_of_no_tet_is_an_internal_error',
]]}
