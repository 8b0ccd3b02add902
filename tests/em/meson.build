test_em = executable('test_em', files('test_em.c'),
  include_directories: [inc, include_directories('..')],
  link_with: harness,
  dependencies: [em_dep, core_dep, m_dep])
module_tests += {'em': [test_em, [
  'stack_even_mode_satisfies_the_closed_form_slab_relation',
  'coupler_exact_lengths_match_the_reference_figures',
  'hankel_matches_tabulated_bessel_values',
  'point_source_matches_the_2d_greens_function',
  'anisotropic_point_source_matches_the_stretched_greens_function',
  'solver_is_reciprocal_on_an_irregular_grid',
  'solver_refuses_bad_grids_with_a_message',
  'fdfd_coupling_length_in_air_within_2_percent_of_exact',
  'fdfd_coupling_length_in_eps_2_5_within_2_percent_of_exact',
  'fdfd_coupling_length_in_eps_4_within_2_percent_of_exact',
  'fdfd_coupling_length_in_eps_6_25_within_2_percent_of_exact',
  'fdfd_coupling_length_uniaxial_4_6_25_within_2_percent_of_exact',
  'fdfd_coupling_length_layers_period_20_within_2_percent_of_exact',
  'fdfd_coupling_length_layers_period_40_within_2_percent_of_exact',
  'fdfd_coupling_length_layers_period_80_within_2_percent_of_exact',
  'coupler_refuses_bad_parameters_with_a_message',
  'coupler_every_allocation_failure_is_clean',
]]}
# The command built on this module (svam coupler).
foreach c : ['coupler_cli_json_form_and_num_longer_than_homogeneous', 'coupler_cli_bad_usage_is_exit_2']
  test(c, find_program('bash'), args: [files('test_cli_coupler.sh'), svam_exe, c],
    env: test_env, suite: 'em', timeout: 600)
endforeach
# svam crosstalk on a hand-made output directory.
foreach c : ['crosstalk_cli_k_to_l_equals_l_to_k', 'crosstalk_cli_bad_usage_is_exit_2']
  test(c, find_program('bash'), args: [files('test_cli_crosstalk.sh'), svam_exe, c],
    env: test_env, suite: 'em', timeout: 600)
endforeach
