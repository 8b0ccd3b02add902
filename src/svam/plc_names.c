/* svam/plc_names.c — names of the pipeline's inputs and PLC facets in messages: which
 * component (by its name), or which cell wall (by the two components whose cells it
 * separates). */
#include "svam/internal.h"
#include <stdio.h>

void svam__component_label(const svam_input *in, size_t i, char *buf, size_t size)
{
    if (in[i].name && in[i].name[0])
        snprintf(buf, size, "component %lu (%s)", (unsigned long)i + 1, in[i].name);
    else
        snprintf(buf, size, "component %lu", (unsigned long)i + 1);
}

void svam__describe_plc_facet(void *user, size_t f, char *buf, size_t size)
{
    const svam__facet_names *fn = (const svam__facet_names *)user;
    char a[160], b[160];
    int32_t l0, l1;
    if (f >= fn->cells->nt) {
        svam__component_label(fn->comps, (size_t)(fn->marker[f] - SVAM__COMPONENT_MARKER_BASE),
                              buf, size);
        return;
    }
    l0 = fn->cells->label[2 * f], l1 = fn->cells->label[2 * f + 1];
    svam__component_label(fn->comps, (size_t)l0, a, sizeof a);
    if (l1 < 0) {
        snprintf(buf, size, "the box face of the cell of %s", a);
        return;
    }
    svam__component_label(fn->comps, (size_t)l1, b, sizeof b);
    snprintf(buf, size, "the wall between the cells of %s and %s", a, b);
}
