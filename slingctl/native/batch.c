/* Launches of many parameter sets in one foreign call, with their step-response metrics.
 *
 * Compiled by build_fmu.py together with the FMU's own sources (model.c, solver.c, dense.c,
 * instance.c, web_instance.c), so a launch here is the co-simulation FMU's doStep, with the same
 * variable checks and error messages: one instance is reset and set up for each parameter set,
 * integrated over the whole horizon in one step, and the metrics are located on the solver's
 * continuous output as it goes (eventmetrics.c). Nothing of the physics is here.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "eventmetrics.h"
#include "guid.h"
#include "web_instance.h"

/* The entry points are the only symbols the library exports (it is built hidden by default). */
#if defined(_WIN32)
#define EXPORT __declspec(dllexport)
#elif defined(__GNUC__) || defined(__clang__)
#define EXPORT __attribute__((visibility("default")))
#else
#define EXPORT
#endif

/* Kinds of a parameter column. */
enum { COLUMN_REAL = 0, COLUMN_INTEGER = 1, COLUMN_BOOLEAN = 2 };

/* Numbers per launch in the metrics array, in this order. */
enum {
    M_RISE_START, M_RISE_END, M_PEAK, M_PEAK_TIME, M_MINIMUM, M_SETTLING_RELATIVE,
    M_SETTLING_ABSOLUTE, M_SETTLING_PAPER, M_EXTREMA_AFTER_PEAK, M_INITIAL, M_SWITCHES,
    M_STEPS, M_X_MAX, M_ENERGY_STORED, M_ENERGY_MAX, M_DISSIPATED_MIN, M_WORK_MAX, N_METRICS
};

/* What a launch tracks on each accepted step: the metric events, and at each step end the
 * largest |x|, the largest total energy less the work of the input forces and the smallest
 * dissipated energy (slingctl's validity checks; step ends are as dense as the solver's
 * steps). The inputs are held over the launch, so their work is force x displacement from the
 * release point (x0, y0). */
typedef struct {
    EventMetrics events;
    const InstanceData *d;
    double x0, y0, xMax, energyMax, dissipatedMin, workMax;
} Launch;

static void track_energy(Launch *launch, const double s[N_STATES], bool held) {
    const InstanceData *d = launch->d;
    ModelOutputs o;
    const double work = d->u.forceX * (s[IX] - launch->x0) + d->u.forceY * (s[IY] - launch->y0);
    model_outputs(&d->p, &d->d, &d->u, s, held, &o);
    launch->xMax = fmax(launch->xMax, fabs(s[IX]));
    launch->energyMax =
        fmax(launch->energyMax, o.energyKinetic + o.energyElastic + s[IEDISS] - work);
    launch->dissipatedMin = fmin(launch->dissipatedMin, s[IEDISS]);
    launch->workMax = fmax(launch->workMax, fabs(work));
}

static void observe_launch(void *context, const DenseStep *step) {
    Launch *launch = context;
    eventmetrics_observe(&launch->events, step);
    if (step->t < launch->events.tStop) track_energy(launch, step->s1, false);
}

typedef struct {
    char *message;
    size_t size;
} MessageBuffer;

/* instance_log needs a logger function; the messages go to keep_message, so it is never called. */
static void unused_logger(void) {}

/* Keeps the first error message of a launch (every log category is on: the others are dropped
 * here). */
static void keep_message(void *environment, LoggerFunction loggerFunction, const char *instanceName,
                         Status status, const char *category, const char *message) {
    MessageBuffer *buffer = environment;
    (void)loggerFunction;
    (void)instanceName;
    (void)category;
    if (status >= STATUS_DISCARD && buffer->message[0] == '\0')
        snprintf(buffer->message, buffer->size, "%s", message);
}

EXPORT const char *slingctl_batch_guid(void) { return MODEL_GUID; }

EXPORT size_t slingctl_batch_metric_count(void) { return N_METRICS; }

/* The version of the entry points' arguments (slingctl checks it before calling them). */
EXPORT int slingctl_batch_interface_version(void) { return 3; }

/* Resets `inst` and sets one parameter set; returns false (message logged) if one is refused. */
static bool set_values(Instance *inst, const double *values, const unsigned *vrs,
                       const int *kinds, size_t nColumns) {
    if (instance_reset(inst) != STATUS_OK) return false;
    for (size_t j = 0; j < nColumns; j++) {
        const double v = values[j];
        Status status;
        if (kinds[j] == COLUMN_REAL) {
            status = instance_set_real(inst, vrs[j], v);
        } else if (kinds[j] == COLUMN_INTEGER) {
            if (!(v == floor(v) && fabs(v) < 2147483647.0)) {
                instance_log(inst, STATUS_ERROR, "logStatusError",
                             "value reference %u is a whole number: %g is not", vrs[j], v);
                return false;
            }
            status = instance_set_integer(inst, vrs[j], (int)v);
        } else {
            if (!(v == 0.0 || v == 1.0)) {
                instance_log(inst, STATUS_ERROR, "logStatusError",
                             "value reference %u is a switch: %g is neither 0 nor 1", vrs[j], v);
                return false;
            }
            status = instance_set_boolean(inst, vrs[j], v == 1.0);
        }
        if (status > STATUS_WARNING) return false;
    }
    return instance_setup_experiment(inst, 0.0, false, 0.0, false, 0.0) <= STATUS_WARNING &&
           instance_enter_initialization(inst) <= STATUS_WARNING &&
           instance_exit_initialization(inst) <= STATUS_WARNING;
}

/* Launches `nSets` parameter sets (row k of `values`: one value per column, as `kinds[j]` says,
 * for value reference vrs[j]) from t = 0 to stopTime; set k's final value of y is yEq[k]
 * (absolute) and its absolute settling band absoluteBand[k] (m). Writes N_METRICS numbers per set
 * to `metrics` (times absolute, r = (y - y(0)) / (yEq - y(0))) and each set's first error message
 * (empty if none) to `messages` (messageSize bytes each). With withMetrics == 0 the launches only
 * integrate (the metrics stay NaN; for timing). Returns the number of failed sets. */
EXPORT size_t slingctl_batch_launch(size_t nSets, size_t nColumns, const double *values,
                                    const unsigned *vrs, const int *kinds, double stopTime,
                                    const double *yEq, double riseLow, double riseHigh,
                                    double relativeBand, const double *absoluteBand,
                                    int withMetrics, double *metrics, char *messages,
                                    size_t messageSize) {
    MessageBuffer buffer = {messages, messageSize};
    Instance *inst = instance_new("slingctl-batch", KIND_COSIMULATION, true, NULL, NULL,
                                  keep_message, &buffer, unused_logger);
    size_t failed = 0;
    if (!inst) return nSets;
    for (size_t k = 0; k < nSets; k++) {
        double *out = metrics + k * N_METRICS;
        Launch launch;
        EventMetrics *em = &launch.events;
        bool ok;
        buffer.message = messages + k * messageSize;
        buffer.message[0] = '\0';
        for (int i = 0; i < N_METRICS; i++) out[i] = NAN;
        ok = set_values(inst, values + k * nColumns, vrs, kinds, nColumns);
        if (ok) {
            const InstanceData *d = &inst->data;
            const double band[N_BANDS] = {relativeBand,
                                          absoluteBand[k] / fabs(yEq[k] - d->s[IY])};
            eventmetrics_start(em, d->s[IY], yEq[k], fmax(0.0, d->p.releaseTime), stopTime,
                               riseLow, riseHigh, band);
            launch.d = d;
            launch.x0 = d->s[IX];
            launch.y0 = d->s[IY];
            launch.xMax = launch.energyMax = -INFINITY;
            launch.dissipatedMin = INFINITY;
            launch.workMax = 0.0;
            track_energy(&launch, d->s, true);
            out[M_INITIAL] = d->s[IY];
            out[M_ENERGY_STORED] = d->o.energyElastic;
            ok = web_do_step_observed(inst, 0.0, stopTime, withMetrics ? observe_launch : NULL,
                                      &launch) == STATUS_OK;
        }
        if (!ok) {
            failed++;
            if (buffer.message[0] == '\0') snprintf(buffer.message, messageSize, "launch failed");
            continue;
        }
        if (!withMetrics) continue;
        out[M_RISE_START] = em->riseStart;
        out[M_RISE_END] = em->riseEnd;
        out[M_PEAK] = em->peak;
        out[M_PEAK_TIME] = em->peakTime;
        out[M_MINIMUM] = em->minimum;
        out[M_SETTLING_RELATIVE] = eventmetrics_settling(em, 0);
        out[M_SETTLING_ABSOLUTE] = eventmetrics_settling(em, 1);
        out[M_SETTLING_PAPER] = em->paperTime;
        out[M_EXTREMA_AFTER_PEAK] = (double)em->extremaAfterPeak;
        out[M_X_MAX] = launch.xMax;
        out[M_ENERGY_MAX] = launch.energyMax;
        out[M_DISSIPATED_MIN] = launch.dissipatedMin;
        out[M_WORK_MAX] = launch.workMax;
        out[M_SWITCHES] = (double)inst->data.solver.switches;
        out[M_STEPS] = (double)inst->data.solver.steps;
    }
    instance_free(inst);
    return failed;
}

/* States sampled from the continuous output at increasing times (a SolverObserver). */
typedef struct {
    const double *times;
    size_t nTimes, next;
    double *states;
} Sampler;

static void sample(void *context, const DenseStep *step) {
    Sampler *sp = context;
    while (sp->next < sp->nTimes && sp->times[sp->next] <= step->t + step->h) {
        dense_state(step, sp->times[sp->next], sp->states + sp->next * N_STATES);
        sp->next++;
    }
}

/* One launch of one parameter set (as for slingctl_batch_launch) with its states (x, vx, y, vy,
 * energy.dissipated) at `times` (increasing, from 0, last <= stopTime) written to `states`;
 * times before the release hold the release state. Returns 0, or 1 with the error in message. */
EXPORT int slingctl_batch_trajectory(size_t nColumns, const double *values, const unsigned *vrs,
                                     const int *kinds, double stopTime, const double *times,
                                     size_t nTimes, double *states, char *message,
                                     size_t messageSize) {
    MessageBuffer buffer = {message, messageSize};
    Instance *inst = instance_new("slingctl-batch", KIND_COSIMULATION, true, NULL, NULL,
                                  keep_message, &buffer, unused_logger);
    Sampler sp = {times, nTimes, 0, states};
    int failed = 1;
    message[0] = '\0';
    if (!inst) return 1;
    if (set_values(inst, values, vrs, kinds, nColumns)) {
        const double release = inst->data.p.releaseTime;
        while (sp.next < nTimes && times[sp.next] <= release) {
            memcpy(states + sp.next * N_STATES, inst->data.s, N_STATES * sizeof(double));
            sp.next++;
        }
        failed = web_do_step_observed(inst, 0.0, stopTime, sample, &sp) != STATUS_OK;
    }
    instance_free(inst);
    return failed;
}
