test_render = executable('test_render', files('test_render.c', 'render_shapes.c'),
  include_directories: [inc, include_directories('..')],
  link_with: harness,
  dependencies: [render_dep, io_dep, core_dep, m_dep])
module_tests += {'render': [test_render, [
  'section_of_cube_is_one_ccw_unit_square_on_every_axis',
  'section_through_cube_faces_is_the_limit_from_below',
  'section_through_an_edge_or_a_vertex_is_consistent',
  'section_of_sphere_equator_is_the_exact_ring_polygon',
  'section_of_torus_has_outer_ccw_and_hole_cw_loops',
  'section_of_cubes_sharing_an_edge_closes_through_the_shared_edge',
  'section_refuses_open_soups_and_bad_arguments',
  'section_every_allocation_failure_is_clean',
  'png_pixel_counts_match_section_areas',
  'png_even_odd_and_nonzero_fill_agree_on_simple_sections',
  'svg_has_one_path_per_nonempty_layer_and_is_deterministic',
  'threemf_two_parts_pass_unzip_and_slice_with_both_extruders',
]]}
# The commands built on this module (svam slice, svam export), on a hand-made OUTDIR.
foreach c : ['slice_cli_writes_one_picture_per_plane', 'slice_cli_bad_usage_is_exit_2',
             'slice_cli_colours_each_layer_of_a_generated_section_by_its_index',
             'export_cli_writes_one_object_on_two_extruders']
  test(c, find_program('bash'), args: [files('test_cli_render.sh'), svam_exe, c],
    env: test_env, suite: 'render', timeout: 600)
endforeach
