/* bench/bench_report.h — the stage times of a svam_generate report as fields of a bench
 * JSON line (bench_util.h), shared by the pipeline benches.
 * Based on: nothing beyond svam_report. */
#ifndef SVAM_BENCH_REPORT_H
#define SVAM_BENCH_REPORT_H

#include "bench_util.h"
#include "svam/svam.h"

static inline void bench_json_stage_seconds(const svam_report *r)
{
    bench_json_num("t_validate", r->t_validate);
    bench_json_num("t_cells", r->t_cells);
    bench_json_num("t_tetgen", r->t_tetgen);
    bench_json_num("t_fem", r->t_fem);
    bench_json_num("t_layers", r->t_layers);
    bench_json_num("t_clip", r->t_clip);
    bench_json_num("t_check", r->t_check);
}

/* The mesh the tolerance loop ended on: meshings, tets within / beyond the outline's
 * reach, and the interface estimate reached (mm). */
static inline void bench_json_mesh_figures(const svam_report *r)
{
    bench_json_num("passes", r->mesh_passes);
    bench_json_num("tets_inside_outline", (double)r->tets_inside);
    bench_json_num("tets_outside_outline", (double)r->tets_outside);
    bench_json_num("estimate_mm", r->interface_error);
}

#endif
