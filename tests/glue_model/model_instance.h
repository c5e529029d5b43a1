/* The glue's test model (tests/test_fmu_glue.py): what an instance holds. */
#ifndef GLUE_TEST_MODEL_INSTANCE_H
#define GLUE_TEST_MODEL_INSTANCE_H

#include "value_references.h"

#define MODEL_DATA_FIELDS                                                                       \
    int increment;                                                                              \
    int count;                                                                                  \
    bool odd;                                                                                   \
    double elapsed;                                                                             \
    long steps;

#define MODEL_STATE_MAGIC "GLUET01"
#define MODEL_HAS_MODEL_EXCHANGE 0
#define MODEL_HAS_DIRECTIONAL_DERIVATIVES 0
#define MODEL_CONTINUOUS_STATES 0
#define MODEL_EVENT_INDICATORS 0

#endif
