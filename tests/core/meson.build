test_core = executable('test_core', files('test_core.c'),
  include_directories: [inc, include_directories('..')], link_with: harness, dependencies: [core_dep])
module_tests += {'core': [test_core, [
  'core_status_names_are_distinct_and_ok_is_zero',
  'core_vec_grows_and_frees_everything',
  'core_failed_allocation_reports_nomem_and_keeps_old_block',
  'core_array_allocation_refuses_overflowing_sizes',
  'core_progress_callback_cancels',
  'core_pool_hands_a_freed_block_to_the_next_request_of_its_class',
  'core_pool_realloc_keeps_contents_through_every_class_and_back',
  'core_pool_keeps_no_more_than_its_limit',
  'core_pool_passes_allocation_failures_through_and_leaks_nothing',
]]}
