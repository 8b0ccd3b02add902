# tests/real — scenes of real component meshes (the Debian corpus of
# tests/data/real/PROVENANCE, extracted by scripts/corpus.sh into build-corpus/).
real_scene_lib = static_library('real_scene', files('scene.c'),
  include_directories: inc, dependencies: [io_dep, geom_dep, m_dep])
scene_maker = executable('scene_maker', files('scene_maker.c'), link_with: real_scene_lib,
  include_directories: inc, dependencies: [io_dep, geom_dep, m_dep])

# The scenes CI runs (coarse options: --layers 4 --mesh-size 2 --tolerance 0; about a
# minute in all). The heavier ones (r06 r07 r14 ...) are in bench/real_scenes.sh. EXPECTED TO FAIL, each
# for the reason given (the README's "Real circuits" section, measured at 12:15 UTC):
# remove a name when its fix lands (meson then reports an unexpected pass as a failure
# until the name is removed).
real_expected_fail = [
  'real_r11_broken_inputs_is_valid_and_balanced',          # --repair all: the 0805's self-union
                                                           # leaves two sheets 3.7e-15 mm apart,
                                                           # which TetGen cannot mesh (exit 1,
                                                           # names the part and the vertices)
  'real_r13_usb_overlapping_shells_is_valid_and_balanced', # --repair union refuses it: the union of
                                                           # the rotated USB's shells touches itself
                                                           # along an edge (exit 1, says where)
]
# r16 (the outline cuts the relay) failed on the corpus branch alone and passes once the
# other branches are merged (not traced to one change).
real_cases = [
  'real_scene_maker_writes_identical_bytes_when_rerun',
  'real_r01_resistor_disc_is_valid_and_balanced',
  'real_r02_led_to92_opto_is_valid_and_balanced',
  'real_r03_five_tht_is_valid_and_balanced',
  'real_r04_smd_carrier_is_valid_and_balanced',
  'real_r08_outline_cuts_a_part_is_valid_and_balanced',
  'real_r09_screw_nut_opto_is_valid_and_balanced',
  'real_r10_smd_close_is_valid_and_balanced',
  'real_r11_broken_inputs_is_valid_and_balanced',
  'real_r12_open_parts_is_valid_and_balanced',
  'real_r13_usb_overlapping_shells_is_valid_and_balanced',
  'real_r15_packages_is_valid_and_balanced',
  'real_r16_outline_cuts_the_relay_is_valid_and_balanced',
]
test_real = executable('test_real_scenes', files('test_real_scenes.c'), link_with: [real_scene_lib, harness],
  include_directories: [inc, include_directories('..')], dependencies: [io_dep, geom_dep, m_dep])
# The sanitizer builds run the quicker scenes only (ASan makes generate several times slower).
real_heavy = ['real_r02_led_to92_opto_is_valid_and_balanced',
              'real_r03_five_tht_is_valid_and_balanced',
              'real_r04_smd_carrier_is_valid_and_balanced',
              'real_r09_screw_nut_opto_is_valid_and_balanced',
              'real_r12_open_parts_is_valid_and_balanced',
              'real_r15_packages_is_valid_and_balanced',
              'real_r16_outline_cuts_the_relay_is_valid_and_balanced']
foreach c : real_cases
  # without TetGen generate cannot run; the scene maker's own case still can
  if (tetgen_found or c == 'real_scene_maker_writes_identical_bytes_when_rerun') and \
     (get_option('b_sanitize') == 'none' or not real_heavy.contains(c))
    test(c, test_real, args: [c, svam_exe], env: test_env, suite: 'real', timeout: 900,
      should_fail: real_expected_fail.contains(c))
  endif
endforeach

# Every broken corpus mesh repairs into a valid solid (svam check --repair all, checked by
# a second svam check).
test('real_broken_corpus_meshes_repair_into_valid_solids', find_program('bash'),
  args: [files('test_repair_corpus.sh'), svam_exe, meson.project_source_root()],
  env: test_env, suite: 'real', timeout: 600)
