/* Version-independent FMU instance: the variable table, call-sequence checks and stepping. */
#include "instance.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- the variable table, expanded ------------------------------------------------------- */

/* Which causalities may be set, and in which modes. */
#define SETTABLE_PARAMETER (MODE_INSTANTIATED | MODE_INITIALIZATION)
#define SETTABLE_INPUT (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP | MODE_EVENT | MODE_CONTINUOUS)
#define SETTABLE_CALCULATED 0
#define SETTABLE_OUTPUT 0
#define SETTABLE_LOCAL 0
#define SETTABLE_INDEPENDENT 0

#define IS_INPUT_PARAMETER 0
#define IS_INPUT_INPUT 1
#define IS_INPUT_CALCULATED 0
#define IS_INPUT_OUTPUT 0
#define IS_INPUT_LOCAL 0
#define IS_INPUT_INDEPENDENT 0

#define IS_PARAMETER_PARAMETER 1
#define IS_PARAMETER_INPUT 0
#define IS_PARAMETER_CALCULATED 0
#define IS_PARAMETER_OUTPUT 0
#define IS_PARAMETER_LOCAL 0
#define IS_PARAMETER_INDEPENDENT 0

#define FIELD(member) (inst->data.member)

/* ONLY_<wanted>_<type>(x) keeps x for the table rows of the wanted type. */
#define KEEP(...) __VA_ARGS__
#define DROP(...)
#define ONLY_REAL_REAL KEEP
#define ONLY_REAL_INTEGER DROP
#define ONLY_REAL_BOOLEAN DROP
#define ONLY_INTEGER_REAL DROP
#define ONLY_INTEGER_INTEGER KEEP
#define ONLY_INTEGER_BOOLEAN DROP
#define ONLY_BOOLEAN_REAL DROP
#define ONLY_BOOLEAN_INTEGER DROP
#define ONLY_BOOLEAN_BOOLEAN KEEP

static void set_start_values(Instance *inst) {
#define VAR(vr, type, name, caus, var, init, unit, start, lo, hi, member, desc)                 \
    if (SETTABLE_##caus) FIELD(member) = (start);
#include "variables.h"
#undef VAR
}

/* ---- creation, logging, call sequence ---------------------------------------------------- */

Instance *instance_new(const char *instanceName, InstanceKind kind, bool loggingOn,
                       void *(*allocate)(size_t, size_t), void (*freeMemory)(void *),
                       InstanceLogger emit, void *loggerEnvironment, void *loggerFunction) {
    const char *name = instanceName ? instanceName : "";
    Instance *inst;
    if ((allocate == NULL) != (freeMemory == NULL)) return NULL;
    if (!allocate) {
        allocate = calloc;
        freeMemory = free;
    }
    inst = allocate(1, sizeof *inst);
    if (!inst) return NULL;
    inst->instanceName = allocate(strlen(name) + 1, 1);
    if (!inst->instanceName) {
        freeMemory(inst);
        return NULL;
    }
    memcpy(inst->instanceName, name, strlen(name) + 1);
    inst->data.kind = kind;
    inst->loggingOn = loggingOn;
    inst->emit = emit;
    inst->loggerEnvironment = loggerEnvironment;
    inst->loggerFunction = loggerFunction;
    inst->allocate = allocate;
    inst->freeMemory = freeMemory;
    instance_reset(inst);
    return inst;
}

void instance_free(Instance *inst) {
    if (!inst) return;
    {
        void (*freeMemory)(void *) = inst->freeMemory;
        freeMemory(inst->instanceName);
        freeMemory(inst);
    }
}

void instance_log(Instance *inst, Status status, const char *category, const char *format, ...) {
    char message[768];
    va_list args;
    if (!inst->emit || !inst->loggerFunction) return;
    if (status < STATUS_WARNING && !inst->loggingOn) return;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    for (char *c = message; *c; c++)
        if (*c == '%') *c = '?';
    inst->emit(inst->loggerEnvironment, inst->loggerFunction, inst->instanceName, status,
               category, message);
}

static const char *mode_name(Mode mode) {
    switch (mode) {
    case MODE_INSTANTIATED: return "Instantiated";
    case MODE_INITIALIZATION: return "InitializationMode";
    case MODE_STEP: return "StepMode";
    case MODE_EVENT: return "EventMode";
    case MODE_CONTINUOUS: return "ContinuousTimeMode";
    case MODE_TERMINATED: return "Terminated";
    case MODE_ERROR: return "Error";
    default: return "Fatal";
    }
}

bool instance_allowed(Instance *inst, const char *function, int allowedModes) {
    if (inst->data.mode & allowedModes) return true;
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "%s must not be called in state %s (FMI call sequence)", function,
                 mode_name(inst->data.mode));
    return false;
}

Status instance_set_debug_logging(Instance *inst, const char *function, bool loggingOn,
                                  size_t nCategories, const char *const categories[]) {
    static const char *known[] = {"logEvents", "logStatusWarning", "logStatusError"};
    for (size_t i = 0; i < nCategories; i++) {
        bool found = false;
        for (size_t k = 0; k < sizeof known / sizeof known[0]; k++)
            if (categories && categories[i] && strcmp(categories[i], known[k]) == 0) found = true;
        if (!found) {
            instance_log(inst, STATUS_ERROR, "logStatusError",
                         "%s: unknown log category '%s' (known: logEvents logStatusWarning "
                         "logStatusError)",
                         function, categories && categories[i] ? categories[i] : "(null)");
            return STATUS_ERROR;
        }
    }
    inst->loggingOn = loggingOn;
    return STATUS_OK;
}

Status instance_null_argument(Instance *inst, const char *function, const char *argument) {
    instance_log(inst, STATUS_ERROR, "logStatusError", "%s: %s must not be NULL", function,
                 argument);
    return STATUS_ERROR;
}

/* Marks the instance broken after an error that leaves it unusable. */
static Status fail(Instance *inst, const char *format, const char *detail) {
    instance_log(inst, STATUS_ERROR, "logStatusError", format, detail);
    inst->data.mode = MODE_ERROR;
    return STATUS_ERROR;
}

/* ---- life cycle --------------------------------------------------------------------------- */

static bool held(const Instance *inst) { return inst->data.time < inst->data.p.releaseTime; }

static bool before_initialization(const Instance *inst) {
    return inst->data.mode & (MODE_INSTANTIATED | MODE_INITIALIZATION);
}

/* Before initialisation the state follows the release parameters. */
static void sync_release_state(Instance *inst) {
    if (before_initialization(inst)) model_release_state(&inst->data.p, inst->data.s);
}

/* True when every Real output is a finite number. */
static bool outputs_finite(const Instance *inst) {
#define FINITE_CHECK(vr, type, name, caus, var, init, unit, start, lo, hi, member, desc)        \
    if (!isfinite(FIELD(member))) return false;
#define VAR(vr, type, ...) ONLY_REAL_##type(FINITE_CHECK(vr, type, __VA_ARGS__))
#include "variables.h"
#undef VAR
#undef FINITE_CHECK
    return true;
}

/* Brings the cached outputs up to date; an error (logged) where they would not be finite,
 * e.g. with the spider on a line anchor, where the line directions are undefined. */
static Status refresh_outputs(Instance *inst) {
    InstanceData *d = &inst->data;
    if (d->outputsValid) return STATUS_OK;
    sync_release_state(inst);
    model_outputs(&d->p, &d->d, &d->u, d->s, held(inst), &d->o);
    if (!outputs_finite(inst)) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "the outputs are undefined at x = %g m, y = %g m: the spider sits on a line "
                     "anchor (move release.x0/release.y0 or the state inside the web)",
                     d->s[IX], d->s[IY]);
        return STATUS_ERROR;
    }
    d->outputsValid = true;
    return STATUS_OK;
}

Status instance_reset(Instance *inst) {
    const InstanceKind kind = inst->data.kind;
    memset(&inst->data, 0, sizeof inst->data);
    inst->data.kind = kind;
    set_start_values(inst);
    inst->data.d = model_derive(&inst->data.p);
    model_release_state(&inst->data.p, inst->data.s);
    inst->data.mode = MODE_INSTANTIATED;
    return STATUS_OK;
}

Status instance_setup_experiment(Instance *inst, double startTime, bool toleranceDefined,
                                 double tolerance) {
    if (!isfinite(startTime)) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "setupExperiment: startTime = %g is invalid: it must be finite", startTime);
        return STATUS_ERROR;
    }
    inst->data.startTime = startTime;
    inst->data.time = startTime;
    if (toleranceDefined) {
        if (isfinite(tolerance) && tolerance >= 1e-14 && tolerance <= 1e-2) {
            inst->data.p.tolerance = tolerance;
        } else {
            instance_log(inst, STATUS_WARNING, "logStatusWarning",
                         "the importer's tolerance %g is outside [1e-14, 1e-2]; "
                         "solver.tolerance = %g is used",
                         tolerance, inst->data.p.tolerance);
            return STATUS_WARNING;
        }
    }
    return STATUS_OK;
}

Status instance_enter_initialization(Instance *inst) {
    inst->data.outputsValid = false;
    inst->data.mode = MODE_INITIALIZATION;
    return STATUS_OK;
}

/* Absolute tolerances: the relative tolerance times a nominal size of each state. */
static void set_tolerances(InstanceData *d) {
    const double position = fmax(hypot(d->p.x0, d->p.y0), 1e-3 * d->p.radialRestLength);
    const double rate = sqrt((d->d.Kr + d->d.Kt) / d->p.mass);
    const double velocity = position * (rate > 0.0 ? rate : 1.0);
    const double energy = fmax(d->o.energyElastic, 0.5 * d->p.mass * velocity * velocity);
    const double nominal[N_STATES] = {position, velocity, position, velocity, energy};
    for (int i = 0; i < N_STATES; i++) d->absTol[i] = d->p.tolerance * nominal[i];
}

Status instance_exit_initialization(Instance *inst) {
    InstanceData *d = &inst->data;
    const char *problem = model_check_consistency(&d->p, &d->u);
    if (problem) return fail(inst, "invalid parameters: %s", problem);
    d->outputsValid = false;
    if (refresh_outputs(inst) != STATUS_OK) {
        inst->data.mode = MODE_ERROR;
        return STATUS_ERROR;
    }
    set_tolerances(d);
    memset(&d->solver, 0, sizeof d->solver);
    d->outputsValid = false;
    inst->data.mode = inst->data.kind == KIND_COSIMULATION ? MODE_STEP : MODE_EVENT;
    return STATUS_OK;
}

Status instance_terminate(Instance *inst) {
    inst->data.mode = MODE_TERMINATED;
    return STATUS_OK;
}

/* ---- variables --------------------------------------------------------------------------- */

static Status unknown_reference(Instance *inst, const char *type, unsigned vr) {
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "value reference %u is not a variable of type %s of this FMU "
                 "(see modelDescription.xml)",
                 vr, type);
    return STATUS_ERROR;
}

static Status check_settable(Instance *inst, const char *name, int settableModes) {
    if (settableModes == 0) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "%s is computed by the FMU and cannot be set", name);
        return STATUS_ERROR;
    }
    if (!(inst->data.mode & settableModes)) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "%s cannot be set in state %s: parameters are set before "
                     "exitInitializationMode (reset the FMU to change them)",
                     name, mode_name(inst->data.mode));
        return STATUS_ERROR;
    }
    return STATUS_OK;
}

static void after_set(Instance *inst, bool isParameter) {
    if (isParameter) inst->data.d = model_derive(&inst->data.p);
    inst->data.outputsValid = false;
}

/* Each accessor expands the table with one macro per type; the others expand to nothing. */
#define NOTHING(...)

#define RANGE_CHECK_REAL(name, unit, lo, hi)                                                    \
    if (!(value >= (lo) && value <= (hi))) {                                                    \
        instance_log(inst, STATUS_ERROR, "logStatusError",                                      \
                     "%s = %g is invalid: it must be a finite number in [%g, %g] %s", name,     \
                     value, (double)(lo), (double)(hi), unit);                                  \
        return STATUS_ERROR;                                                                    \
    }
#define RANGE_CHECK_INTEGER(name, unit, lo, hi)                                                 \
    if (value < (lo) || value > (hi)) {                                                         \
        instance_log(inst, STATUS_ERROR, "logStatusError",                                      \
                     "%s = %d is invalid: it must be an integer in [%d, %d]", name, value,       \
                     (int)(lo), (int)(hi));                                                     \
        return STATUS_ERROR;                                                                    \
    }
#define RANGE_CHECK_BOOLEAN(name, unit, lo, hi)

#define GET_CASE(vr, type, name, caus, var, init, unit, start, lo, hi, member, desc)            \
    case vr: *value = FIELD(member); return STATUS_OK;
#define SET_CASE(vr, type, name, caus, var, init, unit, start, lo, hi, member, desc)            \
    case vr: {                                                                                  \
        const Status st = check_settable(inst, name, SETTABLE_##caus);                         \
        if (st != STATUS_OK) return st;                                                         \
        RANGE_CHECK_##type(name, unit, lo, hi)                                                  \
        if (IS_INPUT_##caus) {                                                                  \
            InstanceData trial = inst->data;                                                    \
            const char *problem;                                                                \
            trial.member = value;                                                               \
            problem = model_check_inputs(&trial.p, &trial.u);                                   \
            if (problem) {                                                                      \
                instance_log(inst, STATUS_ERROR, "logStatusError", "%s = %g is refused: %s",    \
                             name, (double)value, problem);                                     \
                return STATUS_ERROR;                                                            \
            }                                                                                   \
        }                                                                                       \
        FIELD(member) = value;                                                                  \
        after_set(inst, IS_PARAMETER_##caus);                                                   \
        return STATUS_OK;                                                                       \
    }

Status instance_get_real(Instance *inst, unsigned vr, double *value) {
    if (refresh_outputs(inst) != STATUS_OK) return STATUS_ERROR;
    switch (vr) {
#define VAR(vr, type, ...) ONLY_REAL_##type(GET_CASE(vr, type, __VA_ARGS__))
#include "variables.h"
#undef VAR
    default: return unknown_reference(inst, "Real/Float64", vr);
    }
}

Status instance_set_real(Instance *inst, unsigned vr, double value) {
    switch (vr) {
#define VAR(vr, type, ...) ONLY_REAL_##type(SET_CASE(vr, type, __VA_ARGS__))
#include "variables.h"
#undef VAR
    default: return unknown_reference(inst, "Real/Float64", vr);
    }
}

Status instance_get_integer(Instance *inst, unsigned vr, int *value) {
    switch (vr) {
#define VAR(vr, type, ...) ONLY_INTEGER_##type(GET_CASE(vr, type, __VA_ARGS__))
#include "variables.h"
#undef VAR
    default: return unknown_reference(inst, "Integer/Int32", vr);
    }
}

Status instance_set_integer(Instance *inst, unsigned vr, int value) {
    switch (vr) {
#define VAR(vr, type, ...) ONLY_INTEGER_##type(SET_CASE(vr, type, __VA_ARGS__))
#include "variables.h"
#undef VAR
    default: return unknown_reference(inst, "Integer/Int32", vr);
    }
}

Status instance_get_boolean(Instance *inst, unsigned vr, bool *value) {
    if (refresh_outputs(inst) != STATUS_OK) return STATUS_ERROR;
    switch (vr) {
#define VAR(vr, type, ...) ONLY_BOOLEAN_##type(GET_CASE(vr, type, __VA_ARGS__))
#include "variables.h"
#undef VAR
    default: return unknown_reference(inst, "Boolean", vr);
    }
}

Status instance_set_boolean(Instance *inst, unsigned vr, bool value) {
    switch (vr) {
#define VAR(vr, type, ...) ONLY_BOOLEAN_##type(SET_CASE(vr, type, __VA_ARGS__))
#include "variables.h"
#undef VAR
    default: return unknown_reference(inst, "Boolean", vr);
    }
}

/* ---- co-simulation -------------------------------------------------------------------------- */

static void rhs(void *context, const double s[N_STATES], double ds[N_STATES]) {
    const InstanceData *d = context;
    model_derivatives(&d->p, &d->d, &d->u, s, ds);
}

static void events(void *context, const double s[N_STATES], double g[N_LINES]) {
    const InstanceData *d = context;
    model_stretches(&d->p, &d->u, s[IX], s[IY], g);
}

static const char *solver_failure(SolverStatus status) {
    switch (status) {
    case SOLVER_NOT_FINITE:
        return "the state became NaN or infinite (parameters far outside the physical range?)";
    case SOLVER_TOO_MANY_STEPS:
        return "the step needs more than 2e6 internal steps: use shorter communication steps";
    default:
        return "the step size fell below 1e-14 s: the error test cannot be met "
               "(loosen solver.tolerance or check the parameters)";
    }
}

Status instance_do_step(Instance *inst, double currentTime, double stepSize) {
    InstanceData *d = &inst->data;
    const double slack = 1e-9 * fmax(1.0, fabs(d->time));
    double t, s[N_STATES], tEnd;
    if (!isfinite(stepSize) || !(stepSize > 0.0)) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "doStep: communicationStepSize = %g is invalid: it must be a positive "
                     "finite number of seconds",
                     stepSize);
        return STATUS_ERROR;
    }
    if (!isfinite(currentTime) || fabs(currentTime - d->time) > slack) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "doStep: currentCommunicationPoint = %.17g does not match the FMU time "
                     "%.17g: steps must follow each other (use get/setFMUState to roll back)",
                     currentTime, d->time);
        return STATUS_ERROR;
    }
    tEnd = currentTime + stepSize;
    t = currentTime;
    memcpy(s, d->s, sizeof s);
    if (t < d->p.releaseTime) t = fmin(tEnd, d->p.releaseTime); /* the spider holds still */
    if (t < tEnd) {
        const SolverProblem problem = {rhs, events, d, d->p.tolerance,
                                       {d->absTol[0], d->absTol[1], d->absTol[2], d->absTol[3],
                                        d->absTol[4]}};
        const SolverStatus status = solver_advance(&problem, &d->solver, &t, s, tEnd);
        if (status != SOLVER_OK) {
            char detail[400];
            snprintf(detail, sizeof detail, "at t = %.9g s %s", t, solver_failure(status));
            return fail(inst, "doStep failed %s", detail);
        }
    }
    memcpy(d->s, s, sizeof s);
    d->time = tEnd;
    d->outputsValid = false;
    return STATUS_OK;
}

/* ---- model exchange ------------------------------------------------------------------------- */

static Status check_size(Instance *inst, const char *what, size_t n, size_t expected) {
    if (n == expected) return STATUS_OK;
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "%s: this FMU has %u of them, not %u", what, (unsigned)expected, (unsigned)n);
    return STATUS_ERROR;
}

Status instance_set_time(Instance *inst, double time) {
    if (!isfinite(time)) {
        instance_log(inst, STATUS_ERROR, "logStatusError", "setTime: time must be finite");
        return STATUS_ERROR;
    }
    inst->data.time = time;
    inst->data.outputsValid = false;
    return STATUS_OK;
}

Status instance_set_states(Instance *inst, const double *states, size_t n) {
    if (check_size(inst, "setContinuousStates: number of states", n, N_STATES)) return STATUS_ERROR;
    for (size_t i = 0; i < n; i++)
        if (!isfinite(states[i])) {
            instance_log(inst, STATUS_ERROR, "logStatusError",
                         "setContinuousStates: state %u is not finite", (unsigned)i);
            return STATUS_ERROR;
        }
    memcpy(inst->data.s, states, sizeof inst->data.s);
    inst->data.outputsValid = false;
    return STATUS_OK;
}

Status instance_get_states(Instance *inst, double *states, size_t n) {
    if (check_size(inst, "getContinuousStates: number of states", n, N_STATES)) return STATUS_ERROR;
    sync_release_state(inst);
    memcpy(states, inst->data.s, sizeof inst->data.s);
    return STATUS_OK;
}

Status instance_get_derivatives(Instance *inst, double *derivatives, size_t n) {
    if (check_size(inst, "getDerivatives: number of states", n, N_STATES)) return STATUS_ERROR;
    if (refresh_outputs(inst) != STATUS_OK) return STATUS_ERROR;
    if (held(inst)) {
        for (size_t i = 0; i < n; i++) derivatives[i] = 0.0;
        return STATUS_OK;
    }
    model_derivatives(&inst->data.p, &inst->data.d, &inst->data.u, inst->data.s, derivatives);
    return STATUS_OK;
}

Status instance_get_event_indicators(Instance *inst, double *indicators, size_t n) {
    if (check_size(inst, "getEventIndicators: number of indicators", n, N_LINES))
        return STATUS_ERROR;
    sync_release_state(inst);
    model_stretches(&inst->data.p, &inst->data.u, inst->data.s[IX], inst->data.s[IY], indicators);
    return STATUS_OK;
}

Status instance_get_nominals(Instance *inst, double *nominals, size_t n) {
    if (check_size(inst, "getNominalsOfContinuousStates: number of states", n, N_STATES))
        return STATUS_ERROR;
    for (size_t i = 0; i < n; i++)
        nominals[i] = inst->data.absTol[i] > 0.0 ? inst->data.absTol[i] / inst->data.p.tolerance : 1.0;
    return STATUS_OK;
}

bool instance_next_time_event(const Instance *inst, double *time) {
    if (!held(inst)) return false;
    *time = inst->data.p.releaseTime;
    return true;
}

/* ---- directional derivatives ---------------------------------------------------------------- */

enum { VR_INPUT0 = 200, VR_STATE0 = 300, VR_DERIVATIVE0 = 400, VR_AX = 310, VR_AY = 311,
       VR_POWER = 352, N_INPUTS = 3 };

/* Row of the Jacobian for an unknown: derivative index, or -1 - i for state i itself. */
static bool unknown_row(unsigned vr, int *row) {
    if (vr >= VR_DERIVATIVE0 && vr < VR_DERIVATIVE0 + N_STATES) *row = (int)(vr - VR_DERIVATIVE0);
    else if (vr >= VR_STATE0 && vr < VR_STATE0 + N_STATES) *row = -1 - (int)(vr - VR_STATE0);
    else if (vr == VR_AX) *row = IVX;
    else if (vr == VR_AY) *row = IVY;
    else if (vr == VR_POWER) *row = IEDISS;
    else return false;
    return true;
}

Status instance_directional_derivative(Instance *inst, const unsigned *unknowns, size_t nUnknown,
                                       const unsigned *knowns, size_t nKnown,
                                       const double *seed, double *sensitivity) {
    InstanceData *d = &inst->data;
    double J[N_STATES][N_STATES], B[N_STATES][N_INPUTS];
    if (refresh_outputs(inst) != STATUS_OK) return STATUS_ERROR;
    model_jacobian(&d->p, &d->d, &d->u, d->s, J);
    model_input_jacobian(&d->p, &d->d, &d->u, d->s, B);
    for (size_t j = 0; j < nKnown; j++) {
        const unsigned k = knowns[j];
        if (!((k >= VR_STATE0 && k < VR_STATE0 + N_STATES) ||
              (k >= VR_INPUT0 && k < VR_INPUT0 + N_INPUTS))) {
            instance_log(inst, STATUS_ERROR, "logStatusError",
                         "getDirectionalDerivative: known %u is not a state or an input", k);
            return STATUS_ERROR;
        }
    }
    for (size_t i = 0; i < nUnknown; i++) {
        int row;
        double sum = 0.0;
        if (!unknown_row(unknowns[i], &row)) {
            instance_log(inst, STATUS_ERROR, "logStatusError",
                         "getDirectionalDerivative: unknown %u is not a derivative, a state, "
                         "an acceleration or the dissipated power",
                         unknowns[i]);
            return STATUS_ERROR;
        }
        for (size_t j = 0; j < nKnown; j++) {
            const unsigned k = knowns[j];
            const bool isState = k >= VR_STATE0;
            const int col = (int)(isState ? k - VR_STATE0 : k - VR_INPUT0);
            double partial;
            if (row < 0) partial = (isState && col == -1 - row) ? 1.0 : 0.0;
            else if (held(inst)) partial = 0.0;
            else partial = isState ? J[row][col] : B[row][col];
            sum += partial * seed[j];
        }
        sensitivity[i] = sum;
    }
    return STATUS_OK;
}

/* ---- FMU state --------------------------------------------------------------------------- */

typedef struct {
    char magic[8];
    unsigned version;
    unsigned size;
} StateHeader;

static const char STATE_MAGIC[8] = "SLWEB01";

Status instance_get_state(Instance *inst, void **state) {
    InstanceData *copy = *state ? *state : inst->allocate(1, sizeof *copy);
    if (!copy) return fail(inst, "%s: out of memory", "getFMUState");
    memcpy(copy, &inst->data, sizeof *copy);
    *state = copy;
    return STATUS_OK;
}

Status instance_set_state(Instance *inst, const void *state) {
    if (!state) {
        instance_log(inst, STATUS_ERROR, "logStatusError", "setFMUState: the state is NULL");
        return STATUS_ERROR;
    }
    if (((const InstanceData *)state)->kind != inst->data.kind) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "setFMUState: the state was taken from a %s instance, this is a %s one",
                     ((const InstanceData *)state)->kind == KIND_COSIMULATION ? "Co-Simulation"
                                                                             : "Model Exchange",
                     inst->data.kind == KIND_COSIMULATION ? "Co-Simulation" : "Model Exchange");
        return STATUS_ERROR;
    }
    memcpy(&inst->data, state, sizeof inst->data);
    return STATUS_OK;
}

Status instance_free_state(Instance *inst, void **state) {
    if (state && *state) {
        inst->freeMemory(*state);
        *state = NULL;
    }
    return STATUS_OK;
}

size_t instance_serialized_size(void) { return sizeof(StateHeader) + sizeof(InstanceData); }

Status instance_serialize(Instance *inst, const void *state, char *buffer, size_t size) {
    StateHeader header;
    if (!state || !buffer || size < instance_serialized_size()) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "serializeFMUState: needs a state and a buffer of %u bytes",
                     (unsigned)instance_serialized_size());
        return STATUS_ERROR;
    }
    memset(&header, 0, sizeof header);
    memcpy(header.magic, STATE_MAGIC, sizeof header.magic);
    header.version = 1;
    header.size = (unsigned)sizeof(InstanceData);
    memcpy(buffer, &header, sizeof header);
    memcpy(buffer + sizeof header, state, sizeof(InstanceData));
    {   /* the cached outputs are not part of a serialised state: they are recomputed */
        const bool noCache = false;
        memcpy(buffer + sizeof header + offsetof(InstanceData, outputsValid), &noCache,
               sizeof noCache);
    }
    return STATUS_OK;
}

/* A deserialised state must hold valid booleans and values the setters would accept. */
static const char *invalid_state(const char *raw) {
    const unsigned char *bytes = (const unsigned char *)raw;
    const size_t boolOffsets[] = {
        offsetof(InstanceData, p.trueTensionDirection), offsetof(InstanceData, p.dragOpposesVelocity),
        offsetof(InstanceData, p.signedQuadraticDrag), offsetof(InstanceData, o.tautRadial1),
        offsetof(InstanceData, o.tautRadial2), offsetof(InstanceData, o.tautTension),
        offsetof(InstanceData, outputsValid)};
    InstanceData data, *d = &data;
    for (size_t i = 0; i < sizeof boolOffsets / sizeof boolOffsets[0]; i++)
        if (bytes[boolOffsets[i]] > 1) return "a boolean field holds neither 0 nor 1";
    memcpy(&data, raw, sizeof data);
    for (int i = 0; i < N_STATES; i++)
        if (!isfinite(d->s[i]) || !isfinite(d->absTol[i])) return "a state is not finite";
    if (!isfinite(d->time) || !isfinite(d->startTime) || !isfinite(d->solver.hNext) ||
        d->solver.hNext < 0.0)
        return "the time or the solver's step is not valid";
    if (d->kind != KIND_COSIMULATION && d->kind != KIND_MODEL_EXCHANGE)
        return "the instance kind is neither Co-Simulation nor Model Exchange";
    if (d->mode != MODE_INSTANTIATED && d->mode != MODE_INITIALIZATION && d->mode != MODE_STEP &&
        d->mode != MODE_EVENT && d->mode != MODE_CONTINUOUS && d->mode != MODE_TERMINATED &&
        d->mode != MODE_ERROR)
        return "the call-sequence state is not valid";
    if (d->mode & MODES_INITIALIZED)
        for (int i = 0; i < N_STATES; i++)
            if (!(d->absTol[i] > 0.0)) return "a solver tolerance is not positive";
    if (d->outputsValid) return "it claims cached outputs, which serializeFMUState never writes";
#define CHECK_REAL(name, lo, hi, member)                                                        \
    if (!(d->member >= (lo) && d->member <= (hi))) return name " is out of its range";
#define CHECK_INTEGER(name, lo, hi, member)                                                     \
    if (d->member < (lo) || d->member > (hi)) return name " is out of its range";
#define CHECK_BOOLEAN(name, lo, hi, member)
#define CHECK_NONE_REAL(name, lo, hi, member)
#define CHECK_NONE_INTEGER(name, lo, hi, member)
#define CHECK_NONE_BOOLEAN(name, lo, hi, member)
#define CHECKED_PARAMETER(type) CHECK_##type
#define CHECKED_INPUT(type) CHECK_##type
#define CHECKED_CALCULATED(type) CHECK_NONE_##type
#define CHECKED_OUTPUT(type) CHECK_NONE_##type
#define CHECKED_LOCAL(type) CHECK_NONE_##type
#define CHECKED_INDEPENDENT(type) CHECK_NONE_##type
#define VAR(vr, type, name, caus, var, init, unit, start, lo, hi, member, desc)                 \
    CHECKED_##caus(type)(name, lo, hi, member)
#include "variables.h"
#undef VAR
    {
        const ModelDerived fresh = model_derive(&d->p);
        if (memcmp(&fresh, &d->d, sizeof fresh) != 0)
            return "its derived coefficients do not follow from its parameters";
    }
    return NULL;
}

Status instance_deserialize(Instance *inst, const char *buffer, size_t size, void **state) {
    StateHeader header;
    const char *problem;
    InstanceData *copy;
    if (!buffer || !state || size != instance_serialized_size()) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "deserializeFMUState: expected %u bytes from serializeFMUState, got %u",
                     (unsigned)instance_serialized_size(), (unsigned)size);
        return STATUS_ERROR;
    }
    memcpy(&header, buffer, sizeof header);
    if (memcmp(header.magic, STATE_MAGIC, sizeof header.magic) != 0 || header.version != 1 ||
        header.size != sizeof(InstanceData)) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "deserializeFMUState: the bytes are not a state of this FMU version");
        return STATUS_ERROR;
    }
    problem = invalid_state(buffer + sizeof header);
    if (problem) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "deserializeFMUState: the state is corrupt: %s", problem);
        return STATUS_ERROR;
    }
    copy = *state ? *state : inst->allocate(1, sizeof *copy);
    if (!copy) return fail(inst, "%s: out of memory", "deserializeFMUState");
    memcpy(copy, buffer + sizeof header, sizeof *copy);
    *state = copy;
    return STATUS_OK;
}
