# tests/embed/consumer — a project that uses svam as a meson subproject. The test makes
# subprojects/svam a symlink to svam's source tree in a scratch copy of this directory.
# Release build: the consumer runs a small generation.
project('svam_consumer', 'c', default_options: ['c_std=c99', 'warning_level=3', 'buildtype=release'])

# What a user writes: an installed svam if there is one, else the subproject (the test
# forces the subproject with --force-fallback-for=svam).
svam = dependency('svam', fallback: ['svam', 'svam_subproject_dep'])
executable('consumer', 'consumer.c', dependencies: svam)

# svam's static dependency variable, taken by name.
svam_static = subproject('svam').get_variable('svam_dep')
executable('consumer_static', 'consumer.c', dependencies: svam_static)
