# tests/embed — svam embedded in other tools: installed library + pkg-config, meson
# subproject, headers from C and C++, exported symbols, version, static binary.
embed_cases = [
  'embed_pkg_config_after_install_gives_working_flags',
  'embed_example_builds_against_installed_library_and_frees_everything',
  'embed_subproject_fallback_builds_and_runs',
  'embed_public_headers_compile_as_c99_and_cxx',
  'embed_shared_library_exports_only_svam_symbols_with_soname_0',
  'embed_version_cli_macro_and_runtime_agree',
  'embed_static_binary_runs_demo_without_libtet',
]
foreach c : embed_cases
  test(c, find_program('bash'),
    args: [files('test_embed.sh'), meson.project_source_root(), meson.project_build_root(),
      meson.project_version(), get_option('b_sanitize'), c],
    env: test_env, suite: 'embed', timeout: 900,
    depends: [libsvam.get_shared_lib(), libsvam.get_static_lib(), svam_exe])
endforeach
