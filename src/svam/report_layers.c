/* svam/report_layers.c — the report's layer figures: thickness distribution per
 * material inside the outline, the frequency the layers hold to, and the warnings that
 * follow from them (all from the same numbers).
 * Based on: the quarter-wave limit of effective-medium theory for laminates (a layer must
 * stay well below λ/4 in the denser medium), weighted percentiles of traced thickness. */
#include "svam/internal.h"
#include <math.h>

#define SPEED_OF_LIGHT_MM_PER_S 299792458.0e3

double svam__quarter_wave_mm(double frequency_hz, const svam_options *o)
{
    double emax = o->eps1 > o->eps2 ? o->eps1 : o->eps2;
    return SPEED_OF_LIGHT_MM_PER_S / (4.0 * frequency_hz * sqrt(emax));
}

double svam__outline_diagonal(const svam_tetmesh *tm, const svam_mesh *outline)
{
    double b[6] = {HUGE_VAL, HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    size_t i;
    int k;
    if (outline && outline->nt)
        svam_mesh_bbox(outline, b);
    else
        for (i = 0; i < tm->nv; i++)
            for (k = 0; k < 3; k++) {
                double x = tm->V[3 * i + k];
                b[k] = x < b[k] ? x : b[k];
                b[k + 3] = x > b[k + 3] ? x : b[k + 3];
            }
    return sqrt((b[3] - b[0]) * (b[3] - b[0]) + (b[4] - b[1]) * (b[4] - b[1]) +
                (b[5] - b[2]) * (b[5] - b[2]));
}

/* Both materials' figures folded into the report's summary numbers. */
static void summarize(svam_report *rep)
{
    const svam_layers_thickness *a = &rep->layer_thickness[0], *b = &rep->layer_thickness[1];
    double p5;
    rep->t_max = a->max > b->max ? a->max : b->max;
    rep->t_p95 = a->p95 > b->p95 ? a->p95 : b->p95;
    rep->t_min = !b->samples || (a->samples && a->p1 < b->p1) ? a->p1 : b->p1;
    p5 = !b->samples || (a->samples && a->p5 < b->p5) ? a->p5 : b->p5;
    rep->t_mean = a->volume + b->volume > 0
                      ? (a->mean * a->volume + b->mean * b->volume) / (a->volume + b->volume)
                      : 0;
    rep->thickness_spread = p5 > 0 ? rep->t_p95 / p5 : 0;
}

svam_status svam__report_layers(svam_ctx *ctx, const svam_tetmesh *tm, const double *u,
                                const double *levels, size_t nlevels,
                                const double *inside_volume, const uint8_t *whole,
                                const svam_mesh *outline, const svam_options *o,
                                svam_report *rep)
{
    svam_status st = svam_layers_measure_thickness(ctx, tm, u, levels, nlevels, inside_volume,
                                                   whole, outline, tm->N,
                                                   svam__outline_diagonal(tm, outline),
                                                   rep->layer_thickness,
                                                   &rep->thickness_dropped);
    if (st)
        return st;
    summarize(rep);
    svam__report_physics(rep, o);
    if (!rep->layer_thickness[0].samples && !rep->layer_thickness[1].samples)
        svam__report_warn(rep, "no layer could be measured inside the outline: no thickness "
                               "figures, no f_c");
    if (rep->t_min > 0 && rep->t_min < o->min_wall)
        svam__report_warn(rep, "1%% of the layer volume is thinner than %.3g mm, below the "
                          "printable wall %.3g mm", rep->t_min, o->min_wall);
    if (o->design_frequency > 0 && rep->f_c > 0 && o->design_frequency > rep->f_c)
        svam__report_warn(rep,
                          "design frequency %.4g GHz is above f_c = %.4g GHz: 5%% of the layer "
                          "volume is thicker than the quarter wave %.3g mm",
                          o->design_frequency * 1e-9, rep->f_c * 1e-9,
                          svam__quarter_wave_mm(o->design_frequency, o));
    return SVAM_OK;
}
