/* Version-independent FMU instance, shared by every model: the variable table, call-sequence
 * checks, logging, the FMU state. What differs between models goes through the fmu_model_*
 * hooks of instance.h. */
#include "instance.h"

#include <limits.h>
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
                       InstanceLogger emit, void *loggerEnvironment, LoggerFunction loggerFunction) {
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
    inst->logCategories = loggingOn ? LOG_ALL : 0u;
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

/* The log categories by name, in the order of their LogCategory bits. */
static const char *const LOG_CATEGORY_NAMES[] = {"logEvents", "logStatusWarning",
                                                 "logStatusDiscard", "logStatusError"};
enum { N_LOG_CATEGORIES = sizeof LOG_CATEGORY_NAMES / sizeof LOG_CATEGORY_NAMES[0] };

/* The LogCategory bit of a category name, or 0 if the FMU has no such category. */
static unsigned log_category(const char *name) {
    for (unsigned k = 0; name && k < N_LOG_CATEGORIES; k++)
        if (strcmp(name, LOG_CATEGORY_NAMES[k]) == 0) return 1u << k;
    return 0u;
}

void instance_log(Instance *inst, Status status, const char *category, const char *format, ...) {
    char message[768];
    va_list args;
    if (!inst || !inst->emit || !inst->loggerFunction) return;
    if (!(inst->logCategories & log_category(category))) return;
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

bool instance_refuse_call(Instance *inst, const char *function) {
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "%s must not be called in state %s (FMI call sequence)", function,
                 mode_name(inst->data.mode));
    return false;
}

Status instance_set_debug_logging(Instance *inst, const char *function, bool loggingOn,
                                  size_t nCategories, const char *const categories[]) {
    unsigned named = nCategories == 0 ? LOG_ALL : 0u;
    if (nCategories > 0 && !categories)
        return instance_null_argument(inst, function, "categories (nCategories > 0)");
    for (size_t i = 0; i < nCategories; i++) {
        const unsigned bit = log_category(categories[i]);
        if (!bit) {
            instance_log(inst, STATUS_ERROR, "logStatusError",
                         "%s: unknown log category '%s' (known: logEvents logStatusWarning "
                         "logStatusDiscard logStatusError)",
                         function, categories[i] ? categories[i] : "(null)");
            return STATUS_ERROR;
        }
        named |= bit;
    }
    inst->logCategories = loggingOn ? inst->logCategories | named : inst->logCategories & ~named;
    return STATUS_OK;
}

bool instance_kind_is(Instance *inst, InstanceKind wanted, const char *function) {
    if (inst->data.kind == wanted) return true;
    instance_log(inst, STATUS_ERROR, "logStatusError", "%s: the instance was created for %s",
                 function, wanted == KIND_COSIMULATION ? "Model Exchange" : "Co-Simulation");
    return false;
}

Status instance_null_argument(Instance *inst, const char *function, const char *argument) {
    instance_log(inst, STATUS_ERROR, "logStatusError", "%s: %s must not be NULL", function,
                 argument);
    return STATUS_ERROR;
}


Status instance_fail(Instance *inst, const char *format, const char *detail) {
    instance_log(inst, STATUS_ERROR, "logStatusError", format, detail);
    return STATUS_ERROR;
}

/* ---- life cycle --------------------------------------------------------------------------- */

/* Which causalities fmu_model_update_outputs computes (the others are set, range-checked, or
 * follow from parameters in their ranges). */
#define COMPUTED_PARAMETER 0
#define COMPUTED_INPUT 0
#define COMPUTED_CALCULATED 0
#define COMPUTED_OUTPUT 1
#define COMPUTED_LOCAL 1
#define COMPUTED_INDEPENDENT 0

bool instance_outputs_finite(const Instance *inst) {
#define FINITE_CHECK(vr, type, name, caus, var, init, unit, start, lo, hi, member, desc)        \
    if (COMPUTED_##caus && !isfinite(FIELD(member))) return false;
#define VAR(vr, type, ...) ONLY_REAL_##type(FINITE_CHECK(vr, type, __VA_ARGS__))
#include "variables.h"
#undef VAR
#undef FINITE_CHECK
    return true;
}

Status instance_refresh_outputs(Instance *inst) {
    if (inst->data.outputsValid) return STATUS_OK;
    if (fmu_model_update_outputs(inst) != STATUS_OK) return STATUS_ERROR;
    inst->data.outputsValid = true;
    return STATUS_OK;
}

Status instance_reset(Instance *inst) {
    const InstanceKind kind = inst->data.kind;
    memset(&inst->data, 0, sizeof inst->data);
    inst->data.kind = kind;
    set_start_values(inst);
    fmu_model_reset(&inst->data);
    inst->data.mode = MODE_INSTANTIATED;
    return STATUS_OK;
}

Status instance_setup_experiment(Instance *inst, double startTime, bool toleranceDefined,
                                 double tolerance, bool stopTimeDefined, double stopTime) {
    if (!isfinite(startTime)) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "setupExperiment: startTime = %g is invalid: it must be finite", startTime);
        return STATUS_ERROR;
    }
    if (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime)) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "setupExperiment: stopTime = %g is invalid: it must be a finite time at or "
                     "after startTime = %g (or leave it undefined)",
                     stopTime, startTime);
        return STATUS_ERROR;
    }
    inst->data.startTime = startTime;
    inst->data.time = startTime;
    inst->data.stopTimeDefined = stopTimeDefined;
    inst->data.stopTime = stopTimeDefined ? stopTime : 0.0;
    return toleranceDefined ? fmu_model_set_tolerance(inst, tolerance) : STATUS_OK;
}

/* An error (logged) where a doStep would end at tEnd past a defined stop time. */
static Status check_stop_time(Instance *inst, double tEnd) {
    const InstanceData *d = &inst->data;
    if (!d->stopTimeDefined || !(tEnd > d->stopTime + instance_time_slack(d->stopTime)))
        return STATUS_OK;
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "doStep: the step would end at t = %.17g s, past stopTime = %.17g s, and "
                 "computing past the stop time the importer defined is an error: end the step at "
                 "stopTime, or define a later one",
                 tEnd, d->stopTime);
    return STATUS_ERROR;
}

Status instance_enter_initialization(Instance *inst) {
    inst->data.outputsValid = false;
    inst->data.mode = MODE_INITIALIZATION;
    return STATUS_OK;
}

Status instance_exit_initialization(Instance *inst) {
    inst->data.outputsValid = false;
    if (fmu_model_exit_initialization(inst) != STATUS_OK) return STATUS_ERROR;
    inst->data.initialized = true;
    inst->data.outputsValid = false;
    inst->data.mode = inst->data.kind == KIND_COSIMULATION ? MODE_STEP : MODE_EVENT;
    return STATUS_OK;
}

Status instance_enter_event_mode(Instance *inst) {
    inst->data.mode = MODE_EVENT;
    inst->data.outputsValid = false;
    return STATUS_OK;
}

Status instance_enter_continuous_time_mode(Instance *inst) {
    inst->data.outputsValid = false;
    if (instance_refresh_outputs(inst) != STATUS_OK) return STATUS_ERROR;
    inst->data.mode = MODE_CONTINUOUS;
    inst->data.outputsValid = false;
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
    if (isParameter) fmu_model_parameters_changed(&inst->data);
    inst->data.outputsValid = false;
}

/* Where the variables of each type live, for the getters: indexed by value reference + 1, the
 * offset of the member in InstanceData + 1, or 0 where no variable of the type has the reference
 * (entry 0 is no reference: it keeps the initializer valid for a model without variables of the
 * type). A lookup, not a switch: a get of many variables costs no indirect jump per value. */
#define OFFSET_ENTRY(vr, type, name, caus, var, init, unit, start, lo, hi, member, desc)        \
    [(vr) + 1] = offsetof(InstanceData, member) + 1,
static const size_t REAL_AT[] = {
    0,
#define VAR(vr, type, ...) ONLY_REAL_##type(OFFSET_ENTRY(vr, type, __VA_ARGS__))
#include "variables.h"
#undef VAR
};
static const size_t INTEGER_AT[] = {
    0,
#define VAR(vr, type, ...) ONLY_INTEGER_##type(OFFSET_ENTRY(vr, type, __VA_ARGS__))
#include "variables.h"
#undef VAR
};
static const size_t BOOLEAN_AT[] = {
    0,
#define VAR(vr, type, ...) ONLY_BOOLEAN_##type(OFFSET_ENTRY(vr, type, __VA_ARGS__))
#include "variables.h"
#undef VAR
};
#undef OFFSET_ENTRY

/* Which value references fmu_model_update_outputs computes, of every type (value references
 * are unique across types, as FMI 3 requires), indexed as REAL_AT by value reference + 1. */
#define COMPUTED_ENTRY(vr, type, name, caus, var, init, unit, start, lo, hi, member, desc)      \
    [(vr) + 1] = COMPUTED_##caus,
static const unsigned char COMPUTED_AT[] = {
    0,
#define VAR(vr, ...) COMPUTED_ENTRY(vr, __VA_ARGS__)
#include "variables.h"
#undef VAR
};
#undef COMPUTED_ENTRY

static bool any_computed(const unsigned *vr, size_t n) {
    for (size_t i = 0; i < n; i++)
        if (vr[i] < sizeof COMPUTED_AT - 1 && COMPUTED_AT[vr[i] + 1]) return true;
    return false;
}

/* The entry a table has for value reference vr (0: none), and the member of type T at an entry. */
#define OFFSET_AT(table, vr) ((vr) < sizeof table / sizeof table[0] - 1 ? table[(vr) + 1] : 0)
#define MEMBER(T, at) (*(const T *)((const char *)&inst->data + (at) - 1))

/* A getter's copy of the members vr[i..n) of type T into values[i..n), returning the error of
 * the first reference the table does not have. */
#define COPY_MEMBERS(table, T, typeName)                                                        \
    for (; i < n; i++) {                                                                        \
        const size_t at = OFFSET_AT(table, vr[i]);                                              \
        if (!at) return unknown_reference(inst, typeName, vr[i]);                               \
        values[i] = MEMBER(T, at);                                                              \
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

#define SET_CASE(vr, type, name, caus, var, init, unit, start, lo, hi, member, desc)            \
    case vr: {                                                                                  \
        const Status st =                                                                       \
            check_settable(inst, name, SETTABLE_##caus ? SETTABLE_##caus | SET_IN_ANY : 0);     \
        if (st != STATUS_OK) return st;                                                         \
        RANGE_CHECK_##type(name, unit, lo, hi)                                                  \
        if (IS_INPUT_##caus) {                                                                  \
            InstanceData trial = inst->data;                                                    \
            const char *problem;                                                                \
            trial.member = value;                                                               \
            problem = fmu_model_check_inputs(&trial);                                     \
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

#if MODEL_CONTINUOUS_STATES > 0
static const unsigned STATE_OUTPUTS[MODEL_CONTINUOUS_STATES] = {MODEL_STATE_OUTPUTS};
#endif

/* The state an output shows, where it shows one: it needs no evaluation of the other outputs. */
static const double *state_output(const Instance *inst, unsigned vr) {
#if MODEL_CONTINUOUS_STATES > 0
    if (inst->data.initialized)
        for (int i = 0; i < MODEL_CONTINUOUS_STATES; i++)
            if (STATE_OUTPUTS[i] == vr) return &inst->data.s[i];
#endif
    (void)inst;
    (void)vr;
    return NULL;
}

/* A get brings the cached outputs up to date before it reads them, whatever their type, where
 * it reads one of them: a get of parameters alone computes no output (and needs none to be
 * defined). */
static Status refresh_before_get(Instance *inst, const unsigned *vr, size_t n) {
    return any_computed(vr, n) ? instance_refresh_outputs(inst) : STATUS_OK;
}

Status instance_get_reals(Instance *inst, const unsigned *vr, size_t n, double *values) {
    size_t i = 0;
    if (!inst->data.outputsValid) /* states first need no refresh; the outputs repeat them */
        for (const double *state; i < n && (state = state_output(inst, vr[i])) != NULL; i++)
            values[i] = *state;
    if (refresh_before_get(inst, vr + i, n - i) != STATUS_OK) return STATUS_ERROR;
    COPY_MEMBERS(REAL_AT, double, "Real/Float64");
    return STATUS_OK;
}

/* A set of a Real variable; anyMode (~0) lifts the call-sequence check (SET_IN_ANY in
 * SET_CASE), 0 keeps it. */
static Status set_real(Instance *inst, unsigned vr, double value, int anyMode) {
    switch (vr) {
#define SET_IN_ANY anyMode
#define VAR(vr, type, ...) ONLY_REAL_##type(SET_CASE(vr, type, __VA_ARGS__))
#include "variables.h"
#undef VAR
#undef SET_IN_ANY
    default: return unknown_reference(inst, "Real/Float64", vr);
    }
}

Status instance_set_real(Instance *inst, unsigned vr, double value) {
    return set_real(inst, vr, value, 0);
}

Status instance_trial_set_real(Instance *inst, unsigned vr, double value) {
    return set_real(inst, vr, value, ~0);
}

Status instance_get_integers(Instance *inst, const unsigned *vr, size_t n, int *values) {
    size_t i = 0;
    if (refresh_before_get(inst, vr, n) != STATUS_OK) return STATUS_ERROR;
    COPY_MEMBERS(INTEGER_AT, int, "Integer/Int32");
    return STATUS_OK;
}

Status instance_set_integer(Instance *inst, unsigned vr, int value) {
    (void)value; /* a model may have no variables of this type */
    switch (vr) {
#define SET_IN_ANY 0
#define VAR(vr, type, ...) ONLY_INTEGER_##type(SET_CASE(vr, type, __VA_ARGS__))
#include "variables.h"
#undef VAR
#undef SET_IN_ANY
    default: return unknown_reference(inst, "Integer/Int32", vr);
    }
}

Status instance_get_booleans(Instance *inst, const unsigned *vr, size_t n, bool *values) {
    size_t i = 0;
    if (refresh_before_get(inst, vr, n) != STATUS_OK) return STATUS_ERROR;
    COPY_MEMBERS(BOOLEAN_AT, bool, "Boolean");
    return STATUS_OK;
}

Status instance_set_boolean(Instance *inst, unsigned vr, bool value) {
    (void)value; /* a model may have no variables of this type */
    switch (vr) {
#define SET_IN_ANY 0
#define VAR(vr, type, ...) ONLY_BOOLEAN_##type(SET_CASE(vr, type, __VA_ARGS__))
#include "variables.h"
#undef VAR
#undef SET_IN_ANY
    default: return unknown_reference(inst, "Boolean", vr);
    }
}

/* ---- co-simulation -------------------------------------------------------------------------- */

Status instance_do_step(Instance *inst, double currentTime, double stepSize) {
    InstanceData *d = &inst->data;
    const double slack = instance_time_slack(d->time);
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
    if (check_stop_time(inst, currentTime + stepSize) != STATUS_OK)
        return STATUS_ERROR;
    {
        const Status status = fmu_model_do_step(inst, currentTime, currentTime + stepSize);
        if (status != STATUS_OK) return status; /* Discard: still at the communication point */
    }
    d->time = currentTime + stepSize;
    d->outputsValid = false;
    return STATUS_OK;
}

/* ---- FMU state --------------------------------------------------------------------------- */

static const char STATE_MAGIC[8] = MODEL_STATE_MAGIC;
/* Layout of a serialised state (every number little-endian):
 *   magic (8 bytes) | format version (u32) | FMI version (u32) | payload size (u32) | payload |
 *   CRC-32 (IEEE 802.3, u32) of everything before it.
 * The payload: time, startTime, stopTime, stopTimeDefined, initialized, call-sequence state,
 * instance kind, every parameter and input of the table in table order, then the model's fields
 * (fmu_model_state_fields). */
enum { STATE_FORMAT = 3, STATE_HEADER = 20, STATE_TRAILER = 4 };

static void codec_bytes(StateCodec *codec, unsigned char *value, size_t n) {
    if (codec->reading) {
        if (codec->at + n > codec->size) {
            codec->invalid = true;
            memset(value, 0, n);
            return;
        }
        memcpy(value, codec->bytes + codec->at, n);
    } else if (codec->bytes) {
        memcpy(codec->bytes + codec->at, value, n);
    }
    codec->at += n;
}

/* An unsigned integer of n bytes, least significant first. */
static void codec_unsigned(StateCodec *codec, unsigned long long *value, size_t n) {
    unsigned char b[8];
    for (size_t i = 0; i < n; i++) b[i] = (unsigned char)(*value >> (8 * i));
    codec_bytes(codec, b, n);
    if (codec->reading) {
        *value = 0;
        for (size_t i = 0; i < n; i++) *value |= (unsigned long long)b[i] << (8 * i);
    }
}

void codec_double(StateCodec *codec, double *value) {
    unsigned long long bits;
    memcpy(&bits, value, sizeof bits);
    codec_unsigned(codec, &bits, 8);
    if (codec->reading) memcpy(value, &bits, sizeof bits);
}

/* A signed integer of n bytes in two's complement. */
static long long codec_signed(StateCodec *codec, long long value, size_t n) {
    unsigned long long bits = (unsigned long long)value;
    codec_unsigned(codec, &bits, n);
    if (codec->reading && n < 8 && (bits >> (8 * n - 1)) & 1u) bits |= ~0ULL << (8 * n);
    return bits > (unsigned long long)LLONG_MAX ? -(long long)(~bits) - 1 : (long long)bits;
}

void codec_int(StateCodec *codec, int *value) {
    const long long v = codec_signed(codec, *value, 4);
    if (codec->reading) *value = (int)v;
}

void codec_long(StateCodec *codec, long *value) {
    const long long v = codec_signed(codec, *value, 8);
    if (codec->reading) {
        if (v < LONG_MIN || v > LONG_MAX) codec->invalid = true;
        else *value = (long)v;
    }
}

void codec_bool(StateCodec *codec, bool *value) {
    unsigned char b = *value ? 1 : 0;
    codec_bytes(codec, &b, 1);
    if (codec->reading) {
        if (b > 1) codec->invalid = true;
        *value = b == 1;
    }
}

#define CODEC_REAL(member) codec_double(codec, &d->member);
#define CODEC_INTEGER(member) codec_int(codec, &d->member);
#define CODEC_BOOLEAN(member) codec_bool(codec, &d->member);
#define CODEC_NONE(member)
#define CODED_PARAMETER(type) CODEC_##type
#define CODED_INPUT(type) CODEC_##type
#define CODED_CALCULATED(type) CODEC_NONE
#define CODED_OUTPUT(type) CODEC_NONE
#define CODED_LOCAL(type) CODEC_NONE
#define CODED_INDEPENDENT(type) CODEC_NONE

static void state_payload(InstanceData *d, StateCodec *codec) {
    int mode = (int)d->mode, kind = (int)d->kind;
    codec_double(codec, &d->time);
    codec_double(codec, &d->startTime);
    codec_double(codec, &d->stopTime);
    codec_bool(codec, &d->stopTimeDefined);
    codec_bool(codec, &d->initialized);
    codec_int(codec, &mode);
    codec_int(codec, &kind);
    d->mode = (Mode)mode;
    d->kind = (InstanceKind)kind;
#define VAR(vr, type, name, caus, var, init, unit, start, lo, hi, member, desc)                     CODED_##caus(type)(member)
#include "variables.h"
#undef VAR
    fmu_model_state_fields(d, codec);
}

/* CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320), bit by bit: states are small. */
static unsigned long crc32_of(const unsigned char *bytes, size_t n) {
    unsigned long crc = 0xFFFFFFFFUL;
    for (size_t i = 0; i < n; i++) {
        crc ^= bytes[i];
        for (int k = 0; k < 8; k++) crc = (crc >> 1) ^ (0xEDB88320UL & (0UL - (crc & 1UL)));
    }
    return crc ^ 0xFFFFFFFFUL;
}

static size_t payload_size(void) {
    InstanceData dummy;
    StateCodec counter = {NULL, 0, 0, false, false};
    memset(&dummy, 0, sizeof dummy);
    state_payload(&dummy, &counter);
    return counter.at;
}

Status instance_get_state(Instance *inst, void **state) {
    InstanceData *copy = *state ? *state : inst->allocate(1, sizeof *copy);
    if (!copy) return instance_fail(inst, "%s: out of memory", "getFMUState");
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

size_t instance_serialized_size(Instance *inst) {
    (void)inst;
    return STATE_HEADER + payload_size() + STATE_TRAILER;
}

Status instance_serialize(Instance *inst, const void *state, char *buffer, size_t size) {
    const size_t total = instance_serialized_size(inst);
    unsigned char *out = (unsigned char *)buffer;
    if (!state || !buffer || size < total) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "serializeFMUState: needs a state and a buffer of %u bytes",
                     (unsigned)total);
        return STATUS_ERROR;
    }
    {
        InstanceData data = *(const InstanceData *)state;
        StateCodec codec = {out, total, 0, false, false};
        unsigned long long format = STATE_FORMAT, fmi = (unsigned long long)inst->fmiVersion,
                           payload = total - STATE_HEADER - STATE_TRAILER, crc;
        codec_bytes(&codec, (unsigned char *)STATE_MAGIC, sizeof STATE_MAGIC);
        codec_unsigned(&codec, &format, 4);
        codec_unsigned(&codec, &fmi, 4);
        codec_unsigned(&codec, &payload, 4);
        state_payload(&data, &codec);
        crc = crc32_of(out, codec.at);
        codec_unsigned(&codec, &crc, 4);
    }
    return STATUS_OK;
}

/* A decoded state must hold values the setters would accept. */
static const char *invalid_state(const InstanceData *d) {
    if (!isfinite(d->time) || !isfinite(d->startTime) || !isfinite(d->stopTime))
        return "the time is not valid";
    if (d->initialized != !(d->mode & (MODE_INSTANTIATED | MODE_INITIALIZATION)) &&
        !(d->mode & (MODE_TERMINATED | MODE_ERROR)))
        return "the call-sequence state does not fit the initialization";
    if (d->kind != KIND_COSIMULATION && d->kind != KIND_MODEL_EXCHANGE)
        return "the instance kind is neither Co-Simulation nor Model Exchange";
    if (d->mode != MODE_INSTANTIATED && d->mode != MODE_INITIALIZATION && d->mode != MODE_STEP &&
        d->mode != MODE_EVENT && d->mode != MODE_CONTINUOUS && d->mode != MODE_TERMINATED &&
        d->mode != MODE_ERROR)
        return "the call-sequence state is not valid";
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
    return fmu_model_invalid_state(d);
}

static Status refuse_bytes(Instance *inst, const char *why) {
    instance_log(inst, STATUS_ERROR, "logStatusError", "deserializeFMUState: %s", why);
    return STATUS_ERROR;
}

Status instance_deserialize(Instance *inst, const char *buffer, size_t size, void **state) {
    const size_t total = instance_serialized_size(inst);
    const unsigned char *in = (const unsigned char *)buffer;
    unsigned long long format = 0, fmi = 0, payload = 0, crc;
    unsigned char magic[sizeof STATE_MAGIC];
    InstanceData data;
    StateCodec codec = {(unsigned char *)in, size, 0, true, false};
    const char *problem;
    InstanceData *copy;
    if (!buffer || !state || size != total) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "deserializeFMUState: expected %u bytes from serializeFMUState, got %u",
                     (unsigned)total, (unsigned)size);
        return STATUS_ERROR;
    }
    codec_bytes(&codec, magic, sizeof magic);
    codec_unsigned(&codec, &format, 4);
    codec_unsigned(&codec, &fmi, 4);
    codec_unsigned(&codec, &payload, 4);
    if (memcmp(magic, STATE_MAGIC, sizeof magic) != 0)
        return refuse_bytes(inst, "the bytes are not a serialized state of this model");
    if (format != STATE_FORMAT || payload != total - STATE_HEADER - STATE_TRAILER)
        return refuse_bytes(inst, "the state was serialized in another format version of this "
                                  "FMU");
    if (fmi != (unsigned long long)inst->fmiVersion) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "deserializeFMUState: the state was serialized by the FMI %u FMU; this is "
                     "the FMI %u FMU",
                     (unsigned)fmi, (unsigned)inst->fmiVersion);
        return STATUS_ERROR;
    }
    crc = (unsigned long long)in[size - 4] | (unsigned long long)in[size - 3] << 8 |
          (unsigned long long)in[size - 2] << 16 | (unsigned long long)in[size - 1] << 24;
    if (crc != crc32_of(in, size - STATE_TRAILER))
        return refuse_bytes(inst, "the checksum (CRC-32) does not match: the bytes were changed "
                                  "after serializeFMUState");
    data = inst->data;
    state_payload(&data, &codec);
    if (codec.invalid) return refuse_bytes(inst, "the state is corrupt: a boolean is neither 0 "
                                                 "nor 1");
    data.outputsValid = false;
    fmu_model_parameters_changed(&data);
    problem = invalid_state(&data);
    if (problem) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "deserializeFMUState: the state is corrupt: %s", problem);
        return STATUS_ERROR;
    }
    copy = *state ? *state : inst->allocate(1, sizeof *copy);
    if (!copy) return instance_fail(inst, "%s: out of memory", "deserializeFMUState");
    *copy = data;
    *state = copy;
    return STATUS_OK;
}

/* ---- what a model may leave out ------------------------------------------------------------- */

#if !MODEL_HAS_MODEL_EXCHANGE || !MODEL_HAS_DIRECTIONAL_DERIVATIVES
static Status not_provided(Instance *inst, const char *function, const char *why) {
    instance_log(inst, STATUS_ERROR, "logStatusError", "%s: not provided by this FMU (%s)",
                 function, why);
    return STATUS_ERROR;
}
#endif

#if !MODEL_HAS_MODEL_EXCHANGE
/* A Co-Simulation-only model: fmi*Instantiate never creates a Model Exchange instance of it, and
 * the Model Exchange functions refuse. */
#define CO_SIMULATION_ONLY "it is for Co-Simulation only"

Status instance_set_time(Instance *inst, double time) {
    (void)time;
    return not_provided(inst, "setTime", CO_SIMULATION_ONLY);
}

Status instance_set_states(Instance *inst, const double *states, size_t n) {
    (void)states;
    (void)n;
    return not_provided(inst, "setContinuousStates", CO_SIMULATION_ONLY);
}

Status instance_get_states(Instance *inst, double *states, size_t n) {
    (void)states;
    (void)n;
    return not_provided(inst, "getContinuousStates", CO_SIMULATION_ONLY);
}

Status instance_get_derivatives(Instance *inst, double *derivatives, size_t n) {
    (void)derivatives;
    (void)n;
    return not_provided(inst, "getDerivatives", CO_SIMULATION_ONLY);
}

Status instance_get_event_indicators(Instance *inst, double *indicators, size_t n) {
    (void)indicators;
    (void)n;
    return not_provided(inst, "getEventIndicators", CO_SIMULATION_ONLY);
}

Status instance_get_nominals(Instance *inst, double *nominals, size_t n) {
    (void)nominals;
    (void)n;
    return not_provided(inst, "getNominalsOfContinuousStates", CO_SIMULATION_ONLY);
}

bool instance_next_time_event(const Instance *inst, double *time) {
    (void)inst;
    (void)time;
    return false;
}
#endif

#if !MODEL_HAS_DIRECTIONAL_DERIVATIVES
Status instance_directional_derivative(Instance *inst, const unsigned *unknowns, size_t nUnknown,
                                       const unsigned *knowns, size_t nKnown,
                                       const double *seed, double *sensitivity) {
    (void)unknowns;
    (void)nUnknown;
    (void)knowns;
    (void)nKnown;
    (void)seed;
    (void)sensitivity;
    return not_provided(inst, "getDirectionalDerivative", "providesDirectionalDerivative is false");
}
#endif
