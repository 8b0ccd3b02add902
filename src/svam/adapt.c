/* svam/adapt.c — where the next tet mesh must be finer so that the layer interfaces are
 * within the user's tolerance of the converged field's: the midpoints of the edges to
 * split, given to TetGen as free vertices of the next mesh.
 * Based on: the interface displacement |u_h − u| / |∇u| of a level set (first-order
 * perturbation of an implicit surface), with |u_h − u| estimated per tet by
 * svam_fem_interpolation_error (recovered Hessian, O(h²)); the target edge length
 * h' = h·sqrt(tol/δ) of a-priori-driven adaptation for a second-order error (P. J. Frey
 * and P.-L. George, "Mesh Generation", 2nd ed., Wiley 2008, ch. 21); edge bisection as
 * the refinement (M.-C. Rivara, "Mixed longest edge bisection", IJNME 40, 1997). */
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

double svam__tet_volume(const svam_tetmesh *tm, size_t t)
{
    const double *a = tm->V + 3 * tm->T[4 * t], *b = tm->V + 3 * tm->T[4 * t + 1];
    const double *c = tm->V + 3 * tm->T[4 * t + 2], *d = tm->V + 3 * tm->T[4 * t + 3];
    double e1[3], e2[3], e3[3];
    int k;
    for (k = 0; k < 3; k++)
        e1[k] = b[k] - a[k], e2[k] = c[k] - a[k], e3[k] = d[k] - a[k];
    return (e1[0] * (e2[1] * e3[2] - e2[2] * e3[1]) - e1[1] * (e2[0] * e3[2] - e2[2] * e3[0]) +
            e1[2] * (e2[0] * e3[1] - e2[1] * e3[0])) / 6.0;
}

/* A tet counts when it is within the outline's reach and can hold an interface: not one
 * whose four vertices all carry boundary values (at a junction of cell walls u is
 * constant there), nor one lying wholly in the top of the last band against a cell wall
 * (u >= wall_level), where no level is placed. */
static int tet_counts(const svam_tetmesh *tm, size_t t, const double *u, const uint8_t *reach,
                      const uint8_t *fixed, double wall_level)
{
    const uint32_t *q = tm->T + 4 * t;
    double lo = u[q[0]];
    int k;
    for (k = 1; k < 4; k++)
        lo = u[q[k]] < lo ? u[q[k]] : lo;
    return reach[t] && lo < wall_level &&
           !(fixed[q[0]] && fixed[q[1]] && fixed[q[2]] && fixed[q[3]]);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The median of |∇u| over the tets that count, scaled: below it the estimate does not
 * divide by the gradient any more. Where |∇u| vanishes (a saddle of the field between
 * components) a level set moves without bound under any perturbation of u, so no
 * mesh could hold it to a tolerance there; a floor keeps the refinement finite. */
static svam_status gradient_floor(svam_ctx *ctx, const svam_tetmesh *tm, const double *u,
                                  const double *gnorm, const uint8_t *reach,
                                  const uint8_t *fixed, double wall_level, double *floor_out)
{
    double *g = (double *)svam__malloc_array(ctx, tm->nt ? tm->nt : 1, sizeof *g);
    size_t t, n = 0;
    if (!g)
        return svam__nomem(ctx, "mesh adaptation");
    for (t = 0; t < tm->nt; t++)
        if (tet_counts(tm, t, u, reach, fixed, wall_level))
            g[n++] = gnorm[t];
    if (n)
        qsort(g, n, sizeof *g, cmp_double);
    *floor_out = n ? SVAM__ADAPT_GRADIENT_FLOOR * g[n / 2] : 0;
    svam__free(ctx, g);
    return SVAM_OK;
}

static double edge_length(const svam_tetmesh *tm, uint32_t a, uint32_t b)
{
    double d2 = 0;
    int k;
    for (k = 0; k < 3; k++) {
        double d = tm->V[3 * (size_t)a + k] - tm->V[3 * (size_t)b + k];
        d2 += d * d;
    }
    return sqrt(d2);
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return (x > y) - (x < y);
}

/* Edges lying on a face of the mesh (the PLC's facets): a midpoint there would be a
 * free vertex on a facet, which TetGen cannot take. Sorted keys lo << 32 | hi. */
static svam_status facet_edges(svam_ctx *ctx, const svam_tetmesh *tm, uint64_t **out)
{
    uint64_t *key = (uint64_t *)svam__malloc_array(ctx, 3 * tm->nf + 1, sizeof *key);
    size_t f;
    int k;
    if (!key)
        return svam__nomem(ctx, "mesh adaptation");
    for (f = 0; f < tm->nf; f++)
        for (k = 0; k < 3; k++) {
            uint64_t a = tm->F[3 * f + k], b = tm->F[3 * f + (k + 1) % 3];
            key[3 * f + k] = a < b ? a << 32 | b : b << 32 | a;
        }
    qsort(key, 3 * tm->nf, sizeof *key, cmp_u64);
    *out = key;
    return SVAM_OK;
}

/* Mark for splitting the edges of tet t longer than `fraction` of its longest edge (the
 * longest one at least), none below min_length. */
static svam_status mark_edges(svam_ctx *ctx, const svam_tetmesh *tm, size_t t, double fraction,
                              double min_length, svam__vec *keys)
{
    static const int ends[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    const uint32_t *q = tm->T + 4 * t;
    double len[6], longest = 0, want;
    int e;
    for (e = 0; e < 6; e++) {
        len[e] = edge_length(tm, q[ends[e][0]], q[ends[e][1]]);
        longest = len[e] > longest ? len[e] : longest;
    }
    want = fraction * longest;
    if (want < min_length) /* the estimate's own resolution: no edge below it */
        return SVAM_OK;
    for (e = 0; e < 6; e++)
        if (len[e] > want || len[e] == longest) {
            uint64_t a = q[ends[e][0]], b = q[ends[e][1]];
            uint64_t key = a < b ? a << 32 | b : b << 32 | a;
            svam_status st = svam__vec_push(ctx, keys, &key, 1);
            if (st)
                return st;
        }
    return SVAM_OK;
}

/* The midpoints of the marked edges, each once, none on a facet edge. */
static svam_status midpoints(svam_ctx *ctx, const svam_tetmesh *tm, svam__vec *keys,
                             svam__vec *points)
{
    uint64_t *k = (uint64_t *)keys->data, *fe = NULL;
    size_t i, n = keys->len;
    svam_status st = facet_edges(ctx, tm, &fe);
    if (st)
        return st;
    if (n)
        qsort(k, n, sizeof *k, cmp_u64);
    for (i = 0; i < n && !st; i++) {
        uint32_t a = (uint32_t)(k[i] >> 32), b = (uint32_t)(k[i] & 0xffffffffu);
        double mid[3];
        int j;
        if (i > 0 && k[i] == k[i - 1])
            continue;
        if (bsearch(&k[i], fe, 3 * tm->nf, sizeof *fe, cmp_u64))
            continue;
        for (j = 0; j < 3; j++)
            mid[j] = 0.5 * (tm->V[3 * (size_t)a + j] + tm->V[3 * (size_t)b + j]);
        st = svam__vec_push(ctx, points, mid, 3);
    }
    svam__free(ctx, fe);
    return st;
}

svam_status svam__adapt_refine(svam_ctx *ctx, const svam_tetmesh *tm, const double *u,
                               const uint8_t *fixed, const int32_t *cell, const uint8_t *reach,
                               double tol, double wall_level, svam__adapt_step *out)
{
    double *err = NULL, *grad = NULL, *gnorm = NULL, floor_g = 0;
    svam__vec keys;
    svam_status st = SVAM_OK;
    size_t t;
    memset(out, 0, sizeof *out);
    svam__vec_init(&out->points, sizeof(double));
    svam__vec_init(&keys, sizeof(uint64_t));
    err = (double *)svam__malloc_array(ctx, tm->nt, sizeof *err);
    grad = (double *)svam__malloc_array(ctx, tm->nt, 3 * sizeof *grad);
    gnorm = (double *)svam__malloc_array(ctx, tm->nt, sizeof *gnorm);
    if (!err || !grad || !gnorm) {
        st = svam__nomem(ctx, "mesh adaptation");
        goto done;
    }
    st = svam_fem_interpolation_error(ctx, tm, u, cell, err);
    if (!st)
        st = svam_fem_gradient(ctx, tm, u, grad);
    if (st)
        goto done;
    for (t = 0; t < tm->nt; t++)
        gnorm[t] = sqrt(grad[3 * t] * grad[3 * t] + grad[3 * t + 1] * grad[3 * t + 1] +
                        grad[3 * t + 2] * grad[3 * t + 2]);
    st = gradient_floor(ctx, tm, u, gnorm, reach, fixed, wall_level, &floor_g);
    for (t = 0; t < tm->nt && !st; t++) {
        double g, delta, vol;
        if (!tet_counts(tm, t, u, reach, fixed, wall_level))
            continue;
        g = gnorm[t] > floor_g ? gnorm[t] : floor_g;
        delta = g > 0 ? err[t] / g : 0;
        vol = svam__tet_volume(tm, t);
        out->counted++;
        out->counted_volume += vol;
        if (delta > out->max_error)
            out->max_error = delta;
        if (delta > tol) {
            out->over++;
            out->over_volume += vol;
            st = mark_edges(ctx, tm, t, SVAM__ADAPT_MARGIN * sqrt(tol / delta), tol, &keys);
        }
    }
    if (!st)
        st = midpoints(ctx, tm, &keys, &out->points);
done:
    svam__vec_free(ctx, &keys);
    svam__free(ctx, err);
    svam__free(ctx, grad);
    svam__free(ctx, gnorm);
    if (st)
        svam__vec_free(ctx, &out->points);
    return st;
}
