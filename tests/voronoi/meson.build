test_voronoi = executable('test_voronoi', files('test_voronoi.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  dependencies: [voronoi_dep, geom_dep, tet_dep, m_dep],
  link_language: tetgen_found ? 'cpp' : 'c')
module_tests += {'voronoi': [test_voronoi, [
  'delaunay_random_points_are_valid_and_fill_their_hull',
  'delaunay_empty_sphere_on_grid_points',
  'delaunay_box_face_samples_have_no_flat_tets',
  'delaunay_cospherical_cube_corners_and_sphere_lattice',
  'delaunay_duplicates_are_merged_and_reported',
  'delaunay_rejects_coplanar_and_too_few_points',
  'delaunay_allocation_failures_leak_nothing',
  'cells_two_boxes_partition_the_box',
  'cells_lattice_aligned_boxes_are_closed_without_degenerate_triangles',
  'cells_six_spheres_and_boxes_partition_the_box',
  'cells_single_component_fills_the_box',
  'cells_reject_overlapping_and_too_close_components',
  'cells_allocation_failures_leak_nothing',
]]}
