# tests/geom — the predicates block (test_predicates) goes first, owned by the predicates
# work; the mesh block below is independent of it.

# ---- exact predicates and segment/triangle intersection (predicates.c, tritri.c) ----
test_predicates = executable('test_predicates', files('test_predicates.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  dependencies: [geom_dep, m_dep])
module_tests += {'predicates': [test_predicates, [
  'predicates_sign_conventions_match_the_header_on_textbook_cases',
  'predicates_orient_signs_match_bigint_on_random_inputs',
  'predicates_incircle_insphere_signs_match_bigint_on_random_inputs',
  'predicates_orient_signs_match_bigint_near_lines_and_planes',
  'predicates_incircle_insphere_signs_match_bigint_near_circles_and_spheres',
  'predicates_exact_zero_on_cospherical_and_coplanar_points_with_inexact_differences',
  'predicates_signs_match_bigint_on_integer_grids_and_lattice_spheres',
  'predicates_signs_match_bigint_at_extreme_magnitudes',
  'predicates_antisymmetric_under_swaps_and_invariant_under_exact_translation',
  'predicates_split_and_product_are_exact_and_fail_if_fma_contracted',
  'predicates_signs_exact_when_products_need_all_106_bits',
  'predicates_signs_match_bigint_when_points_share_coordinates_exactly',
  'predicates_axis_rectangles_are_exactly_cocircular_and_near_rectangles_are_not',
  'predicates_insphere_sos_matches_bigint_on_shared_coordinates_and_rectangles',
  'predicates_insphere_sos_matches_the_perturbed_bigint_determinant',
  'predicates_fixed_point_signs_match_bigint_on_grids_box_faces_and_spheres',
  'predicates_fixed_point_signs_match_bigint_at_the_full_62_bit_range',
  'predicates_fixed_point_conversion_is_exact_or_refused',
  'predicates_limb_products_equal_the_portable_forms_and_bigint',
  'predicates_insphere_sos_is_definite_and_antisymmetric_on_cospherical_points',
  'predicates_insphere_sos_triangulates_cube_corners_grids_and_lattice_spheres',
  'predicates_incircle3d_sos_triangulates_a_tilted_square_lattice',
  'predicates_incircle3d_sos_agrees_with_insphere_sos_for_any_apex',
  'tritri_segment_triangle_matches_separating_axis_reference',
  'tritri_closed_intersection_matches_separating_axis_reference',
  'tritri_improper_matches_cone_and_side_references_for_shared_vertices',
  'tritri_hand_cases_crossing_touching_sharing_and_coplanar',
]]}

# ---- mesh core (mesh.c, diagnose.c, repair.c, bvh.c) ----
# the `svam check` command is compiled in to test it without the rest of the CLI
test_mesh = executable('test_mesh', files('test_mesh.c', 'mesh_gen.c', 'repair_util.c', '../../src/cli/cmd_check.c', '../../src/cli/cli_util.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  dependencies: [geom_dep, io_dep, csg_dep, m_dep])
module_tests += {'mesh': [test_mesh, [
  'mesh_cube_is_a_valid_solid_with_exact_volume',
  'mesh_volume_is_exact_far_from_the_origin',
  'mesh_volume_is_the_exactly_rounded_sum_despite_cancellation',
  'mesh_volume_matches_integer_arithmetic_on_random_soups',
  'mesh_open_cube_has_four_boundary_edges',
  'mesh_require_solid_names_the_component_and_defect',
  'mesh_flipped_face_has_three_misoriented_edges',
  'mesh_cubes_sharing_an_edge_have_one_nonmanifold_edge',
  'mesh_cubes_sharing_a_vertex_have_one_nonmanifold_vertex',
  'mesh_triangle_through_a_cube_cuts_exactly_eight_side_triangles',
  'mesh_prism_through_a_cube_gives_exactly_sixteen_pairs',
  'mesh_overlapping_cubes_intersect_and_touching_ones_do_not',
  'mesh_hollow_cube_with_reversed_inner_surface_is_outward',
  'mesh_twenty_nested_shells_get_their_nesting_parity',
  'mesh_inverted_cube_is_not_outward',
  'mesh_degenerate_and_duplicate_triangles_are_counted',
  'mesh_invalid_index_is_rejected_with_the_triangle_named',
  'mesh_skipping_the_intersection_test_is_reported',
  'mesh_counts_are_invariant_under_rotation_and_renumbering',
  'mesh_empty_mesh_is_not_a_solid',
  'mesh_diagnose_reports_progress_and_can_be_cancelled',
  'mesh_moebius_strip_cannot_be_oriented',
  'mesh_repair_orient_fixes_a_flipped_face',
  'mesh_repair_outward_flips_inverted_shells_by_nesting',
  'mesh_repair_weld_merges_split_vertices',
  'mesh_repair_near_weld_links_chains_and_keeps_far_points',
  'mesh_repair_drops_degenerate_duplicate_and_unused',
  'mesh_repair_rejects_bad_tolerance',
  'mesh_sphere_is_solid_and_overlapping_spheres_match_brute_force',
  'mesh_intersections_match_brute_force_on_random_grid_triangles',
  'mesh_bvh_finds_exactly_the_overlapping_box_pairs',
  'mesh_diagnose_survives_every_allocation_failure',
  'mesh_repair_survives_every_allocation_failure',
  'check_command_exit_status_and_json_keys',
  'mesh_shells_and_volume_agree_with_admesh',
]]}

# ---- rounding solids to float32 (round.c) ----
test_round = executable('test_round', files('test_round.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  dependencies: [geom_dep, m_dep])
module_tests += {'mesh_round': [test_round, [
  'round_float32_folded_needle_is_collapsed_and_the_solid_stays_valid',
  'round_float32_shared_face_of_two_solids_stays_shared',
  'round_float32_leaves_a_float_exact_solid_as_it_is',
  'round_float32_survives_every_allocation_failure_leaving_the_mesh_untouched',
  'round_float32_refuses_bad_arguments',
  'round_float32_tip_touching_a_face_gets_a_vertex_of_its_own_off_the_face',
  'round_float32_two_tips_touching_are_pulled_apart',
  'separate_touching_sheets_in_doubles_moves_only_the_tip_by_4_ulps',
]]}

# ---- repairs that close broken meshes (repair*.c) and the exact self-union (csg) ----
test_repair = executable('test_repair', files('test_repair.c', 'mesh_gen.c', 'repair_util.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  dependencies: [geom_dep, csg_dep, io_dep, tet_dep, m_dep, thread_dep],
  link_language: tetgen_found ? 'cpp' : 'c')
module_tests += {'repair': [test_repair, [
  'repair_auto_weld_closes_a_block_with_a_corner_duplicated_a_hair_apart',
  'repair_auto_weld_collapses_many_needles_because_they_hold_no_area',
  'repair_slivers_are_flipped_and_the_missing_triangle_filled_never_opening_the_mesh',
  'repair_holes_of_a_small_scan_are_filled_and_reported_per_hole',
  'repair_tjunction_split_closes_a_crack_where_one_side_has_an_extra_vertex',
  'repair_flipped_faces_come_out_consistent_and_outward',
  'repair_union_merges_two_overlapping_boxes_even_when_one_looks_like_a_hole',
  'repair_union_of_three_mutually_crossing_cubes_has_the_inclusion_exclusion_volume',
  'repair_union_resolves_a_shell_crossing_itself_to_its_winding_interior',
  'repair_union_refuses_an_open_mesh_with_the_defect_named',
  'repair_cannot_fix_a_nonmanifold_fan_and_says_so',
  'repair_new_steps_survive_every_allocation_failure',
  'repair_a_cap_flat_up_to_rounding_is_flipped_and_tetgen_then_meshes_the_solid',
  'repair_a_hole_fill_folded_onto_its_neighbour_is_flipped_flat',
  'repair_self_union_survives_every_allocation_failure',
  'repair_survives_random_soups_on_a_grid',
  'repair_rejects_bad_options',
]]}
