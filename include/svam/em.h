/* svam/em.h — a 2D full-wave frequency-domain solver (FDFD) for the polarisation in which
 * layers stretch space, the paper's directional coupler (Fig. 2) on it, and the exact
 * supermodes of layered slab couplers that check it.
 *
 * Polarisation and conventions
 *   The magnetic field is out of the plane, H = H_z(x, y) z, the electric field in the
 *   plane, so the field sees the in-plane relative permittivity tensor
 *       ε = [εxx εxy; εxy εyy]   (symmetric, positive definite, per cell).
 *   Time dependence exp(+iωt) (engineering convention): a wave travelling towards +y is
 *   exp(−iβy); outgoing cylindrical waves are the Hankel function H0^(2). Lengths are in
 *   any one unit (the coupler uses free-space wavelengths λ0); k0 = 2π / wavelength.
 *   With T = ε / det ε (so Txx = 1/εyy, Tyy = 1/εxx for a diagonal tensor) the field obeys
 *       −∇·(T ∇H) − k0² H = f,
 *   H and the tangential E (∝ the normal component of T∇H) are continuous across
 *   material interfaces. E = (1/(iωε0)) ε⁻¹ (∂H/∂y, −∂H/∂x); the Poynting flux along +y
 *   is S_y = −½ Re(E_x H*).
 *   A perfect electric conductor (PEC) cell carries no field: its faces are walls with
 *   ∂H/∂n = 0 (tangential E = 0).
 *
 * Discretisation: cell-centred finite volumes on a tensor grid (non-uniform edges along x
 *   and y), H at cell centres, permittivity per cell: the flux across a face uses the
 *   series (harmonic) combination of the two half cells, exact for interfaces on cell
 *   faces; εxy couples diagonal neighbours through the cell corners (a symmetric 9-point
 *   stencil). Absorbing layers are stretched coordinates (complex cell widths,
 *   s = 1 − iσ, σ cubic in the depth) on the outer cells of the grid; the grid's outer
 *   faces are walls. The matrix is complex symmetric (reciprocal: the field at cell q of
 *   a source at p equals the field at p of the same source at q).
 * Solver: block LU along y (rows of nx cells): the Schur complement of the rows below
 *   each row, inverted densely (nx³). Along a uniform guide that complement converges to
 *   the map of a semi-infinite guide, so a row identical to the one below whose complement
 *   changed by less than 3e-4 (relative) reuses it; the factorisation then preconditions
 *   restarted GMRES on the exact matrix (relative residual 1e-9). If that does not
 *   converge, every row is factorised exactly and the solve repeated. Memory: one nx×nx
 *   complex matrix per distinct complement (every row of a general grid) plus 14 vectors
 *   of the grid; work nx³ per complement: keep nx the smaller dimension.
 */
#ifndef SVAM_EM_H
#define SVAM_EM_H

#include "svam/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- The 2D solver ------------------------------------------------------------------ */

/* A tensor grid of permittivity cells. Cell (i, j) spans [x_edges[i], x_edges[i+1]] ×
 * [y_edges[j], y_edges[j+1]]; index c = j·nx + i (x fastest). All arrays are borrowed.
 *   x_edges: #(nx+1) doubles, strictly increasing; y_edges: #(ny+1) doubles, likewise.
 *   eps: #(nx·ny)×3 doubles (εxx, εyy, εxy) per cell; symmetric positive definite.
 *   pec: #(nx·ny) bytes, nonzero = PEC cell; NULL = none.
 *   pml_cells: absorbing cells inside the grid at x-min, x-max, y-min, y-max (0 = wall). */
typedef struct svam_em_grid {
    size_t nx, ny;
    const double *x_edges;
    const double *y_edges;
    const double *eps;
    const uint8_t *pec;
    size_t pml_cells[4];
    double wavelength;
} svam_em_grid;

/* What a solve did. */
typedef struct svam_em_stats {
    size_t complements;     /* distinct Schur complements inverted (each nx³) */
    size_t iterations;      /* GMRES iterations after the first block solve */
    double residual;        /* final ‖b − A h‖₂ / ‖b‖₂ */
} svam_em_stats;

/* Solve −∇·(T∇H) − k0² H = f on the grid.
 *   source: #(nx·ny)×2 doubles (re, im): f integrated over each cell (a unit point source
 *           at cell c is source[2c] = 1; in a homogeneous isotropic medium ε it gives
 *           H(r) = ε · (−i/4) H0^(2)(k0 √ε r) away from the source).
 *   field:  #(nx·ny)×2 doubles (re, im), written by the call; caller-allocated.
 *   stats:  may be NULL.
 * SVAM_OK; SVAM_E_INVALID_ARG (sizes, edges not increasing, ε not positive definite or
 * not finite, PML wider than the grid); SVAM_E_NOMEM; SVAM_E_LIMIT (more than 2^31 cells
 * or nx > 4096); SVAM_E_NOT_CONVERGED (GMRES did not reach 1e-9 even on the exact
 * factorisation: a singular or near-resonant system). Progress stage "em" (cancel:
 * SVAM_E_CANCELLED). */
svam_status svam_em_solve(svam_ctx *ctx, const svam_em_grid *grid, const double *source,
                          double *field, svam_em_stats *stats);

/* Complex Hankel function of the second kind, order 0: H0^(2)(x) = J0(x) − i Y0(x), x > 0
 * (long-double power series below 20, asymptotic expansion above; about 1e-12).
 * out: 2 doubles (re, im). */
void svam_em_hankel2_0(double x, double out[2]);

/* ---- Exact supermodes of symmetric layered slab couplers ---------------------------- */

/* One slab: thickness (any unit, as the wavelength) and its diagonal permittivity. */
typedef struct svam_em_slab {
    double thickness;
    double eps_x, eps_y;
} svam_em_slab;

/* A structure symmetric about x = 0, invariant along y, described from x = 0 outwards:
 * inner[0..n_inner-1], then either a homogeneous half-space (n_period == 0: outer_eps_x,
 * outer_eps_y) or the unit cell period[0..n_period-1] repeated to infinity. Borrowed. */
typedef struct svam_em_stack {
    const svam_em_slab *inner;
    size_t n_inner;
    const svam_em_slab *period;
    size_t n_period;
    double outer_eps_x, outer_eps_y;
} svam_em_stack;

/* Effective indices n = β / k0 of the fundamental even (H_z symmetric) and odd
 * supermodes, from the exact dispersion relations: in each slab
 * H'' = (εy/εx)(β² − k0² εx) H, H and H'/εy continuous, field decaying outwards (the
 * decaying Bloch wave of a periodic outside). Transfer matrices in long double, roots
 * bracketed on a fine scan and bisected to full precision. SVAM_OK; SVAM_E_INVALID_ARG;
 * SVAM_E_NOT_CONVERGED (no guided even or odd mode). */
svam_status svam_em_stack_supermodes(svam_ctx *ctx, const svam_em_stack *stack,
                                     double wavelength, double *n_even, double *n_odd);

/* ---- The directional coupler of the paper's Fig. 2 ----------------------------------- */

typedef enum svam_em_cladding {
    SVAM_EM_UNIFORM = 0,   /* one (possibly uniaxial) medium eps_x, eps_y everywhere */
    SVAM_EM_LAYERS = 1     /* stripes of eps1 (fill·period thick) and eps2, parallel to the
                              guides, laid outwards from each core face on both sides with
                              eps1 touching the core; in the gap they meet at the centre */
} svam_em_cladding;

/* Two identical slab guides along y, cores at |x| ∈ [gap/2, gap/2 + core_width].
 * Lengths in free-space wavelengths. */
typedef struct svam_em_coupler {
    double core_eps, core_width, gap;
    svam_em_cladding cladding;
    double eps_x, eps_y;               /* SVAM_EM_UNIFORM */
    double eps1, eps2, fill, period;   /* SVAM_EM_LAYERS */
} svam_em_coupler;

/* The default coupler (core ε 10, width 0.15, gap 0.3) with a uniform cladding ε. */
void svam_em_coupler_init(svam_em_coupler *c, double eps);

/* Exact coupling length λ0 / (2 (n_even − n_odd)) of the coupler (svam_em_stack_supermodes
 * on its half structure); n_even, n_odd may be NULL. INFINITY when n_even == n_odd. */
svam_status svam_em_coupler_exact(svam_ctx *ctx, const svam_em_coupler *c,
                                  double *coupling_length, double *n_even, double *n_odd);

typedef struct svam_em_coupler_options {
    size_t struct_size;   /* = sizeof(svam_em_coupler_options); set by _init */
    double dx;            /* largest cell width across the guides (λ0); default 0.0075 */
    double dy;            /* cell height along the guides (λ0); default 0.0125 */
    double margin;        /* cladding beyond each core before the absorber (λ0); 0.3,
                             more where the odd supermode's tail is longer than 1/3 */
    double max_length;    /* longest guide simulated (λ0); beyond: "no transfer"; 200 */
    int want_field;       /* nonzero: return |H| of the whole grid */
} svam_em_coupler_options;

void svam_em_coupler_options_init(svam_em_coupler_options *o);

/* The simulation of one coupler. The field arrays (want_field only) are allocated with
 * ctx's allocator and owned by the caller: release with svam_em_coupler_result_free.
 *   coupling_length: distance from the source to the first maximum of the power in the
 *       second guide (λ0), interpolated between rows; INFINITY when none (no transfer
 *       within max_length).
 *   max_transfer: the second guide's share of the guided power at that maximum (0..1).
 *   n_even, n_odd: the supermode indices of the discretised cross-section (what set the
 *       simulated length; for diagnosis).
 *   x_edges: #(nx+1), y_edges: #(ny+1), field_abs: #(nx·ny) doubles |H| (x fastest),
 *       in units of the launched amplitude; NULL unless want_field. */
typedef struct svam_em_coupler_result {
    double coupling_length;
    double max_transfer;
    double n_even, n_odd;
    size_t nx, ny;
    double *x_edges, *y_edges, *field_abs;
    svam_em_stats stats;
} svam_em_coupler_result;

/* Launch the first guide's field (its even and odd supermodes of the discretised
 * cross-section with equal power and opposite sign in the second guide, as one-way
 * total-field / scattered-field sources), solve the whole coupler with svam_em_solve
 * (absorbers all round), and follow the Poynting flux through each half (x < 0, x > 0)
 * row by row. The guide is made 1.25 times the discrete coupling length long (at most
 * max_length). SVAM_OK; SVAM_E_INVALID_ARG (a non-positive or non-finite size or
 * permittivity, fill outside (0,1)); SVAM_E_NOMEM; SVAM_E_LIMIT (grid too large);
 * SVAM_E_NOT_CONVERGED (no guided supermode). */
svam_status svam_em_coupler_run(svam_ctx *ctx, const svam_em_coupler *c,
                                const svam_em_coupler_options *opt,
                                svam_em_coupler_result *out);

void svam_em_coupler_result_free(svam_ctx *ctx, svam_em_coupler_result *r);

#ifdef __cplusplus
}
#endif
#endif
