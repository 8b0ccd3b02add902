/* io/vtk_write.c — legacy ASCII VTK writer for tetrahedral meshes with point/cell data.
 * Based on: "VTK File Formats" (Kitware, The VTK User's Guide, legacy format 3.0:
 * UNSTRUCTURED_GRID, cell type VTK_TETRA = 10, SCALARS/VECTORS attributes). */
#include "internal.h"
#include <math.h>
#include <stdint.h>

static int name_ok(const char *s)
{
    if (!s || !*s)
        return 0;
    for (; *s; s++)
        if (!((*s >= 'a' && *s <= 'z') || (*s >= 'A' && *s <= 'Z') || (*s >= '0' && *s <= '9') ||
              *s == '_' || *s == '-' || *s == '.'))
            return 0;
    return 1;
}

static svam_status check_fields(svam_ctx *ctx, const char *path, const svam_vtk_field *f,
                                size_t nf, size_t n, const char *where)
{
    size_t i, j;
    for (i = 0; i < nf; i++) {
        if (!name_ok(f[i].name))
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "%s: %s field %zu: name must be letters, digits, '_', '-', '.'",
                              path, where, i);
        if (f[i].components != 1 && f[i].components != 3)
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "%s: %s field '%s': %d components (1 or 3 allowed)", path, where,
                              f[i].name, f[i].components);
        if (n && !f[i].values)
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "%s: %s field '%s': NULL values", path,
                              where, f[i].name);
        for (j = 0; j < n * (size_t)f[i].components; j++)
            if (!isfinite(f[i].values[j]))
                return svam__fail(ctx, SVAM_E_INVALID_ARG,
                                  "%s: %s field '%s': value %zu is not finite", path, where,
                                  f[i].name, j / (size_t)f[i].components);
    }
    return SVAM_OK;
}

static svam_status write_fields(svam_io_writer *w, const svam_vtk_field *f, size_t nf, size_t n)
{
    size_t i, j;
    svam_status s = SVAM_OK;
    for (i = 0; i < nf && !s; i++) {
        int c = f[i].components, k;
        s = c == 1 ? svam_io_printf(w, "SCALARS %s double 1\nLOOKUP_TABLE default\n", f[i].name)
                   : svam_io_printf(w, "VECTORS %s double\n", f[i].name);
        for (j = 0; j < n && !s; j++) {
            for (k = 0; k < c && !s; k++) {
                if (k)
                    s = svam_io_write(w, " ", 1);
                if (!s)
                    s = svam_io_put_double(w, f[i].values[j * (size_t)c + (size_t)k]);
            }
            if (!s)
                s = svam_io_write(w, "\n", 1);
        }
    }
    return s;
}

static svam_status check_all(svam_ctx *ctx, const char *path, const svam_tetmesh *m,
                             const svam_vtk_field *pf, size_t npf, const svam_vtk_field *cf,
                             size_t ncf)
{
    svam_status s = svam__check_cells(ctx, path, m->V, m->nv, m->T, m->nt, 4, "tet");
    if (!s)
        s = check_fields(ctx, path, pf, npf, m->nv, "point");
    if (!s)
        s = check_fields(ctx, path, cf, ncf, m->nt, "cell");
    return s;
}

svam_status svam_io_write_vtk_to(svam_io_writer *w, const svam_tetmesh *m,
                                 const svam_vtk_field *pf, size_t npf, const svam_vtk_field *cf,
                                 size_t ncf)
{
    svam_ctx *ctx = svam__writer_ctx(w);
    size_t i;
    svam_status s = check_all(ctx, svam_io_writer_path(w), m, pf, npf, cf, ncf);
    if (!s)
        s = svam_io_printf(w,
                           "# vtk DataFile Version 3.0\nsvam tetrahedral mesh\nASCII\n"
                           "DATASET UNSTRUCTURED_GRID\nPOINTS %zu double\n",
                           m->nv);
    for (i = 0; i < m->nv && !s; i++) {
        int k;
        for (k = 0; k < 3 && !s; k++) {
            if (k)
                s = svam_io_write(w, " ", 1);
            if (!s)
                s = svam_io_put_double(w, m->V[3 * i + (size_t)k]);
        }
        if (!s)
            s = svam_io_write(w, "\n", 1);
    }
    if (!s)
        s = svam_io_printf(w, "CELLS %zu %zu\n", m->nt, 5 * m->nt);
    for (i = 0; i < m->nt && !s; i++)
        s = svam_io_printf(w, "4 %lu %lu %lu %lu\n", (unsigned long)m->T[4 * i],
                           (unsigned long)m->T[4 * i + 1], (unsigned long)m->T[4 * i + 2],
                           (unsigned long)m->T[4 * i + 3]);
    if (!s)
        s = svam_io_printf(w, "CELL_TYPES %zu\n", m->nt);
    for (i = 0; i < m->nt && !s; i++)
        s = svam_io_write(w, "10\n", 3);
    if (!s && npf) {
        s = svam_io_printf(w, "POINT_DATA %zu\n", m->nv);
        if (!s)
            s = write_fields(w, pf, npf, m->nv);
    }
    if (!s && (ncf || m->region)) {
        s = svam_io_printf(w, "CELL_DATA %zu\n", m->nt);
        if (!s && m->region) {
            s = svam_io_puts(w, "SCALARS region int 1\nLOOKUP_TABLE default\n");
            for (i = 0; i < m->nt && !s; i++)
                s = svam_io_printf(w, "%ld\n", (long)m->region[i]);
        }
        if (!s)
            s = write_fields(w, cf, ncf, m->nt);
    }
    return s;
}

svam_status svam_io_write_vtk(svam_ctx *ctx, const char *path, const svam_tetmesh *m,
                              const svam_vtk_field *pf, size_t npf, const svam_vtk_field *cf,
                              size_t ncf)
{
    svam_io_txn *t;
    svam_io_writer *w;
    svam_status s = check_all(ctx, path ? path : "(null)", m, pf, npf, cf, ncf);
    if (s || (s = svam_io_txn_begin(ctx, NULL, &t)))
        return s;
    if ((s = svam_io_txn_add(t, path, &w)) || (s = svam_io_write_vtk_to(w, m, pf, npf, cf, ncf))) {
        svam_io_txn_abort(t);
        return s;
    }
    return svam_io_txn_commit(t);
}
