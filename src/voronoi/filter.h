/* voronoi/filter.h — inlined floating-point filters for the Delaunay hot loop.
 * Based on: Shewchuk 1997, "Adaptive precision floating-point arithmetic and fast robust
 * geometric predicates" (stage-A error bounds of orient3d and insphere, for exactly the
 * evaluation order used here). They answer +1/-1 only when the sign is certain and 0
 * otherwise; the caller then asks the exact predicates of svam/predicates.h. The
 * predicates module is the reference; these exist because calls across translation
 * units cost as much as the filter itself in the insertion loop. */
#ifndef SVAM_VORONOI_FILTER_H
#define SVAM_VORONOI_FILTER_H

#include <float.h>
#include <math.h>

#define VOR_EPS (DBL_EPSILON * 0.5)
#define VOR_O3D_A ((7.0 + 56.0 * VOR_EPS) * VOR_EPS)
#define VOR_ISP_A ((16.0 + 224.0 * VOR_EPS) * VOR_EPS)

/* Certain sign of svam_orient3d(a, b, c, d) = det[b−a; c−a; d−a], or 0. */
static inline int vor_orient3d_filter(const double *a, const double *b, const double *c,
                                      const double *d)
{
    /* Shewchuk's det[a−d; b−d; c−d] is the negative of ours */
    double adx = a[0] - d[0], bdx = b[0] - d[0], cdx = c[0] - d[0];
    double ady = a[1] - d[1], bdy = b[1] - d[1], cdy = c[1] - d[1];
    double adz = a[2] - d[2], bdz = b[2] - d[2], cdz = c[2] - d[2];
    double bc = bdx * cdy, cb = cdx * bdy, ca = cdx * ady, ac = adx * cdy;
    double ab = adx * bdy, ba = bdx * ady;
    double det = adz * (bc - cb) + bdz * (ca - ac) + cdz * (ab - ba);
    double perm = (fabs(bc) + fabs(cb)) * fabs(adz) + (fabs(ca) + fabs(ac)) * fabs(bdz) +
                  (fabs(ab) + fabs(ba)) * fabs(cdz);
    double bound = VOR_O3D_A * perm;
    return det > bound ? -1 : -det > bound ? 1 : 0;
}

/* Certain sign of svam_insphere(a, b, c, d, e) (> 0: e inside the sphere of the
 * positive tet abcd), or 0. */
static inline int vor_insphere_filter(const double *a, const double *b, const double *c,
                                      const double *d, const double *e)
{
    double aex = a[0] - e[0], bex = b[0] - e[0], cex = c[0] - e[0], dex = d[0] - e[0];
    double aey = a[1] - e[1], bey = b[1] - e[1], cey = c[1] - e[1], dey = d[1] - e[1];
    double aez = a[2] - e[2], bez = b[2] - e[2], cez = c[2] - e[2], dez = d[2] - e[2];
    double aexbey = aex * bey, bexaey = bex * aey, ab = aexbey - bexaey;
    double bexcey = bex * cey, cexbey = cex * bey, bc = bexcey - cexbey;
    double cexdey = cex * dey, dexcey = dex * cey, cd = cexdey - dexcey;
    double dexaey = dex * aey, aexdey = aex * dey, da = dexaey - aexdey;
    double aexcey = aex * cey, cexaey = cex * aey, ac = aexcey - cexaey;
    double bexdey = bex * dey, dexbey = dex * bey, bd = bexdey - dexbey;
    double abc = aez * bc - bez * ac + cez * ab;
    double bcd = bez * cd - cez * bd + dez * bc;
    double cda = cez * da + dez * ac + aez * cd;
    double dab = dez * ab + aez * bd + bez * da;
    double al = aex * aex + aey * aey + aez * aez, bl = bex * bex + bey * bey + bez * bez;
    double cl = cex * cex + cey * cey + cez * cez, dl = dex * dex + dey * dey + dez * dez;
    double det = (dl * abc - cl * dab) + (bl * cda - al * bcd);
    double pab = fabs(aexbey) + fabs(bexaey), pbc = fabs(bexcey) + fabs(cexbey);
    double pcd = fabs(cexdey) + fabs(dexcey), pda = fabs(dexaey) + fabs(aexdey);
    double pac = fabs(aexcey) + fabs(cexaey), pbd = fabs(bexdey) + fabs(dexbey);
    double az = fabs(aez), bz = fabs(bez), cz = fabs(cez), dz = fabs(dez);
    double perm = (pcd * bz + pbd * cz + pbc * dz) * al + (pda * cz + pac * dz + pcd * az) * bl +
                  (pab * dz + pbd * az + pda * bz) * cl + (pbc * az + pac * bz + pab * cz) * dl;
    double bound = VOR_ISP_A * perm;
    /* Shewchuk's insphere is positive for e inside a NEGATIVELY oriented (his positive)
     * tet; ours is its negative */
    return det > bound ? -1 : -det > bound ? 1 : 0;
}

/* ---- double-double stage: exact differences, every later operation with an absolute
 * error below a few u² times the magnitude of its operands (u = 2^-53), so the total
 * error of the insphere determinant stays below VOR_DD_BOUND × its permanent (the same
 * expression over absolute values; about 80 u² by a forward analysis, bounded here by
 * 2^-96 = 1024 u²). Decides almost every nearly-degenerate case that stage A cannot
 * (surface samples); true zeros still go to the exact predicate. */

typedef struct vor_dd {
    double h, l;
} vor_dd;

#define VOR_DD_BOUND 1.2621774483536189e-29 /* 2^-96 */

static inline vor_dd vor_two_sum(double a, double b)
{
    vor_dd r;
    double bv;
    r.h = a + b;
    bv = r.h - a;
    r.l = (a - (r.h - bv)) + (b - bv);
    return r;
}

static inline vor_dd vor_two_diff(double a, double b)
{
    vor_dd r;
    double bv;
    r.h = a - b;
    bv = a - r.h;
    r.l = (a - (r.h + bv)) + (bv - b);
    return r;
}

static inline vor_dd vor_two_prod(double a, double b)
{
    const double split = 134217729.0; /* 2^27 + 1 (Veltkamp) */
    vor_dd r;
    double t = split * a, ah = t - (t - a), al = a - ah;
    double u = split * b, bh = u - (u - b), bl = b - bh;
    r.h = a * b;
    r.l = al * bl - (((r.h - ah * bh) - al * bh) - ah * bl);
    return r;
}

static inline vor_dd vor_dd_add(vor_dd a, vor_dd b)
{
    vor_dd s = vor_two_sum(a.h, b.h);
    return vor_two_sum(s.h, s.l + (a.l + b.l));
}

static inline vor_dd vor_dd_neg(vor_dd a)
{
    a.h = -a.h;
    a.l = -a.l;
    return a;
}

static inline vor_dd vor_dd_mul(vor_dd a, vor_dd b)
{
    vor_dd p = vor_two_prod(a.h, b.h);
    return vor_two_sum(p.h, p.l + (a.h * b.l + a.l * b.h));
}

/* a*d - b*c */
static inline vor_dd vor_dd_cross(vor_dd a, vor_dd b, vor_dd c, vor_dd d)
{
    return vor_dd_add(vor_dd_mul(a, d), vor_dd_neg(vor_dd_mul(b, c)));
}

/* Certain sign of svam_insphere(a, b, c, d, e), or 0 (same sign convention). */
static inline int vor_insphere_dd(const double *a, const double *b, const double *c,
                                  const double *d, const double *e)
{
    const double *p[4];
    vor_dd x[4], y[4], z[4], l[4], ab, bc, cd, da, ac, bd, abc, bcd, cda, dab, det;
    double X[4], Y[4], Z[4], L[4], pab, pbc, pcd, pda, pac, pbd, perm;
    int i;
    p[0] = a, p[1] = b, p[2] = c, p[3] = d;
    for (i = 0; i < 4; i++) {
        x[i] = vor_two_diff(p[i][0], e[0]);
        y[i] = vor_two_diff(p[i][1], e[1]);
        z[i] = vor_two_diff(p[i][2], e[2]);
        l[i] = vor_dd_add(vor_dd_add(vor_dd_mul(x[i], x[i]), vor_dd_mul(y[i], y[i])),
                          vor_dd_mul(z[i], z[i]));
        X[i] = fabs(x[i].h) + fabs(x[i].l);
        Y[i] = fabs(y[i].h) + fabs(y[i].l);
        Z[i] = fabs(z[i].h) + fabs(z[i].l);
        L[i] = X[i] * X[i] + Y[i] * Y[i] + Z[i] * Z[i];
    }
    ab = vor_dd_cross(x[0], x[1], y[0], y[1]);
    bc = vor_dd_cross(x[1], x[2], y[1], y[2]);
    cd = vor_dd_cross(x[2], x[3], y[2], y[3]);
    da = vor_dd_cross(x[3], x[0], y[3], y[0]);
    ac = vor_dd_cross(x[0], x[2], y[0], y[2]);
    bd = vor_dd_cross(x[1], x[3], y[1], y[3]);
    abc = vor_dd_add(vor_dd_add(vor_dd_mul(z[0], bc), vor_dd_neg(vor_dd_mul(z[1], ac))),
                     vor_dd_mul(z[2], ab));
    bcd = vor_dd_add(vor_dd_add(vor_dd_mul(z[1], cd), vor_dd_neg(vor_dd_mul(z[2], bd))),
                     vor_dd_mul(z[3], bc));
    cda = vor_dd_add(vor_dd_add(vor_dd_mul(z[2], da), vor_dd_mul(z[3], ac)),
                     vor_dd_mul(z[0], cd));
    dab = vor_dd_add(vor_dd_add(vor_dd_mul(z[3], ab), vor_dd_mul(z[0], bd)),
                     vor_dd_mul(z[1], da));
    det = vor_dd_add(vor_dd_add(vor_dd_mul(l[3], abc), vor_dd_neg(vor_dd_mul(l[2], dab))),
                     vor_dd_add(vor_dd_mul(l[1], cda), vor_dd_neg(vor_dd_mul(l[0], bcd))));
    pab = X[0] * Y[1] + X[1] * Y[0];
    pbc = X[1] * Y[2] + X[2] * Y[1];
    pcd = X[2] * Y[3] + X[3] * Y[2];
    pda = X[3] * Y[0] + X[0] * Y[3];
    pac = X[0] * Y[2] + X[2] * Y[0];
    pbd = X[1] * Y[3] + X[3] * Y[1];
    perm = (pcd * Z[1] + pbd * Z[2] + pbc * Z[3]) * L[0] +
           (pda * Z[2] + pac * Z[3] + pcd * Z[0]) * L[1] +
           (pab * Z[3] + pbd * Z[0] + pda * Z[1]) * L[2] +
           (pbc * Z[0] + pac * Z[1] + pab * Z[2]) * L[3];
    perm *= VOR_DD_BOUND * (1.0 + 1e-6); /* the permanent itself is rounded */
    {
        double v = det.h + det.l;
        /* Shewchuk's sign: positive for e inside a negatively oriented tet; ours flips */
        return v > perm ? -1 : -v > perm ? 1 : 0;
    }
}

#endif
