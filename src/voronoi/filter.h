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

#endif
