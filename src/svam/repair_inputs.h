/* svam/repair_inputs.h — svam_generate's `repair` option (repair_inputs.c). */
#ifndef SVAM_REPAIR_INPUTS_H
#define SVAM_REPAIR_INPUTS_H
#include "svam/svam.h"

/* The components with the repairs applied: inputs (#n) points at the caller's meshes for
 * those that were valid solids already and at meshes (owned, #n, unused slots zeroed)
 * for the repaired ones. Both NULL when no repair was asked for. */
typedef struct svam__repaired {
    svam_input *inputs;
    svam_mesh *meshes;
    size_t n;
} svam__repaired;

/* When o->repair is set, repair every component that is not a valid solid
 * (svam_mesh_repair with o->repair's flags, then svam_csg_self_union for
 * SVAM_REPAIR_UNION), one report warning per repaired component saying what was done.
 * SVAM_E_BAD_MESH naming the component when the repair cannot make it a valid solid. */
svam_status svam__repair_inputs(svam_ctx *ctx, const svam_input *comps, size_t n,
                                const svam_options *o, svam_report *rep, svam__repaired *out);
void svam__repaired_free(svam_ctx *ctx, svam__repaired *r);
#endif
