/* FMI 3.0 glue: Co-Simulation and Model Exchange in one binary, onto instance.h. With
 * FMI3_FUNCTION_PREFIX defined every function carries the prefix (fmu_prefix.h). */

#include <string.h>

#include "fmi3Functions.h"
#include "guid.h"
#include "instance.h"

#define INSTANCE(c) ((Instance *)(c))

#define ENTER(function, modes)                                                                  \
    Instance *inst = INSTANCE(instance);                                                        \
    if (!inst) return fmi3Error;                                                                \
    if (!instance_allowed(inst, function, modes)) return fmi3Error

static fmi3Status to_fmi3(Status s) { return (fmi3Status)s; }

static void emit(void *environment, LoggerFunction loggerFunction, const char *instanceName, Status status,
                 const char *category, const char *message) {
    const fmi3LogMessageCallback logger = (fmi3LogMessageCallback)loggerFunction;
    (void)instanceName;
    logger(environment, (fmi3Status)status, category, message);
}

const char *fmi3GetVersion(void) { return fmi3Version; }

static fmi3Instance instantiate(fmi3String instanceName, fmi3String token, InstanceKind kind,
                                fmi3Boolean loggingOn, fmi3InstanceEnvironment env,
                                fmi3LogMessageCallback logMessage) {
    Instance *inst;
    if (!token || strcmp(token, MODEL_GUID) != 0) {
        if (logMessage)
            logMessage(env, fmi3Error, "logStatusError",
                       "fmi3Instantiate: the instantiationToken does not match this FMU's "
                       "modelDescription.xml (" MODEL_GUID ")");
        return NULL;
    }
    inst = instance_new(instanceName, kind, loggingOn, NULL, NULL, emit, env, (LoggerFunction)logMessage);
    if (inst) inst->fmiVersion = 3;
    if (!inst && logMessage)
        logMessage(env, fmi3Error, "logStatusError", "fmi3Instantiate: out of memory");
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
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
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
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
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
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: this FMU supports Co-Simulation and "
                   "Model Exchange only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { instance_free(INSTANCE(instance)); }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    ENTER("fmi3SetDebugLogging", MODES_ANY_BUT_BROKEN);
    return to_fmi3(instance_set_debug_logging(inst, "fmi3SetDebugLogging", loggingOn,
                                                nCategories, categories));
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Status st;
    ENTER("fmi3EnterInitializationMode", MODE_INSTANTIATED);
    (void)stopTimeDefined;
    (void)stopTime;
    st = instance_setup_experiment(inst, startTime, toleranceDefined, tolerance);
    if (st > STATUS_WARNING) return to_fmi3(st);
    instance_enter_initialization(inst);
    return to_fmi3(st);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    ENTER("fmi3ExitInitializationMode", MODE_INITIALIZATION);
    return to_fmi3(instance_exit_initialization(inst));
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    ENTER("fmi3Terminate", MODE_STEP | MODE_EVENT | MODE_CONTINUOUS);
    return to_fmi3(instance_terminate(inst));
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    Instance *inst = INSTANCE(instance);
    if (!inst || inst->data.mode == MODE_FATAL) return fmi3Error;
    return to_fmi3(instance_reset(inst));
}

/* ---- variables ------------------------------------------------------------------------------ */

/* getters are allowed in the Error state too, for debugging (FMI 2.0 section 4.2.4, FMI 3.0
 * section 4.2.4 and the Reference-FMUs' masks) */
#define GET_MODES (MODE_INITIALIZATION | MODES_INITIALIZED | MODE_ERROR)
#define SET_MODES (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP | MODE_EVENT | MODE_CONTINUOUS)

/* Get/set of scalar variables only (one value per value reference): the entry checks (call
 * sequence, array sizes, NULL arrays); each stops at the first failing value reference. */
#define ARRAY_CHECKS(function, modes)                                                           \
    ENTER(function, modes);                                                                     \
    if (nValues != nValueReferences) {                                                          \
        instance_log(inst, STATUS_ERROR, "logStatusError",                                      \
                     function ": nValues must equal nValueReferences (all variables are "       \
                     "scalars)");                                                               \
        return fmi3Error;                                                                       \
    }                                                                                           \
    if (nValueReferences > 0 && (!valueReferences || !values)) {                                \
        instance_log(inst, STATUS_ERROR, "logStatusError",                                      \
                     function ": the value reference or value array is NULL");                  \
        return fmi3Error;                                                                       \
    }

/* A get changes no variable (it may only bring the cached outputs up to date), so it needs no
 * copy to roll back to; the instance reads the whole array in one call. */
#define GET_ARRAY(function, call)                                                               \
    ARRAY_CHECKS(function, GET_MODES)                                                           \
    return to_fmi3(call)

/* A set is all or nothing: a refused value leaves every variable as it was. */
#define SET_ARRAY(function, call)                                                               \
    ARRAY_CHECKS(function, SET_MODES)                                                           \
    {                                                                                           \
        const InstanceData before = inst->data;                                                 \
        for (size_t i = 0; i < nValueReferences; i++) {                                         \
            const Status st = call;                                                             \
            if (st != STATUS_OK) {                                                              \
                inst->data = before;                                                            \
                return to_fmi3(st);                                                             \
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

/* Types this FMU has no variables of: any value reference is an error. */
static fmi3Status no_such_type(fmi3Instance instance, const char *function, size_t n) {
    Instance *inst = INSTANCE(instance);
    if (!inst) return fmi3Error; /* no instance, so no logger to say so */
    if (n == 0) return fmi3OK;
    instance_log(inst, STATUS_ERROR, "logStatusError",
                 "%s: this FMU has no variables of that type (it has Float64 Int32 and Boolean)",
                 function);
    return fmi3Error;
}

#define NO_SUCH_TYPE(Type, CType)                                                               \
    fmi3Status fmi3Get##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                             size_t nValueReferences, CType values[], size_t nValues) {         \
        (void)valueReferences;                                                                  \
        (void)values;                                                                           \
        (void)nValues;                                                                          \
        return no_such_type(instance, "fmi3Get" #Type, nValueReferences);                      \
    }                                                                                           \
    fmi3Status fmi3Set##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                             size_t nValueReferences, const CType values[], size_t nValues) {   \
        (void)valueReferences;                                                                  \
        (void)values;                                                                           \
        (void)nValues;                                                                          \
        return no_such_type(instance, "fmi3Set" #Type, nValueReferences);                      \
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
    return no_such_type(instance, "fmi3GetBinary", nValueReferences);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return no_such_type(instance, "fmi3SetBinary", nValueReferences);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[]) {
    (void)valueReferences;
    (void)values;
    return no_such_type(instance, "fmi3GetClock", nValueReferences);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[]) {
    (void)valueReferences;
    (void)values;
    return no_such_type(instance, "fmi3SetClock", nValueReferences);
}

/* ---- not supported: dependencies at run time, clocks, configuration, adjoints --------------- */

static fmi3Status unsupported(fmi3Instance instance, const char *function, const char *why) {
    Instance *inst = INSTANCE(instance);
    if (!inst) return fmi3Error; /* no instance, so no logger to say so */
    instance_log(inst, STATUS_ERROR, "logStatusError", "%s is not supported: %s", function, why);
    return fmi3Error;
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
    (void)valueReferences;
    (void)orders;
    (void)values;
    (void)nValues;
    if (nValueReferences == 0) return INSTANCE(instance) ? fmi3OK : fmi3Error;
    return unsupported(instance, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

/* ---- FMU state and derivatives ---------------------------------------------------------------- */

/* FMU states can be taken and restored in every state but Fatal, also to recover from Error */
#define STATE_MODES (MODE_INSTANTIATED | MODE_INITIALIZATION | MODES_INITIALIZED | MODE_ERROR)

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    ENTER("fmi3GetFMUState", STATE_MODES);
    if (!FMUState) return to_fmi3(instance_null_argument(inst, "fmi3GetFMUState", "FMUState"));
    return to_fmi3(instance_get_state(inst, FMUState));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    ENTER("fmi3SetFMUState", STATE_MODES);
    return to_fmi3(instance_set_state(inst, FMUState));
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    ENTER("fmi3FreeFMUState", STATE_MODES);
    return to_fmi3(instance_free_state(inst, FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size) {
    ENTER("fmi3SerializedFMUStateSize", STATE_MODES);
    (void)FMUState;
    if (!size) return to_fmi3(instance_null_argument(inst, "fmi3SerializedFMUStateSize", "size"));
    *size = instance_serialized_size(inst);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    ENTER("fmi3SerializeFMUState", STATE_MODES);
    return to_fmi3(instance_serialize(inst, FMUState, (char *)serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    ENTER("fmi3DeserializeFMUState", STATE_MODES);
    return to_fmi3(instance_deserialize(inst, (const char *)serializedState, size, FMUState));
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    ENTER("fmi3GetDirectionalDerivative", MODE_INITIALIZATION | MODES_INITIALIZED);
    if (nSeed != nKnowns || nSensitivity != nUnknowns || (nUnknowns && (!unknowns || !sensitivity)) ||
        (nKnowns && (!knowns || !seed))) {
        instance_log(inst, STATUS_ERROR, "logStatusError",
                     "fmi3GetDirectionalDerivative: nSeed must equal nKnowns and nSensitivity "
                     "nUnknowns, with non-NULL arrays");
        return fmi3Error;
    }
    return to_fmi3(instance_directional_derivative(inst, unknowns, nUnknowns, knowns, nKnowns,
                                                   seed, sensitivity));
}

/* ---- Co-Simulation ---------------------------------------------------------------------------- */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Status st;
    ENTER("fmi3DoStep", MODE_STEP);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (inst->data.kind != KIND_COSIMULATION) return fmi3Error;
    st = instance_do_step(inst, currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = inst->data.time;
    return to_fmi3(st);
}

/* ---- Model Exchange ----------------------------------------------------------------------------- */

#define ME_ONLY(function)                                                                       \
    if (inst->data.kind != KIND_MODEL_EXCHANGE) {                                                    \
        instance_log(inst, STATUS_ERROR, "logStatusError",                                      \
                     function ": the instance was created for Co-Simulation");                  \
        return fmi3Error;                                                                       \
    }

/* A Model Exchange entry point that hands one array to the instance: sequence, kind and NULL
 * checks, then the call. */
#define ME_ARRAY_CALL(function, modes, array, call)                                             \
    ENTER(function, modes);                                                                     \
    ME_ONLY(function);                                                                          \
    if (!(array)) return to_fmi3(instance_null_argument(inst, function, #array));            \
    return to_fmi3(call)

#define ME_QUERY_MODES (MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS | MODE_TERMINATED)


fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    ENTER("fmi3EnterEventMode", MODE_EVENT | MODE_CONTINUOUS);
    ME_ONLY("fmi3EnterEventMode");
    return to_fmi3(instance_enter_event_mode(inst));
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    double next = 0.0;
    const bool defined = INSTANCE(instance) && instance_next_time_event(INSTANCE(instance), &next);
    ENTER("fmi3UpdateDiscreteStates", MODE_EVENT);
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
    ENTER("fmi3EnterContinuousTimeMode", MODE_EVENT);
    ME_ONLY("fmi3EnterContinuousTimeMode");
    return to_fmi3(instance_enter_continuous_time_mode(inst));
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    ENTER("fmi3CompletedIntegratorStep", MODE_CONTINUOUS);
    ME_ONLY("fmi3CompletedIntegratorStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    if (enterEventMode) *enterEventMode = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    ENTER("fmi3SetTime", MODE_EVENT | MODE_CONTINUOUS);
    ME_ONLY("fmi3SetTime");
    return to_fmi3(instance_set_time(inst, time));
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    ME_ARRAY_CALL("fmi3SetContinuousStates", MODE_CONTINUOUS, continuousStates,
                  instance_set_states(inst, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    ME_ARRAY_CALL("fmi3GetContinuousStateDerivatives", ME_QUERY_MODES, derivatives,
                  instance_get_derivatives(inst, derivatives, nContinuousStates));
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
    ME_ARRAY_CALL("fmi3GetEventIndicators", ME_QUERY_MODES, eventIndicators,
                  instance_get_event_indicators(inst, eventIndicators, nEventIndicators));
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    ME_ARRAY_CALL("fmi3GetContinuousStates", ME_QUERY_MODES, continuousStates,
                  instance_get_states(inst, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    ME_ARRAY_CALL("fmi3GetNominalsOfContinuousStates", MODES_ANY_BUT_BROKEN, nominals,
                  instance_get_nominals(inst, nominals, nContinuousStates));
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    ENTER("fmi3GetNumberOfEventIndicators", MODES_ANY_BUT_BROKEN);
    if (!nEventIndicators) return to_fmi3(instance_null_argument(inst, "fmi3GetNumberOfEventIndicators", "nEventIndicators"));
    *nEventIndicators = MODEL_EVENT_INDICATORS;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    ENTER("fmi3GetNumberOfContinuousStates", MODES_ANY_BUT_BROKEN);
    if (!nContinuousStates) return to_fmi3(instance_null_argument(inst, "fmi3GetNumberOfContinuousStates", "nContinuousStates"));
    *nContinuousStates = MODEL_CONTINUOUS_STATES;
    return fmi3OK;
}
