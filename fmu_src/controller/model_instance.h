/* The controller's side of the shared FMU glue (instance.h): what an instance holds. */
#ifndef SLINGSHOT_MODEL_INSTANCE_H
#define SLINGSHOT_MODEL_INSTANCE_H

#include "pid.h"
#include "value_references.h" /* generated from variables.h by build_fmu.py */

/* The controller's fields of InstanceData (variables.h names its members from here). */
#define MODEL_DATA_FIELDS                                                                       \
    PidParameters p;                                                                            \
    PidInputs u;                                                                                \
    PidState x;

#define MODEL_STATE_MAGIC "SLPID01"
#define MODEL_HAS_MODEL_EXCHANGE 0 /* a sampled controller: Co-Simulation only */
#define MODEL_HAS_DIRECTIONAL_DERIVATIVES 0
#define MODEL_CONTINUOUS_STATES 0
#define MODEL_EVENT_INDICATORS 0

#endif
