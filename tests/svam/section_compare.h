/* tests/svam/section_compare.h — how much two generated designs differ in one plane
 * section, measured on their output meshes only (exact sections of the material solids
 * by the render module, then a raster and a point-to-boundary distance): used by the
 * convergence tests and the convergence bench, independent of the pipeline's own field. */
#ifndef SVAM_TEST_SECTION_COMPARE_H
#define SVAM_TEST_SECTION_COMPARE_H

#include "svam/svam.h"

typedef struct section_difference {
    double disagreement; /* area where the two designs have a different material (or
                            one has material and the other none) / area where either
                            has material, from a raster */
    double max_shift;    /* largest distance from a point of design A's material-1
                            boundary in the section to design B's (mm) */
    double p99_shift;    /* its 99th percentile over the boundary points */
    size_t pixels;       /* raster cells with material in either design */
} section_difference;

/* Compare the sections {x_axis = value} of two designs (a[2], b[2]: material_1 and
 * material_2 of each, welded closed meshes) on a raster of `cells` cells along the
 * longer side of the sections' common box. Returns 0 on success. */
int section_compare(const svam_mesh a[2], const svam_mesh b[2], int axis, double value,
                    int cells, section_difference *out);

#endif
