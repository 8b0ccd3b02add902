# tests/real — scenes of real component meshes (the Debian corpus of
# tests/data/real/PROVENANCE, extracted by scripts/corpus.sh into build-corpus/).
real_scene_lib = static_library('real_scene', files('scene.c'),
  include_directories: inc, dependencies: [io_dep, geom_dep, m_dep])
scene_maker = executable('scene_maker', files('scene_maker.c'), link_with: real_scene_lib,
  include_directories: inc, dependencies: [io_dep, geom_dep, m_dep])

# The scenes CI runs (coarse options). EXPECTED TO FAIL today, each for a reason in the
# failure catalogue of the README's "Real circuits" section; remove a name when the fix
# lands (meson then counts an unexpected pass as a failure until it is removed).
real_expected_fail = [
  'real_r01_resistor_disc_is_valid_and_balanced',        # balance 7e-6 > 1e-6
  'real_r02_led_to92_opto_is_valid_and_balanced',        # balance 1e-5 > 1e-6
  'real_r03_five_tht_is_valid_and_balanced',             # balance 1e-5 > 1e-6
  'real_r06_twelve_is_valid_and_balanced',               # final check: non-manifold edges, exit 4
  'real_r08_outline_cuts_a_part_is_valid_and_balanced',  # balance 2e-5 > 1e-6
  'real_r10_smd_close_is_valid_and_balanced',            # balance 4e-6 > 1e-6
  'real_r13_usb_overlapping_shells_is_valid_and_balanced', # no --repair union yet
]
real_cases = [
  'real_r01_resistor_disc_is_valid_and_balanced',
  'real_r02_led_to92_opto_is_valid_and_balanced',
  'real_r03_five_tht_is_valid_and_balanced',
  'real_r06_twelve_is_valid_and_balanced',
  'real_r08_outline_cuts_a_part_is_valid_and_balanced',
  'real_r10_smd_close_is_valid_and_balanced',
  'real_r13_usb_overlapping_shells_is_valid_and_balanced',
]
test_real = executable('test_real_scenes', files('test_real_scenes.c'), link_with: [real_scene_lib, harness],
  include_directories: [inc, include_directories('..')], dependencies: [io_dep, geom_dep, m_dep])
foreach c : real_cases
  test(c, test_real, args: [c, svam_exe], env: test_env, suite: 'real', timeout: 900,
    should_fail: real_expected_fail.contains(c))
endforeach
