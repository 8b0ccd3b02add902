# tests/valgrind — the demo pipeline under valgrind memcheck: no invalid access, no use of
# uninitialised memory, no definite or indirect leak, in svam and in TetGen's forked child.
# (Only without sanitizers: valgrind cannot run an ASan-instrumented program.)
valgrind_prog = find_program('valgrind', required: false)
if valgrind_prog.found() and get_option('b_sanitize') == 'none'
  test('valgrind_demo_generate_is_memcheck_clean_in_parent_and_tetgen_child', find_program('bash'),
    args: [files('test_valgrind.sh'), valgrind_prog.full_path(), svam_exe,
           files('tetgen_child.supp')], env: test_env, suite: 'valgrind',
    timeout: 1800)
endif
