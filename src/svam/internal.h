/* svam/internal.h — helpers shared by the pipeline's files. */
#ifndef SVAM_PIPELINE_INTERNAL_H
#define SVAM_PIPELINE_INTERNAL_H
#include "svam/svam.h"
#include "core/internal.h"

/* Fill eps_o, eps_e, stretch, eps_transform, f_c, thickness_spread from the options and
 * the thicknesses already in rep. */
void svam__report_physics(svam_report *rep, const svam_options *opt);
void svam__report_warn(svam_report *rep, const char *fmt, ...) SVAM__PRINTF(2, 3);
#endif
