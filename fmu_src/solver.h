/* Adaptive Dormand-Prince 5(4) integrator with location of the silk lines' slack/taut switches.
 *
 * The right-hand side is autonomous between communication points (inputs are held), so the
 * integrator needs no time argument. Each step where a line's stretch changes sign is cut back
 * to end on the switch, so no step integrates across a kink of the force law.
 */
#ifndef SLINGSHOT_SOLVER_H
#define SLINGSHOT_SOLVER_H

/* with a function prefix (fmu_prefix.h) */
#include "fmu_prefix.h"
#define solver_advance FMU_NAME(solver_advance)

#include "dense.h"
#include "model.h"

typedef void (*SolverRhs)(void *context, const double s[N_STATES], double ds[N_STATES]);
typedef void (*SolverEvents)(void *context, const double s[N_STATES], double g[N_LINES]);
/* Called with every accepted step and its continuous output. */
typedef void (*SolverObserver)(void *context, const DenseStep *step);

typedef struct {
    SolverRhs rhs;
    SolverEvents events;
    void *context;
    double relTol;
    double absTol[N_STATES]; /* per state: relTol times the state's nominal value */
    SolverObserver observe;  /* optional (NULL): sees each accepted step */
    void *observerContext;
    bool pastEnd; /* the last step is not clipped to tEnd: the call ends on the first step end
                     at or after tEnd, and memory.last interpolates back to tEnd */
    bool continues; /* the right-hand side is the one of the last call: where the call starts
                       at the end of the last step, its derivative there is reused */
} SolverProblem;

/* What the integrator carries from one call to the next (plain values, copyable). */
typedef struct {
    double hNext; /* proposed size of the next step; 0 before the first step */
    long steps, rejectedSteps, rhsCalls, switches;
    DenseStep last;     /* the last accepted step with its continuous output */
    int sides[N_LINES]; /* first_switch's sides at last.s1, for a call that continues there */
    bool haveEndDerivative;        /* endDerivative holds the derivative at last.s1 (not part */
    double endDerivative[N_STATES]; /* of a serialized state: a read state has none) */
} SolverMemory;

typedef enum {
    SOLVER_OK = 0,
    SOLVER_STEP_TOO_SMALL, /* the error test cannot be met: stiff or singular right-hand side */
    SOLVER_NOT_FINITE,     /* the state or its derivative became NaN or infinite */
    SOLVER_TOO_MANY_STEPS  /* 2e6 steps were taken and tEnd is not reached */
} SolverStatus;

/* Integrates s from *t exactly to tEnd (> *t). On success *t == tEnd, or with pastEnd
 * *t >= tEnd and s the state at *t. */
SolverStatus solver_advance(const SolverProblem *problem, SolverMemory *memory, double *t,
                            double s[N_STATES], double tEnd);

#endif
