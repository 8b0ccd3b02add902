test_pipeline = executable('test_pipeline', files('test_pipeline.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  dependencies: [svam_dep], link_language: tetgen_found ? 'cpp' : 'c')
module_tests += {'svam': [test_pipeline, [
  'generate_demo_materials_are_valid_disjoint_solids_that_conserve_volume',
  'generate_fill_0_3_gives_material_1_fraction_0_3',
  'generate_components_rotated_at_arbitrary_angles',
  'generate_component_touching_the_outline',
  'generate_twenty_components',
  'generate_is_deterministic_and_reentrant_across_threads',
  'generate_cancelled_at_every_progress_call_frees_everything',
  'generate_refuses_bad_options_with_a_message',
  'generate_refuses_an_open_component_naming_it',
  'generate_refuses_overlapping_components_naming_both',
  'generate_refuses_a_component_outside_the_outline',
  'report_json_states_the_physics',
  'generate_allocation_failures_return_nomem_and_leak_nothing',
  'generate_every_allocation_failure_returns_nomem_and_leaks_nothing',
  'generate_allocation_failures_while_adapting_the_mesh_return_nomem_and_leak_nothing',
  'generate_single_component_and_tiny_scale_scenes',
  'generate_tiny_memory_limit_stops_before_the_cells_naming_the_sites',
  'generate_memory_limit_refuses_a_tet_mesh_too_fine_before_tetgen',
  'generate_memory_limit_holds_tetgen_to_the_tets_it_allows',
  'generate_tiny_time_limit_stops_at_the_first_progress_point',
  'generate_limits_not_reached_change_nothing',
  'generate_refuses_bad_limits_with_a_message',
]]}

# More executables in the same suite (module_tests holds one executable per suite, so
# their cases are registered here): the binding entry points, option validation,
# hostile geometry.
more_svam_tests = {
  'test_bindings': [
    'bindings_sizeof_functions_match_the_public_structs',
    'bindings_options_set_writes_only_the_named_field',
    'bindings_options_set_refuses_values_an_integer_field_cannot_hold',
    'bindings_options_set_refuses_unknown_names_and_changes_nothing',
    'bindings_result_material_is_null_outside_0_and_1'],
  'test_options': [
    'generate_refuses_each_out_of_range_option_naming_it',
    'generate_float_output_is_float32_exact_or_warned_and_solids_stay_valid'],
  'test_hostile': [
    'hostile_self_intersecting_component_is_named',
    'hostile_components_touching_along_a_face_are_named',
    'hostile_identical_components_are_refused_as_overlapping',
    'hostile_zero_volume_component_is_named',
    'hostile_open_outline_is_named',
    'hostile_inverted_outline_is_named',
    'hostile_outline_smaller_than_a_component_is_named',
    'hostile_component_sticking_out_of_the_outline_is_fine',
    'hostile_scene_of_1e_minus_9_mm_gives_valid_solids',
    'hostile_scene_of_1e9_mm_gives_valid_solids'],
  'test_clearance': [
    'clip_of_layers_with_clearance_stays_solid_near_saddle_vertices'],
  'test_contract': [
    'contract_partly_filled_allocator_is_refused_by_every_call',
    'contract_context_struct_size_is_checked',
    'contract_every_options_struct_follows_the_one_struct_size_rule',
    'contract_generate_leaves_the_callers_context_and_accepts_its_own_grid_step',
    'csg_grid_step_is_one_the_boolean_accepts_at_the_span_limit'],
  'test_layer_thickness': [
    'report_layer_thickness_matches_chords_on_the_output_meshes',
    'equal_levels_narrow_the_thickness_spread_measured_on_the_meshes',
    'design_frequency_5ghz_holds_the_quarter_wave_or_names_the_min_wall',
    'design_frequency_50ghz_exits_naming_the_conflict_with_the_min_wall'],
}
foreach name, cases : more_svam_tests
  exe = executable(name, files(name + '.c', '../layers/layers_grid.c'),
    include_directories: [inc, include_directories('..')], link_with: harness,
    dependencies: [svam_dep], link_language: tetgen_found ? 'cpp' : 'c')
  foreach c : cases
    test(c, exe, args: [c], env: test_env, suite: 'svam', timeout: 600)
  endforeach
endforeach

# Convergence with the interface tolerance (measured on the output meshes' sections).
test_converge = executable('test_converge', files('test_converge.c', 'section_compare.c'),
  include_directories: [inc, include_directories('..')], link_with: harness,
  dependencies: [svam_dep], link_language: tetgen_found ? 'cpp' : 'c')
# The two that mesh the demo at several tolerances are suite 'converge': the release
# build runs them, the sanitizer and coverage builds leave them out (minutes each there;
# the cheap cases below run the same adaptation code).
foreach c : [
  'generate_interfaces_at_tolerance_t_lie_within_t_of_those_at_t_over_4',
  'generate_refines_the_mesh_where_the_layers_are_kept']
  test(c, test_converge, args: [c], env: test_env, suite: 'converge', timeout: 900)
endforeach
foreach c : [
  'generate_refuses_a_negative_or_non_finite_tolerance_naming_it',
  'report_json_states_the_tolerance_and_the_estimate_reached']
  test(c, test_converge, args: [c], env: test_env, suite: 'svam', timeout: 900)
endforeach
