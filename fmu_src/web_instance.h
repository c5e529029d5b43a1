/* The web's entry points beyond the FMI hooks, for slingctl's batch launches. */
#ifndef SLINGSHOT_WEB_INSTANCE_H
#define SLINGSHOT_WEB_INSTANCE_H

/* with a function prefix (fmu_prefix.h) */
#include "fmu_prefix.h"
#define web_do_step_observed FMU_NAME(web_do_step_observed)

#include "instance.h"

/* doStep from currentTime to tEnd as the co-simulation FMU takes it (the glue's checks and the
 * time update aside), showing each new accepted step of the solver to `observe` (may be NULL).
 * Steps the solver had already taken past currentTime are not shown again. */
Status web_do_step_observed(Instance *inst, double currentTime, double tEnd,
                            SolverObserver observe, void *observerContext);

#endif
