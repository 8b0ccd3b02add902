/* fem/estimate.c — a-posteriori estimate of how far the P1 field is from its linear
 * interpolation of the exact field inside each tet, from a recovered Hessian.
 * Based on: O. C. Zienkiewicz and J. Z. Zhu, "The superconvergent patch recovery and
 * a posteriori error estimates", IJNME 33 (1992) (gradient recovery by patch averaging);
 * the linear interpolation error bound |u − I_h u| <= h² |D²u| / 8 along an edge of
 * length h; M. J. Castro-Díaz et al., "Anisotropic unstructured mesh adaption for flow
 * simulations", IJNMF 25 (1997) (a Hessian recovered from the recovered gradient). */
#include "internal.h"

#include <math.h>
#include <string.h>

/* Tets around each vertex, as a CSR: tets[off[v] .. off[v+1]). */
typedef struct vertex_tets {
    size_t *off;
    uint32_t *tets;
} vertex_tets;

static void vertex_tets_free(svam_ctx *ctx, vertex_tets *vt)
{
    svam__free(ctx, vt->off);
    svam__free(ctx, vt->tets);
    vt->off = NULL;
    vt->tets = NULL;
}

static svam_status vertex_tets_build(svam_ctx *ctx, const svam_tetmesh *m, vertex_tets *vt)
{
    size_t i;
    vt->off = (size_t *)svam__calloc(ctx, m->nv + 1, sizeof *vt->off);
    vt->tets = (uint32_t *)svam__malloc_array(ctx, 4 * m->nt, sizeof *vt->tets);
    if (!vt->off || !vt->tets) {
        vertex_tets_free(ctx, vt);
        return svam__nomem(ctx, "fem: tets around each vertex");
    }
    for (i = 0; i < 4 * m->nt; i++)
        vt->off[m->T[i] + 1]++;
    for (i = 0; i < m->nv; i++)
        vt->off[i + 1] += vt->off[i];
    for (i = 0; i < 4 * m->nt; i++)
        vt->tets[vt->off[m->T[i]]++] = (uint32_t)(i / 4);
    for (i = m->nv; i > 0; i--) /* the fill advanced each start to the next one's */
        vt->off[i] = vt->off[i - 1];
    vt->off[0] = 0;
    return SVAM_OK;
}

/* Volume-weighted mean of the element gradients around vertex v over the tets of the
 * same piece as tet t (the field's gradient jumps across a piece boundary, so a patch
 * never reaches over one). vol6: #nt values of 6·volume. */
static void recovered_gradient(const vertex_tets *vt, const double *grad, const double *vol6,
                               const int32_t *piece, size_t t, uint32_t v, double g[3])
{
    double w = 0;
    size_t i;
    int k;
    g[0] = g[1] = g[2] = 0;
    for (i = vt->off[v]; i < vt->off[v + 1]; i++) {
        uint32_t s = vt->tets[i];
        if (piece && piece[s] != piece[t])
            continue;
        for (k = 0; k < 3; k++)
            g[k] += vol6[s] * grad[3 * (size_t)s + k];
        w += vol6[s];
    }
    for (k = 0; k < 3; k++)
        g[k] /= w; /* w > 0: tet t itself is in the patch */
}

static double longest_edge_squared(const double *V, const uint32_t *t)
{
    double best = 0;
    int i, j, k;
    for (i = 0; i < 4; i++)
        for (j = i + 1; j < 4; j++) {
            double d2 = 0;
            for (k = 0; k < 3; k++) {
                double d = V[3 * (size_t)t[i] + k] - V[3 * (size_t)t[j] + k];
                d2 += d * d;
            }
            best = d2 > best ? d2 : best;
        }
    return best;
}

/* Largest |eigenvalue| of the symmetric 3×3 matrix S, from the roots of its
 * characteristic polynomial (trigonometric form: the three roots are real). */
static double spectral_radius(double S[3][3])
{
    const double pi = 3.14159265358979323846;
    double q = (S[0][0] + S[1][1] + S[2][2]) / 3.0, p1, p2, p, r, phi, e1, e3, B[3][3], det;
    int j, k;
    p1 = S[0][1] * S[0][1] + S[0][2] * S[0][2] + S[1][2] * S[1][2];
    if (p1 == 0) { /* diagonal */
        double a = fabs(S[0][0]), b = fabs(S[1][1]), c = fabs(S[2][2]);
        return a > b ? (a > c ? a : c) : (b > c ? b : c);
    }
    p2 = (S[0][0] - q) * (S[0][0] - q) + (S[1][1] - q) * (S[1][1] - q) +
         (S[2][2] - q) * (S[2][2] - q) + 2 * p1;
    p = sqrt(p2 / 6.0);
    for (j = 0; j < 3; j++)
        for (k = 0; k < 3; k++)
            B[j][k] = (S[j][k] - (j == k ? q : 0)) / p;
    det = B[0][0] * (B[1][1] * B[2][2] - B[1][2] * B[2][1]) -
          B[0][1] * (B[1][0] * B[2][2] - B[1][2] * B[2][0]) +
          B[0][2] * (B[1][0] * B[2][1] - B[1][1] * B[2][0]);
    r = det / 2;
    phi = r <= -1 ? pi / 3 : r >= 1 ? 0 : acos(r) / 3;
    e1 = q + 2 * p * cos(phi);                /* the largest eigenvalue */
    e3 = q + 2 * p * cos(phi + 2 * pi / 3);   /* the smallest */
    return fabs(e1) > fabs(e3) ? fabs(e1) : fabs(e3);
}

svam_status svam_fem_interpolation_error(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                                         const int32_t *piece, double *err)
{
    vertex_tets vt = {NULL, NULL};
    double *grad = NULL, *vol6 = NULL;
    svam_status st;
    size_t t;
    if (!ctx)
        return SVAM_E_INVALID_ARG;
    if (!m || !u || !err)
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "fem: NULL argument to svam_fem_interpolation_error");
    st = svam__check_mesh(ctx, m);
    if (st)
        return st;
    grad = (double *)svam__malloc_array(ctx, 3 * m->nt, sizeof *grad);
    vol6 = (double *)svam__malloc_array(ctx, m->nt, sizeof *vol6);
    if (!grad || !vol6) {
        st = svam__nomem(ctx, "fem: error estimate");
        goto done;
    }
    st = svam_fem_gradient(ctx, m, u, grad);
    if (!st)
        st = vertex_tets_build(ctx, m, &vt);
    if (st)
        goto done;
    for (t = 0; t < m->nt; t++) {
        double c[4][3];
        vol6[t] = svam__tet_grads(m->V, m->T + 4 * t, c);
    }
    for (t = 0; t < m->nt; t++) {
        const uint32_t *T = m->T + 4 * t;
        double c[4][3], d = svam__tet_grads(m->V, T, c), H[3][3], S[3][3], G[4][3];
        int i, j, k;
        for (i = 0; i < 4; i++)
            recovered_gradient(&vt, grad, vol6, piece, t, T[i], G[i]);
        /* H[j][k] = ∂G_j/∂x_k of the linear interpolant of the recovered gradient */
        for (j = 0; j < 3; j++)
            for (k = 0; k < 3; k++) {
                double s = 0;
                for (i = 0; i < 4; i++)
                    s += G[i][j] * c[i][k];
                H[j][k] = s / d;
            }
        for (j = 0; j < 3; j++)
            for (k = 0; k < 3; k++)
                S[j][k] = 0.5 * (H[j][k] + H[k][j]);
        err[t] = 0.125 * longest_edge_squared(m->V, T) * spectral_radius(S);
    }
done:
    vertex_tets_free(ctx, &vt);
    svam__free(ctx, grad);
    svam__free(ctx, vol6);
    return st;
}
