/* fem/assemble.c — P1 stiffness matrix of a tetrahedral mesh assembled row by row
 * straight into CSR (pattern = diagonal + unique edges), with optional Dirichlet
 * elimination, and per-tet gradients.
 * Based on: the P1 element stiffness K_lm = vol ∇λ_l·∇λ_m with ∇λ from the cross products
 * of the edge vectors (e.g. Ciarlet, "The Finite Element Method for Elliptic Problems");
 * row-wise (vertex-to-element) assembly so each row is owned by one thread. */
#include "fem/internal.h"
#include <math.h>

/* Canonical element geometry: c[l] = D ∇λ_l with D = 6·volume. Computed from the tet's
 * own vertex order only, so every row that visits the tet sees the same doubles. */
double svam__tet_grads(const double *V, const uint32_t *t, double c[4][3])
{
    const double *x0 = V + 3 * (size_t)t[0], *x1 = V + 3 * (size_t)t[1];
    const double *x2 = V + 3 * (size_t)t[2], *x3 = V + 3 * (size_t)t[3];
    double e1[3], e2[3], e3[3];
    int k;
    for (k = 0; k < 3; k++) {
        e1[k] = x1[k] - x0[k];
        e2[k] = x2[k] - x0[k];
        e3[k] = x3[k] - x0[k];
    }
    c[1][0] = e2[1] * e3[2] - e2[2] * e3[1];
    c[1][1] = e2[2] * e3[0] - e2[0] * e3[2];
    c[1][2] = e2[0] * e3[1] - e2[1] * e3[0];
    c[2][0] = e3[1] * e1[2] - e3[2] * e1[1];
    c[2][1] = e3[2] * e1[0] - e3[0] * e1[2];
    c[2][2] = e3[0] * e1[1] - e3[1] * e1[0];
    c[3][0] = e1[1] * e2[2] - e1[2] * e2[1];
    c[3][1] = e1[2] * e2[0] - e1[0] * e2[2];
    c[3][2] = e1[0] * e2[1] - e1[1] * e2[0];
    for (k = 0; k < 3; k++)
        c[0][k] = -(c[1][k] + c[2][k] + c[3][k]);
    return e1[0] * c[1][0] + e1[1] * c[1][1] + e1[2] * c[1][2];
}

/* ---- mesh validation -------------------------------------------------------------- */

typedef struct chk_job {
    const svam_tetmesh *m;
    int nthreads;
    size_t bad[64]; /* first bad tet per member, or (size_t)-1 */
} chk_job;

static void chk_worker(void *arg, int tid)
{
    chk_job *j = (chk_job *)arg;
    size_t t0 = j->m->nt * (size_t)tid / (size_t)j->nthreads;
    size_t t1 = j->m->nt * (size_t)(tid + 1) / (size_t)j->nthreads, t;
    double c[4][3];
    j->bad[tid] = (size_t)-1;
    for (t = t0; t < t1; t++) {
        double d = svam__tet_grads(j->m->V, j->m->T + 4 * t, c);
        if (!(d > 0.0) || !isfinite(d)) {
            j->bad[tid] = t;
            return;
        }
    }
}

static svam_status check_indices(svam_ctx *ctx, const svam_tetmesh *m)
{
    size_t k, n4 = 4 * m->nt;
    if (!m->T || (!m->V && m->nv))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "fem: tet mesh without V or T arrays");
    if (m->nv >= SVAM__NONE || m->nt >= SVAM__NONE)
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "fem: mesh too large (%lu vertices, %lu tets; limit 2^32-1)",
                          (unsigned long)m->nv, (unsigned long)m->nt);
    for (k = 0; k < n4; k++)
        if (m->T[k] >= m->nv)
            return svam__fail(ctx, SVAM_E_BAD_MESH,
                              "fem: tet %lu refers to vertex %lu but the mesh has %lu vertices",
                              (unsigned long)(k / 4), (unsigned long)m->T[k],
                              (unsigned long)m->nv);
    return SVAM_OK;
}

static svam_status check_orientation(svam_ctx *ctx, svam__team *team, const svam_tetmesh *m)
{
    chk_job j;
    int i;
    size_t bad = (size_t)-1;
    j.m = m;
    j.nthreads = svam__team_size(team);
    svam__team_run(team, chk_worker, &j);
    for (i = 0; i < j.nthreads; i++)
        if (j.bad[i] < bad)
            bad = j.bad[i];
    if (bad != (size_t)-1) {
        double c[4][3];
        double d = svam__tet_grads(m->V, m->T + 4 * bad, c);
        return svam__fail(ctx, SVAM_E_BAD_MESH,
                          "fem: tet %lu (vertices %lu %lu %lu %lu) is not positively oriented "
                          "(6·volume = %g)", (unsigned long)bad,
                          (unsigned long)m->T[4 * bad], (unsigned long)m->T[4 * bad + 1],
                          (unsigned long)m->T[4 * bad + 2], (unsigned long)m->T[4 * bad + 3], d);
    }
    return SVAM_OK;
}

svam_status svam__check_mesh(svam_ctx *ctx, const svam_tetmesh *m)
{
    svam_status st;
    if (!m)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "fem: NULL mesh");
    st = check_indices(ctx, m);
    if (st)
        return st;
    return check_orientation(ctx, NULL, m);
}

/* ---- vertex-to-tet adjacency -------------------------------------------------------- */

typedef struct adj {
    size_t *ptr;   /* nv+1 */
    uint32_t *tet; /* 4 nt tet ids, increasing within each vertex */
    size_t maxdeg;
} adj;

/* Counting sort of the (vertex, tet) incidences, parallel over tet ranges: member t counts
 * its tets per vertex, the merge turns the counts into per-member cursors, so each vertex
 * lists member 0's tets, then member 1's...: increasing tet order whatever the team size. */
typedef struct adj_job {
    const svam_tetmesh *m;
    adj *a;
    size_t *cur; /* nthreads × nv */
    int pass, nthreads;
} adj_job;

static void adj_worker(void *arg, int tid)
{
    const adj_job *j = (const adj_job *)arg;
    const uint32_t *restrict T = j->m->T;
    size_t *restrict cur = j->cur + (size_t)tid * j->m->nv;
    uint32_t *restrict tet = j->a->tet;
    size_t k0 = 4 * (j->m->nt * (size_t)tid / (size_t)j->nthreads);
    size_t k1 = 4 * (j->m->nt * (size_t)(tid + 1) / (size_t)j->nthreads), k;
    if (j->pass == 0)
        for (k = k0; k < k1; k++)
            cur[T[k]]++;
    else
        for (k = k0; k < k1; k++)
            tet[cur[T[k]]++] = (uint32_t)(k / 4);
}

static void adj_merge(const adj_job *j)
{
    size_t v, nv = j->m->nv, off = 0;
    int t;
    adj *a = j->a;
    a->ptr[0] = 0;
    for (v = 0; v < nv; v++) {
        size_t start = off;
        for (t = 0; t < j->nthreads; t++) {
            size_t *c = j->cur + (size_t)t * nv + v, n = *c;
            *c = off;
            off += n;
        }
        a->ptr[v + 1] = off;
        if (off - start > a->maxdeg)
            a->maxdeg = off - start;
    }
}

static svam_status adj_build(svam_ctx *ctx, svam__team *team, const svam_tetmesh *m, adj *a)
{
    size_t n4 = 4 * m->nt;
    adj_job j;
    j.m = m;
    j.a = a;
    j.nthreads = svam__team_size(team);
    a->ptr = (size_t *)svam__malloc_array(ctx, m->nv + 1, sizeof(size_t));
    a->tet = (uint32_t *)svam__malloc_array(ctx, n4 ? n4 : 1, sizeof(uint32_t));
    j.cur = (size_t *)svam__calloc(ctx, (size_t)j.nthreads * (m->nv ? m->nv : 1),
                                       sizeof(size_t));
    a->maxdeg = 0;
    if (!a->ptr || !a->tet || !j.cur) {
        svam__free(ctx, a->ptr);
        svam__free(ctx, a->tet);
        svam__free(ctx, j.cur);
        return svam__nomem(ctx, "vertex-tet adjacency");
    }
    j.pass = 0;
    svam__team_run(team, adj_worker, &j);
    adj_merge(&j);
    j.pass = 1;
    svam__team_run(team, adj_worker, &j);
    svam__free(ctx, j.cur);
    return SVAM_OK;
}

/* ---- row assembly -------------------------------------------------------------------- */

typedef struct asm_job {
    const svam_tetmesh *m;
    const adj *a;
    const uint32_t *map;
    const double *u;
    double *rhs;
    svam_csr *K;
    size_t *count;  /* per row */
    uint32_t *mark; /* nthreads × nv */
    uint32_t *list; /* nthreads × (3 maxdeg + 1) */
    double *acc;    /* nthreads × (3 maxdeg + 1) */
    int pass, nthreads;
} asm_job;

static int in_system(const uint32_t *map, uint32_t w)
{
    return !map || map[w] != SVAM__NONE;
}

static uint32_t row_of(const uint32_t *map, uint32_t w)
{
    return map ? map[w] : w;
}

static void count_row(const asm_job *j, uint32_t v, uint32_t *mark)
{
    const uint32_t *T = j->m->T;
    size_t k, c = 1;
    int l;
    mark[v] = v;
    for (k = j->a->ptr[v]; k < j->a->ptr[v + 1]; k++) {
        const uint32_t *t = T + 4 * (size_t)j->a->tet[k];
        for (l = 0; l < 4; l++) {
            uint32_t w = t[l];
            if (mark[w] != v && in_system(j->map, w)) {
                mark[w] = v;
                c++;
            }
        }
    }
    j->count[row_of(j->map, v)] = c;
}

/* Neighbours of v (v included), sorted by their row number (vertices outside the system
 * last); pos[w] gives w's slot. Returns the count. */
static size_t gather_row(const asm_job *j, uint32_t v, uint32_t *pos, uint32_t *list)
{
    const uint32_t *T = j->m->T;
    size_t k, len = 0, a, b;
    int l;
    for (k = j->a->ptr[v]; k < j->a->ptr[v + 1]; k++) {
        const uint32_t *t = T + 4 * (size_t)j->a->tet[k];
        for (l = 0; l < 4; l++) {
            uint32_t w = t[l], p = pos[w];
            if (p < len && list[p] == w)
                continue;
            pos[w] = (uint32_t)len;
            list[len++] = w;
        }
    }
    if (len == 0)
        list[len++] = v; /* a vertex in no tet: just its (zero) diagonal */
    for (a = 1; a < len; a++) {
        uint32_t w = list[a], kw = row_of(j->map, w);
        for (b = a; b > 0 && row_of(j->map, list[b - 1]) > kw; b--)
            list[b] = list[b - 1];
        list[b] = w;
    }
    for (a = 0; a < len; a++)
        pos[list[a]] = (uint32_t)a;
    return len;
}

static void accumulate_row(const asm_job *j, uint32_t v, const uint32_t *pos, double *acc)
{
    const uint32_t *T = j->m->T;
    size_t k;
    for (k = j->a->ptr[v]; k < j->a->ptr[v + 1]; k++) {
        const uint32_t *t = T + 4 * (size_t)j->a->tet[k];
        double c[4][3], s, diag = 0.0;
        int l, me = 0;
        s = 1.0 / (6.0 * svam__tet_grads(j->m->V, t, c));
        for (l = 1; l < 4; l++)
            if (t[l] == v)
                me = l;
        for (l = 0; l < 4; l++) {
            double e;
            if (l == me)
                continue;
            e = (c[me][0] * c[l][0] + c[me][1] * c[l][1] + c[me][2] * c[l][2]) * s;
            acc[pos[t[l]]] += e;
            diag -= e;
        }
        acc[pos[v]] += diag;
    }
}

static void fill_row(const asm_job *j, uint32_t v, uint32_t *pos, uint32_t *list, double *acc)
{
    svam_csr *K = j->K;
    size_t len = gather_row(j, v, pos, list), a;
    uint32_t r = row_of(j->map, v);
    size_t d = K->rowptr[r];
    double rhs = 0.0;
    for (a = 0; a < len; a++)
        acc[a] = 0.0;
    accumulate_row(j, v, pos, acc);
    for (a = 0; a < len; a++) {
        uint32_t w = list[a];
        if (in_system(j->map, w)) {
            K->col[d] = row_of(j->map, w);
            K->val[d] = acc[a];
            d++;
        } else {
            rhs -= acc[a] * j->u[w];
        }
    }
    if (j->map)
        j->rhs[r] = rhs;
}

static void asm_worker(void *arg, int tid)
{
    const asm_job *j = (const asm_job *)arg;
    size_t nv = j->m->nv, nb = svam__nblocks(nv), b0, b1, v, w = 3 * j->a->maxdeg + 1;
    uint32_t *mark = j->mark + (size_t)tid * nv;
    uint32_t *list = j->list + (size_t)tid * w;
    double *acc = j->acc + (size_t)tid * w;
    svam__team_range(nb, tid, j->nthreads, &b0, &b1);
    if (j->pass == 0)
        for (v = 0; v < nv; v++)
            mark[v] = SVAM__NONE;
    for (v = b0 * SVAM__BLOCK; v < b1 * SVAM__BLOCK && v < nv; v++) {
        if (!in_system(j->map, (uint32_t)v))
            continue;
        if (j->pass == 0)
            count_row(j, (uint32_t)v, mark);
        else
            fill_row(j, (uint32_t)v, mark, list, acc);
    }
}

static svam_status asm_scratch(svam_ctx *ctx, asm_job *j, size_t nrows)
{
    size_t nt = (size_t)j->nthreads, w = 3 * j->a->maxdeg + 1;
    j->count = (size_t *)svam__malloc_array(ctx, nrows + 1, sizeof(size_t));
    j->mark = (uint32_t *)svam__malloc_array(ctx, nt * (j->m->nv ? j->m->nv : 1),
                                             sizeof(uint32_t));
    j->list = (uint32_t *)svam__malloc_array(ctx, nt * w, sizeof(uint32_t));
    j->acc = (double *)svam__malloc_array(ctx, nt * w, sizeof(double));
    if (!j->count || !j->mark || !j->list || !j->acc)
        return svam__nomem(ctx, "stiffness assembly");
    return SVAM_OK;
}

static void asm_scratch_free(svam_ctx *ctx, asm_job *j)
{
    svam__free(ctx, j->count);
    svam__free(ctx, j->mark);
    svam__free(ctx, j->list);
    svam__free(ctx, j->acc);
}

static svam_status asm_rows(svam_ctx *ctx, svam__team *team, asm_job *j, size_t nrows)
{
    size_t r, nnz = 0;
    svam_status st = asm_scratch(ctx, j, nrows);
    if (st)
        return st;
    svam__team_run(team, asm_worker, j);
    for (r = 0; r < nrows; r++)
        nnz += j->count[r];
    st = svam__csr_alloc(ctx, nrows, nnz, j->K);
    if (st)
        return st;
    for (r = 0; r < nrows; r++)
        j->K->rowptr[r + 1] = j->K->rowptr[r] + j->count[r];
    j->pass = 1;
    /* pass 1 leaves mark[] with stale vertex ids; gather_row validates slots by list[] */
    svam__team_run(team, asm_worker, j);
    return SVAM_OK;
}

svam_status svam__assemble(svam_ctx *ctx, svam__team *team, const svam_tetmesh *m,
                           const uint32_t *map, size_t nrows, const double *u, double *rhs,
                           svam_csr *K)
{
    asm_job j;
    adj a;
    svam_status st;
    memset(K, 0, sizeof *K);
    memset(&j, 0, sizeof j);
    st = check_indices(ctx, m);
    if (!st)
        st = check_orientation(ctx, team, m);
    if (st)
        return st;
    st = adj_build(ctx, team, m, &a);
    if (st)
        return st;
    j.m = m;
    j.a = &a;
    j.map = map;
    j.u = u;
    j.rhs = rhs;
    j.K = K;
    j.nthreads = svam__team_size(team);
    st = asm_rows(ctx, team, &j, nrows);
    asm_scratch_free(ctx, &j);
    svam__free(ctx, a.ptr);
    svam__free(ctx, a.tet);
    return st;
}

svam_status svam_fem_assemble_laplace(svam_ctx *ctx, const svam_tetmesh *m, svam_csr *K)
{
    svam__team *team = NULL;
    svam_status st;
    if (!ctx || !K)
        return ctx ? svam__fail(ctx, SVAM_E_INVALID_ARG, "fem: NULL argument")
                   : SVAM_E_INVALID_ARG;
    memset(K, 0, sizeof *K);
    if (!m)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "fem: NULL mesh");
    st = svam__team_create(ctx, 2, &team);
    if (st)
        return st;
    st = svam__assemble(ctx, team, m, NULL, m->nv, NULL, NULL, K);
    svam__team_destroy(ctx, team);
    return st;
}

svam_status svam_fem_gradient(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                              double *grad)
{
    size_t t;
    svam_status st;
    if (!ctx)
        return SVAM_E_INVALID_ARG;
    if (!m || !u || !grad)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "fem: NULL argument to svam_fem_gradient");
    st = svam__check_mesh(ctx, m);
    if (st) {
        memset(grad, 0, 3 * m->nt * sizeof(double));
        return st;
    }
    for (t = 0; t < m->nt; t++) {
        const uint32_t *T = m->T + 4 * t;
        double c[4][3], d = svam__tet_grads(m->V, T, c);
        double d1 = u[T[1]] - u[T[0]], d2 = u[T[2]] - u[T[0]], d3 = u[T[3]] - u[T[0]];
        int k;
        for (k = 0; k < 3; k++)
            grad[3 * t + k] = (d1 * c[1][k] + d2 * c[2][k] + d3 * c[3][k]) / d;
    }
    return SVAM_OK;
}
