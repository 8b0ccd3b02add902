/* fem/solve.c — preconditioned conjugate gradients with a choice of preconditioner and
 * fallbacks, and the Dirichlet-eliminated Laplace solve on a tet mesh.
 * Based on: Hestenes & Stiefel 1952 (CG); Saad, "Iterative Methods for Sparse Linear
 * Systems", 2nd ed., Alg. 9.1 (preconditioned CG). */
#include "fem/internal.h"
#include <math.h>

void svam_solver_options_init(svam_solver_options *opt)
{
    if (!opt)
        return;
    memset(opt, 0, sizeof *opt);
    opt->struct_size = sizeof *opt;
    opt->precond = SVAM_PRECOND_AMG;
    opt->rel_tol = 1e-8;
    opt->max_iter = 1000;
    opt->threads = 0;
    opt->use_initial_guess = 0;
}

void svam_solver_report_init(svam_solver_report *rep)
{
    if (!rep)
        return;
    memset(rep, 0, sizeof *rep);
    rep->struct_size = sizeof *rep;
}

/* The caller's options (the struct_size rule of common.h), or the defaults. */
static svam_status read_options(svam_ctx *ctx, const svam_solver_options *in,
                                svam_solver_options *o)
{
    svam_solver_options_init(o);
    if (svam__options_check(ctx, in, sizeof *in, "svam_solver_options"))
        return SVAM_E_INVALID_ARG;
    if (in)
        *o = *in;
    if (o->precond != SVAM_PRECOND_JACOBI && o->precond != SVAM_PRECOND_IC0 &&
        o->precond != SVAM_PRECOND_AMG)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "fem: unknown preconditioner %d",
                          (int)o->precond);
    if (!(o->rel_tol > 0.0 && o->rel_tol < 1.0))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "fem: rel_tol %g is not in (0, 1)",
                          o->rel_tol);
    if (o->max_iter < 1)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "fem: max_iter %d < 1", o->max_iter);
    if (o->threads < 0 || o->threads > 64)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "fem: threads %d is not in 0..64",
                          o->threads);
    if (o->threads == 0)
        o->threads = 2;
    return SVAM_OK;
}

static void write_report(const svam_solver_report *r, svam_solver_report *out)
{
    size_t n;
    if (!out)
        return;
    n = out->struct_size && out->struct_size < sizeof *r ? out->struct_size : sizeof *r;
    memcpy(out, r, n);
    out->struct_size = n;
}

/* ---- preconditioner ------------------------------------------------------------------- */

typedef struct prec {
    svam_precond kind;
    double *dinv;
    svam__ic0 ic;
    svam__amg *amg;
} prec;

static void prec_free(svam_ctx *ctx, prec *p)
{
    svam__free(ctx, p->dinv);
    svam__ic0_free(ctx, &p->ic);
    svam__amg_free(ctx, p->amg);
    memset(p, 0, sizeof *p);
}

/* A failed IC(0)/AMG setup (other than memory) degrades to Jacobi, logged as a warning. */
static svam_status prec_fallback(svam_ctx *ctx, prec *p, svam_status st, const char *what)
{
    if (st == SVAM_E_NOMEM || st == SVAM_E_CANCELLED)
        return st;
    svam__log(ctx, 1, "fem: %s preconditioner unavailable (%s); using Jacobi", what,
              ctx->message);
    ctx->message[0] = '\0';
    p->kind = SVAM_PRECOND_JACOBI;
    return SVAM_OK;
}

static svam_status prec_setup(svam_ctx *ctx, svam__team *team, const svam_csr *A,
                              svam_precond want, prec *p, svam_solver_report *rep)
{
    svam_status st = SVAM_OK;
    memset(p, 0, sizeof *p);
    p->kind = want;
    if (want == SVAM_PRECOND_IC0) {
        st = svam__ic0_setup(ctx, A, &p->ic);
        if (st == SVAM_OK)
            rep->ic0_shifted = p->ic.shift > 0.0;
        else
            st = prec_fallback(ctx, p, st, "IC(0)");
    } else if (want == SVAM_PRECOND_AMG) {
        st = svam__amg_setup(ctx, team, A, &p->amg);
        if (st == SVAM_OK) {
            rep->amg_levels = svam__amg_levels(p->amg);
            rep->amg_operator_complexity = svam__amg_complexity(p->amg);
        } else {
            st = prec_fallback(ctx, p, st, "AMG");
        }
    }
    /* Jacobi, asked for or fallen back to; also the check of an invalid diagonal. */
    if (!st && p->kind == SVAM_PRECOND_JACOBI)
        st = svam__inv_diag(ctx, A, &p->dinv);
    if (st)
        prec_free(ctx, p);
    rep->precond_used = p->kind;
    return st;
}

/* z = M r; returns r·z. */
static double prec_apply(prec *p, svam__kern *k, size_t n, const double *r, double *z)
{
    if (p->kind == SVAM_PRECOND_AMG)
        return svam__amg_apply(p->amg, k, r, z);
    if (p->kind == SVAM_PRECOND_JACOBI)
        return svam__jacobi_dot(k, n, p->dinv, r, z);
    svam__ic0_apply(&p->ic, r, z);
    return svam__dot(k, n, r, z);
}

/* ---- PCG --------------------------------------------------------------------------- */

typedef struct pcg_work {
    double *r, *z, *p, *q;
} pcg_work;

/* Progress of the "fem" stage: 0.1 after assembly, 0.2 after the preconditioner setup,
 * then 0.2 + 0.8·log(residual)/log(tolerance) during the iterations. */
#define FEM_PROGRESS_ASSEMBLED 0.1
#define FEM_PROGRESS_SETUP 0.2

static svam_status pcg_progress(svam_ctx *ctx, double res, double tol)
{
    double f = res > 0.0 ? log(res) / log(tol) : 1.0;
    if (!(f > 0.0))
        f = 0.0;
    if (f > 1.0)
        f = 1.0;
    return svam__progress(ctx, "fem", FEM_PROGRESS_SETUP + (1.0 - FEM_PROGRESS_SETUP) * f);
}

static svam_status pcg_loop(svam_ctx *ctx, svam__kern *k, const svam_csr *A, const double *b,
                            double *x, prec *pc, const svam_solver_options *o,
                            pcg_work *w, svam_solver_report *rep)
{
    size_t n = A->n;
    double bnorm = sqrt(svam__dot(k, n, b, b)), rr, rz;
    int it;
    svam__residual(k, A, b, x, w->r);
    rr = svam__dot(k, n, w->r, w->r);
    rep->rel_residual = bnorm > 0.0 ? sqrt(rr) / bnorm : 0.0;
    if (bnorm == 0.0) {
        memset(x, 0, n * sizeof(double));
        return SVAM_OK;
    }
    if (sqrt(rr) <= o->rel_tol * bnorm)
        return SVAM_OK;
    rz = prec_apply(pc, k, n, w->r, w->z);
    memcpy(w->p, w->z, n * sizeof(double));
    for (it = 1; it <= o->max_iter; it++) {
        double pq = svam__spmv_dot(k, A, w->p, w->q, w->p), alpha, rz1;
        svam_status st;
        if (!(pq > 0.0) || !(rz > 0.0) || !isfinite(pq))
            return svam__fail(ctx, SVAM_E_NOT_CONVERGED,
                              "fem: PCG breakdown at iteration %d (p·Ap = %g, r·z = %g): "
                              "the matrix or the preconditioner is not positive definite",
                              it, pq, rz);
        alpha = rz / pq;
        rr = svam__cg_update(k, n, alpha, w->p, x, w->q, w->r);
        rep->iterations = it;
        rep->rel_residual = sqrt(rr) / bnorm;
        if (sqrt(rr) <= o->rel_tol * bnorm)
            return SVAM_OK;
        if (it % 4 == 0 && (st = pcg_progress(ctx, rep->rel_residual, o->rel_tol)) != SVAM_OK)
            return st;
        rz1 = prec_apply(pc, k, n, w->r, w->z);
        svam__cg_direction(k, n, rz1 / rz, w->z, w->p);
        rz = rz1;
    }
    return svam__fail(ctx, SVAM_E_NOT_CONVERGED,
                      "fem: PCG did not converge in %d iterations (relative residual %.3g, "
                      "tolerance %.3g)", o->max_iter, rep->rel_residual, o->rel_tol);
}

static svam_status pcg_alloc(svam_ctx *ctx, size_t n, pcg_work *w, svam__kern *k)
{
    size_t m = n ? n : 1;
    w->r = (double *)svam__malloc_array(ctx, m, sizeof(double));
    w->z = (double *)svam__malloc_array(ctx, m, sizeof(double));
    w->p = (double *)svam__malloc_array(ctx, m, sizeof(double));
    w->q = (double *)svam__malloc_array(ctx, m, sizeof(double));
    k->partial = (double *)svam__malloc_array(ctx, 2 * svam__nblocks(m), sizeof(double));
    if (!w->r || !w->z || !w->p || !w->q || !k->partial)
        return svam__nomem(ctx, "PCG vectors");
    return SVAM_OK;
}

static void pcg_free(svam_ctx *ctx, pcg_work *w, svam__kern *k)
{
    svam__free(ctx, w->r);
    svam__free(ctx, w->z);
    svam__free(ctx, w->p);
    svam__free(ctx, w->q);
    svam__free(ctx, k->partial);
}

/* After an AMG setup that keeps its own copy of a zero-heavy level 0 (AMG decides: it
 * counts the zeros anyway), the iterations' products need not read the zeros either. */
static svam_status compact_after_setup(svam_ctx *ctx, svam__team *team, const prec *pc,
                                       svam_csr *own)
{
    if (!own || pc->kind != SVAM_PRECOND_AMG || svam__amg_reads_matrix(pc->amg))
        return SVAM_OK;
    return svam__csr_drop_zeros(ctx, team, own);
}

/* Setup + iterations with an existing team; fills the timing fields of rep. own: NULL, or
 * A itself when A belongs to the solve (it may then be compacted after the setup). */
static svam_status pcg_solve(svam_ctx *ctx, svam__team *team, const svam_csr *A,
                             svam_csr *own, const double *b, double *x,
                             const svam_solver_options *o, svam_solver_report *rep)
{
    prec pc;
    pcg_work w;
    svam__kern k;
    double t0 = svam__now(), t1;
    svam_status st;
    memset(&w, 0, sizeof w);
    k.team = team;
    k.partial = NULL;
    rep->unknowns = A->n;
    rep->nnz = A->nnz;
    st = prec_setup(ctx, team, A, o->precond, &pc, rep);
    if (st)
        return st;
    st = compact_after_setup(ctx, team, &pc, own);
    t1 = svam__now();
    rep->setup_seconds = t1 - t0;
    if (!st)
        st = svam__progress(ctx, "fem", FEM_PROGRESS_SETUP);
    if (!st)
        st = pcg_alloc(ctx, A->n, &w, &k);
    if (!st)
        st = pcg_loop(ctx, &k, A, b, x, &pc, o, &w, rep);
    rep->solve_seconds = svam__now() - t1;
    pcg_free(ctx, &w, &k);
    prec_free(ctx, &pc);
    return st;
}

static int all_finite(const double *v, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

svam_status svam_fem_pcg(svam_ctx *ctx, const svam_csr *A, const double *b, double *x,
                         const svam_solver_options *opt, svam_solver_report *rep)
{
    svam_solver_options o;
    svam_solver_report r;
    svam__team *team = NULL;
    svam_status st;
    if (!ctx)
        return SVAM_E_INVALID_ARG;
    svam_solver_report_init(&r);
    if (!A || !b || !x || (A->n && (!A->rowptr || !A->col || !A->val)))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "fem: NULL argument to svam_fem_pcg");
    if ((st = read_options(ctx, opt, &o)) != SVAM_OK)
        return st;
    if (A->n >= SVAM__NONE)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "fem: matrix too large");
    if (!all_finite(b, A->n) || !all_finite(x, A->n))
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "fem: right-hand side or initial guess is not finite");
    st = svam__team_create(ctx, o.threads, &team);
    if (!st)
        st = pcg_solve(ctx, team, A, NULL, b, x, &o, &r);
    svam__team_destroy(ctx, team);
    write_report(&r, rep);
    return st;
}

/* ---- Laplace with Dirichlet elimination ---------------------------------------------- */

/* map[v] = free unknown index of v (Morton order), or NONE for Dirichlet vertices and
 * vertices in no tet. Out-of-range tet indices are skipped here; assembly reports them. */
static svam_status free_map(svam_ctx *ctx, const svam_tetmesh *m, const uint8_t *fixed,
                            uint32_t **map_out, size_t *nfree)
{
    size_t v, k;
    svam_status st;
    uint32_t *map = (uint32_t *)svam__malloc_array(ctx, m->nv ? m->nv : 1, sizeof(uint32_t));
    *map_out = NULL;
    if (!map)
        return svam__nomem(ctx, "fem unknown numbering");
    for (v = 0; v < m->nv; v++)
        map[v] = SVAM__NONE;
    for (k = 0; k < 4 * m->nt; k++)
        if (m->T[k] < m->nv)
            map[m->T[k]] = 0; /* used */
    for (v = 0; v < m->nv; v++)
        if (map[v] != 0 || fixed[v])
            map[v] = SVAM__NONE;
    st = svam__morton_number(ctx, m, map, nfree);
    if (st) {
        svam__free(ctx, map);
        return st;
    }
    *map_out = map;
    return SVAM_OK;
}

typedef struct lap {
    uint32_t *map;
    double *rhs, *x;
    svam_csr K;
    svam__team *team;
    size_t nfree;
} lap;

static void lap_free(svam_ctx *ctx, lap *L)
{
    svam__free(ctx, L->map);
    svam__free(ctx, L->rhs);
    svam__free(ctx, L->x);
    svam_csr_free(ctx, &L->K);
    svam__team_destroy(ctx, L->team);
}

static svam_status lap_prepare(svam_ctx *ctx, const svam_tetmesh *m, const uint8_t *fixed,
                               const double *u, const svam_solver_options *o, lap *L)
{
    size_t v, n;
    svam_status st = free_map(ctx, m, fixed, &L->map, &L->nfree);
    if (st)
        return st;
    n = L->nfree ? L->nfree : 1;
    L->rhs = (double *)svam__calloc(ctx, n, sizeof(double));
    L->x = (double *)svam__calloc(ctx, n, sizeof(double));
    if (!L->rhs || !L->x)
        return svam__nomem(ctx, "fem right-hand side");
    for (v = 0; v < m->nv; v++) {
        if (L->map[v] != SVAM__NONE && o->use_initial_guess)
            L->x[L->map[v]] = u[v];
        if (!isfinite(u[v]) && (fixed[v] || o->use_initial_guess))
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "fem: u[%lu] = %g is not finite",
                              (unsigned long)v, u[v]);
    }
    return svam__team_create(ctx, o->threads, &L->team);
}

svam_status svam_fem_solve_laplace(svam_ctx *ctx, const svam_tetmesh *m,
                                   const uint8_t *is_dirichlet, double *u,
                                   const svam_solver_options *opt, svam_solver_report *rep)
{
    svam_solver_options o;
    svam_solver_report r;
    lap L;
    svam_status st;
    double t0;
    size_t v;
    if (!ctx)
        return SVAM_E_INVALID_ARG;
    svam_solver_report_init(&r);
    memset(&L, 0, sizeof L);
    if (!m || !is_dirichlet || !u || !m->T || (m->nv && !m->V))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "fem: NULL argument to svam_fem_solve_laplace");
    if ((st = read_options(ctx, opt, &o)) != SVAM_OK)
        return st;
    if ((st = svam__progress(ctx, "fem", 0.0)) != SVAM_OK)
        return st;
    t0 = svam__now();
    st = lap_prepare(ctx, m, is_dirichlet, u, &o, &L);
    if (!st)
        st = svam__assemble(ctx, L.team, m, L.map, L.nfree, u, L.rhs, &L.K);
    r.assemble_seconds = svam__now() - t0;
    if (!st)
        st = svam__progress(ctx, "fem", FEM_PROGRESS_ASSEMBLED);
    if (!st)
        st = pcg_solve(ctx, L.team, &L.K, &L.K, L.rhs, L.x, &o, &r);
    if (!st) {
        for (v = 0; v < m->nv; v++) {
            if (L.map[v] != SVAM__NONE)
                u[v] = L.x[L.map[v]];
            else if (!is_dirichlet[v])
                u[v] = 0.0;
        }
    }
    lap_free(ctx, &L);
    write_report(&r, rep);
    return st;
}
