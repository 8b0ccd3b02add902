test_voronoi = executable('test_voronoi', files('test_voronoi.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  dependencies: [voronoi_dep, geom_dep, tet_dep, m_dep],
  link_language: tetgen_found ? 'cpp' : 'c')
module_tests += {'voronoi': [test_voronoi, [
  'delaunay_random_points_are_valid_and_fill_their_hull',
  'delaunay_empty_sphere_on_grid_points',
  'delaunay_box_face_samples_have_no_flat_tets',
  'delaunay_cospherical_cube_corners_and_sphere_lattice',
  'delaunay_cylinder_samples_with_and_without_fixed_point_images',
  'delaunay_cavities_of_hundreds_of_vertices_link_like_small_ones',
  'delaunay_duplicates_are_merged_and_reported',
  'delaunay_rejects_coplanar_and_too_few_points',
  'delaunay_allocation_failures_leak_nothing',
  'delaunay_filters_agree_with_exact_predicates',
  'delaunay_equals_tetgen_on_points_in_general_position',
  'cells_two_boxes_partition_the_box',
  'cells_lattice_aligned_boxes_are_closed_without_degenerate_triangles',
  'cells_six_spheres_and_boxes_partition_the_box',
  'cells_single_component_fills_the_box',
  'cells_reject_overlapping_and_too_close_components',
  'cells_narrow_gap_costs_no_more_sites_and_its_wall_is_on_the_mid_plane',
  'cells_allocation_failures_leak_nothing',
]]}

# svam_cells_clean (src/voronoi/clean.c): a separate executable
test_clean = executable('test_clean', files('test_clean.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  dependencies: [svam_dep],
  link_language: tetgen_found ? 'cpp' : 'c')
module_tests += {'voronoi_clean': [test_clean, [
  'clean_mixed_scene_keeps_cells_closed_embedded_and_partitioning',
  'clean_demo_circuit_short_edges_drop_to_near_zero',
  'clean_allocation_failures_leave_cells_unchanged_and_leak_nothing',
  'clean_is_deterministic_and_stable_on_its_result',
  'clean_rejects_bad_arguments_and_keeps_features',
  'clean_without_decimation_keeps_more_of_the_walls_and_every_invariant',
]]}
