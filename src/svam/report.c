/* svam/report.c — the physics of the layered medium and the report as JSON.
 * Based on: the effective-medium theory of a two-layer laminate (Rytov 1956; Sihvola,
 * "Electromagnetic Mixing Formulas and Applications", 1999) and the transformation-optics
 * view of negative uniaxial metamaterials (Rumpf et al., spatially-variant anisotropic
 * metamaterials for 3D volumetric circuits). */
#include "svam/svam.h"
#include "core/internal.h"
#include "svam/internal.h"
#include <math.h>
#include <stdarg.h>
#include <stdio.h>

#define SPEED_OF_LIGHT_MM_PER_S 299792458.0e3

void svam__report_physics(svam_report *rep, const svam_options *opt)
{
    double f = opt->fill, e1 = opt->eps1, e2 = opt->eps2;
    double emax = e1 > e2 ? e1 : e2;
    rep->eps_o = f * e1 + (1.0 - f) * e2;
    rep->eps_e = 1.0 / (f / e1 + (1.0 - f) / e2);
    rep->stretch = sqrt(rep->eps_o / rep->eps_e);
    rep->eps_transform = sqrt(rep->eps_o * rep->eps_e);
    rep->f_c = rep->t_p95 > 0 ? SPEED_OF_LIGHT_MM_PER_S / (4.0 * rep->t_p95 * sqrt(emax)) : 0.0;
}

void svam__report_warn(svam_report *rep, const char *fmt, ...)
{
    va_list ap;
    if (rep->nwarnings >= SVAM_MAX_WARNINGS)
        return;
    va_start(ap, fmt);
    vsnprintf(rep->warnings[rep->nwarnings], sizeof rep->warnings[0], fmt, ap);
    va_end(ap);
    rep->nwarnings++;
}

/* A growing NUL-terminated string; the first failure sticks. */
typedef struct json_buf {
    svam_ctx *ctx;
    svam__vec chars;
    svam_status status;
} json_buf;

static void jb_printf(json_buf *jb, const char *fmt, ...) SVAM__PRINTF(2, 3);

static void jb_printf(json_buf *jb, const char *fmt, ...)
{
    char tmp[512];
    int len;
    va_list ap;
    if (jb->status)
        return;
    va_start(ap, fmt);
    len = vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    if (len < 0 || (size_t)len >= sizeof tmp)
        len = (int)sizeof tmp - 1;
    jb->status = svam__vec_push(jb->ctx, &jb->chars, tmp, (size_t)len);
}

static void jb_string(json_buf *jb, const char *s)
{
    char esc[8];
    jb_printf(jb, "\"");
    for (; s && *s && !jb->status; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            jb_printf(jb, "\\%c", c);
        else if (c < 0x20) {
            snprintf(esc, sizeof esc, "\\u%04x", c);
            jb_printf(jb, "%s", esc);
        } else
            jb->status = svam__vec_push(jb->ctx, &jb->chars, &c, 1);
    }
    jb_printf(jb, "\"");
}

/* JSON has no NaN/Inf: write null for them. */
static void jb_number(json_buf *jb, const char *key, double v, int last)
{
    if (isfinite(v))
        jb_printf(jb, "    \"%s\": %.10g%s\n", key, v, last ? "" : ",");
    else
        jb_printf(jb, "    \"%s\": null%s\n", key, last ? "" : ",");
}

svam_status svam_report_json(svam_ctx *ctx, const svam_report *r, const svam_options *o,
                             const svam_input *components, size_t n, char **json)
{
    json_buf jb;
    size_t i;
    int w;
    *json = NULL;
    jb.ctx = ctx;
    jb.status = SVAM_OK;
    svam__vec_init(&jb.chars, 1);
    jb_printf(&jb, "{\n  \"svam_version\": \"%s\",\n  \"inputs\": {\n    \"components\": [",
              svam_version());
    for (i = 0; i < n; i++) {
        jb_printf(&jb, "%s", i ? ", " : "");
        jb_string(&jb, components && components[i].name ? components[i].name : "");
    }
    jb_printf(&jb, "]\n  },\n  \"options\": {\n");
    jb_printf(&jb, "    \"layers\": %d,\n", o->layers);
    jb_number(&jb, "fill", o->fill, 0);
    jb_number(&jb, "eps1", o->eps1, 0);
    jb_number(&jb, "eps2", o->eps2, 0);
    jb_number(&jb, "box_scale", o->box_scale, 0);
    jb_number(&jb, "spacing", o->spacing, 0);
    jb_number(&jb, "mesh_size", o->mesh_size, 0);
    jb_number(&jb, "quality", o->quality, 0);
    jb_number(&jb, "solver_tol", o->solver_tol, 0);
    jb_number(&jb, "min_wall", o->min_wall, 0);
    jb_number(&jb, "design_frequency", o->design_frequency, 0);
    jb_number(&jb, "tolerance", o->tolerance, 0);
    jb_printf(&jb, "    \"fill_by_volume\": %s,\n", o->fill_by_volume ? "true" : "false");
    jb_printf(&jb, "    \"levels\": \"%s\"\n", o->level_rule == SVAM_LEVELS_FIELD ? "field" : "equal");
    jb_printf(&jb, "  },\n  \"stages\": {\n");
    jb_printf(&jb, "    \"validate\": {\"seconds\": %.4f, \"components\": %lu},\n", r->t_validate,
              (unsigned long)r->components);
    jb_printf(&jb, "    \"cells\": {\"seconds\": %.4f, \"sites\": %lu, \"delaunay_tets\": %lu, "
                   "\"cell_triangles\": %lu, \"spacing\": %.6g},\n",
              r->t_cells, (unsigned long)r->sites, (unsigned long)r->delaunay_tets,
              (unsigned long)r->cell_triangles, r->spacing_used);
    jb_printf(&jb, "    \"tetgen\": {\"seconds\": %.4f, \"vertices\": %lu, \"tets\": %lu, "
                   "\"passes\": %d, \"tets_inside_outline\": %lu, \"tets_outside_outline\": %lu, "
                   "\"interface_error_mm\": %.4g, \"volume_fraction_above_tolerance\": %.4g},\n",
              r->t_tetgen, (unsigned long)r->tet_vertices, (unsigned long)r->tets,
              r->mesh_passes, (unsigned long)r->tets_inside, (unsigned long)r->tets_outside,
              r->interface_error, r->interface_over_fraction);
    jb_printf(&jb, "    \"fem\": {\"seconds\": %.4f, \"unknowns\": %lu, \"cg_iterations\": %d, "
                   "\"cg_residual\": %.3e},\n",
              r->t_fem, (unsigned long)r->unknowns, r->cg_iterations, r->cg_residual);
    jb_printf(&jb, "    \"layers\": {\"seconds\": %.4f},\n", r->t_layers);
    jb_printf(&jb, "    \"clip\": {\"seconds\": %.4f},\n", r->t_clip);
    jb_printf(&jb, "    \"check\": {\"seconds\": %.4f},\n", r->t_check);
    jb_printf(&jb, "    \"total_seconds\": %.4f\n  },\n", r->t_total);
    jb_printf(&jb, "  \"box\": [%.10g, %.10g, %.10g, %.10g, %.10g, %.10g],\n", r->box[0],
              r->box[1], r->box[2], r->box[3], r->box[4], r->box[5]);
    jb_printf(&jb, "  \"materials\": [\n");
    for (i = 0; i < 2; i++)
        jb_printf(&jb, "    {\"name\": \"material_%lu\", \"eps\": %.10g, \"volume\": %.10g, "
                       "\"triangles\": %lu, \"shells\": %lu}%s\n",
                  (unsigned long)i + 1, i ? o->eps2 : o->eps1, r->volume[i],
                  (unsigned long)r->output_triangles[i], (unsigned long)r->output_shells[i],
                  i ? "" : ",");
    jb_printf(&jb, "  ],\n  \"volumes\": {\n");
    jb_number(&jb, "components_in_outline", r->volume_components, 0);
    jb_number(&jb, "outline", r->volume_outline, 0);
    jb_number(&jb, "outline_on_grid", r->volume_outline_on_grid, 0);
    jb_number(&jb, "grid_step", r->grid_step, 0);
    jb_number(&jb, "relative_error", r->volume_error, 0);
    jb_number(&jb, "fill_measured", r->fill_measured, 1);
    jb_printf(&jb, "  },\n  \"physics\": {\n");
    jb_number(&jb, "eps_o", r->eps_o, 0);
    jb_number(&jb, "eps_e", r->eps_e, 0);
    jb_number(&jb, "stretch", r->stretch, 0);
    jb_number(&jb, "eps_transform", r->eps_transform, 0);
    jb_printf(&jb, "    \"layers_used\": %d,\n", r->layers_used);
    jb_printf(&jb, "    \"layer_thickness_mm\": {\n");
    for (i = 0; i < 2; i++) {
        const svam_layers_thickness *t = &r->layer_thickness[i];
        jb_printf(&jb, "      \"material_%lu\": {\"p1\": %.6g, \"p5\": %.6g, \"p50\": %.6g, "
                       "\"p95\": %.6g, \"max\": %.6g, \"mean\": %.6g, \"volume\": %.6g, "
                       "\"samples\": %lu}%s\n",
                  (unsigned long)i + 1, t->p1, t->p5, t->p50, t->p95, t->max, t->mean,
                  t->volume, (unsigned long)t->samples, i ? "" : ",");
    }
    jb_printf(&jb, "    },\n    \"layer_thickness_measure\": \"distance between the two "
                   "interfaces of a layer along the field line through each tet centroid "
                   "inside the outline, percentiles by volume\",\n");
    jb_printf(&jb, "    \"thickness_dropped_tets\": %lu,\n", (unsigned long)r->thickness_dropped);
    jb_number(&jb, "thickest_layer_mm", r->t_max, 0);
    jb_number(&jb, "thinnest_layer_mm", r->t_min, 0);
    jb_number(&jb, "mean_layer_mm", r->t_mean, 0);
    jb_number(&jb, "thickness_spread", r->thickness_spread, 0);
    jb_number(&jb, "f_c_thickness_mm", r->t_p95, 0);
    jb_printf(&jb, "    \"f_c_from\": \"p95 of the layer thickness (the larger of the two "
                   "materials): c0 / (4 p95 sqrt(eps_max))\",\n");
    jb_number(&jb, "f_c_hz", r->f_c, 0);
    jb_number(&jb, "f_c_ghz", r->f_c * 1e-9, 1);
    jb_printf(&jb, "  },\n  \"warnings\": [");
    for (w = 0; w < r->nwarnings; w++) {
        jb_printf(&jb, "%s\n    ", w ? "," : "");
        jb_string(&jb, r->warnings[w]);
    }
    jb_printf(&jb, "%s]\n}\n", r->nwarnings ? "\n  " : "");
    if (!jb.status)
        jb.status = svam__vec_push(ctx, &jb.chars, "", 1);
    if (jb.status) {
        svam__vec_free(ctx, &jb.chars);
        return jb.status;
    }
    *json = (char *)svam__vec_release(&jb.chars);
    return SVAM_OK;
}

void svam_free(svam_ctx *ctx, void *ptr) { svam__free(ctx, ptr); }

size_t svam_sizeof_ctx(void) { return sizeof(svam_ctx); }
size_t svam_sizeof_options(void) { return sizeof(svam_options); }
size_t svam_sizeof_result(void) { return sizeof(svam_result); }

/* Whether v can be stored in an integer field whose values lie in lo..hi (1e15: beyond
 * that a double no longer holds every integer exactly). */
static int fits(double v, double lo, double hi) { return isfinite(v) && v >= lo && v <= hi; }

svam_status svam_options_set(svam_options *o, const char *name, double v)
{
    int is_int = !strcmp(name, "layers");
    int is_size = !strcmp(name, "max_tets") || !strcmp(name, "max_memory_mb");
    if ((is_int && !fits(v, -1e9, 1e9)) || (is_size && !fits(v, 0, 1e15)))
        return SVAM_E_INVALID_ARG; /* the field cannot hold it: refused, field unchanged */
    if (is_int)
        o->layers = (int)v;
    else if (!strcmp(name, "fill"))
        o->fill = v;
    else if (!strcmp(name, "eps1"))
        o->eps1 = v;
    else if (!strcmp(name, "eps2"))
        o->eps2 = v;
    else if (!strcmp(name, "box_scale"))
        o->box_scale = v;
    else if (!strcmp(name, "spacing"))
        o->spacing = v;
    else if (!strcmp(name, "mesh_size"))
        o->mesh_size = v;
    else if (!strcmp(name, "quality"))
        o->quality = v;
    else if (!strcmp(name, "solver_tol"))
        o->solver_tol = v;
    else if (!strcmp(name, "min_wall"))
        o->min_wall = v;
    else if (!strcmp(name, "design_frequency"))
        o->design_frequency = v;
    else if (!strcmp(name, "max_tets"))
        o->max_tets = (size_t)v;
    else if (!strcmp(name, "check_outputs"))
        o->check_outputs = v != 0;
    else if (!strcmp(name, "fill_by_volume"))
        o->fill_by_volume = v != 0;
    else if (!strcmp(name, "float_output"))
        o->float_output = v != 0;
    else if (!strcmp(name, "level_rule")) /* out of range: refused by svam_generate */
        o->level_rule = v == SVAM_LEVELS_EQUAL || v == SVAM_LEVELS_FIELD ? (int)v : -1;
    else if (!strcmp(name, "max_seconds"))
        o->max_seconds = v;
    else if (!strcmp(name, "tolerance"))
        o->tolerance = v;
    else if (!strcmp(name, "max_memory_mb"))
        o->max_memory_mb = (size_t)v;
    else
        return SVAM_E_INVALID_ARG;
    return SVAM_OK;
}

const svam_mesh *svam_result_material(const svam_result *res, int k)
{
    return k == 0 || k == 1 ? &res->material[k] : NULL;
}

const svam_report *svam_result_report(const svam_result *res) { return &res->report; }
