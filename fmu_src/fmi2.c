/* FMI 2.0 glue: Co-Simulation and Model Exchange in one binary, onto instance.h. With
 * FMI2_FUNCTION_PREFIX defined every function carries the prefix (fmu_prefix.h). */
#include <math.h>
#include <string.h>

#include "fmi2Functions.h"
#include "instance.h"

#include "guid.h"

#define INSTANCE(c) ((Instance *)(c))

/* ---- the call sequence: one row per entry point ----------------------------------------------
 * The states each entry point may be called in, as the tables of FMI 2.0.5 section 3.2.3 (Model
 * Exchange) and 4.2.4 (Co-Simulation) give them; stepComplete is MODE_STEP, and this FMU has no
 * stepInProgress, stepFailed or stepCanceled (doStep never returns Pending, and a Discard leaves
 * it at the communication point, step complete). tests/test_fmu_call_sequence.py holds the same
 * table, written from the standard, and calls every entry point in every state. */
#define ALL_BUT_FATAL                                                                           \
    (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP | MODE_EVENT | MODE_CONTINUOUS |       \
     MODE_TERMINATED | MODE_ERROR)
#define QUERIES (MODE_INITIALIZATION | MODE_STEP | MODE_EVENT | MODE_CONTINUOUS | MODE_TERMINATED | \
                 MODE_ERROR) /* getters: in the Error state "for debugging only" */
#define MODES_fmi2SetDebugLogging ALL_BUT_FATAL
#define MODES_fmi2SetupExperiment MODE_INSTANTIATED
#define MODES_fmi2EnterInitializationMode MODE_INSTANTIATED
#define MODES_fmi2ExitInitializationMode MODE_INITIALIZATION
#define MODES_fmi2Terminate (MODE_STEP | MODE_EVENT | MODE_CONTINUOUS)
#define MODES_fmi2Reset ALL_BUT_FATAL
#define MODES_fmi2GetReal QUERIES
#define MODES_fmi2GetInteger QUERIES
#define MODES_fmi2GetBoolean QUERIES
#define MODES_fmi2GetString QUERIES
#define MODES_fmi2SetReal (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP | MODE_EVENT |     \
                           MODE_CONTINUOUS)
#define MODES_fmi2SetInteger (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP | MODE_EVENT)
#define MODES_fmi2SetBoolean MODES_fmi2SetInteger
#define MODES_fmi2SetString MODES_fmi2SetInteger
#define MODES_fmi2GetFMUstate ALL_BUT_FATAL
#define MODES_fmi2SetFMUstate ALL_BUT_FATAL
#define MODES_fmi2FreeFMUstate ALL_BUT_FATAL
#define MODES_fmi2SerializedFMUstateSize ALL_BUT_FATAL
#define MODES_fmi2SerializeFMUstate ALL_BUT_FATAL
#define MODES_fmi2DeSerializeFMUstate ALL_BUT_FATAL
#define MODES_fmi2GetDirectionalDerivative QUERIES
/* Co-Simulation only */
#define MODES_fmi2SetRealInputDerivatives (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP)
#define MODES_fmi2GetRealOutputDerivatives (MODE_STEP | MODE_TERMINATED | MODE_ERROR)
#define MODES_fmi2DoStep MODE_STEP
#define MODES_fmi2CancelStep 0 /* stepInProgress only */
#define MODES_fmi2GetStatus (MODE_STEP | MODE_TERMINATED)
#define MODES_fmi2GetRealStatus MODES_fmi2GetStatus
#define MODES_fmi2GetIntegerStatus MODES_fmi2GetStatus
#define MODES_fmi2GetBooleanStatus MODES_fmi2GetStatus
#define MODES_fmi2GetStringStatus MODES_fmi2GetStatus
/* Model Exchange only; setTime in Event Mode is for pure discrete-time FMUs only */
#define MODES_fmi2EnterEventMode (MODE_EVENT | MODE_CONTINUOUS)
#define MODES_fmi2NewDiscreteStates MODE_EVENT
#define MODES_fmi2EnterContinuousTimeMode MODE_EVENT
#define MODES_fmi2CompletedIntegratorStep MODE_CONTINUOUS
#define MODES_fmi2SetTime MODE_CONTINUOUS
#define MODES_fmi2SetContinuousStates MODE_CONTINUOUS
#define MODES_fmi2GetEventIndicators (MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS |      \
                                      MODE_TERMINATED | MODE_ERROR)
#define MODES_fmi2GetContinuousStates MODES_fmi2GetEventIndicators
#define MODES_fmi2GetDerivatives MODES_fmi2GetEventIndicators
#define MODES_fmi2GetNominalsOfContinuousStates (MODE_INSTANTIATED | MODES_fmi2GetEventIndicators)

/* The end rule of every entry point (FMI 2.0.5 sections 2.1.3 and 3.2.3): a call that returns
 * fmi2Error leaves the instance in the Error state, where only the getters (for debugging),
 * the FMU state functions, setDebugLogging, reset and freeInstance are allowed. */
static fmi2Status end(Instance *inst, Status status) {
    if (status == STATUS_ERROR) inst->data.mode = MODE_ERROR;
    if (status == STATUS_FATAL) inst->data.mode = MODE_FATAL;
    return (fmi2Status)status;
}

/* The begin rule of every entry point: a NULL instance is an error, never a crash, and a call in
 * a state its row does not allow is refused. */
#define ENTER(F)                                                                                \
    Instance *inst = INSTANCE(c);                                                               \
    if (!inst) return fmi2Error;                                                                \
    if (!instance_allowed(inst, "fmi2" #F, MODES_fmi2##F)) return end(inst, STATUS_ERROR)

/* An entry point of one interface type called on an instance of the other is refused. */
#define CS_ONLY(function)                                                                       \
    if (!instance_kind_is(inst, KIND_COSIMULATION, function)) return end(inst, STATUS_ERROR)
#define ME_ONLY(function)                                                                       \
    if (!instance_kind_is(inst, KIND_MODEL_EXCHANGE, function)) return end(inst, STATUS_ERROR)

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
    if (inst) {
        inst->fmiVersion = 2;
        /* FMI 2.0.5 section 2.1.3: for Warning and Error "logger was called", whatever
         * loggingOn; a Discard's message is shown "if the FMU was called in debug mode
         * (loggingOn = fmi2True)", as the debugging categories logEvents and logStatusDiscard
         * are (section 2.1.5: loggingOn enables the categories useful for debugging) */
        if (loggingOn == fmi2False) inst->logCategories = LOG_STATUS_WARNING | LOG_STATUS_ERROR;
    }
    if (!inst && logger)
        functions->logger(env, instanceName, fmi2Error, "logStatusError",
                          "fmi2Instantiate: out of memory, or only one of allocateMemory and "
                          "freeMemory given");
    return inst;
}

void fmi2FreeInstance(fmi2Component c) { instance_free(INSTANCE(c)); }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    ENTER(SetDebugLogging);
    return end(inst, instance_set_debug_logging(inst, "fmi2SetDebugLogging",
                                                loggingOn != fmi2False, nCategories, categories));
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    ENTER(SetupExperiment);
    return end(inst, instance_setup_experiment(inst, startTime, toleranceDefined != fmi2False,
                                               tolerance, stopTimeDefined != fmi2False,
                                               stopTime));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ENTER(EnterInitializationMode);
    return end(inst, instance_enter_initialization(inst));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    ENTER(ExitInitializationMode);
    return end(inst, instance_exit_initialization(inst));
}

fmi2Status fmi2Terminate(fmi2Component c) {
    ENTER(Terminate);
    return end(inst, instance_terminate(inst));
}

fmi2Status fmi2Reset(fmi2Component c) {
    ENTER(Reset);
    return end(inst, instance_reset(inst));
}

/* Get/set: the entry checks (call sequence, NULL arrays); each stops at the first failing value
 * reference. */
#define ARRAY_CHECKS(F)                                                                         \
    ENTER(F);                                                                                   \
    if (nvr > 0 && (!vr || !value)) {                                                           \
        instance_log(inst, STATUS_ERROR, "logStatusError",                                      \
                     "fmi2" #F ": the value reference or value array is NULL");                 \
        return end(inst, STATUS_ERROR);                                                         \
    }

/* A get changes no variable (it may only bring the cached outputs up to date), so it needs no
 * copy to roll back to; the instance reads the whole array in one call. */
#define GET_ARRAY(F, call)                                                                      \
    ARRAY_CHECKS(F)                                                                             \
    return end(inst, call)

/* A set is all or nothing: a refused value leaves every variable as it was. */
#define SET_ARRAY(F, call)                                                                      \
    ARRAY_CHECKS(F)                                                                             \
    {                                                                                           \
        const InstanceData before = inst->data;                                                 \
        for (size_t i = 0; i < nvr; i++) {                                                      \
            const Status st = call;                                                             \
            if (st != STATUS_OK) {                                                              \
                inst->data = before;                                                            \
                return end(inst, st);                                                           \
            }                                                                                   \
        }                                                                                       \
    }                                                                                           \
    return fmi2OK

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    GET_ARRAY(GetReal, instance_get_reals(inst, vr, nvr, value));
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    GET_ARRAY(GetInteger, instance_get_integers(inst, vr, nvr, value));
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
    GET_ARRAY(GetBoolean, get_booleans(inst, vr, nvr, value));
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    ENTER(GetString);
    (void)value;
    if (nvr == 0) return fmi2OK;
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "fmi2GetString: this FMU has no String variables (value reference %u)",
                 vr ? vr[0] : 0u);
    return end(inst, STATUS_ERROR);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    SET_ARRAY(SetReal, instance_set_real(inst, vr[i], value[i]));
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    SET_ARRAY(SetInteger, instance_set_integer(inst, vr[i], value[i]));
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    SET_ARRAY(SetBoolean,
              instance_set_boolean(inst, vr[i], value[i] != fmi2False));
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    ENTER(SetString);
    (void)value;
    if (nvr == 0) return fmi2OK;
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "fmi2SetString: this FMU has no String variables (value reference %u)",
                 vr ? vr[0] : 0u);
    return end(inst, STATUS_ERROR);
}

/* ---- FMU state ---------------------------------------------------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    ENTER(GetFMUstate);
    if (!state) return end(inst, instance_null_argument(inst, "fmi2GetFMUstate", "state"));
    return end(inst, instance_get_state(inst, state));
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    ENTER(SetFMUstate);
    return end(inst, instance_set_state(inst, state));
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    ENTER(FreeFMUstate);
    return end(inst, instance_free_state(inst, state));
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    ENTER(SerializedFMUstateSize);
    (void)state;
    if (!size)
        return end(inst, instance_null_argument(inst, "fmi2SerializedFMUstateSize", "size"));
    *size = instance_serialized_size(inst);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte buffer[],
                                 size_t size) {
    ENTER(SerializeFMUstate);
    return end(inst, instance_serialize(inst, state, buffer, size));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte buffer[], size_t size,
                                   fmi2FMUstate *state) {
    ENTER(DeSerializeFMUstate);
    return end(inst, instance_deserialize(inst, buffer, size, state));
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    ENTER(GetDirectionalDerivative);
    if ((nUnknown && (!vUnknown || !dvUnknown)) || (nKnown && (!vKnown || !dvKnown))) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "fmi2GetDirectionalDerivative: an array argument is NULL");
        return end(inst, STATUS_ERROR);
    }
    return end(inst, instance_directional_derivative(inst, vUnknown, nUnknown, vKnown, nKnown,
                                                     dvKnown, dvUnknown));
}

/* ---- Co-Simulation ------------------------------------------------------------------------ */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    ENTER(SetRealInputDerivatives);
    CS_ONLY("fmi2SetRealInputDerivatives");
    (void)vr;
    (void)order;
    (void)value;
    if (nvr == 0) return fmi2OK;
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "fmi2SetRealInputDerivatives: inputs are held over a step "
                 "(canInterpolateInputs is false)");
    return end(inst, STATUS_ERROR);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    ENTER(GetRealOutputDerivatives);
    CS_ONLY("fmi2GetRealOutputDerivatives");
    (void)vr;
    (void)order;
    (void)value;
    if (nvr == 0) return fmi2OK;
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder is 0)");
    return end(inst, STATUS_ERROR);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    ENTER(DoStep); /* step mode: only a Co-Simulation instance is ever in it */
    (void)noSetFMUStatePriorToCurrentPoint;
    return end(inst, instance_do_step(inst, currentCommunicationPoint, communicationStepSize));
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    ENTER(CancelStep); /* refused in every state: doStep always completes synchronously */
    return fmi2OK;
}

/* FMI 2.0.5 section 4.2.3: a status the slave cannot give is a Discard. */
static Status no_status(Instance *inst, const char *function) {
    instance_log(inst, STATUS_DISCARD, "logStatusDiscard",
                 "%s: doStep never returns fmi2Pending, so there is no status to ask for",
                 function);
    return STATUS_DISCARD;
}

/* Status queries with no answer: this FMU's doStep never returns fmi2Pending. */
#define NO_STATUS(F, Type)                                                                      \
    fmi2Status fmi2##F(fmi2Component c, const fmi2StatusKind s, Type *value) {                  \
        ENTER(F);                                                                               \
        CS_ONLY("fmi2" #F);                                                                     \
        (void)s;                                                                                \
        (void)value;                                                                            \
        return end(inst, no_status(inst, "fmi2" #F));                                           \
    }

NO_STATUS(GetStatus, fmi2Status)

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    ENTER(GetRealStatus);
    CS_ONLY("fmi2GetRealStatus");
    if (s == fmi2LastSuccessfulTime && value) {
        *value = inst->data.time;
        return fmi2OK;
    }
    return end(inst, no_status(inst, "fmi2GetRealStatus"));
}

NO_STATUS(GetIntegerStatus, fmi2Integer)

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    ENTER(GetBooleanStatus);
    CS_ONLY("fmi2GetBooleanStatus");
    if (s == fmi2Terminated && value) {
        *value = fmi2False;
        return fmi2OK;
    }
    return end(inst, no_status(inst, "fmi2GetBooleanStatus"));
}

NO_STATUS(GetStringStatus, fmi2String)

/* ---- Model Exchange ------------------------------------------------------------------------- */

/* A Model Exchange entry point that hands one array to the instance: sequence, kind and NULL
 * checks, then the call. */
#define ME_ARRAY_CALL(F, array, call)                                                           \
    ENTER(F);                                                                                   \
    ME_ONLY("fmi2" #F);                                                                         \
    if (!(array)) return end(inst, instance_null_argument(inst, "fmi2" #F, #array));          \
    return end(inst, call)

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    ENTER(EnterEventMode);
    ME_ONLY("fmi2EnterEventMode");
    return end(inst, instance_enter_event_mode(inst));
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    double next = 0.0;
    ENTER(NewDiscreteStates);
    ME_ONLY("fmi2NewDiscreteStates");
    if (!info) return end(inst, instance_null_argument(inst, "fmi2NewDiscreteStates", "info"));
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = instance_next_time_event(inst, &next) ? fmi2True : fmi2False;
    info->nextEventTime = next;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    ENTER(EnterContinuousTimeMode);
    ME_ONLY("fmi2EnterContinuousTimeMode");
    return end(inst, instance_enter_continuous_time_mode(inst));
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    ENTER(CompletedIntegratorStep);
    ME_ONLY("fmi2CompletedIntegratorStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!enterEventMode)
        return end(inst, instance_null_argument(inst, "fmi2CompletedIntegratorStep",
                                                "enterEventMode"));
    if (!terminateSimulation)
        return end(inst, instance_null_argument(inst, "fmi2CompletedIntegratorStep",
                                                "terminateSimulation"));
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    ENTER(SetTime);
    ME_ONLY("fmi2SetTime");
    return end(inst, instance_set_time(inst, time));
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    ME_ARRAY_CALL(SetContinuousStates, x, instance_set_states(inst, x, nx));
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    ME_ARRAY_CALL(GetDerivatives, derivatives,
                  instance_get_derivatives(inst, derivatives, nx));
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    ME_ARRAY_CALL(GetEventIndicators, eventIndicators,
                  instance_get_event_indicators(inst, eventIndicators, ni));
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    ME_ARRAY_CALL(GetContinuousStates, x, instance_get_states(inst, x, nx));
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    ME_ARRAY_CALL(GetNominalsOfContinuousStates, x_nominal,
                  instance_get_nominals(inst, x_nominal, nx));
}
