/* FMI 2.0 glue: Co-Simulation and Model Exchange in one binary, onto instance.h. With
 * FMI2_FUNCTION_PREFIX defined every function carries the prefix (fmu_prefix.h). */
#include <math.h>
#include <string.h>

#include "fmi2Functions.h"
#include "instance.h"

#include "guid.h"

#define INSTANCE(c) ((Instance *)(c))

/* Every entry point starts here: a NULL instance is an error, never a crash. */
#define ENTER(function, modes)                                                                  \
    Instance *inst = INSTANCE(c);                                                               \
    if (!inst) return fmi2Error;                                                                \
    if (!instance_allowed(inst, function, modes)) return fmi2Error

static fmi2Status to_fmi2(Status s) { return (fmi2Status)s; }

static void emit(void *environment, LoggerFunction loggerFunction, const char *instanceName, Status status,
                 const char *category, const char *message) {
    const fmi2CallbackLogger logger = (fmi2CallbackLogger)loggerFunction;
    logger(environment, instanceName, (fmi2Status)status, category, message);
}

/* The FMI 2 allocator (calloc-like) and deallocator, or NULL for the C library's. */
static void *(*allocator_of(const fmi2CallbackFunctions *f))(size_t, size_t) {
    return f ? f->allocateMemory : NULL;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    const LoggerFunction logger = functions ? (LoggerFunction)functions->logger : NULL;
    void *env = functions ? functions->componentEnvironment : NULL;
    Instance *inst;
    (void)fmuResourceLocation;
    (void)visible;
    if (!instanceName) {
        if (logger)
            functions->logger(env, "", fmi2Error, "logStatusError",
                              "fmi2Instantiate: instanceName must not be NULL");
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, MODEL_GUID) != 0) {
        if (logger)
            functions->logger(env, instanceName ? instanceName : "", fmi2Error, "logStatusError",
                              "fmi2Instantiate: the GUID does not match this FMU's "
                              "modelDescription.xml (" MODEL_GUID ")");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation && (fmuType != fmi2ModelExchange || !MODEL_HAS_MODEL_EXCHANGE)) {
        if (logger)
            functions->logger(env, instanceName, fmi2Error, "logStatusError",
                              "fmi2Instantiate: fmuType is not one this FMU supports (see "
                              "modelDescription.xml)");
        return NULL;
    }
    inst = instance_new(instanceName, fmuType == fmi2CoSimulation ? KIND_COSIMULATION
                                                                  : KIND_MODEL_EXCHANGE,
                        loggingOn != fmi2False, allocator_of(functions),
                        functions ? functions->freeMemory : NULL, emit, env, logger);
    if (inst) inst->fmiVersion = 2;
    if (!inst && logger)
        functions->logger(env, instanceName, fmi2Error, "logStatusError",
                          "fmi2Instantiate: out of memory, or only one of allocateMemory and "
                          "freeMemory given");
    return inst;
}

void fmi2FreeInstance(fmi2Component c) { instance_free(INSTANCE(c)); }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    ENTER("fmi2SetDebugLogging", MODES_ANY_BUT_BROKEN);
    return to_fmi2(instance_set_debug_logging(inst, "fmi2SetDebugLogging", loggingOn != fmi2False,
                                                nCategories, categories));
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    ENTER("fmi2SetupExperiment", MODE_INSTANTIATED);
    (void)stopTimeDefined;
    (void)stopTime;
    return to_fmi2(instance_setup_experiment(inst, startTime, toleranceDefined != fmi2False,
                                             tolerance));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ENTER("fmi2EnterInitializationMode", MODE_INSTANTIATED);
    return to_fmi2(instance_enter_initialization(inst));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    ENTER("fmi2ExitInitializationMode", MODE_INITIALIZATION);
    return to_fmi2(instance_exit_initialization(inst));
}

fmi2Status fmi2Terminate(fmi2Component c) {
    ENTER("fmi2Terminate", MODE_STEP | MODE_EVENT | MODE_CONTINUOUS);
    return to_fmi2(instance_terminate(inst));
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = INSTANCE(c);
    if (!inst || inst->data.mode == MODE_FATAL) return fmi2Error;
    return to_fmi2(instance_reset(inst));
}

/* Get/set: the entry checks (call sequence, NULL arrays); each stops at the first failing value
 * reference. */
#define ARRAY_CHECKS(function, modes)                                                           \
    ENTER(function, modes);                                                                     \
    if (nvr > 0 && (!vr || !value)) {                                                           \
        instance_log(inst, STATUS_ERROR, "logStatusError",                                      \
                     function ": the value reference or value array is NULL");                  \
        return fmi2Error;                                                                       \
    }

/* A get changes no variable (it may only bring the cached outputs up to date), so it needs no
 * copy to roll back to; the instance reads the whole array in one call. */
#define GET_ARRAY(function, call)                                                               \
    ARRAY_CHECKS(function, GET_MODES)                                                           \
    return to_fmi2(call)

/* A set is all or nothing: a refused value leaves every variable as it was. */
#define SET_ARRAY(function, call)                                                               \
    ARRAY_CHECKS(function, SET_MODES)                                                           \
    {                                                                                           \
        const InstanceData before = inst->data;                                                 \
        for (size_t i = 0; i < nvr; i++) {                                                      \
            const Status st = call;                                                             \
            if (st != STATUS_OK) {                                                              \
                inst->data = before;                                                            \
                return to_fmi2(st);                                                             \
            }                                                                                   \
        }                                                                                       \
    }                                                                                           \
    return fmi2OK

/* getters are allowed in the Error state too, for debugging (FMI 2.0 section 4.2.4, FMI 3.0
 * section 4.2.4 and the Reference-FMUs' masks) */
#define GET_MODES (MODE_INITIALIZATION | MODES_INITIALIZED | MODE_ERROR)
#define SET_MODES (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP | MODE_EVENT | MODE_CONTINUOUS)

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    GET_ARRAY("fmi2GetReal", instance_get_reals(inst, vr, nvr, value));
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    GET_ARRAY("fmi2GetInteger", instance_get_integers(inst, vr, nvr, value));
}

/* FMI 2 Booleans are ints: read through a buffer of C booleans, a chunk at a time. */
static Status get_booleans(Instance *inst, const fmi2ValueReference *vr, size_t n,
                           fmi2Boolean *value) {
    enum { CHUNK = 64 };
    bool chunk[CHUNK];
    for (size_t i = 0; i < n; i += CHUNK) {
        const size_t m = n - i < CHUNK ? n - i : CHUNK;
        const Status st = instance_get_booleans(inst, vr + i, m, chunk);
        if (st != STATUS_OK) return st;
        for (size_t k = 0; k < m; k++) value[i + k] = chunk[k] ? fmi2True : fmi2False;
    }
    return STATUS_OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    GET_ARRAY("fmi2GetBoolean", get_booleans(inst, vr, nvr, value));
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    ENTER("fmi2GetString", GET_MODES);
    (void)value;
    if (nvr == 0) return fmi2OK;
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "fmi2GetString: this FMU has no String variables (value reference %u)",
                 vr ? vr[0] : 0u);
    return fmi2Error;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    SET_ARRAY("fmi2SetReal", instance_set_real(inst, vr[i], value[i]));
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    SET_ARRAY("fmi2SetInteger", instance_set_integer(inst, vr[i], value[i]));
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    SET_ARRAY("fmi2SetBoolean",
              instance_set_boolean(inst, vr[i], value[i] != fmi2False));
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    ENTER("fmi2SetString", SET_MODES);
    (void)value;
    if (nvr == 0) return fmi2OK;
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "fmi2SetString: this FMU has no String variables (value reference %u)",
                 vr ? vr[0] : 0u);
    return fmi2Error;
}

/* ---- FMU state ---------------------------------------------------------------------------- */

/* FMU states can be taken and restored in every state but Fatal, also to recover from Error */
#define STATE_MODES (MODE_INSTANTIATED | MODE_INITIALIZATION | MODES_INITIALIZED | MODE_ERROR)

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    ENTER("fmi2GetFMUstate", STATE_MODES);
    if (!state) return to_fmi2(instance_null_argument(inst, "fmi2GetFMUstate", "state"));
    return to_fmi2(instance_get_state(inst, state));
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    ENTER("fmi2SetFMUstate", STATE_MODES);
    return to_fmi2(instance_set_state(inst, state));
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    ENTER("fmi2FreeFMUstate", STATE_MODES);
    return to_fmi2(instance_free_state(inst, state));
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    ENTER("fmi2SerializedFMUstateSize", STATE_MODES);
    (void)state;
    if (!size) return to_fmi2(instance_null_argument(inst, "fmi2SerializedFMUstateSize", "size"));
    *size = instance_serialized_size(inst);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte buffer[],
                                 size_t size) {
    ENTER("fmi2SerializeFMUstate", STATE_MODES);
    return to_fmi2(instance_serialize(inst, state, buffer, size));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte buffer[], size_t size,
                                   fmi2FMUstate *state) {
    ENTER("fmi2DeSerializeFMUstate", STATE_MODES);
    return to_fmi2(instance_deserialize(inst, buffer, size, state));
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    ENTER("fmi2GetDirectionalDerivative", MODE_INITIALIZATION | MODES_INITIALIZED);
    if ((nUnknown && (!vUnknown || !dvUnknown)) || (nKnown && (!vKnown || !dvKnown))) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "fmi2GetDirectionalDerivative: an array argument is NULL");
        return fmi2Error;
    }
    return to_fmi2(instance_directional_derivative(inst, vUnknown, nUnknown, vKnown, nKnown,
                                                   dvKnown, dvUnknown));
}

/* ---- Co-Simulation ------------------------------------------------------------------------ */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    ENTER("fmi2SetRealInputDerivatives", MODE_INITIALIZATION | MODE_STEP);
    (void)vr;
    (void)order;
    (void)value;
    if (nvr == 0) return fmi2OK;
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "fmi2SetRealInputDerivatives: inputs are held over a step "
                 "(canInterpolateInputs is false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    ENTER("fmi2GetRealOutputDerivatives", MODE_STEP | MODE_TERMINATED | MODE_ERROR);
    (void)vr;
    (void)order;
    (void)value;
    if (nvr == 0) return fmi2OK;
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder is 0)");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    ENTER("fmi2DoStep", MODE_STEP);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (inst->data.kind != KIND_COSIMULATION) return fmi2Error;
    return to_fmi2(instance_do_step(inst, currentCommunicationPoint, communicationStepSize));
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    ENTER("fmi2CancelStep", MODE_STEP);
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "fmi2CancelStep: doStep always completes synchronously");
    return fmi2Error;
}

static fmi2Status no_status(Instance *inst, const char *function) {
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "%s: doStep never returns fmi2Pending, so there is no status to ask for",
                 function);
    return fmi2Discard;
}

/* Status queries with no answer: this FMU's doStep never returns fmi2Pending. */
#define NO_STATUS(function, Type)                                                               \
    fmi2Status function(fmi2Component c, const fmi2StatusKind s, Type *value) {                 \
        ENTER(#function, MODE_STEP | MODE_TERMINATED | MODE_ERROR);                             \
        (void)s;                                                                                \
        (void)value;                                                                            \
        return no_status(inst, #function);                                                      \
    }

NO_STATUS(fmi2GetStatus, fmi2Status)

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    ENTER("fmi2GetRealStatus", MODE_STEP | MODE_TERMINATED | MODE_ERROR);
    if (s == fmi2LastSuccessfulTime && value) {
        *value = inst->data.time;
        return fmi2OK;
    }
    return no_status(inst, "fmi2GetRealStatus");
}

NO_STATUS(fmi2GetIntegerStatus, fmi2Integer)

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    ENTER("fmi2GetBooleanStatus", MODE_STEP | MODE_TERMINATED | MODE_ERROR);
    if (s == fmi2Terminated && value) {
        *value = fmi2False;
        return fmi2OK;
    }
    return no_status(inst, "fmi2GetBooleanStatus");
}

NO_STATUS(fmi2GetStringStatus, fmi2String)

/* ---- Model Exchange ------------------------------------------------------------------------- */

#define ME_ONLY(function)                                                                       \
    if (inst->data.kind != KIND_MODEL_EXCHANGE) {                                                    \
        instance_log(inst, STATUS_ERROR, "logStatusError",                                      \
                     function ": the instance was created for Co-Simulation");                  \
        return fmi2Error;                                                                       \
    }

/* A Model Exchange entry point that hands one array to the instance: sequence, kind and NULL
 * checks, then the call. */
#define ME_ARRAY_CALL(function, modes, array, call)                                             \
    ENTER(function, modes);                                                                     \
    ME_ONLY(function);                                                                          \
    if (!(array)) return to_fmi2(instance_null_argument(inst, function, #array));            \
    return to_fmi2(call)

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    ENTER("fmi2EnterEventMode", MODE_EVENT | MODE_CONTINUOUS);
    ME_ONLY("fmi2EnterEventMode");
    return to_fmi2(instance_enter_event_mode(inst));
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    double next = 0.0;
    ENTER("fmi2NewDiscreteStates", MODE_EVENT);
    ME_ONLY("fmi2NewDiscreteStates");
    if (!info) return to_fmi2(instance_null_argument(inst, "fmi2NewDiscreteStates", "info"));
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = instance_next_time_event(inst, &next) ? fmi2True : fmi2False;
    info->nextEventTime = next;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    ENTER("fmi2EnterContinuousTimeMode", MODE_EVENT);
    ME_ONLY("fmi2EnterContinuousTimeMode");
    return to_fmi2(instance_enter_continuous_time_mode(inst));
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    ENTER("fmi2CompletedIntegratorStep", MODE_CONTINUOUS);
    ME_ONLY("fmi2CompletedIntegratorStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!enterEventMode) return to_fmi2(instance_null_argument(inst, "fmi2CompletedIntegratorStep", "enterEventMode"));
    if (!terminateSimulation) return to_fmi2(instance_null_argument(inst, "fmi2CompletedIntegratorStep", "terminateSimulation"));
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    ENTER("fmi2SetTime", MODE_EVENT | MODE_CONTINUOUS);
    ME_ONLY("fmi2SetTime");
    return to_fmi2(instance_set_time(inst, time));
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    ME_ARRAY_CALL("fmi2SetContinuousStates", MODE_CONTINUOUS, x, instance_set_states(inst, x, nx));
}

#define ME_QUERY_MODES (MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS | MODE_TERMINATED)


fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    ME_ARRAY_CALL("fmi2GetDerivatives", ME_QUERY_MODES, derivatives,
                  instance_get_derivatives(inst, derivatives, nx));
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    ME_ARRAY_CALL("fmi2GetEventIndicators", ME_QUERY_MODES, eventIndicators,
                  instance_get_event_indicators(inst, eventIndicators, ni));
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    ME_ARRAY_CALL("fmi2GetContinuousStates", ME_QUERY_MODES, x, instance_get_states(inst, x, nx));
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    ME_ARRAY_CALL("fmi2GetNominalsOfContinuousStates", MODES_ANY_BUT_BROKEN, x_nominal,
                  instance_get_nominals(inst, x_nominal, nx));
}
