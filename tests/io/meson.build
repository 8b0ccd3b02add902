test_io = executable('test_io', files('test_io.c'),
  include_directories: [inc, include_directories('..')], link_with: harness, dependencies: [io_dep])
module_tests += {'io': [test_io, [
  'io_hostile_files_fail_with_status_file_place_and_defect',
  'io_hostile_buffers_fail_the_same_from_memory',
  'io_missing_file_and_directory_are_io_errors',
  'io_ascii_stl_multiple_solids_concatenate_unwelded',
  'io_ascii_stl_accepts_any_whitespace_case_and_crlf',
  'io_binary_stl_starting_with_solid_is_read_as_binary',
  'io_obj_accepts_every_corner_form_and_negative_indices',
  'io_obj_polygons_are_fan_split_from_the_first_corner',
  'io_obj_comments_crlf_and_line_continuations',
  'io_format_is_detected_from_content_without_extension',
  'io_larger_than_limits_gives_limit_status',
  'io_megabyte_lines_are_read_or_refused_without_choking',
  'io_binary_stl_round_trip_keeps_float_coordinates_exactly',
  'io_ascii_stl_round_trip_keeps_double_coordinates_exactly',
  'io_obj_round_trip_keeps_coordinates_and_indexing_exactly',
  'io_binary_stl_has_unit_right_hand_normals_and_no_solid_header',
  'io_writers_give_identical_bytes_every_time',
  'io_writers_refuse_invalid_meshes_and_write_nothing',
  'io_every_reader_survives_failure_of_every_allocation',
  'io_every_writer_survives_failure_of_every_allocation',
  'io_failure_midway_keeps_the_earlier_file_byte_identical',
  'io_transaction_replaces_all_files_or_none',
  'io_write_to_dev_full_fails_cleanly',
  'io_write_into_missing_or_unwritable_directory_fails_cleanly',
  'io_overwrite_keeps_the_earlier_file_mode',
  'io_vtk_writes_points_tets_and_named_fields',
  'io_3mf_is_one_object_with_two_parts_in_a_valid_stored_zip',
  'io_3mf_prusaslicer_prints_the_parts_with_two_extruders',
  'io_3mf_refuses_empty_or_invalid_parts',
  'io_png_re_reads_with_valid_crcs_adler_and_identical_pixels',
  'io_number_parser_matches_strtod_bit_for_bit',
  'io_readers_report_progress_and_stop_when_cancelled',
  'io_numbers_ignore_a_comma_decimal_locale',
]]}

# The readers' less travelled paths (forced formats, streams), a second executable in the
# suite: its cases are registered here (module_tests holds one executable per suite).
test_read_paths = executable('test_read_paths', files('test_read_paths.c'),
  include_directories: [inc, include_directories('..')], link_with: harness, dependencies: [io_dep])
foreach c : ['io_forced_format_is_parsed_as_that_format_only',
             'io_stream_is_read_like_a_file_and_stopped_at_the_limit']
  test(c, test_read_paths, args: [c], env: test_env, suite: 'io', timeout: 600)
endforeach

# The VRML reader, a third executable in the suite.
test_vrml = executable('test_vrml', files('test_vrml.c'),
  include_directories: [inc, include_directories('..')], link_with: harness, dependencies: [io_dep])
foreach c : ['vrml_kicad_style_face_set_reads_exact_coordinates_outward',
             'vrml_transform_applies_scale_rotation_center_translation_in_order',
             'vrml_use_instances_again_and_mirrors_keep_the_outward_orientation',
             'vrml_switch_contributes_only_its_chosen_child',
             'vrml_convex_polygons_are_fan_split_from_the_first_corner',
             'vrml_hostile_inputs_fail_with_status_file_line_and_defect',
             'vrml_exponential_use_chains_stop_at_the_limit',
             'vrml_extension_or_header_selects_the_reader']
  test(c, test_vrml, args: [c], env: test_env, suite: 'io', timeout: 600)
endforeach
