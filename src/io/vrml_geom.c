/* io/vrml_geom.c — the geometry of the VRML reader: Transform matrices and the convexity
 * test that decides whether a polygon may be fan-split.
 * Based on: ISO/IEC 14772-1:1997 (VRML97) 6.52 Transform (T·C·R·SR·S·(-SR)·(-C)); Rodrigues'
 * rotation formula; M. Newell's polygon normal (Sutherland, Sproull, Schumacker 1974). */
#include "internal.h"
#include <math.h>

/* Row-major 3×4 affine maps. */
void svam__vrml_affine_identity(double m[12])
{
    memset(m, 0, 12 * sizeof *m);
    m[0] = m[5] = m[10] = 1;
}

void svam__vrml_affine_mul(const double a[12], const double b[12], double out[12])
{
    double r[12];
    int i, j;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 4; j++)
            r[4 * i + j] = a[4 * i] * b[j] + a[4 * i + 1] * b[4 + j] + a[4 * i + 2] * b[8 + j] +
                           (j == 3 ? a[4 * i + 3] : 0);
    }
    memcpy(out, r, sizeof r);
}

/* Rotation by angle about axis (normalised here; a zero axis is refused by the caller). */
void svam__vrml_affine_rotation(const double r[4], double m[12])
{
    double n = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    double x = r[0] / n, y = r[1] / n, z = r[2] / n, c = cos(r[3]), s = sin(r[3]), t = 1 - c;
    svam__vrml_affine_identity(m);
    m[0] = t * x * x + c, m[1] = t * x * y - s * z, m[2] = t * x * z + s * y;
    m[4] = t * x * y + s * z, m[5] = t * y * y + c, m[6] = t * y * z - s * x;
    m[8] = t * x * z - s * y, m[9] = t * y * z + s * x, m[10] = t * z * z + c;
}

void svam__vrml_affine_translation(double x, double y, double z, double m[12])
{
    svam__vrml_affine_identity(m);
    m[3] = x, m[7] = y, m[11] = z;
}

double svam__vrml_affine_det(const double m[12])
{
    return m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) +
           m[2] * (m[4] * m[9] - m[5] * m[8]);
}

/* T · C · R · SR · S · SR⁻¹ · C⁻¹ (the VRML97 order). */
void svam__vrml_transform_matrix(const svam__vrml_transform *f, double m[12])
{
    double a[12], b[12], sr_inv[4];
    svam__vrml_affine_translation(f->translation[0], f->translation[1], f->translation[2], m);
    svam__vrml_affine_translation(f->center[0], f->center[1], f->center[2], a);
    svam__vrml_affine_mul(m, a, m);
    svam__vrml_affine_rotation(f->rotation, a);
    svam__vrml_affine_mul(m, a, m);
    svam__vrml_affine_rotation(f->scale_orientation, a);
    svam__vrml_affine_mul(m, a, m);
    svam__vrml_affine_identity(a);
    a[0] = f->scale[0], a[5] = f->scale[1], a[10] = f->scale[2];
    svam__vrml_affine_mul(m, a, m);
    memcpy(sr_inv, f->scale_orientation, sizeof sr_inv);
    sr_inv[3] = -sr_inv[3];
    svam__vrml_affine_rotation(sr_inv, a);
    svam__vrml_affine_mul(m, a, m);
    svam__vrml_affine_translation(-f->center[0], -f->center[1], -f->center[2], b);
    svam__vrml_affine_mul(m, b, m);
}

/* Newell normal of polygon q (k corners of pts). */
static void newell(const double *pts, const int32_t *q, size_t k, double n[3])
{
    size_t i;
    n[0] = n[1] = n[2] = 0;
    for (i = 0; i < k; i++) {
        const double *a = pts + 3 * (size_t)q[i], *b = pts + 3 * (size_t)q[(i + 1) % k];
        n[0] += (a[1] - b[1]) * (a[2] + b[2]);
        n[1] += (a[2] - b[2]) * (a[0] + b[0]);
        n[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
}

/* Does (a,b,c) turn the way n points (cross product · n > 0)? */
static int turns_with(const double *a, const double *b, const double *c, const double n[3])
{
    double u[3], v[3];
    int i;
    for (i = 0; i < 3; i++)
        u[i] = b[i] - a[i], v[i] = c[i] - b[i];
    return (u[1] * v[2] - u[2] * v[1]) * n[0] + (u[2] * v[0] - u[0] * v[2]) * n[1] +
               (u[0] * v[1] - u[1] * v[0]) * n[2] >
           0;
}

/* A polygon of more than three corners is fan-split from its first corner, which is right
 * only for a convex polygon: every corner must turn the same way about its normal and
 * every fan triangle must face that way too (a star or a spiral fails one of the two). */
int svam__vrml_polygon_is_convex(const double *pts, const int32_t *q, size_t k)
{
    double n[3];
    size_t i;
    newell(pts, q, k, n);
    for (i = 0; i < k; i++)
        if (!turns_with(pts + 3 * (size_t)q[i], pts + 3 * (size_t)q[(i + 1) % k],
                        pts + 3 * (size_t)q[(i + 2) % k], n))
            return 0;
    for (i = 1; i + 1 < k; i++) {
        const double *a = pts + 3 * (size_t)q[0], *b = pts + 3 * (size_t)q[i],
                     *c = pts + 3 * (size_t)q[i + 1];
        double x[3];
        svam__tri_cross(a, b, c, x);
        if (x[0] * n[0] + x[1] * n[1] + x[2] * n[2] <= 0)
            return 0;
    }
    return 1;
}

void svam__vrml_apply(const double m[12], const double *p, double *out)
{
    int i;
    for (i = 0; i < 3; i++)
        out[i] = m[4 * i] * p[0] + m[4 * i + 1] * p[1] + m[4 * i + 2] * p[2] + m[4 * i + 3];
}

