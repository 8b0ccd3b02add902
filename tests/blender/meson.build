# The Blender add-on for real: headless Blender enables it, builds a scene, presses
# "Create SVAM" and checks the result (scripts/deps.sh --test installs blender).
# (Not in sanitizer builds: an ASan-instrumented libsvam cannot be loaded into Blender.)
blender_prog = find_program('blender', required: false)
if blender_prog.found() and get_option('b_sanitize') == 'none'
  blender_env = environment()
  blender_env.set('SVAM_LIBRARY', libsvam.get_shared_lib().full_path())
  test('blender_addon_creates_two_closed_materials_that_fill_the_outline', blender_prog,
    args: ['-b', '--factory-startup', '--python', files('test_addon.py'), '--',
           meson.project_source_root() / 'blender', meson.current_build_dir() / 'svam_blender.png'],
    env: blender_env, depends: libsvam.get_shared_lib(), suite: 'blender', timeout: 300)
endif

# The add-on's copies of enum values against the headers (plain Python, no Blender).
python3_prog = find_program('python3', required: false)
if python3_prog.found()
  test('addon_constants_match_the_headers', python3_prog,
    args: [files('test_constants.py'), meson.project_source_root()], suite: 'blender')
endif
