/* csg/internal.h — private types of the exact Boolean: multiword integers, planes with
 * integer coefficients, plane-based vertices and the filtered predicates over them. */
#ifndef SVAM_CSG_INTERNAL_H
#define SVAM_CSG_INTERNAL_H

#include "core/internal.h"
#include "svam/csg.h"
#include <stdint.h>

/* Fixed-width two's complement integer, 6×64 = 384 bits in the limbs of geom/limbs.h
 * (least significant first): the largest quantity the Boolean forms (a vertex coordinate
 * numerator times another vertex's denominator, about 2^234 for a 2^17 grid) fits with a
 * wide margin. Overflow is impossible by the bounds in csg.c (grid at most
 * SVAM_CSG_GRID_SPAN steps per axis). */
#define SVAM__BIG_LIMBS 6
typedef struct svam__big {
    uint64_t w[SVAM__BIG_LIMBS];
} svam__big;

void svam__big_set(svam__big *r, int64_t v);
void svam__big_add(svam__big *r, const svam__big *a, const svam__big *b);
void svam__big_sub(svam__big *r, const svam__big *a, const svam__big *b);
void svam__big_mul(svam__big *r, const svam__big *a, const svam__big *b);
int svam__big_sign(const svam__big *a);
int svam__big_cmp(const svam__big *a, const svam__big *b);
double svam__big_to_double(const svam__big *a);

/* Plane a x + b y + c z + d = 0 with integer coefficients stored exactly in doubles
 * (|a|,|b|,|c| <= 2^35, |d| <= 2^53 on the grid csg.c uses). */
typedef struct svam__plane {
    double a, b, c, d;
} svam__plane;

/* A vertex: the point where three planes meet, with filtered homogeneous coordinates
 * h = (X, Y, Z, W) (point = (X/W, Y/W, Z/W), W > 0 after normalising by the exact sign
 * of det of the normals) and absolute error bounds e of each. */
typedef struct svam__vtx {
    int32_t p[3];   /* plane indices */
    double h[4];
    float e[4];     /* rounded up: a bound needs no more precision, and the record fits 64 bytes */
} svam__vtx;

/* 192-bit two's complement integer (three limbs of geom/limbs.h, least significant
 * first): holds every determinant of plane coefficients the Boolean forms (below 2^128
 * for three planes, 2^166 for four, by the bounds below) and every plane value at an
 * exact vertex (below 2^166). */
typedef struct svam__s192 {
    uint64_t w[3];
} svam__s192;

/* Exact homogeneous coordinates of a vertex (W > 0); each below 2^128. */
typedef struct svam__hom {
    svam__s192 c[4];
} svam__hom;

/* Coordinate k (X, Y, Z, W) of h as a multiword integer. */
void svam__hom_coord(const svam__hom *h, int k, svam__big *out);

/* Sign of det of the three normals (exact). */
int svam__det3n_sign(const svam__plane *p, const svam__plane *q, const svam__plane *r);
/* Fill v (h, e) for the planes p,q,r; returns 0 if the normals are linearly dependent
 * (no single intersection point). */
int svam__vtx_make(svam__vtx *v, const svam__plane *pl, int32_t i, int32_t j, int32_t k);
/* Exact homogeneous coordinates of v. */
void svam__vtx_exact(const svam__vtx *v, const svam__plane *pl, svam__hom *out);
/* Sign of plane q at vertex v (exact). */
int svam__side(const svam__vtx *v, const svam__plane *pl, const svam__plane *q);
/* Sign of plane q at vertex v when the filter is sure, else 0 (the caller then decides
 * exactly, e.g. with svam__side_hom on cached exact coordinates). */
int svam__side_filter(const svam__vtx *v, const svam__plane *q);
/* Sign of q at a vertex given exactly. */
int svam__side_hom(const svam__hom *h, const svam__plane *q);
/* Exact sign of n_q · n_r (dot product of normals). */
int svam__dot_sign(const svam__plane *q, const svam__plane *r);
/* Exact equality of two vertices given exactly. */
int svam__hom_equal(const svam__hom *a, const svam__hom *b);
/* Equality of two constructed vertices decided from their planes alone, when they share
 * two of them (the common case of one point built from both sides of an edge): 1 equal,
 * 0 not, -1 undecided this way (then compare exact coordinates). */
int svam__vtx_equal_planes(const svam__vtx *a, const svam__vtx *b, const svam__plane *pl);
/* Approximate Cartesian coordinates of v with |error| < 1e-6 grid units (exact
 * fallback when the filter is not tight enough). */
void svam__vtx_point(const svam__vtx *v, const svam__plane *pl, double out[3]);

#endif
