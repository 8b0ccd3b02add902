/* tet/tet.c — public API of the TetGen shim: options, switches, and the conversion of
 * TetGen's output into a checked, positively oriented svam_tetmesh.
 * Based on: TetGen 1.5 user manual (H. Si, WIAS technical report 13, 2013) for the
 * command-line switches and output conventions. */
#define _XOPEN_SOURCE 700
#include "internal.h"
#include "core/internal.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

void svam_tet_options_init(svam_tet_options *o)
{
    memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    o->isolate = 1;
    o->validate = 1;
}

int svam_tet_available(void)
{
#ifdef SVAM_HAVE_TETGEN
    return 1;
#else
    return 0;
#endif
}

/* The caller's options (the struct_size rule of common.h), or the defaults. */
static svam_status read_options(svam_ctx *ctx, const svam_tet_options *in, svam_tet_options *o)
{
    svam_tet_options_init(o);
    if (svam__options_check(ctx, in, sizeof *in, "svam_tet_options"))
        return SVAM_E_INVALID_ARG;
    if (in)
        *o = *in;
    if (isnan(o->max_volume) || isinf(o->max_volume))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "tet options: max_volume %g is not finite", o->max_volume);
    if (!(o->radius_edge_ratio == 0 || (o->radius_edge_ratio > 1.0 && o->radius_edge_ratio < 1e6)))
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "tet options: radius_edge_ratio %g must be 0 (no quality) or above 1.0",
                          o->radius_edge_ratio);
    if (!(o->min_dihedral >= 0 && o->min_dihedral < 70))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "tet options: min_dihedral %g must be in [0, 70) degrees",
                          o->min_dihedral);
    if (isnan(o->max_seconds))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "tet options: max_seconds is NaN");
    if (o->max_tets == 0)
        o->max_tets = SVAM_TET_DEFAULT_MAX_TETS;
    return SVAM_OK;
}

/* TetGen numbers everything with int. */
static svam_status check_counts(svam_ctx *ctx, const svam_plc *plc)
{
    const size_t lim = (size_t)INT_MAX / 8;
    if (plc->nv > lim || plc->nt > lim || plc->nholes > lim || plc->nregions > lim)
        return svam__fail(ctx, SVAM_E_LIMIT, "PLC: %lu vertices, %lu facets: too many for TetGen's int",
                          (unsigned long)plc->nv, (unsigned long)plc->nt);
    if ((plc->nv && !plc->V) || (plc->nt && !plc->T) || (plc->nholes && !plc->holes) ||
        (plc->nregions && !plc->regions))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "PLC: an array is NULL but its count is not 0");
    return SVAM_OK;
}

/* Steiner points TetGen may add: tets ≈ 6 × points in a Delaunay-based mesh, so this
 * cap stops it well before max_tets and bounds its memory. */
static size_t steiner_cap(const svam_tet_options *o, size_t nv)
{
    size_t cap = o->max_tets / 4;
    if (cap > (size_t)INT_MAX / 2 - nv)
        cap = (size_t)INT_MAX / 2 - nv;
    return cap < 1 ? 1 : cap;
}

/* p: PLC; z: zero-based; A: region attributes; n: neighbours; q/a: quality and size;
 * Y: keep boundary; S: Steiner cap. (Q, quiet, is added for in-process runs only: in the
 * child TetGen's progress lines are captured, and the last one says where it failed.)
 * The output faces of -p (without -f) are exactly the subfaces: the faces on input
 * facets, internal ones included, each once, with their facet markers. */
static void plc_switches(const svam_plc *plc, const svam_tet_options *o, char *sw, size_t n)
{
    size_t len, i;
    int region_volumes = 0;
    for (i = 0; i < plc->nregions; i++)
        region_volumes |= plc->regions[5 * i + 4] > 0;
    len = (size_t)snprintf(sw, n, "pzAn");
    if (o->radius_edge_ratio > 0 && len < n) {
        if (o->min_dihedral > 0)
            len += (size_t)snprintf(sw + len, n - len, "q%.17g/%.17g", o->radius_edge_ratio, o->min_dihedral);
        else
            len += (size_t)snprintf(sw + len, n - len, "q%.17g", o->radius_edge_ratio);
    }
    if (o->max_volume > 0 && len < n)
        len += (size_t)snprintf(sw + len, n - len, "a%.17g", o->max_volume);
    if (region_volumes && len < n)
        len += (size_t)snprintf(sw + len, n - len, "a");
    if (o->preserve_boundary && len < n)
        len += (size_t)snprintf(sw + len, n - len, "Y");
    if (len < n)
        snprintf(sw + len, n - len, "S%lu", (unsigned long)steiner_cap(o, plc->nv));
}

/* ---- output ----------------------------------------------------------------------- */

static svam_status check_raw(svam_ctx *ctx, const svam__tg_raw *r, size_t nv_in, const char *what)
{
    size_t i;
    if (r->nt == 0)
        return svam__fail(ctx, SVAM_E_TETGEN, "TetGen produced no tets for %s (an open or inverted surface?)", what);
    if (r->nv < nv_in)
        return svam__fail(ctx, SVAM_E_TETGEN, "TetGen returned fewer vertices (%lu) than it was given (%lu) for %s",
                          (unsigned long)r->nv, (unsigned long)nv_in, what);
    for (i = 0; i < 4 * r->nt; i++)
        if (r->T[i] < 0 || (size_t)r->T[i] >= r->nv)
            return svam__fail(ctx, SVAM_E_INTERNAL, "TetGen returned tet %lu with vertex %ld out of range",
                              (unsigned long)(i / 4), (long)r->T[i]);
    for (i = 0; r->N && i < 4 * r->nt; i++)
        if (r->N[i] < -1 || (r->N[i] >= 0 && (size_t)r->N[i] >= r->nt))
            return svam__fail(ctx, SVAM_E_INTERNAL, "TetGen returned tet %lu with neighbour %ld out of range",
                              (unsigned long)(i / 4), (long)r->N[i]);
    for (i = 0; i < 3 * r->nf; i++)
        if (r->F[i] < 0 || (size_t)r->F[i] >= r->nv)
            return svam__fail(ctx, SVAM_E_INTERNAL, "TetGen returned face %lu with vertex %ld out of range",
                              (unsigned long)(i / 3), (long)r->F[i]);
    for (i = 0; i < 3 * r->nv; i++)
        if (!isfinite(r->V[i]))
            return svam__fail(ctx, SVAM_E_TETGEN, "TetGen returned a non-finite coordinate (vertex %lu)",
                              (unsigned long)(i / 3));
    for (i = 0; r->attr && i < r->nt; i++)
        if (r->attr[i] != floor(r->attr[i]) || !(fabs(r->attr[i]) < 2147483647.0))
            return svam__fail(ctx, SVAM_E_TETGEN, "TetGen returned region attribute %g (tet %lu), not an int32",
                              r->attr[i], (unsigned long)i);
    return SVAM_OK;
}

/* The face of positively oriented tet (a,b,c,d) opposite its vertex k, with the
 * right-hand normal pointing out of the tet. */
static void outward_face(const uint32_t *t, int k, uint32_t f[3])
{
    static const int opp[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
    int j;
    for (j = 0; j < 3; j++)
        f[j] = t[opp[k][j]];
}

/* Tets around each vertex (CSR): off[v]..off[v+1] index into tets. */
typedef struct incidence {
    uint32_t *off;
    uint32_t *tets;
} incidence;

static svam_status build_incidence(svam_ctx *ctx, const svam__tg_raw *r, incidence *inc)
{
    size_t i;
    inc->off = (uint32_t *)svam__calloc(ctx, r->nv + 1, sizeof *inc->off);
    inc->tets = (uint32_t *)svam__malloc_array(ctx, 4 * r->nt, sizeof *inc->tets);
    if (!inc->off || !inc->tets) {
        svam__free(ctx, inc->off);
        svam__free(ctx, inc->tets);
        return svam__nomem(ctx, "tet incidence");
    }
    for (i = 0; i < 4 * r->nt; i++)
        inc->off[r->T[i] + 1]++;
    for (i = 0; i < r->nv; i++)
        inc->off[i + 1] += inc->off[i];
    for (i = 0; i < 4 * r->nt; i++)
        inc->tets[inc->off[r->T[i]]++] = (uint32_t)(i / 4);
    for (i = r->nv; i > 0; i--) /* the fill advanced each start to the next one's */
        inc->off[i] = inc->off[i - 1];
    inc->off[0] = 0;
    return SVAM_OK;
}

/* Orient face f out of the tet containing it with the smaller (region, index): for a
 * boundary face that is its only tet, so the normal points out of the domain. (TetGen
 * 1.5.0's own adjacent-tet list for subfaces is unreliable, so this looks the tets up.) */
static svam_status orient_face(svam_ctx *ctx, uint32_t *f, const incidence *inc, const uint32_t *T,
                               const int32_t *region)
{
    uint32_t i, best = UINT32_MAX;
    int bestk = 4;
    for (i = inc->off[f[0]]; i < inc->off[f[0] + 1]; i++) {
        uint32_t t = inc->tets[i];
        int k = svam__tet_opposite(T + 4 * (size_t)t, f);
        if (k < 4 && (best == UINT32_MAX || region[t] < region[best]))
            best = t, bestk = k; /* tets are visited in increasing index */
    }
    if (best == UINT32_MAX)
        return svam__fail(ctx, SVAM_E_INTERNAL, "TetGen returned a face that is no tet's face");
    outward_face(T + 4 * (size_t)best, bestk, f);
    return SVAM_OK;
}

static int is_tet_face(const incidence *inc, const uint32_t *T, const uint32_t *f)
{
    uint32_t i;
    for (i = inc->off[f[0]]; i < inc->off[f[0] + 1]; i++)
        if (svam__tet_opposite(T + 4 * (size_t)inc->tets[i], f) < 4)
            return 1;
    return 0;
}

/* Number of vertices faces f and g share; *apex_f, *apex_g: a vertex of each not shared. */
static int shared_vertices(const uint32_t *f, const uint32_t *g, uint32_t *apex_f, uint32_t *apex_g)
{
    int i, j, n = 0;
    for (i = 0; i < 3; i++) {
        int in_g = 0, in_f = 0;
        for (j = 0; j < 3; j++)
            in_g |= f[i] == g[j], in_f |= g[i] == f[j];
        n += in_g;
        if (!in_g)
            *apex_f = f[i];
        if (!in_f)
            *apex_g = g[i];
    }
    return n;
}

/* Replace the pair of listed faces f, g (sharing an edge) by the pair on the other
 * diagonal of their quad when both of those are tet faces. 1 when done. */
static int take_flipped_pair(const incidence *inc, const uint32_t *T, uint32_t *f, uint32_t *g)
{
    uint32_t c = 0, d = 0, ab[2], nf[6];
    int k, n = 0;
    if (shared_vertices(f, g, &c, &d) != 2 || is_tet_face(inc, T, g))
        return 0;
    for (k = 0; k < 3; k++)
        if (f[k] != c)
            ab[n++] = f[k];
    nf[0] = ab[0], nf[1] = c, nf[2] = d;
    nf[3] = ab[1], nf[4] = d, nf[5] = c;
    if (!is_tet_face(inc, T, nf) || !is_tet_face(inc, T, nf + 3))
        return 0;
    memcpy(f, nf, 3 * sizeof *f);
    memcpy(g, nf + 3, 3 * sizeof *g);
    return 1;
}

/* TetGen 1.5.0 can list two facet triangles (a,b,c), (b,a,d) that a late 2-2 flip on
 * their facet replaced in the tets by (a,c,d), (b,d,c) (seen on a 100-component scene:
 * 2 of 454k faces, reproduced with the tetgen program). Take the flipped pair when both
 * of its triangles are tet faces and the two listed ones carry the same marker; any
 * other missing face is an error. */
#define MAX_FLIPPED_FACES 64
static svam_status repair_flipped_faces(svam_ctx *ctx, svam__tg_raw *r, const incidence *inc,
                                       double *where)
{
    const uint32_t *T = (const uint32_t *)r->T;
    uint32_t *F = (uint32_t *)r->F;
    size_t i, j, nmiss = 0, fixed = 0, miss[MAX_FLIPPED_FACES];
    for (i = 0; i < r->nf; i++)
        if (!is_tet_face(inc, T, F + 3 * i) && nmiss++ < MAX_FLIPPED_FACES)
            miss[nmiss - 1] = i;
    for (i = 0; i < nmiss && nmiss <= MAX_FLIPPED_FACES; i++)
        for (j = i + 1; j < nmiss && miss[i] != SIZE_MAX; j++) {
            uint32_t *f = F + 3 * miss[i], *g;
            if (miss[j] == SIZE_MAX || (r->fmarker && r->fmarker[miss[i]] != r->fmarker[miss[j]]))
                continue;
            g = F + 3 * miss[j];
            if (take_flipped_pair(inc, T, f, g)) {
                miss[i] = miss[j] = SIZE_MAX;
                fixed += 2;
            }
        }
    if (nmiss > fixed) { /* the first one left: where TetGen went wrong */
        double c[3] = {0, 0, 0};
        int k, a;
        for (i = 0; i < nmiss && i < MAX_FLIPPED_FACES && miss[i] == SIZE_MAX; i++)
            ;
        if (i == nmiss || i == MAX_FLIPPED_FACES) /* more missing faces than were kept */
            i = 0;
        for (k = 0; k < 3; k++)
            for (a = 0; a < 3; a++)
                c[a] += r->V[3 * (size_t)F[3 * miss[i] + (size_t)k] + (size_t)a] / 3.0;
        if (where)
            memcpy(where, c, sizeof c);
        return svam__fail(ctx, SVAM_E_INTERNAL, "TetGen returned faces that belong to no tet "
                          "(%lu of %lu, the first near (%.6g, %.6g, %.6g), facet marker %ld)",
                          (unsigned long)(nmiss - fixed), (unsigned long)r->nf, c[0], c[1], c[2],
                          (long)(r->fmarker ? r->fmarker[miss[i]] : 0));
    }
    if (fixed)
        svam__log(ctx, 1, "TetGen listed %lu facet triangles that a final flip had replaced "
                  "in its tets: the flipped ones are used", (unsigned long)fixed);
    return SVAM_OK;
}

svam_status svam__tet_orient_faces(svam_ctx *ctx, svam__tg_raw *r, const int32_t *region,
                                   double *where)
{
    incidence inc;
    size_t i;
    svam_status st = build_incidence(ctx, r, &inc);
    if (st != SVAM_OK)
        return st;
    st = repair_flipped_faces(ctx, r, &inc, where);
    for (i = 0; st == SVAM_OK && i < r->nf; i++)
        st = orient_face(ctx, (uint32_t *)r->F + 3 * i, &inc, (const uint32_t *)r->T, region);
    svam__free(ctx, inc.off);
    svam__free(ctx, inc.tets);
    return st;
}

/* Take raw's arrays into out (raw is emptied either way). TetGen's tets are already
 * positively oriented in svam's sense: its orient3d (Shewchuk's, det[a−d, b−d, c−d])
 * is negative for them, which is det[b−a, c−a, d−a] > 0. */
static svam_status finish(svam_ctx *ctx, svam__tg_raw *raw, size_t nv_in, const char *what,
                          double *where, svam_tetmesh *out)
{
    svam_status st = check_raw(ctx, raw, nv_in, what);
    size_t i;
    int32_t *region = NULL, *fmarker = raw->fmarker;
    if (st == SVAM_OK) {
        region = (int32_t *)svam__calloc(ctx, raw->nt, sizeof *region);
        if (!fmarker)
            fmarker = (int32_t *)svam__calloc(ctx, raw->nf, sizeof *fmarker);
        if (!region || !fmarker)
            st = svam__nomem(ctx, "tet mesh");
    }
    for (i = 0; st == SVAM_OK && raw->attr && i < raw->nt; i++)
        region[i] = (int32_t)raw->attr[i];
    if (st == SVAM_OK)
        st = svam__tet_orient_faces(ctx, raw, region, where);
    if (st == SVAM_OK && raw->N) /* TetGen's -1 is SVAM_LAYERS_NO_TET as uint32 */
        st = svam__tet_check_neighbors(ctx, (const uint32_t *)raw->T, (const uint32_t *)raw->N,
                                       raw->nt);
    if (st != SVAM_OK) {
        svam__free(ctx, region);
        if (fmarker != raw->fmarker)
            svam__free(ctx, fmarker);
        svam__tg_raw_free(ctx, raw);
        return st;
    }
    out->V = raw->V, out->nv = raw->nv;
    out->T = (uint32_t *)raw->T, out->nt = raw->nt;
    out->F = (uint32_t *)raw->F, out->nf = raw->nf;
    out->region = region;
    out->fmarker = fmarker;
    out->N = (uint32_t *)raw->N;
    raw->V = NULL, raw->T = NULL, raw->F = NULL, raw->fmarker = NULL, raw->N = NULL;
    svam__tg_raw_free(ctx, raw);
    return SVAM_OK;
}

static int same_point(const double *a, const double *b)
{
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

/* TetGen leaves some input points out of its output (coincident Delaunay points, free
 * PLC vertices outside the domain) and renumbers the rest, keeping their order, before
 * its Steiner points. Put the caller's points back in front, unchanged, so that the
 * caller's indices hold; the left-out ones stay unreferenced. *added = Steiner points. */
static svam_status restore_points(svam_ctx *ctx, svam__tg_raw *r, const double *P, size_t n, size_t *added)
{
    uint32_t *map;
    double *V;
    size_t i = 0, j, k, kept, nv;
    for (kept = 0; kept < r->nv && kept < n && same_point(r->V + 3 * kept, P + 3 * kept); kept++)
        ;
    if (kept == n) { /* the usual case: nothing left out */
        *added = r->nv - n;
        return SVAM_OK;
    }
    map = (uint32_t *)svam__malloc_array(ctx, r->nv, sizeof *map);
    if (!map)
        return svam__nomem(ctx, "TetGen vertex map");
    for (j = 0; j < r->nv; j++, i++) {
        while (i < n && !same_point(P + 3 * i, r->V + 3 * j))
            i++;
        if (i == n)
            break;
        map[j] = (uint32_t)i;
    }
    *added = r->nv - j; /* the first unmatched output vertex starts the Steiner points */
    nv = n + *added;
    V = (double *)svam__malloc_array(ctx, nv, 3 * sizeof *V);
    if (!V || nv > UINT32_MAX) {
        svam__free(ctx, map);
        svam__free(ctx, V);
        return V ? svam__fail(ctx, SVAM_E_LIMIT, "too many vertices") : svam__nomem(ctx, "TetGen vertices");
    }
    memcpy(V, P, n * 3 * sizeof *V);
    for (k = j; k < r->nv; k++) {
        map[k] = (uint32_t)(n + k - j);
        memcpy(V + 3 * map[k], r->V + 3 * k, 3 * sizeof *V);
    }
    for (k = 0; k < 4 * r->nt; k++)
        r->T[k] = (int32_t)map[r->T[k]];
    for (k = 0; k < 3 * r->nf; k++)
        r->F[k] = (int32_t)map[r->F[k]];
    svam__free(ctx, r->V);
    svam__free(ctx, map);
    r->V = V, r->nv = nv;
    return SVAM_OK;
}

/* where (3 doubles, or NULL): a place TetGen's output showed it went wrong, when the
 * run fails so (its value is kept otherwise). */
static svam_status run_and_finish(svam_ctx *ctx, const svam__tg_job *job, size_t nv_in, size_t steiner,
                                  double *where, svam_tetmesh *out)
{
    svam__tg_raw raw;
    size_t added = 0;
    svam_status st = svam__progress(ctx, "tetgen", 0.0);
    if (st != SVAM_OK)
        return st;
    st = svam__tg_execute(ctx, job, &raw);
    if (st != SVAM_OK)
        return st;
    st = check_raw(ctx, &raw, 0, job->what);
    if (st == SVAM_OK)
        st = restore_points(ctx, &raw, job->in->V, nv_in, &added);
    if (st == SVAM_OK && steiner && added >= steiner)
        st = svam__fail(ctx, SVAM_E_LIMIT,
                        "TetGen reached its cap of %lu added points on %s (max_tets %lu): "
                        "the size or quality bounds ask for too many tets",
                        (unsigned long)steiner, job->what, (unsigned long)job->max_tets);
    if (st != SVAM_OK) {
        svam__tg_raw_free(ctx, &raw);
        return st;
    }
    st = finish(ctx, &raw, nv_in, job->what, where, out);
    if (st == SVAM_OK)
        st = svam__progress(ctx, "tetgen", 1.0);
    if (st != SVAM_OK)
        svam_tetmesh_free(ctx, out);
    return st;
}

/* Refuse early what max_volume alone makes too big: at least bbox volume / max_volume
 * tets would be needed if the domain filled its box. */
static svam_status estimate_size(svam_ctx *ctx, const svam_plc *plc, const svam_tet_options *o)
{
    double lo[3], hi[3], vol = 1;
    size_t i;
    int k;
    if (o->max_volume <= 0)
        return SVAM_OK;
    for (k = 0; k < 3; k++)
        lo[k] = hi[k] = plc->V[k];
    for (i = 1; i < plc->nv; i++)
        for (k = 0; k < 3; k++) {
            double x = plc->V[3 * i + k];
            lo[k] = x < lo[k] ? x : lo[k];
            hi[k] = x > hi[k] ? x : hi[k];
        }
    for (k = 0; k < 3; k++)
        vol *= hi[k] - lo[k];
    if (vol / o->max_volume > (double)o->max_tets)
        return svam__fail(ctx, SVAM_E_LIMIT,
                          "PLC: max_volume %g over a bounding box of volume %g would need about %.3g tets, "
                          "more than max_tets %lu",
                          o->max_volume, vol, vol / o->max_volume, (unsigned long)o->max_tets);
    return SVAM_OK;
}

/* Failures worth another switch set: TetGen crashed, asserted or reported an error, or
 * its output failed the checks of finish() (faces of no tet, a broken neighbour table).
 * Limits, cancellation, memory and refused input are final. */
static int retry_may_help(svam_status st)
{
    return st == SVAM_E_TETGEN || st == SVAM_E_INTERNAL;
}

/* The switch sets tried in turn (TetGen 1.5.0 asserts, crashes or returns inconsistent
 * faces on some PLCs, and which step fails depends on the switches): rung 0 the
 * caller's options; rung 1 the quality bound only (its Steiner points are placed
 * differently when no volume bound interleaves them), with a looser ratio; rung 2
 * the volume bound only; rung 3 the plain constrained Delaunay tetrahedralization, no
 * Steiner points away from the facets. 0 when rung r does not apply (it would repeat
 * an earlier one). */
static int ladder_rung(const svam_tet_options *o, int r, svam_tet_options *out)
{
    *out = *o;
    switch (r) {
    case 0:
        return 1;
    case 1:
        if (!(o->radius_edge_ratio > 0))
            return 0;
        out->max_volume = 0;
        out->min_dihedral = 0;
        out->radius_edge_ratio = o->radius_edge_ratio > 2.0 ? o->radius_edge_ratio : 2.0;
        return 1;
    case 2:
        if (!(o->max_volume > 0) || !(o->radius_edge_ratio > 0))
            return 0;
        out->radius_edge_ratio = 0;
        out->min_dihedral = 0;
        return 1;
    case 3:
        if (!(o->max_volume > 0) && !(o->radius_edge_ratio > 0))
            return 0;
        out->radius_edge_ratio = 0;
        out->min_dihedral = 0;
        out->max_volume = 0;
        return 1;
    default:
        return 0;
    }
}

#define LADDER_RUNGS 4

static double monotonic_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static svam_status mesh_validated_plc(svam_ctx *ctx, const svam_plc *plc, const svam_tet_options *o,
                                      svam_tetmesh *out)
{
    svam__tg_input in;
    svam__tg_job job;
    char sw[160], what[96], first_msg[sizeof ctx->message];
    svam_status st = SVAM_OK, first = SVAM_OK;
    int r, tried = 0;
    double start = monotonic_seconds(), place[3] = {NAN, NAN, NAN}; /* TetGen's first place */
    in.V = plc->V, in.nv = (int)plc->nv, in.T = plc->T, in.nt = (int)plc->nt, in.marker = plc->marker;
    in.holes = plc->holes, in.nholes = (int)plc->nholes, in.regions = plc->regions;
    in.nregions = (int)plc->nregions;
    snprintf(what, sizeof what, "a PLC of %lu vertices and %lu facets", (unsigned long)plc->nv,
             (unsigned long)plc->nt);
    first_msg[0] = '\0';
    for (r = 0; r < LADDER_RUNGS; r++) {
        svam_tet_options ro;
        if (!ladder_rung(o, r, &ro))
            continue;
        if (o->max_seconds > 0 && tried > 0) { /* the retries share the caller's limit */
            ro.max_seconds = o->max_seconds - (monotonic_seconds() - start);
            if (ro.max_seconds <= 0)
                return svam__fail(ctx, SVAM_E_LIMIT, "%s; no time left for other switch sets "
                                  "within the limit of %g s", first_msg, o->max_seconds);
        }
        plc_switches(plc, &ro, sw, sizeof sw);
        job.in = &in, job.switches = sw, job.isolate = ro.isolate != 0, job.max_seconds = ro.max_seconds;
        job.max_tets = ro.max_tets, job.debug_fault = ro.debug_fault, job.what = what;
        job.max_memory_mb = ro.max_memory_mb;
        st = run_and_finish(ctx, &job, plc->nv, steiner_cap(&ro, plc->nv),
                            isnan(place[0]) ? place : NULL, out);
        tried++;
        if (st == SVAM_OK && r > 0)
            svam__log(ctx, 1, "TetGen failed with its first switches (%s); switches -%s "
                      "gave a valid mesh", first_msg, sw);
        if (st == SVAM_OK || !retry_may_help(st) || ro.debug_fault || ro.single_try)
            break;
        if (tried == 1) {
            first = st;
            memcpy(first_msg, ctx->message, sizeof first_msg);
        }
    }
    if (st != SVAM_OK && retry_may_help(st) && !o->debug_fault) {
        char last_msg[sizeof ctx->message], where[3 * SVAM__TET_NAME_SIZE];
        memcpy(last_msg, ctx->message, sizeof last_msg);
        svam__tet_where(ctx, plc, o, isnan(place[0]) ? NULL : place, where, sizeof where);
        if (tried > 1)
            return svam__fail(ctx, first, "TetGen failed%s%s: %s (and %d other switch sets "
                              "failed too, the last with: %s)", where[0] ? " " : "", where,
                              first_msg, tried - 1, last_msg);
        return where[0] ? svam__fail(ctx, st, "TetGen failed %s: %s", where, last_msg) : st;
    }
    return st;
}

svam_status svam_tet_mesh_plc(svam_ctx *ctx, const svam_plc *plc, const svam_tet_options *opt,
                              svam_tetmesh *out)
{
    svam_tet_options o;
    svam_status st;
    if (!ctx || !out)
        return SVAM_E_INVALID_ARG;
    memset(out, 0, sizeof *out);
    if (!plc)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "svam_tet_mesh_plc: plc is NULL");
    if (!svam_tet_available())
        return svam__fail(ctx, SVAM_E_UNSUPPORTED, "svam was built without TetGen");
    st = read_options(ctx, opt, &o);
    if (st == SVAM_OK)
        st = check_counts(ctx, plc);
    if (st == SVAM_OK)
        st = svam__tet_check_plc(ctx, plc, o.validate);
    if (st == SVAM_OK)
        st = estimate_size(ctx, plc, &o);
    if (st != SVAM_OK)
        return st;
    return mesh_validated_plc(ctx, plc, &o, out);
}

svam_status svam_tet_delaunay(svam_ctx *ctx, const double *pts, size_t n, svam_tetmesh *out)
{
    svam__tg_input in;
    svam__tg_job job;
    char what[64];
    svam_status st;
    if (!ctx || !out)
        return SVAM_E_INVALID_ARG;
    memset(out, 0, sizeof *out);
    if (!svam_tet_available())
        return svam__fail(ctx, SVAM_E_UNSUPPORTED, "svam was built without TetGen");
    if (n && !pts)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "svam_tet_delaunay: pts is NULL");
    if (n > (size_t)INT_MAX / 8)
        return svam__fail(ctx, SVAM_E_LIMIT, "Delaunay: %lu points, too many for TetGen's int", (unsigned long)n);
    st = svam__tet_check_points(ctx, pts, n, "Delaunay");
    if (st != SVAM_OK)
        return st;
    memset(&in, 0, sizeof in);
    in.V = pts, in.nv = (int)n;
    snprintf(what, sizeof what, "the Delaunay of %lu points", (unsigned long)n);
    job.in = &in, job.switches = "zn", job.isolate = 1, job.max_seconds = 0;
    job.max_tets = (size_t)INT_MAX, job.debug_fault = 0, job.what = what;
    job.max_memory_mb = 0;
    return run_and_finish(ctx, &job, n, 0, NULL, out);
}
