# Benchmarks print figures as JSON lines; each module adds its programs here.
bench_programs = {}

# fem: assembly and Laplace solves (fem_bench [all|assemble|svam|grid] [threads])
bench_fem = executable('fem_bench', files('fem_bench.c', '../tests/fem/fem_meshes.c'),
  include_directories: [inc, include_directories('../tests/fem')],
  dependencies: [fem_dep, m_dep, thread_dep])
bench_programs += {'fem_bench': bench_fem}

# tet: TetGen Delaunay of random points and a quality PLC mesh (tet_bench [points] [holes/axis] [max_volume])
bench_tet = executable('tet_bench', files('tet_bench.c'),
  include_directories: inc,
  dependencies: [tet_dep, m_dep],
  link_language: tetgen_found ? 'cpp' : 'c')
bench_programs += {'tet_bench': bench_tet}

# io: write + read 1M triangles as binary STL, ASCII STL, OBJ (io_bench [triangles] [dir])
bench_io = executable('io_bench', files('io_bench.c'),
  include_directories: inc,
  dependencies: [io_dep, m_dep])
bench_programs += {'io_bench': bench_io}

# mesh: diagnosis (with exact self-intersections) and repair of a ~1M-triangle sphere
# (mesh_bench [triangles])
bench_mesh = executable('mesh_bench', files('mesh_bench.c', '../tests/geom/mesh_gen.c'),
  include_directories: [inc, include_directories('../tests/geom')],
  dependencies: [geom_dep, m_dep])
bench_programs += {'mesh_bench': bench_mesh}

# repair: everything on a ~1M-triangle perturbed soup with holes, and the exact self-union
# of two overlapping spheres (repair_bench [triangles])
bench_repair = executable('repair_bench', files('repair_bench.c', '../tests/geom/mesh_gen.c'),
  include_directories: [inc, include_directories('../tests/geom')],
  dependencies: [geom_dep, csg_dep, m_dep])
bench_programs += {'repair_bench': bench_repair}

# layers: interval volumes on a ~1M-tet grid, N = 10 (layers_bench [cells/axis] [layers])
bench_layers = executable('layers_bench', files('layers_bench.c', '../tests/layers/layers_grid.c'),
  include_directories: [inc, include_directories('../tests/layers')],
  dependencies: [layers_dep, m_dep])
bench_programs += {'layers_bench': bench_layers}

# csg: exact Booleans — sphere ∩ box, sphere op sphere, nested shells ∩ box
# (csg_bench [a|b|c|all] [--no-check-inputs])
bench_csg = executable('csg_bench', files('csg_bench.c', '../tests/csg/shapes.c'),
  include_directories: [inc, include_directories('../tests/csg')],
  c_args: ['-DCSG_PEER_SCRIPT="' + meson.current_source_dir() / 'csg_manifold_peer.mjs' + '"'],
  dependencies: [csg_dep, geom_dep, core_dep, m_dep])
bench_programs += {'csg_bench': bench_csg}

# voronoi: Delaunay of 1M uniform points and of box/sphere/cylinder surface samples, side
# by side with TetGen when available; Voronoi cells of 6 components of 20k triangles
# (voronoi_bench [--n N] [--points FILE] [--only uniform|box|sphere|cylinder|cells])
bench_voronoi = executable('voronoi_bench', files('voronoi_bench.c'),
  include_directories: inc,
  dependencies: [voronoi_dep, tet_dep, m_dep],
  link_language: tetgen_found ? 'cpp' : 'c')
bench_programs += {'voronoi_bench': bench_voronoi}

# predicates: calls/s of the exact predicates on random, grid (exact differences) and
# cospherical (inexact differences) inputs, SoS, tri–tri (predicates_bench [millions of calls])
bench_predicates = executable('predicates_bench', files('predicates_bench.c'),
  include_directories: inc,
  dependencies: [geom_dep, m_dep])
bench_programs += {'predicates_bench': bench_predicates}

# voronoi clean: the demo circuit's interface complex before/after svam_cells_clean, and
# TetGen's CPU time on the pipeline PLC (voronoi_clean_bench [--no-tetgen] [--no-before] [--no-decimate] [--min-edge F])
bench_voronoi_clean = executable('voronoi_clean_bench', files('voronoi_clean_bench.c'),
  include_directories: inc,
  dependencies: [svam_dep],
  link_language: tetgen_found ? 'cpp' : 'c')
bench_programs += {'voronoi_clean_bench': bench_voronoi_clean}

# render: exact section of a ~1M-triangle torus, PNG raster of 3 layers (render_bench [n])
bench_render = executable('render_bench',
  files('render_bench.c', '../tests/render/render_shapes.c'),
  include_directories: [inc, include_directories('../tests/render')],
  dependencies: [render_dep, m_dep])
bench_programs += {'render_bench': bench_render}

# pipeline: svam_generate on the demo circuit and grids of 5, 20, 100 components, per-stage
# seconds, sizes, peak RSS (pipeline_bench [--scenes demo,5,20,100] [--layers N]
# [--spacing H] [--mesh-size H])
bench_pipeline = executable('pipeline_bench', files('pipeline_bench.c'),
  include_directories: inc,
  dependencies: [svam_dep],
  link_language: tetgen_found ? 'cpp' : 'c')
bench_programs += {'pipeline_bench': bench_pipeline}

# the layers' convergence with the interface tolerance on the demo: time, passes, tets,
# and the z = 0 section's difference to the next tolerance (converge_bench [TOL ...])
bench_converge = executable('converge_bench', files('converge_bench.c', '../tests/svam/section_compare.c'),
  include_directories: [inc, include_directories('../tests/svam')],
  dependencies: [svam_dep],
  link_language: tetgen_found ? 'cpp' : 'c')
bench_programs += {'converge_bench': bench_converge}

# em: the default coupler (six claddings) at the default grid and at half its steps:
# coupling lengths, seconds, change when halved, error against the exact supermodes
# (em_bench [--no-halved])
bench_em = executable('em_bench', files('em_bench.c'),
  include_directories: inc,
  dependencies: [em_dep, m_dep])
bench_programs += {'em_bench': bench_em}
