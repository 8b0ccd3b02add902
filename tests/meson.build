# Each module's tests live in tests/<module>/: one executable per module, one meson test
# per test case (the case's name is the property it checks). Helper:
#   module_tests += { 'name': [exe, ['case_a', 'case_b']] }
harness = static_library('svam_test_harness', files('harness.c'),
  include_directories: inc, dependencies: [m_dep])
test_env = environment()
test_env.set('SVAM_TEST_SRCDIR', meson.current_source_dir())
test_env.set('SVAM_TEST_TMP', meson.current_build_dir() / 'tmp')
test_env.set('ASAN_OPTIONS', 'detect_leaks=1:abort_on_error=1')
test_env.set('UBSAN_OPTIONS', 'print_stacktrace=1:halt_on_error=1')

module_tests = {}
foreach m : ['core', 'geom', 'io', 'voronoi', 'fem', 'tet', 'layers', 'csg', 'render', 'em', 'svam', 'cli', 'blender', 'embed', 'valgrind', 'real']
  if import('fs').exists(m / 'meson.build')
    subdir(m)
  endif
endforeach

foreach suite, spec : module_tests
  exe = spec[0]
  foreach case : spec[1]
    test(case, exe, args: [case], env: test_env, suite: suite, timeout: 600)
  endforeach
endforeach
