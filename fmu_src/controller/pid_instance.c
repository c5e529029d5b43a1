/* The controller's side of the shared FMU glue: the fmu_model_* hooks of instance.h on the law
 * of pid.c. A sampled controller has no continuous states: it is a Co-Simulation FMU, and the
 * Model Exchange functions the glue links against refuse (fmi*Instantiate never creates a Model
 * Exchange instance of it). */
#include <limits.h>
#include <math.h>
#include <stdio.h>

#include "instance.h"

void fmu_model_reset(InstanceData *d) { pid_initial_state(&d->x); }

void fmu_model_parameters_changed(InstanceData *d) { (void)d; }

const char *fmu_model_check_inputs(const InstanceData *d) {
    (void)d;
    return NULL;
}

Status fmu_model_set_tolerance(Instance *inst, double tolerance) {
    (void)inst;
    (void)tolerance; /* exact arithmetic per sample: nothing to tolerate */
    return STATUS_OK;
}

Status fmu_model_update_outputs(Instance *inst) {
    (void)inst; /* the outputs are the state of the last sample */
    return STATUS_OK;
}

Status fmu_model_exit_initialization(Instance *inst) {
    const char *problem = pid_check_parameters(&inst->data.p);
    if (problem) return instance_fail(inst, "invalid parameters: %s", problem);
    pid_initial_state(&inst->data.x);
    return STATUS_OK;
}

/* Time of sample k: counted from the start time, so no rounding error accumulates. */
static double sample_time(const InstanceData *d, long k) {
    return d->startTime + (double)k * d->p.samplePeriod;
}

/* Most samples one doStep takes (about a second of computing). */
#define MAX_SAMPLES_PER_STEP 1e8

/* Samples at every instant in [currentTime, tEnd) from the inputs held over the step (set at
 * currentTime), so the step may be of any size and need not start on a sample instant; the
 * output of the last of them is visible at tEnd. An instant within instance_time_slack of tEnd
 * belongs to the next step: a master whose communication points drift from the exact ones by
 * rounding (it adds up its step sizes) still samples each instant once, in the step it means. */
Status fmu_model_do_step(Instance *inst, double currentTime, double tEnd) {
    InstanceData *d = &inst->data;
    const double last = tEnd - instance_time_slack(tEnd);
    const double samples = (last - sample_time(d, d->x.samples)) / d->p.samplePeriod;
    if (samples > MAX_SAMPLES_PER_STEP || (double)d->x.samples + samples >= (double)LONG_MAX) {
        char detail[200];
        snprintf(detail, sizeof detail,
                 "at t = %.9g s: the step of %g s holds %.3g samples of controller.samplePeriod "
                 "= %g s (one doStep takes at most %.0e)",
                 currentTime, tEnd - currentTime, samples, d->p.samplePeriod, MAX_SAMPLES_PER_STEP);
        instance_log(inst, STATUS_ERROR, "logStatusError", "doStep refused %s: use shorter steps",
                     detail);
        return STATUS_ERROR;
    }
    while (sample_time(d, d->x.samples) < last)
        pid_sample(&d->p, &d->u, sample_time(d, d->x.samples), &d->x);
    return STATUS_OK;
}

void fmu_model_state_fields(InstanceData *d, StateCodec *codec) {
    codec_double(codec, &d->x.integral);
    codec_double(codec, &d->x.derivative);
    codec_double(codec, &d->x.output);
    codec_long(codec, &d->x.samples);
    codec_bool(codec, &d->x.saturated);
}

const char *fmu_model_invalid_state(const InstanceData *d) {
    if (!isfinite(d->x.integral) || !isfinite(d->x.derivative) || !isfinite(d->x.output) ||
        d->x.samples < 0)
        return "the controller state is not finite";
    return pid_check_parameters(&d->p) && (d->mode & MODES_INITIALIZED)
               ? "its parameters do not describe a controller"
               : NULL;
}

/* ---- Model Exchange: not provided --------------------------------------------------------- */

static Status no_model_exchange(Instance *inst, const char *function) {
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "%s: this FMU is a sampled controller for Co-Simulation only", function);
    return STATUS_ERROR;
}

Status instance_set_time(Instance *inst, double time) {
    (void)time;
    return no_model_exchange(inst, "setTime");
}

Status instance_set_states(Instance *inst, const double *states, size_t n) {
    (void)states;
    (void)n;
    return no_model_exchange(inst, "setContinuousStates");
}

Status instance_get_states(Instance *inst, double *states, size_t n) {
    (void)states;
    (void)n;
    return no_model_exchange(inst, "getContinuousStates");
}

Status instance_get_derivatives(Instance *inst, double *derivatives, size_t n) {
    (void)derivatives;
    (void)n;
    return no_model_exchange(inst, "getDerivatives");
}

Status instance_get_event_indicators(Instance *inst, double *indicators, size_t n) {
    (void)indicators;
    (void)n;
    return no_model_exchange(inst, "getEventIndicators");
}

Status instance_get_nominals(Instance *inst, double *nominals, size_t n) {
    (void)nominals;
    (void)n;
    return no_model_exchange(inst, "getNominalsOfContinuousStates");
}

bool instance_next_time_event(const Instance *inst, double *time) {
    (void)inst;
    (void)time;
    return false;
}

Status instance_directional_derivative(Instance *inst, const unsigned *unknowns, size_t nUnknown,
                                       const unsigned *knowns, size_t nKnown,
                                       const double *seed, double *sensitivity) {
    (void)unknowns;
    (void)nUnknown;
    (void)knowns;
    (void)nKnown;
    (void)seed;
    (void)sensitivity;
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "getDirectionalDerivative: not provided by the controller "
                 "(providesDirectionalDerivative is false)");
    return STATUS_ERROR;
}
