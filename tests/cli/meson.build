cli_cases = [
  'cli_version_matches_library',
  'cli_generate_demo_writes_meshes_report_and_inputs',
  'cli_generate_outputs_pass_svam_check',
  'cli_generate_outputs_pass_admesh',
  'cli_prusa_slicer_accepts_material_meshes',
  'cli_generate_is_byte_identical_when_rerun',
  'cli_bad_option_is_one_line_and_exit_2',
  'cli_missing_input_names_the_file_and_exit_2',
  'cli_failed_run_leaves_earlier_outputs_untouched',
  'cli_generate_from_files_with_obj_format_and_vtk',
  'cli_generate_3mf_slices_on_two_extruders',
  'cli_frequency_beyond_the_min_wall_is_exit_1_naming_both_and_writes_nothing',
  'cli_limits_stop_with_exit_1_naming_the_limit_and_write_nothing',
  'cli_output_under_a_regular_file_is_exit_3_naming_it',
  'cli_read_only_output_directory_is_exit_3_and_keeps_earlier_outputs',
  'cli_full_device_is_exit_3_and_keeps_earlier_outputs',
  'cli_usage_lists_commands_and_unknown_command_is_exit_2',
  'cli_boolean_of_two_cubes_has_exact_volumes_and_valid_results',
  'cli_boolean_bad_operation_or_open_input_is_a_clear_error',
  'cli_cells_of_two_cubes_partition_the_box_into_valid_solids',
  'cli_cells_bad_option_or_missing_input_is_exit_2',
  'cli_cells_of_two_rotated_waveguides_are_valid_after_float32_rounding',
  'cli_check_repair_orients_a_flipped_cube_and_bad_repairs_are_exit_2',
  'cli_check_repair_all_unites_overlapping_cubes_and_fills_a_hole',
  'cli_check_repair_that_cannot_close_is_exit_1_and_writes_nothing',
  'cli_generate_repair_unites_a_component_and_reports_it',
  'cli_generate_verbose_says_in_one_line_what_was_repaired_or_welded',
]
bash_prog = find_program('bash')
foreach c : cli_cases
  test(c, bash_prog, args: [files('test_cli.sh'), svam_exe, c], env: test_env, suite: 'cli',
    timeout: 600)
endforeach
