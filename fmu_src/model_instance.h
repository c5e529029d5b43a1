/* The web's side of the shared FMU glue (instance.h): what an instance holds and its sizes. */
#ifndef SLINGSHOT_MODEL_INSTANCE_H
#define SLINGSHOT_MODEL_INSTANCE_H

#include "model.h"
#include "solver.h"
#include "value_references.h" /* generated from variables.h by build_fmu.py */

/* The web's fields of InstanceData (variables.h names its members from here). */
#define MODEL_DATA_FIELDS                                                                       \
    ModelParameters p;                                                                          \
    ModelDerived d;                                                                             \
    ModelInputs u;                                                                              \
    double s[N_STATES];                                                                         \
    double absTol[N_STATES];                                                                    \
    SolverMemory solver;                                                                        \
    int ahead;            /* 1: the solver is past `time`, at aheadTime (solver.last spans */   \
    double aheadTime;     /* both), integrated with the inputs aheadInputs */                   \
    ModelInputs aheadInputs;                                                                    \
    ModelOutputs o;                                                                             \
    double relTol;             /* the tolerance the solver uses (see fmu_model_set_tolerance) */\
    double importerTolerance;  /* the importer's, where it defined one */                       \
    bool importerToleranceDefined;                                                              \
    bool latchedTaut[N_LINES]; /* taut.* as of the last event (Model Exchange) */              \
    bool heldInputsLogged;     /* said once that inputs wait for release.time */

#define MODEL_STATE_MAGIC "SLWEB02"
#define MODEL_HAS_MODEL_EXCHANGE 1
#define MODEL_HAS_DIRECTIONAL_DERIVATIVES 1
#define MODEL_CONTINUOUS_STATES N_STATES
#define MODEL_EVENT_INDICATORS N_LINES
/* The output that shows each state s[i], in the order of model.h's state vector. */
#define MODEL_STATE_OUTPUTS VR_POSITION_X, VR_VELOCITY_X, VR_POSITION_Y, VR_VELOCITY_Y, VR_ENERGY_DISSIPATED

#endif
