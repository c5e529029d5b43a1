/* The controller's side of the shared FMU glue: the fmu_model_* hooks of instance.h on the law
 * of pid.c. A sampled controller has no continuous states: it is a Co-Simulation FMU without
 * directional derivatives (model_instance.h says so, and the glue refuses those calls). */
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

/* Most samples one doStep takes (about a second of computing); a longer step is discarded. */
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
        instance_log(inst, STATUS_DISCARD, "logStatusDiscard",
                     "doStep discarded %s: the FMU stays at that time; use shorter steps", detail);
        return STATUS_DISCARD;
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
