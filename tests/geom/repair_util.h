/* tests/geom/repair_util.h — the repair helpers shared by test_mesh and test_repair: a
 * diagnosis and a repair that must succeed (and leak nothing), and the sweep that fails
 * every allocation of a repair in turn. Uses the test harness (CHECK...). */
#ifndef SVAM_TESTS_REPAIR_UTIL_H
#define SVAM_TESTS_REPAIR_UTIL_H

#include "svam/mesh.h"

/* The diagnosis of m, checked to succeed without leaking. */
svam_mesh_report diagnose_ok(const svam_mesh *m);

/* m repaired with flags, weld tolerance tol (0: automatic) and at most max_hole edges per
 * filled hole (0: the default), checked to succeed without leaking; the result's arrays
 * are plain malloc blocks (free them with free_plain). rr may be NULL. */
svam_mesh repair_ok(const svam_mesh *m, unsigned flags, double tol, size_t max_hole,
                    svam_repair_report *rr);
void free_plain(svam_mesh *m);

/* Repair m with o, making allocation k fail for k = 1, 2, ... until a run needs fewer
 * than k allocations (at most max_k runs): every failing run is SVAM_E_NOMEM with no
 * output, a zeroed report and no leak; the run that succeeds reports exactly ref. */
void repair_survives_allocation_failures(const svam_mesh *m, const svam_repair_options *o,
                                         const svam_repair_report *ref, long max_k);

#endif
