/* FMI 3.0 glue: Co-Simulation and Model Exchange in one binary, onto instance.h. With
 * FMI3_FUNCTION_PREFIX defined every function carries the prefix (fmu_prefix.h). */

#include <string.h>

#include "fmi3Functions.h"
#include "guid.h"
#include "instance.h"

#define INSTANCE(c) ((Instance *)(c))

/* ---- the call sequence: one row per entry point ----------------------------------------------
 * The states each entry point may be called in, from the "Allowed Function Calls" of each state
 * in FMI 3.0.2 sections 2.3 (FMU State Settable, Instantiated, Initialization Mode, Initialized,
 * Event Mode, Terminated), 3.2 (Continuous-Time Mode) and 4.2 (Step Mode).
 * tests/test_fmu_call_sequence.py holds the same table, written from the standard, and calls
 * every entry point in every state. */
#define SETTABLE_STATES                                                                         \
    (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP | MODE_EVENT | MODE_CONTINUOUS |       \
     MODE_TERMINATED) /* the super state FMU State Settable */
#define INITIALIZED_STATES (MODE_STEP | MODE_EVENT | MODE_CONTINUOUS) /* super state Initialized */
#define MODES_fmi3SetDebugLogging SETTABLE_STATES
#define MODES_fmi3Reset SETTABLE_STATES
#define MODES_fmi3GetFMUState SETTABLE_STATES
#define MODES_fmi3SetFMUState SETTABLE_STATES
#define MODES_fmi3FreeFMUState SETTABLE_STATES
#define MODES_fmi3SerializedFMUStateSize SETTABLE_STATES
#define MODES_fmi3SerializeFMUState SETTABLE_STATES
#define MODES_fmi3DeserializeFMUState SETTABLE_STATES
#define MODES_fmi3EnterInitializationMode MODE_INSTANTIATED
#define MODES_fmi3ExitInitializationMode MODE_INITIALIZATION
#define MODES_fmi3Terminate INITIALIZED_STATES
/* fmi3Get{VariableType}: in Instantiated the start values; fmi3Set{VariableType}: which
 * variables a state allows is the setter's check */
#define GETTERS SETTABLE_STATES
#define SETTERS (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP | MODE_EVENT | MODE_CONTINUOUS)
#define MODES_fmi3GetDirectionalDerivative (MODE_INITIALIZATION | INITIALIZED_STATES |           \
                                            MODE_TERMINATED)
/* Co-Simulation */
#define MODES_fmi3DoStep MODE_STEP
#define MODES_fmi3GetOutputDerivatives (MODE_STEP | MODE_TERMINATED)
/* Model Exchange (fmi3EnterEventMode also in Step Mode for a Co-Simulation with event mode,
 * which this FMU does not have) */
#define MODES_fmi3EnterEventMode MODE_CONTINUOUS
#define MODES_fmi3UpdateDiscreteStates MODE_EVENT
#define MODES_fmi3EnterContinuousTimeMode MODE_EVENT
#define MODES_fmi3CompletedIntegratorStep MODE_CONTINUOUS
#define MODES_fmi3SetTime MODE_CONTINUOUS
#define MODES_fmi3SetContinuousStates MODE_CONTINUOUS
#define MODES_fmi3GetContinuousStateDerivatives (MODE_INITIALIZATION | MODE_EVENT |              \
                                                 MODE_CONTINUOUS | MODE_TERMINATED)
#define MODES_fmi3GetEventIndicators MODES_fmi3GetContinuousStateDerivatives
#define MODES_fmi3GetContinuousStates MODES_fmi3GetContinuousStateDerivatives
#define MODES_fmi3GetNominalsOfContinuousStates MODES_fmi3GetContinuousStateDerivatives
#define MODES_fmi3GetNumberOfContinuousStates (MODE_INSTANTIATED | MODE_EVENT)
#define MODES_fmi3GetNumberOfEventIndicators (MODE_INSTANTIATED | MODE_EVENT)

/* The end rule of every entry point (FMI 3.0.2 section 2.3.1): "If any function called in super
 * state FMU State Settable returns fmi3Error, the FMU enters state Terminated", where the getters
 * (for debugging), the FMU state functions, fmi3Reset and fmi3FreeInstance remain. */
static fmi3Status end(Instance *inst, Status status) {
    if (status == STATUS_ERROR) inst->data.mode = MODE_TERMINATED;
    if (status == STATUS_FATAL) inst->data.mode = MODE_FATAL;
    return (fmi3Status)status;
}

/* The begin rule of every entry point: a NULL instance is an error, never a crash, and a call in
 * a state its row does not allow is refused. */
#define ENTER_IN(name, modes)                                                                   \
    Instance *inst = INSTANCE(instance);                                                        \
    if (!inst) return fmi3Error;                                                                \
    if (!instance_allowed(inst, name, modes)) return end(inst, STATUS_ERROR)
#define ENTER(F) ENTER_IN("fmi3" #F, MODES_fmi3##F)

/* An entry point of one interface type called on an instance of the other is refused. */
#define CS_ONLY(function)                                                                       \
    if (!instance_kind_is(inst, KIND_COSIMULATION, function)) return end(inst, STATUS_ERROR)
#define ME_ONLY(function)                                                                       \
    if (!instance_kind_is(inst, KIND_MODEL_EXCHANGE, function)) return end(inst, STATUS_ERROR)

static void emit(void *environment, LoggerFunction loggerFunction, const char *instanceName, Status status,
                 const char *category, const char *message) {
    const fmi3LogMessageCallback logger = (fmi3LogMessageCallback)loggerFunction;
    (void)instanceName;
    logger(environment, (fmi3Status)status, category, message);
}

const char *fmi3GetVersion(void) { return fmi3Version; }

/* Where an instantiation reports why it failed: FMI 3.0.2 section 2.3.1, with loggingOn =
 * fmi3False "the logMessage callback function must not be called by the FMU" at all. */
static fmi3LogMessageCallback failure_logger(fmi3Boolean loggingOn,
                                             fmi3LogMessageCallback logMessage) {
    return loggingOn ? logMessage : NULL;
}

static fmi3Instance instantiate(fmi3String instanceName, fmi3String token, InstanceKind kind,
                                fmi3Boolean loggingOn, fmi3InstanceEnvironment env,
                                fmi3LogMessageCallback logMessage) {
    const fmi3LogMessageCallback report = failure_logger(loggingOn, logMessage);
    Instance *inst;
    if (!token || strcmp(token, MODEL_GUID) != 0) {
        if (report)
            report(env, fmi3Error, "logStatusError",
                   "fmi3Instantiate: the instantiationToken does not match this FMU's "
                   "modelDescription.xml (" MODEL_GUID ")");
        return NULL;
    }
    inst = instance_new(instanceName, kind, loggingOn, NULL, NULL, emit, env, (LoggerFunction)logMessage);
    if (inst) inst->fmiVersion = 3;
    if (!inst && report) report(env, fmi3Error, "logStatusError", "fmi3Instantiate: out of memory");
    return inst;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath;
    (void)visible;
    if (!MODEL_HAS_MODEL_EXCHANGE) {
        const fmi3LogMessageCallback report = failure_logger(loggingOn, logMessage);
        if (report)
            report(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateModelExchange: this FMU supports Co-Simulation only");
        return NULL;
    }
    return instantiate(instanceName, instantiationToken, KIND_MODEL_EXCHANGE, loggingOn,
                       instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath;
    (void)visible;
    (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    if (eventModeUsed) {
        const fmi3LogMessageCallback report = failure_logger(loggingOn, logMessage);
        if (report)
            report(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateCoSimulation: eventModeUsed must be false "
                   "(hasEventMode is false: the FMU handles its switches inside doStep)");
        return NULL;
    }
    return instantiate(instanceName, instantiationToken, KIND_COSIMULATION, loggingOn,
                       instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    {
        const fmi3LogMessageCallback report = failure_logger(loggingOn, logMessage);
        if (report)
            report(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: this FMU supports Co-Simulation and "
                   "Model Exchange only");
    }
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { instance_free(INSTANCE(instance)); }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    ENTER(SetDebugLogging);
    return end(inst, instance_set_debug_logging(inst, "fmi3SetDebugLogging", loggingOn,
                                                nCategories, categories));
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Status st;
    ENTER(EnterInitializationMode);
    st = instance_setup_experiment(inst, startTime, toleranceDefined, tolerance, stopTimeDefined,
                                   stopTime);
    if (st > STATUS_WARNING) return end(inst, st);
    instance_enter_initialization(inst);
    return end(inst, st);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    ENTER(ExitInitializationMode);
    return end(inst, instance_exit_initialization(inst));
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    ENTER(Terminate);
    return end(inst, instance_terminate(inst));
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    ENTER(Reset);
    return end(inst, instance_reset(inst));
}

/* ---- variables ------------------------------------------------------------------------------ */

/* Get/set of scalar variables only (one value per value reference): the entry checks (call
 * sequence, array sizes, NULL arrays); each stops at the first failing value reference. */
#define ARRAY_CHECKS(function, modes)                                                           \
    ENTER_IN(function, modes);                                                                  \
    if (nValues != nValueReferences) {                                                          \
        instance_log(inst, STATUS_ERROR, "logStatusError",                                      \
                     function ": nValues must equal nValueReferences (all variables are "       \
                     "scalars)");                                                               \
        return end(inst, STATUS_ERROR);                                                         \
    }                                                                                           \
    if (nValueReferences > 0 && (!valueReferences || !values)) {                                \
        instance_log(inst, STATUS_ERROR, "logStatusError",                                      \
                     function ": the value reference or value array is NULL");                  \
        return end(inst, STATUS_ERROR);                                                         \
    }

/* A get changes no variable (it may only bring the cached outputs up to date), so it needs no
 * copy to roll back to; the instance reads the whole array in one call. */
#define GET_ARRAY(function, call)                                                               \
    ARRAY_CHECKS(function, GETTERS)                                                             \
    return end(inst, call)

/* A set is all or nothing: a refused value leaves every variable as it was. */
#define SET_ARRAY(function, call)                                                               \
    ARRAY_CHECKS(function, SETTERS)                                                             \
    {                                                                                           \
        const InstanceData before = inst->data;                                                 \
        for (size_t i = 0; i < nValueReferences; i++) {                                         \
            const Status st = call;                                                             \
            if (st != STATUS_OK) {                                                              \
                inst->data = before;                                                            \
                return end(inst, st);                                                           \
            }                                                                                   \
        }                                                                                       \
    }                                                                                           \
    return fmi3OK

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    GET_ARRAY("fmi3GetFloat64",
              instance_get_reals(inst, valueReferences, nValueReferences, values));
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues) {
    SET_ARRAY("fmi3SetFloat64",
              instance_set_real(inst, valueReferences[i], values[i]));
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int32 values[], size_t nValues) {
    GET_ARRAY("fmi3GetInt32",
              instance_get_integers(inst, valueReferences, nValueReferences, values));
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int32 values[], size_t nValues) {
    SET_ARRAY("fmi3SetInt32",
              instance_set_integer(inst, valueReferences[i], values[i]));
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Boolean values[], size_t nValues) {
    GET_ARRAY("fmi3GetBoolean",
              instance_get_booleans(inst, valueReferences, nValueReferences, values));
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Boolean values[], size_t nValues) {
    SET_ARRAY("fmi3SetBoolean",
              instance_set_boolean(inst, valueReferences[i], values[i]));
}

/* Types this FMU has no variables of (a getter or setter, as `modes` says): any value reference
 * is an error. */
static fmi3Status no_such_type(fmi3Instance instance, const char *function, int modes, size_t n) {
    ENTER_IN(function, modes);
    if (n == 0) return fmi3OK;
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "%s: this FMU has no variables of that type (it has Float64 Int32 and Boolean)",
                 function);
    return end(inst, STATUS_ERROR);
}

#define NO_SUCH_TYPE(Type, CType)                                                               \
    fmi3Status fmi3Get##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                             size_t nValueReferences, CType values[], size_t nValues) {         \
        (void)valueReferences;                                                                  \
        (void)values;                                                                           \
        (void)nValues;                                                                          \
        return no_such_type(instance, "fmi3Get" #Type, GETTERS, nValueReferences);             \
    }                                                                                           \
    fmi3Status fmi3Set##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                             size_t nValueReferences, const CType values[], size_t nValues) {   \
        (void)valueReferences;                                                                  \
        (void)values;                                                                           \
        (void)nValues;                                                                          \
        return no_such_type(instance, "fmi3Set" #Type, SETTERS, nValueReferences);             \
    }

NO_SUCH_TYPE(Float32, fmi3Float32)
NO_SUCH_TYPE(Int8, fmi3Int8)
NO_SUCH_TYPE(UInt8, fmi3UInt8)
NO_SUCH_TYPE(Int16, fmi3Int16)
NO_SUCH_TYPE(UInt16, fmi3UInt16)
NO_SUCH_TYPE(UInt32, fmi3UInt32)
NO_SUCH_TYPE(Int64, fmi3Int64)
NO_SUCH_TYPE(UInt64, fmi3UInt64)
NO_SUCH_TYPE(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues) {
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return no_such_type(instance, "fmi3GetBinary", GETTERS, nValueReferences);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return no_such_type(instance, "fmi3SetBinary", SETTERS, nValueReferences);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[]) {
    (void)valueReferences;
    (void)values;
    return no_such_type(instance, "fmi3GetClock", GETTERS, nValueReferences);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[]) {
    (void)valueReferences;
    (void)values;
    return no_such_type(instance, "fmi3SetClock", SETTERS, nValueReferences);
}

/* ---- not supported: dependencies at run time, clocks, configuration, adjoints --------------- */

/* Refused in every state, with the reason. */
static fmi3Status unsupported(fmi3Instance instance, const char *function, const char *why) {
    Instance *inst = INSTANCE(instance);
    if (!inst) return fmi3Error; /* no instance, so no logger to say so */
    instance_log(inst, STATUS_ERROR, "logStatusError", "%s is not supported: %s", function, why);
    return end(inst, STATUS_ERROR);
}

#define DEPENDENCIES_IN_XML "the dependencies are in modelDescription.xml"
#define NO_CLOCKS "this FMU has no clocks"

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference;
    (void)nDependencies;
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies", DEPENDENCIES_IN_XML);
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    return unsupported(instance, "fmi3GetVariableDependencies", DEPENDENCIES_IN_XML);
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return unsupported(instance, "fmi3GetAdjointDerivative",
                       "use fmi3GetDirectionalDerivative (providesAdjointDerivatives is false)");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3EnterConfigurationMode", "there are no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3ExitConfigurationMode", "there are no structural parameters");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    (void)vr;
    (void)nvr;
    (void)intervals;
    (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalDecimal", NO_CLOCKS);
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)vr;
    (void)nvr;
    (void)counters;
    (void)resolutions;
    (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalFraction", NO_CLOCKS);
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Float64 shifts[]) {
    (void)vr;
    (void)nvr;
    (void)shifts;
    return unsupported(instance, "fmi3GetShiftDecimal", NO_CLOCKS);
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)vr;
    (void)nvr;
    (void)counters;
    (void)resolutions;
    return unsupported(instance, "fmi3GetShiftFraction", NO_CLOCKS);
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, const fmi3Float64 intervals[]) {
    (void)vr;
    (void)nvr;
    (void)intervals;
    return unsupported(instance, "fmi3SetIntervalDecimal", NO_CLOCKS);
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    (void)vr;
    (void)nvr;
    (void)counters;
    (void)resolutions;
    return unsupported(instance, "fmi3SetIntervalFraction", NO_CLOCKS);
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[]) {
    (void)vr;
    (void)nvr;
    (void)shifts;
    return unsupported(instance, "fmi3SetShiftDecimal", NO_CLOCKS);
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr;
    (void)nvr;
    (void)counters;
    (void)resolutions;
    return unsupported(instance, "fmi3SetShiftFraction", NO_CLOCKS);
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    return unsupported(instance, "fmi3EvaluateDiscreteStates", NO_CLOCKS);
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference;
    (void)activationTime;
    return unsupported(instance, "fmi3ActivateModelPartition", "no Scheduled Execution");
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3EnterStepMode",
                       "the FMU has no event mode in Co-Simulation (hasEventMode is false)");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues) {
    ENTER(GetOutputDerivatives);
    CS_ONLY("fmi3GetOutputDerivatives");
    (void)valueReferences;
    (void)orders;
    (void)values;
    (void)nValues;
    if (nValueReferences == 0) return fmi3OK;
    return unsupported(instance, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

/* ---- FMU state and derivatives ---------------------------------------------------------------- */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    ENTER(GetFMUState);
    if (!FMUState) return end(inst, instance_null_argument(inst, "fmi3GetFMUState", "FMUState"));
    return end(inst, instance_get_state(inst, FMUState));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    ENTER(SetFMUState);
    return end(inst, instance_set_state(inst, FMUState));
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    ENTER(FreeFMUState);
    return end(inst, instance_free_state(inst, FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size) {
    ENTER(SerializedFMUStateSize);
    (void)FMUState;
    if (!size)
        return end(inst, instance_null_argument(inst, "fmi3SerializedFMUStateSize", "size"));
    *size = instance_serialized_size(inst);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    ENTER(SerializeFMUState);
    return end(inst, instance_serialize(inst, FMUState, (char *)serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    ENTER(DeserializeFMUState);
    return end(inst, instance_deserialize(inst, (const char *)serializedState, size, FMUState));
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    ENTER(GetDirectionalDerivative);
    if (nSeed != nKnowns || nSensitivity != nUnknowns || (nUnknowns && (!unknowns || !sensitivity)) ||
        (nKnowns && (!knowns || !seed))) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "fmi3GetDirectionalDerivative: nSeed must equal nKnowns and nSensitivity "
                     "nUnknowns, with non-NULL arrays");
        return end(inst, STATUS_ERROR);
    }
    return end(inst, instance_directional_derivative(inst, unknowns, nUnknowns, knowns, nKnowns,
                                                     seed, sensitivity));
}

/* ---- Co-Simulation ---------------------------------------------------------------------------- */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Status st;
    ENTER(DoStep); /* step mode: only a Co-Simulation instance is ever in it */
    (void)noSetFMUStatePriorToCurrentPoint;
    st = instance_do_step(inst, currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = inst->data.time;
    return end(inst, st);
}

/* ---- Model Exchange ----------------------------------------------------------------------------- */

/* A Model Exchange entry point that hands one array to the instance: sequence, kind and NULL
 * checks, then the call. */
#define ME_ARRAY_CALL(F, array, call)                                                           \
    ENTER(F);                                                                                   \
    ME_ONLY("fmi3" #F);                                                                         \
    if (!(array)) return end(inst, instance_null_argument(inst, "fmi3" #F, #array));          \
    return end(inst, call)

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    ENTER(EnterEventMode);
    ME_ONLY("fmi3EnterEventMode");
    return end(inst, instance_enter_event_mode(inst));
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    double next = 0.0;
    const bool defined = INSTANCE(instance) && instance_next_time_event(INSTANCE(instance), &next);
    ENTER(UpdateDiscreteStates);
    if (discreteStatesNeedUpdate) *discreteStatesNeedUpdate = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (nominalsOfContinuousStatesChanged) *nominalsOfContinuousStatesChanged = fmi3False;
    if (valuesOfContinuousStatesChanged) *valuesOfContinuousStatesChanged = fmi3False;
    if (nextEventTimeDefined) *nextEventTimeDefined = defined;
    if (nextEventTime) *nextEventTime = next;
    (void)inst;
    return fmi3OK;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    ENTER(EnterContinuousTimeMode);
    ME_ONLY("fmi3EnterContinuousTimeMode");
    return end(inst, instance_enter_continuous_time_mode(inst));
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    ENTER(CompletedIntegratorStep);
    ME_ONLY("fmi3CompletedIntegratorStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    if (enterEventMode) *enterEventMode = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    ENTER(SetTime);
    ME_ONLY("fmi3SetTime");
    return end(inst, instance_set_time(inst, time));
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    ME_ARRAY_CALL(SetContinuousStates, continuousStates,
                  instance_set_states(inst, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    ME_ARRAY_CALL(GetContinuousStateDerivatives, derivatives,
                  instance_get_derivatives(inst, derivatives, nContinuousStates));
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
    ME_ARRAY_CALL(GetEventIndicators, eventIndicators,
                  instance_get_event_indicators(inst, eventIndicators, nEventIndicators));
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    ME_ARRAY_CALL(GetContinuousStates, continuousStates,
                  instance_get_states(inst, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    ME_ARRAY_CALL(GetNominalsOfContinuousStates, nominals,
                  instance_get_nominals(inst, nominals, nContinuousStates));
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    ENTER(GetNumberOfEventIndicators);
    ME_ONLY("fmi3GetNumberOfEventIndicators");
    if (!nEventIndicators)
        return end(inst, instance_null_argument(inst, "fmi3GetNumberOfEventIndicators",
                                                "nEventIndicators"));
    *nEventIndicators = MODEL_EVENT_INDICATORS;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    ENTER(GetNumberOfContinuousStates);
    ME_ONLY("fmi3GetNumberOfContinuousStates");
    if (!nContinuousStates)
        return end(inst, instance_null_argument(inst, "fmi3GetNumberOfContinuousStates",
                                                "nContinuousStates"));
    *nContinuousStates = MODEL_CONTINUOUS_STATES;
    return fmi3OK;
}
