// tet/tetgen_shim.cpp — the only C++ in svam: fills a tetgenio, runs tetrahedralize()
// and hands the output to a C callback. Based on: TetGen 1.5 (H. Si, "TetGen, a
// Delaunay-based quality tetrahedral mesh generator", ACM TOMS 41(2), 2015) and its
// library interface in tetgen.h (tetgenio, tetgenbehavior).
//
// Everything given to a tetgenio is allocated with new[] because its destructor uses
// delete[]; nothing allocated by svam's allocator ever reaches TetGen. No exception
// leaves this file.
#include "internal.h"

#include <cstdio>
#include <cstring>
#include <new>

#include <tetgen.h>

namespace {

void set_msg(char *msg, size_t n, const char *text)
{
    if (n == 0)
        return;
    std::snprintf(msg, n, "%s", text);
}

// Why TetGen threw (the codes of terminatetetgen() in tetgen.h).
const char *tetgen_reason(int code)
{
    switch (code) {
    case 1: return "TetGen ran out of memory";
    case 2: return "TetGen hit an internal error";
    case 3: return "TetGen detected a self-intersection";
    case 4: return "TetGen detected a very small input feature";
    case 5: return "TetGen detected two very close input facets";
    case 10: return "TetGen detected an input error";
    default: return "TetGen failed";
    }
}

void fill_points(tetgenio &io, const svam__tg_input *in)
{
    io.firstnumber = 0;
    io.numberofpoints = in->nv;
    io.pointlist = new REAL[3 * (size_t)in->nv];
    std::memcpy(io.pointlist, in->V, sizeof(REAL) * 3 * (size_t)in->nv);
}

void fill_facets(tetgenio &io, const svam__tg_input *in)
{
    io.facetlist = new tetgenio::facet[(size_t)in->nt];
    io.facetmarkerlist = new int[(size_t)in->nt];
    for (int f = 0; f < in->nt; f++) {
        tetgenio::init(&io.facetlist[f]);
        io.facetmarkerlist[f] = in->marker ? (int)in->marker[f] : 0;
    }
    // Counted only as facets get their polygon so that a bad_alloc half way leaves
    // the tetgenio destructible.
    for (int f = 0; f < in->nt; f++) {
        tetgenio::facet *fc = &io.facetlist[f];
        fc->polygonlist = new tetgenio::polygon[1];
        tetgenio::init(&fc->polygonlist[0]);
        fc->numberofpolygons = 1;
        io.numberoffacets = f + 1;
        tetgenio::polygon *p = &fc->polygonlist[0];
        p->vertexlist = new int[3];
        p->numberofvertices = 3;
        for (int k = 0; k < 3; k++)
            p->vertexlist[k] = (int)in->T[3 * (size_t)f + k];
    }
    io.numberoffacets = in->nt;
}

void fill_list(REAL *&dst, int &count, const double *src, int n, int width)
{
    if (n <= 0)
        return;
    dst = new REAL[(size_t)n * width];
    std::memcpy(dst, src, sizeof(REAL) * (size_t)n * width);
    count = n;
}

int run(const svam__tg_input *in, const char *switches, svam__tg_sink sink, void *user,
        char *msg, size_t msgsize)
{
    tetgenio tin, tout;
    fill_points(tin, in);
    if (in->T)
        fill_facets(tin, in);
    fill_list(tin.holelist, tin.numberofholes, in->holes, in->nholes, 3);
    fill_list(tin.regionlist, tin.numberofregions, in->regions, in->nregions, 5);

    // tetrahedralize() takes a non-const char *.
    char sw[256];
    std::snprintf(sw, sizeof sw, "%s", switches);
    try {
        tetrahedralize(sw, &tin, &tout);
    } catch (int code) {
        set_msg(msg, msgsize, tetgen_reason(code));
        return code == 1 ? SVAM__TG_NOMEM : SVAM__TG_ERROR;
    }

    svam__tg_view v;
    v.V = tout.pointlist;
    v.T = tout.tetrahedronlist;
    v.attr = tout.numberoftetrahedronattributes > 0 ? tout.tetrahedronattributelist : NULL;
    v.N = tout.neighborlist;
    v.F = tout.trifacelist;
    v.fmarker = tout.trifacemarkerlist;
    v.nv = tout.numberofpoints;
    v.nt = tout.numberoftetrahedra;
    v.nf = tout.numberoftrifaces;
    if (tout.numberofcorners != 4) {
        set_msg(msg, msgsize, "TetGen returned tets that are not linear (corners != 4)");
        return SVAM__TG_ERROR;
    }
    if (v.attr && tout.numberoftetrahedronattributes != 1) {
        set_msg(msg, msgsize, "TetGen returned more than one attribute per tet");
        return SVAM__TG_ERROR;
    }
    if (sink(user, &v) != 0) {
        set_msg(msg, msgsize, "the result could not be stored");
        return SVAM__TG_SINK;
    }
    return SVAM__TG_OK;
}

} // namespace

extern "C" int svam__tetgen_run(const svam__tg_input *in, const char *switches,
                                svam__tg_sink sink, void *user, char *msg, size_t msgsize)
{
    try {
        return run(in, switches, sink, user, msg, msgsize);
    } catch (const std::bad_alloc &) {
        set_msg(msg, msgsize, "out of memory in TetGen");
        return SVAM__TG_NOMEM;
    } catch (...) {
        set_msg(msg, msgsize, "TetGen threw an unexpected exception");
        return SVAM__TG_ERROR;
    }
}
