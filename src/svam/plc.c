/* svam/plc.c — the TetGen input of the pipeline and what its markers mean afterwards:
 * the piecewise linear complex of the cell walls, the box and the components (holes),
 * the Dirichlet data read off the marked boundary faces, and the cell of each tet. */
#include "svam/internal.h"
#include "geom/internal.h"
#include <stdio.h>

void svam__plc_free(svam_ctx *ctx, svam__plc *p)
{
    svam__vec_free(ctx, &p->V);
    svam__vec_free(ctx, &p->T);
    svam__vec_free(ctx, &p->marker);
    svam__vec_free(ctx, &p->holes);
    svam__free(ctx, p->comp_vfirst);
    p->comp_vfirst = NULL;
}

static svam_status plc_add_mesh(svam_ctx *ctx, svam__plc *p, const svam_mesh *m, int32_t marker)
{
    size_t base = p->V.len / 3, t;
    svam_status st = svam__vec_push(ctx, &p->V, m->V, 3 * m->nv);
    if (st)
        return st;
    for (t = 0; t < m->nt && !st; t++) {
        uint32_t tri[3];
        int k;
        for (k = 0; k < 3; k++)
            tri[k] = (uint32_t)(base + m->T[3 * t + k]);
        st = svam__vec_push(ctx, &p->T, tri, 3);
        if (!st)
            st = svam__vec_push(ctx, &p->marker, &marker, 1);
    }
    return st;
}

/* The cell walls and box pieces, with only the vertices they use (TetGen would take a
 * free vertex as a mesh point, and crashes when one lies on a facet). */
static svam_status plc_add_complex(svam_ctx *ctx, svam__plc *p, const svam_cells *cells)
{
    uint32_t *map = (uint32_t *)svam__malloc_array(ctx, cells->nv, sizeof(uint32_t));
    svam_status st = SVAM_OK;
    size_t i, t;
    if (!map)
        return svam__nomem(ctx, "PLC");
    for (i = 0; i < cells->nv; i++)
        map[i] = UINT32_MAX;
    for (t = 0; t < cells->nt && !st; t++) {
        int32_t mk = cells->label[2 * t + 1] < 0 ? SVAM__BOX_MARKER : SVAM__INTERFACE_MARKER;
        uint32_t tri[3];
        int k;
        for (k = 0; k < 3 && !st; k++) {
            uint32_t v = cells->T[3 * t + k];
            if (map[v] == UINT32_MAX) {
                map[v] = (uint32_t)(p->V.len / 3);
                st = svam__vec_push(ctx, &p->V, cells->V + 3 * (size_t)v, 3);
            }
            tri[k] = map[v];
        }
        if (!st)
            st = svam__vec_push(ctx, &p->T, tri, 3);
        if (!st)
            st = svam__vec_push(ctx, &p->marker, &mk, 1);
    }
    svam__free(ctx, map);
    return st;
}

svam_status svam__plc_build(svam_ctx *ctx, const svam_input *comps, size_t n,
                             const svam_cells *cells, svam__plc *p)
{
    svam_status st;
    size_t c;
    svam__vec_init(&p->V, sizeof(double));
    svam__vec_init(&p->T, sizeof(uint32_t));
    svam__vec_init(&p->marker, sizeof(int32_t));
    svam__vec_init(&p->holes, sizeof(double));
    p->comp_vfirst = (size_t *)svam__calloc(ctx, n + 1, sizeof(size_t));
    if (!p->comp_vfirst)
        return svam__nomem(ctx, "PLC");
    st = plc_add_complex(ctx, p, cells);
    p->comp_vertex_first = p->V.len / 3;
    for (c = 0; c < n && !st; c++) {
        double inside[3];
        char what[160];
        p->comp_vfirst[c] = p->V.len / 3;
        st = plc_add_mesh(ctx, p, comps[c].mesh, (int32_t)(SVAM__COMPONENT_MARKER_BASE + c));
        if (!st && !svam__mesh_interior_point(comps[c].mesh, inside)) {
            svam__component_label(comps, c, what, sizeof what);
            st = svam__fail(ctx, SVAM_E_BAD_MESH, "%s: no interior point found (flat mesh?)",
                            what);
        }
        if (!st)
            st = svam__vec_push(ctx, &p->holes, inside, 3);
    }
    p->comp_vfirst[n] = p->V.len / 3;
    if (!st && p->V.len / 3 > UINT32_MAX)
        st = svam__fail(ctx, SVAM_E_LIMIT, "PLC has more than 2^32 vertices");
    return st;
}

svam_status svam__plc_dirichlet(svam_ctx *ctx, const svam_tetmesh *tm, uint8_t **fixed,
                                        double **u)
{
    size_t f;
    *fixed = (uint8_t *)svam__calloc(ctx, tm->nv, 1);
    *u = (double *)svam__calloc(ctx, tm->nv, sizeof(double));
    if (!*fixed || !*u) {
        svam__free(ctx, *fixed), svam__free(ctx, *u);
        *fixed = NULL, *u = NULL;
        return svam__nomem(ctx, "boundary conditions");
    }
    /* Cell boundaries first (u = 1), then component surfaces (u = 0): a vertex on both
     * would be a component touching a cell wall, which the cells stage refuses. */
    for (f = 0; f < tm->nf; f++)
        if (tm->fmarker[f] == SVAM__INTERFACE_MARKER || tm->fmarker[f] == SVAM__BOX_MARKER) {
            int k;
            for (k = 0; k < 3; k++)
                (*fixed)[tm->F[3 * f + k]] = 1, (*u)[tm->F[3 * f + k]] = 1.0;
        }
    for (f = 0; f < tm->nf; f++)
        if (tm->fmarker[f] >= SVAM__COMPONENT_MARKER_BASE) {
            int k;
            for (k = 0; k < 3; k++)
                (*fixed)[tm->F[3 * f + k]] = 1, (*u)[tm->F[3 * f + k]] = 0.0;
        }
    return SVAM_OK;
}

/* Cell of each tet: TetGen numbers the regions the interfaces enclose; a region's cell
 * is the component whose surface vertices its tets touch. */
svam_status svam__plc_tet_cells(svam_ctx *ctx, const svam_tetmesh *tm, const svam__plc *p,
                             size_t n, int32_t **out)
{
    int32_t rmax = 0, *region_cell, *cell;
    size_t t, c;
    for (t = 0; t < tm->nt; t++)
        if (tm->region[t] > rmax)
            rmax = tm->region[t];
    region_cell = (int32_t *)svam__malloc_array(ctx, (size_t)rmax + 1, sizeof(int32_t));
    cell = (int32_t *)svam__malloc_array(ctx, tm->nt, sizeof(int32_t));
    if (!region_cell || !cell) {
        svam__free(ctx, region_cell), svam__free(ctx, cell);
        return svam__nomem(ctx, "cells per tet");
    }
    for (t = 0; t <= (size_t)rmax; t++)
        region_cell[t] = -1;
    for (t = 0; t < tm->nt; t++) {
        int k;
        if (tm->region[t] < 0)
            continue;
        for (k = 0; k < 4; k++) {
            size_t v = tm->T[4 * t + k];
            if (v >= p->comp_vertex_first && v < p->comp_vfirst[n]) {
                for (c = 0; c < n; c++)
                    if (v >= p->comp_vfirst[c] && v < p->comp_vfirst[c + 1])
                        region_cell[tm->region[t]] = (int32_t)c;
                break;
            }
        }
    }
    for (t = 0; t < tm->nt; t++)
        cell[t] = tm->region[t] >= 0 ? region_cell[tm->region[t]] : -1;
    svam__free(ctx, region_cell);
    *out = cell;
    return SVAM_OK;
}

