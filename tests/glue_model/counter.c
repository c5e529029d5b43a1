/* The glue's test model: counts its steps; every output is computed only when the glue asks
 * for the outputs (fmu_model_update_outputs), so a stale cache shows. */
#include "instance.h"

void fmu_model_reset(InstanceData *d) { d->steps = 0; }

void fmu_model_parameters_changed(InstanceData *d) { (void)d; }

const char *fmu_model_check_inputs(const InstanceData *d) {
    (void)d;
    return NULL;
}

Status fmu_model_set_tolerance(Instance *inst, double tolerance) {
    (void)inst;
    (void)tolerance;
    return STATUS_OK;
}

Status fmu_model_update_outputs(Instance *inst) {
    InstanceData *d = &inst->data;
    d->count = (int)(d->steps * d->increment);
    d->odd = d->count % 2 != 0;
    d->elapsed = d->time - d->startTime;
    return STATUS_OK;
}

Status fmu_model_exit_initialization(Instance *inst) {
    (void)inst;
    return STATUS_OK;
}

Status fmu_model_do_step(Instance *inst, double currentTime, double tEnd) {
    (void)currentTime;
    (void)tEnd;
    inst->data.steps++;
    return STATUS_OK;
}

void fmu_model_state_fields(InstanceData *d, StateCodec *codec) { codec_long(codec, &d->steps); }

const char *fmu_model_invalid_state(const InstanceData *d) {
    return d->steps < 0 ? "the step count is negative" : NULL;
}
