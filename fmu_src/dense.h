/* Continuous output of the Dormand-Prince 5(4) solver, and event location on it.
 *
 * Each accepted step carries Shampine's fourth-order continuous extension (Hairer, Norsett,
 * Wanner, Solving ODEs I, section II.6), so the state is known at any time inside the step to
 * about the accuracy of the step itself: the co-simulation FMU reads communication points from
 * it, and slingctl's batch launches locate the step-response metrics on it as events.
 */
#ifndef SLINGSHOT_DENSE_H
#define SLINGSHOT_DENSE_H

/* with a function prefix (fmu_prefix.h) */
#include "fmu_prefix.h"
#define dense_set_inverse FMU_NAME(dense_set_inverse)
#define dense_build FMU_NAME(dense_build)
#define dense_state FMU_NAME(dense_state)
#define dense_component FMU_NAME(dense_component)
#define dense_root FMU_NAME(dense_root)

#include "model.h"

/* One accepted step on [t, t + h] and its interpolant
 * s(theta) = s0 + theta (s1 - s0 + (1 - theta) (c0 + theta (c1 + (1 - theta) c2))). */
typedef struct {
    double t, h;
    double invH; /* 1 / h (0 for h = 0): a time inside the step needs no division */
    double s0[N_STATES], s1[N_STATES];
    double c[3][N_STATES];
} DenseStep;

/* Sets invH from h (for a step read back from a saved state). */
void dense_set_inverse(DenseStep *step);

/* The interpolant of a step of size h from s0 to s1 with stages k[0] (at s0) .. k[6] (at s1). */
void dense_build(DenseStep *step, double t, double h, const double s0[N_STATES],
                 const double s1[N_STATES], const double k[7][N_STATES]);

/* The state at time `time` (clamped to the step); exactly s0 and s1 at the ends. */
void dense_state(const DenseStep *step, double time, double s[N_STATES]);

/* Component i of the interpolant at fraction theta of the step. */
double dense_component(const DenseStep *step, int i, double theta);

/* The fraction theta in (lo, hi] where component i of the interpolant equals `level`, given that
 * component minus level has opposite signs (or a zero at hi) at lo and hi: the root of the
 * quintic by safeguarded regula falsi, to the last bits of theta. */
double dense_root(const DenseStep *step, int i, double level, double lo, double hi);

#endif
