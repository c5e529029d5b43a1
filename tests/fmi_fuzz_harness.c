/* A C driver for the SlingshotWeb FMU binaries, for AddressSanitizer/UBSan and valgrind runs.
 *
 *   fmi_fuzz_harness VERSION LIBRARY GUID VARIABLES [SEED [CALLS [--strict]]]
 *   fmi_fuzz_harness VERSION LIBRARY GUID VARIABLES --canary-overflow
 *   fmi_fuzz_harness VERSION LIBRARY GUID VARIABLES --list-functions
 *
 * VERSION is 2 or 3; LIBRARY the FMU's shared library (dlopen-ed); GUID the guid or
 * instantiationToken of its modelDescription.xml; VARIABLES a text file with one variable a
 * line, "vr type causality variability start min max name" (type R, I or B; nan where a value
 * is absent), written by tests/test_fmu_sanitizers.py from the model description.
 *
 * It runs, in order:
 *   1. a full launch in Co-Simulation (200 steps of 1 ms) and in Model Exchange (fixed-step RK4
 *      with event-indicator monitoring), checking the peak of position.y - release.y0;
 *   2. FMU state: get/set, serialize/deserialize, in one and in a second instance, and the
 *      continuation reproduced bit for bit; corrupt serialized bytes refused;
 *   3. every bad input: NaN/inf/out-of-range values of each parameter and input, bad doStep
 *      arguments, calls out of the call sequence, setting calculated parameters and outputs,
 *      unknown value references, a wrong and a NULL GUID, model-exchange calls on a
 *      co-simulation instance; (FMI 3) an instance with a NULL logMessage;
 *   3b. every exported FMI function: with a NULL instance (must return Error), and on CS and ME
 *      instances in Instantiated, InitializationMode and after it with NULL for every pointer
 *      argument, sizes that do not fit, unknown value references and enumerations; the
 *      instance must then reset and run (--list-functions runs this part alone and prints the
 *      names of the functions it called, for comparison with the exported symbols);
 *   4. CALLS (default 10000) FMI calls in random order with random arguments (seeded
 *      xorshift64*, default seed 1): random value references incl. invalid ones, random values
 *      incl. NaN/inf/huge, random step sizes, random call order over up to three instances,
 *      NULL pointers where the standard allows them, random and mutated serialized states.
 *
 * Deterministic checks that fail are counted and make the exit status 1. In the random part the
 * invariants are: every call returns a valid status, a NULL instance is refused, an accepted
 * deserialized state serializes back to the same bytes, and (reported, fatal with --strict)
 * values read with an OK status are finite. The last line is a summary "harness fmiN: ...".
 * --canary-overflow deliberately passes a too-short output array to getReal, so that the
 * caller can check the FMU's own writes are instrumented (AddressSanitizer must report it).
 */
#define _POSIX_C_SOURCE 200809L /* alarm, write */
#include <dlfcn.h>
#include <limits.h>
#include <signal.h>
#include <unistd.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

/* ---- checks, counters, randomness ---------------------------------------------------------- */

static long failures, calls, okCalls, errorCalls, nonfiniteReads, nonfiniteDerivatives;
static long messages, errorMessages, instancesCreated, statesAccepted, mutatedAccepted;
static int strict;

#define CHECK(cond, ...)                                                                        \
    do {                                                                                        \
        if (!(cond)) {                                                                          \
            failures++;                                                                         \
            fprintf(stderr, "CHECK FAILED (line %d): ", __LINE__);                              \
            fprintf(stderr, __VA_ARGS__);                                                       \
            fputc('\n', stderr);                                                                \
        }                                                                                       \
    } while (0)

static uint64_t rngState = 1;

static uint64_t rnd(void) {
    rngState ^= rngState >> 12;
    rngState ^= rngState << 25;
    rngState ^= rngState >> 27;
    return rngState * 0x2545F4914F6CDD1DULL;
}
static double urand(void) { return (double)(rnd() >> 11) * 0x1.0p-53; }
static int irand(int n) { return (int)(rnd() % (uint64_t)n); }

/* A watchdog: an FMI call that does not return within the alarm is reported as a hang. */
static const char *volatile phase = "start";

static void on_alarm(int signal) {
    static const char text[] = "HANG: an FMI call did not return within the watchdog time in ";
    (void)signal;
    if (write(2, text, sizeof text - 1) < 0 || write(2, phase, strlen(phase)) < 0 ||
        write(2, "\n", 1) < 0)
        _exit(4);
    _exit(3);
}

/* ---- the variable table -------------------------------------------------------------------- */

typedef struct {
    unsigned vr;
    char type; /* R, I, B */
    char causality[32], variability[16], name[128];
    double start, min, max;
} Var;

enum { MAX_VARS = 256 };
static Var vars[MAX_VARS];
static int nVars;

static void read_variables(const char *path) {
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "cannot open %s\n", path);
        exit(2);
    }
    while (nVars < MAX_VARS) {
        Var *v = &vars[nVars];
        char start[64], lo[64], hi[64];
        if (fscanf(f, "%u %c %31s %15s %63s %63s %63s %127s", &v->vr, &v->type, v->causality,
                   v->variability, start, lo, hi, v->name) != 8)
            break;
        v->start = strtod(start, NULL);
        v->min = strtod(lo, NULL);
        v->max = strtod(hi, NULL);
        nVars++;
    }
    fclose(f);
    if (nVars < 10) {
        fprintf(stderr, "%s: too few variables (%d)\n", path, nVars);
        exit(2);
    }
}

static const Var *var(const char *name) {
    for (int i = 0; i < nVars; i++)
        if (strcmp(vars[i].name, name) == 0) return &vars[i];
    fprintf(stderr, "variable %s not in the table\n", name);
    exit(2);
}

static int is(const Var *v, const char *causality) { return strcmp(v->causality, causality) == 0; }

/* Real outputs, for reading everything after each step. */
static unsigned outputVrs[MAX_VARS];
static size_t nOutputs;

static void collect_outputs(void) {
    for (int i = 0; i < nVars; i++)
        if (vars[i].type == 'R' && is(&vars[i], "output")) outputVrs[nOutputs++] = vars[i].vr;
}

static int all_finite(const double *v, size_t n) {
    for (size_t i = 0; i < n; i++)
        if (!isfinite(v[i])) return 0;
    return 1;
}

/* ---- loggers ------------------------------------------------------------------------------- */

/* The environment handed to the FMU: the logger checks it comes back unchanged. */
typedef struct {
    unsigned magic;
    char name[32];
} Env;

enum { ENV_MAGIC = 0x5eb5eb };
static char lastMessage[1024];
static int echo;

static void note(const Env *env, const char *instanceName, int status, const char *category,
                 const char *message) {
    messages++;
    if (status >= 3) errorMessages++;
    CHECK(env && env->magic == ENV_MAGIC, "logger: the environment pointer is not ours");
    CHECK(status >= 0 && status <= 4, "logger: status %d", status);
    CHECK(category != NULL, "logger: NULL category");
    CHECK(message != NULL, "logger: NULL message");
    if (instanceName && env && env->magic == ENV_MAGIC && env->name[0])
        CHECK(strcmp(instanceName, env->name) == 0, "logger: instance name '%s', expected '%s'",
              instanceName, env->name);
    if (message) snprintf(lastMessage, sizeof lastMessage, "%s", message); /* reads it all */
    if (echo) fprintf(stderr, "  [%d] %s\n", status, message ? message : "(null)");
}

static void logger2(fmi2ComponentEnvironment env, fmi2String instanceName, fmi2Status status,
                    fmi2String category, fmi2String message, ...) {
    CHECK(instanceName != NULL, "fmi2 logger: NULL instanceName");
    note(env, instanceName, status, category, message);
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                    fmi3String message) {
    note(env, NULL, status, category, message);
}

static int message_has(const char *word) { return strstr(lastMessage, word) != NULL; }

/* ---- the FMI functions of the library ------------------------------------------------------ */

static void *library;

static void *sym(const char *name) {
    void *p = dlsym(library, name);
    if (!p) {
        fprintf(stderr, "the library does not export %s\n", name);
        exit(2);
    }
    return p;
}

#define F2(name) static fmi2##name##TYPE *f2##name
#define F3(name) static fmi3##name##TYPE *f3##name
F2(GetTypesPlatform); F2(GetVersion); F2(SetDebugLogging); F2(Instantiate); F2(FreeInstance);
F2(SetupExperiment); F2(EnterInitializationMode); F2(ExitInitializationMode); F2(Terminate);
F2(Reset); F2(GetReal); F2(GetInteger); F2(GetBoolean); F2(GetString); F2(SetReal);
F2(SetInteger); F2(SetBoolean); F2(SetString); F2(GetFMUstate); F2(SetFMUstate);
F2(FreeFMUstate); F2(SerializedFMUstateSize); F2(SerializeFMUstate); F2(DeSerializeFMUstate);
F2(GetDirectionalDerivative); F2(EnterEventMode); F2(NewDiscreteStates);
F2(EnterContinuousTimeMode); F2(CompletedIntegratorStep); F2(SetTime); F2(SetContinuousStates);
F2(GetDerivatives); F2(GetEventIndicators); F2(GetContinuousStates);
F2(GetNominalsOfContinuousStates); F2(SetRealInputDerivatives); F2(GetRealOutputDerivatives);
F2(DoStep); F2(CancelStep); F2(GetStatus); F2(GetRealStatus); F2(GetIntegerStatus);
F2(GetBooleanStatus); F2(GetStringStatus);
F3(GetVersion); F3(SetDebugLogging); F3(InstantiateModelExchange); F3(InstantiateCoSimulation);
F3(InstantiateScheduledExecution); F3(FreeInstance); F3(EnterInitializationMode);
F3(ExitInitializationMode); F3(EnterEventMode); F3(Terminate); F3(Reset); F3(GetFloat32);
F3(GetFloat64); F3(GetInt8); F3(GetUInt8); F3(GetInt16); F3(GetUInt16); F3(GetInt32);
F3(GetUInt32); F3(GetInt64); F3(GetUInt64); F3(GetBoolean); F3(GetString); F3(GetBinary);
F3(GetClock); F3(SetFloat32); F3(SetFloat64); F3(SetInt8); F3(SetUInt8); F3(SetInt16);
F3(SetUInt16); F3(SetInt32); F3(SetUInt32); F3(SetInt64); F3(SetUInt64); F3(SetBoolean);
F3(SetString); F3(SetBinary); F3(SetClock); F3(GetNumberOfVariableDependencies);
F3(GetVariableDependencies); F3(GetFMUState); F3(SetFMUState); F3(FreeFMUState);
F3(SerializedFMUStateSize); F3(SerializeFMUState); F3(DeserializeFMUState);
F3(GetDirectionalDerivative); F3(GetAdjointDerivative); F3(EnterConfigurationMode);
F3(ExitConfigurationMode); F3(GetIntervalDecimal); F3(GetIntervalFraction);
F3(GetShiftDecimal); F3(GetShiftFraction); F3(SetIntervalDecimal); F3(SetIntervalFraction);
F3(SetShiftDecimal); F3(SetShiftFraction); F3(EvaluateDiscreteStates);
F3(UpdateDiscreteStates); F3(EnterContinuousTimeMode); F3(CompletedIntegratorStep);
F3(SetTime); F3(SetContinuousStates); F3(GetContinuousStateDerivatives);
F3(GetEventIndicators); F3(GetContinuousStates); F3(GetNominalsOfContinuousStates);
F3(GetNumberOfEventIndicators); F3(GetNumberOfContinuousStates); F3(EnterStepMode);
F3(GetOutputDerivatives); F3(DoStep); F3(ActivateModelPartition);

#define L2(name) *(void **)(&f2##name) = sym("fmi2" #name)
#define L3(name) *(void **)(&f3##name) = sym("fmi3" #name)

static void load2(void) {
    L2(GetTypesPlatform); L2(GetVersion); L2(SetDebugLogging); L2(Instantiate);
    L2(FreeInstance); L2(SetupExperiment); L2(EnterInitializationMode);
    L2(ExitInitializationMode); L2(Terminate); L2(Reset); L2(GetReal); L2(GetInteger);
    L2(GetBoolean); L2(GetString); L2(SetReal); L2(SetInteger); L2(SetBoolean); L2(SetString);
    L2(GetFMUstate); L2(SetFMUstate); L2(FreeFMUstate); L2(SerializedFMUstateSize);
    L2(SerializeFMUstate); L2(DeSerializeFMUstate); L2(GetDirectionalDerivative);
    L2(EnterEventMode); L2(NewDiscreteStates); L2(EnterContinuousTimeMode);
    L2(CompletedIntegratorStep); L2(SetTime); L2(SetContinuousStates); L2(GetDerivatives);
    L2(GetEventIndicators); L2(GetContinuousStates); L2(GetNominalsOfContinuousStates);
    L2(SetRealInputDerivatives); L2(GetRealOutputDerivatives); L2(DoStep); L2(CancelStep);
    L2(GetStatus); L2(GetRealStatus); L2(GetIntegerStatus); L2(GetBooleanStatus);
    L2(GetStringStatus);
}

static void load3(void) {
    L3(GetVersion); L3(SetDebugLogging); L3(InstantiateModelExchange);
    L3(InstantiateCoSimulation); L3(InstantiateScheduledExecution); L3(FreeInstance);
    L3(EnterInitializationMode); L3(ExitInitializationMode); L3(EnterEventMode); L3(Terminate);
    L3(Reset); L3(GetFloat32); L3(GetFloat64); L3(GetInt8); L3(GetUInt8); L3(GetInt16);
    L3(GetUInt16); L3(GetInt32); L3(GetUInt32); L3(GetInt64); L3(GetUInt64); L3(GetBoolean);
    L3(GetString); L3(GetBinary); L3(GetClock); L3(SetFloat32); L3(SetFloat64); L3(SetInt8);
    L3(SetUInt8); L3(SetInt16); L3(SetUInt16); L3(SetInt32); L3(SetUInt32); L3(SetInt64);
    L3(SetUInt64); L3(SetBoolean); L3(SetString); L3(SetBinary); L3(SetClock);
    L3(GetNumberOfVariableDependencies); L3(GetVariableDependencies); L3(GetFMUState);
    L3(SetFMUState); L3(FreeFMUState); L3(SerializedFMUStateSize); L3(SerializeFMUState);
    L3(DeserializeFMUState); L3(GetDirectionalDerivative); L3(GetAdjointDerivative);
    L3(EnterConfigurationMode); L3(ExitConfigurationMode); L3(GetIntervalDecimal);
    L3(GetIntervalFraction); L3(GetShiftDecimal); L3(GetShiftFraction);
    L3(SetIntervalDecimal); L3(SetIntervalFraction); L3(SetShiftDecimal);
    L3(SetShiftFraction); L3(EvaluateDiscreteStates); L3(UpdateDiscreteStates);
    L3(EnterContinuousTimeMode); L3(CompletedIntegratorStep); L3(SetTime);
    L3(SetContinuousStates); L3(GetContinuousStateDerivatives); L3(GetEventIndicators);
    L3(GetContinuousStates); L3(GetNominalsOfContinuousStates); L3(GetNumberOfEventIndicators);
    L3(GetNumberOfContinuousStates); L3(EnterStepMode); L3(GetOutputDerivatives); L3(DoStep);
    L3(ActivateModelPartition);
}

/* ---- a version-independent layer over the two APIs ------------------------------------------ */

static int version;
static const char *guid;

/* Every FMI call goes through this: counts it and checks the status is a valid one. */
static int counted(int status) {
    calls++;
    CHECK(status >= 0 && status <= 4, "invalid status %d", status);
    if (status == 0) okCalls++;
    if (status >= 3) errorCalls++;
    return status;
}

enum { CB_FULL, CB_NO_ALLOCATORS, CB_NO_LOGGER };

static fmi2CallbackFunctions callbacks2(int kind, Env *env) {
    fmi2CallbackFunctions cb = {kind == CB_NO_LOGGER ? NULL : logger2,
                                kind == CB_NO_ALLOCATORS ? NULL : calloc,
                                kind == CB_NO_ALLOCATORS ? NULL : free, NULL, env};
    return cb;
}

/* FMI 2 keeps the callbacks pointer: one struct per environment, alive as long as it is. */
typedef struct {
    Env env;
    fmi2CallbackFunctions cb;
} Owner;

static void *instantiate(Owner *owner, const char *name, int me, const char *token, int cbKind) {
    void *c;
    snprintf(owner->env.name, sizeof owner->env.name, "%s", name ? name : "");
    owner->env.magic = ENV_MAGIC;
    /* loggingOn: every refusal must say why (with loggingOn = false an FMI 3 FMU says nothing) */
    if (version == 2) {
        owner->cb = callbacks2(cbKind, &owner->env);
        c = f2Instantiate(name, me ? fmi2ModelExchange : fmi2CoSimulation, token,
                          "file:///nonexistent/resources", &owner->cb, fmi2False, fmi2True);
    } else if (me) {
        c = f3InstantiateModelExchange(name, token, "/nonexistent/resources/", fmi3False,
                                       fmi3True, &owner->env,
                                       cbKind == CB_NO_LOGGER ? NULL : logger3);
    } else {
        c = f3InstantiateCoSimulation(name, token, "/nonexistent/resources/", fmi3False,
                                      fmi3True, fmi3False, fmi3False, NULL, 0, &owner->env,
                                      cbKind == CB_NO_LOGGER ? NULL : logger3, NULL);
    }
    calls++;
    if (c) instancesCreated++;
    return c;
}

static void free_instance(void *c) {
    calls++;
    if (version == 2) f2FreeInstance(c);
    else f3FreeInstance(c);
}

static int set_real(void *c, const unsigned *vr, size_t n, const double *v) {
    return counted(version == 2 ? f2SetReal(c, vr, n, v) : f3SetFloat64(c, vr, n, v, n));
}
static int get_real(void *c, const unsigned *vr, size_t n, double *v) {
    return counted(version == 2 ? f2GetReal(c, vr, n, v) : f3GetFloat64(c, vr, n, v, n));
}
static int set_int(void *c, const unsigned *vr, size_t n, const int *v) {
    return counted(version == 2 ? f2SetInteger(c, vr, n, v) : f3SetInt32(c, vr, n, v, n));
}
static int get_int(void *c, const unsigned *vr, size_t n, int *v) {
    return counted(version == 2 ? f2GetInteger(c, vr, n, v) : f3GetInt32(c, vr, n, v, n));
}
static int set_bool(void *c, const unsigned *vr, size_t n, const int *v) {
    fmi3Boolean b[16];
    if (version == 2) return counted(f2SetBoolean(c, vr, n, v));
    for (size_t i = 0; i < n && i < 16; i++) b[i] = v[i] != 0;
    return counted(f3SetBoolean(c, vr, n, v ? b : NULL, n));
}
static int get_bool(void *c, const unsigned *vr, size_t n, int *v) {
    fmi3Boolean b[16] = {0};
    int st;
    if (version == 2) return counted(f2GetBoolean(c, vr, n, v));
    st = counted(f3GetBoolean(c, vr, n, v ? b : NULL, n));
    for (size_t i = 0; st == 0 && v && i < n && i < 16; i++) v[i] = b[i];
    return st;
}
static int enter_init(void *c, int tolDefined, double tol, double start) {
    if (version == 2) {
        const int st = counted(f2SetupExperiment(c, tolDefined, tol, start, fmi2False, 0.0));
        if (st > 1) return st;
        return counted(f2EnterInitializationMode(c));
    }
    return counted(f3EnterInitializationMode(c, tolDefined, tol, start, fmi3False, 0.0));
}
static int exit_init(void *c) {
    return counted(version == 2 ? f2ExitInitializationMode(c) : f3ExitInitializationMode(c));
}
static int terminate_(void *c) { return counted(version == 2 ? f2Terminate(c) : f3Terminate(c)); }
static int reset(void *c) { return counted(version == 2 ? f2Reset(c) : f3Reset(c)); }
static int do_step(void *c, double t, double h) {
    fmi3Boolean event = fmi3False, terminate = fmi3False, early = fmi3False;
    double last = 0.0;
    if (version == 2) return counted(f2DoStep(c, t, h, fmi2True));
    return counted(f3DoStep(c, t, h, fmi3True, &event, &terminate, &early, &last));
}
static int enter_event(void *c) {
    return counted(version == 2 ? f2EnterEventMode(c) : f3EnterEventMode(c));
}
static int update_discrete(void *c) {
    if (version == 2) {
        fmi2EventInfo info;
        memset(&info, 0, sizeof info);
        return counted(f2NewDiscreteStates(c, &info));
    } else {
        fmi3Boolean a, b, d, e, f;
        double next;
        return counted(f3UpdateDiscreteStates(c, &a, &b, &d, &e, &f, &next));
    }
}
static int enter_ct(void *c) {
    return counted(version == 2 ? f2EnterContinuousTimeMode(c) : f3EnterContinuousTimeMode(c));
}
static int completed(void *c) {
    if (version == 2) {
        fmi2Boolean enter, term;
        return counted(f2CompletedIntegratorStep(c, fmi2True, &enter, &term));
    } else {
        fmi3Boolean enter, term;
        return counted(f3CompletedIntegratorStep(c, fmi3True, &enter, &term));
    }
}
static int set_time(void *c, double t) {
    return counted(version == 2 ? f2SetTime(c, t) : f3SetTime(c, t));
}
static int set_states(void *c, const double *x, size_t n) {
    return counted(version == 2 ? f2SetContinuousStates(c, x, n) : f3SetContinuousStates(c, x, n));
}
static int get_states(void *c, double *x, size_t n) {
    return counted(version == 2 ? f2GetContinuousStates(c, x, n) : f3GetContinuousStates(c, x, n));
}
static int get_der(void *c, double *x, size_t n) {
    return counted(version == 2 ? f2GetDerivatives(c, x, n)
                                : f3GetContinuousStateDerivatives(c, x, n));
}
static int get_ind(void *c, double *x, size_t n) {
    return counted(version == 2 ? f2GetEventIndicators(c, x, n) : f3GetEventIndicators(c, x, n));
}
static int get_nom(void *c, double *x, size_t n) {
    return counted(version == 2 ? f2GetNominalsOfContinuousStates(c, x, n)
                                : f3GetNominalsOfContinuousStates(c, x, n));
}
static int get_state(void *c, void **s) {
    return counted(version == 2 ? f2GetFMUstate(c, s) : f3GetFMUState(c, s));
}
static int set_state(void *c, void *s) {
    return counted(version == 2 ? f2SetFMUstate(c, s) : f3SetFMUState(c, s));
}
static int free_state(void *c, void **s) {
    return counted(version == 2 ? f2FreeFMUstate(c, s) : f3FreeFMUState(c, s));
}
static int ser_size(void *c, void *s, size_t *n) {
    return counted(version == 2 ? f2SerializedFMUstateSize(c, s, n)
                                : f3SerializedFMUStateSize(c, s, n));
}
static int serialize(void *c, void *s, char *buffer, size_t n) {
    return counted(version == 2 ? f2SerializeFMUstate(c, s, buffer, n)
                                : f3SerializeFMUState(c, s, (fmi3Byte *)buffer, n));
}
static int deserialize(void *c, const char *buffer, size_t n, void **s) {
    return counted(version == 2 ? f2DeSerializeFMUstate(c, buffer, n, s)
                                : f3DeserializeFMUState(c, (const fmi3Byte *)buffer, n, s));
}
static int dir_der(void *c, const unsigned *unknowns, size_t nu, const unsigned *knowns,
                   size_t nk, const double *seed, double *sensitivity) {
    return counted(version == 2
                       ? f2GetDirectionalDerivative(c, unknowns, nu, knowns, nk, seed, sensitivity)
                       : f3GetDirectionalDerivative(c, unknowns, nu, knowns, nk, seed, nk,
                                                    sensitivity, nu));
}

static int read_outputs(void *c, double *values) { return get_real(c, outputVrs, nOutputs, values); }

static int set_one_real(void *c, const char *name, double value) {
    return set_real(c, &var(name)->vr, 1, &value);
}

/* An error status and an error message; EXPECT_ERROR_NAMING also wants `word` in the message. */
#define EXPECT_ERROR(call)                                                                      \
    do {                                                                                        \
        const long before_ = errorMessages;                                                     \
        const int st_ = (call);                                                                 \
        CHECK(st_ == 3, "expected an error from %s, got %d", #call, st_);                       \
        CHECK(errorMessages > before_, "no error message from %s", #call);                      \
    } while (0)
#define EXPECT_ERROR_NAMING(call, word)                                                         \
    do {                                                                                        \
        EXPECT_ERROR(call);                                                                     \
        CHECK(message_has(word), "the message of %s does not mention '%s': %s", #call, word,     \
              lastMessage);                                                                     \
    } while (0)
/* Calls the standard does not allow at all (NULL instance, NULL required pointer): an error
 * status is enough; the FMU may not be able to log. */
#define EXPECT_ERROR_STATUS(call)                                                               \
    do {                                                                                        \
        const int st_ = (call);                                                                 \
        CHECK(st_ == 3, "expected an error from %s, got %d", #call, st_);                       \
    } while (0)

/* A refusal the instance c carries on after: the FMU state from before the check is set again
 * (an Error leaves FMI 2 in its Error state and FMI 3 in Terminated: FMI 2.0.5 sections 3.2.3 and
 * 4.2.4, FMI 3.0.2 section 2.3.1). get_state and friends are defined below. */
static int get_state(void *c, void **s);
static int set_state(void *c, void *s);
static int free_state(void *c, void **s);
#define REFUSED(c, check)                                                                       \
    do {                                                                                        \
        void *saved_ = NULL;                                                                    \
        CHECK(get_state((c), &saved_) == 0, "get the state before %s", #check);                 \
        check;                                                                                  \
        CHECK(set_state((c), saved_) == 0 && free_state((c), &saved_) == 0,                     \
              "set the state from before %s", #check);                                          \
    } while (0)

/* ---- 1. launches ----------------------------------------------------------------------------- */

static Owner mainOwner, secondOwner;

static void *initialized(Owner *owner, const char *name, int me) {
    void *c = instantiate(owner, name, me, guid, CB_FULL);
    CHECK(c != NULL, "instantiate %s failed: %s", name, lastMessage);
    if (!c) exit(1);
    CHECK(enter_init(c, 0, 0.0, 0.0) == 0, "enter initialization: %s", lastMessage);
    CHECK(exit_init(c) == 0, "exit initialization: %s", lastMessage);
    return c;
}

static void check_peak(const char *what, double peak) {
    printf("%s: peak of position.y - release.y0 = %.4f mm\n", what, peak * 1e3);
    CHECK(fabs(peak - 15.07e-3) < 0.05e-3, "%s: peak %.5f mm, expected 15.07 mm", what,
          peak * 1e3);
}

static void launch_cs(void) {
    void *c = initialized(&mainOwner, "launchCS", 0);
    double out[MAX_VARS], y, peak = -INFINITY;
    const unsigned vy = var("position.y")->vr;
    for (int k = 0; k < 200; k++) {
        CHECK(do_step(c, k * 1e-3, 1e-3) == 0, "doStep %d: %s", k, lastMessage);
        CHECK(read_outputs(c, out) == 0 && all_finite(out, nOutputs), "outputs at step %d", k);
        CHECK(get_real(c, &vy, 1, &y) == 0, "position.y");
        if (y > peak) peak = y;
    }
    check_peak("CS launch", peak - var("release.y0")->start);
    CHECK(terminate_(c) == 0, "terminate");
    free_instance(c);
}

/* Model exchange with a fixed-step RK4 of 20 us, entering event mode on indicator sign changes. */
static void launch_me(void) {
    void *c = initialized(&mainOwner, "launchME", 1);
    const double h = 2e-5;
    double x[5], k1[5], k2[5], k3[5], k4[5], tmp[5], g[3], gOld[3], peak = -INFINITY;
    long events = 0;
    CHECK(update_discrete(c) == 0, "update discrete states");
    CHECK(enter_ct(c) == 0, "enter continuous-time mode");
    CHECK(get_states(c, x, 5) == 0, "states");
    CHECK(get_ind(c, gOld, 3) == 0, "indicators");
    for (int k = 0; k < 10000; k++) {
        const double t = k * h;
        double *stages[4] = {k1, k2, k3, k4};
        const double offsets[4] = {0.0, 0.5, 0.5, 1.0};
        for (int s = 0; s < 4; s++) {
            for (int i = 0; i < 5; i++)
                tmp[i] = s == 0 ? x[i] : x[i] + offsets[s] * h * stages[s - 1][i];
            CHECK(set_time(c, t + offsets[s] * h) == 0, "setTime");
            CHECK(set_states(c, tmp, 5) == 0, "setContinuousStates");
            CHECK(get_der(c, stages[s], 5) == 0 && all_finite(stages[s], 5), "derivatives");
        }
        for (int i = 0; i < 5; i++) x[i] += h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
        CHECK(set_time(c, t + h) == 0, "setTime");
        CHECK(set_states(c, x, 5) == 0, "setContinuousStates");
        CHECK(completed(c) == 0, "completedIntegratorStep");
        CHECK(get_ind(c, g, 3) == 0, "indicators");
        if ((g[0] > 0) != (gOld[0] > 0) || (g[1] > 0) != (gOld[1] > 0) ||
            (g[2] > 0) != (gOld[2] > 0)) {
            events++;
            CHECK(enter_event(c) == 0, "enter event mode");
            CHECK(update_discrete(c) == 0, "update discrete states");
            CHECK(enter_ct(c) == 0, "enter continuous-time mode");
        }
        memcpy(gOld, g, sizeof g);
        if (x[2] > peak) peak = x[2];
    }
    printf("ME launch: %ld switch events\n", events);
    CHECK(events > 0, "the tension line never became taut");
    check_peak("ME launch", peak - var("release.y0")->start);
    CHECK(terminate_(c) == 0, "terminate");
    free_instance(c);
}

/* ---- 2. FMU state ------------------------------------------------------------------------------ */

static void run_steps(void *c, double t0, int n, double *record) {
    for (int k = 0; k < n; k++) {
        CHECK(do_step(c, t0 + k * 1e-3, 1e-3) == 0, "doStep: %s", lastMessage);
        CHECK(read_outputs(c, record + (size_t)k * nOutputs) == 0, "outputs");
    }
}

static void state_checks(void) {
    void *c = initialized(&mainOwner, "state", 0), *other;
    void *s = NULL, *copy = NULL, *foreign = NULL, *reused = NULL;
    size_t size = 0, n = 150 * nOutputs;
    double *reference = calloc(n, sizeof(double)), *again = calloc(n, sizeof(double));
    char *buffer, *second, *bigger;
    run_steps(c, 0.0, 50, reference);
    CHECK(get_state(c, &s) == 0 && s, "getFMUState");
    CHECK(ser_size(c, s, &size) == 0 && size > 16, "serialized size");
    buffer = malloc(size);
    second = malloc(size);
    bigger = calloc(size + 1, 1);
    CHECK(serialize(c, s, buffer, size) == 0, "serialize");
    run_steps(c, 0.05, 150, reference);
    CHECK(set_state(c, s) == 0, "setFMUState");
    run_steps(c, 0.05, 150, again);
    CHECK(memcmp(reference, again, n * sizeof(double)) == 0, "continuation after setFMUState");
    CHECK(deserialize(c, buffer, size, &copy) == 0 && copy, "deserialize");
    CHECK(serialize(c, copy, second, size) == 0 && memcmp(buffer, second, size) == 0,
          "serialize(deserialize(bytes)) != bytes");
    CHECK(set_state(c, copy) == 0, "set deserialized");
    run_steps(c, 0.05, 150, again);
    CHECK(memcmp(reference, again, n * sizeof(double)) == 0, "continuation after deserialize");
    /* deserializing into an existing state reuses it */
    reused = copy;
    CHECK(deserialize(c, buffer, size, &reused) == 0 && reused == copy, "deserialize into state");
    /* a second instance */
    other = initialized(&secondOwner, "stateOther", 0);
    CHECK(deserialize(other, buffer, size, &foreign) == 0 && foreign, "deserialize in other");
    CHECK(set_state(other, foreign) == 0, "set in other");
    run_steps(other, 0.05, 150, again);
    CHECK(memcmp(reference, again, n * sizeof(double)) == 0, "continuation in another instance");
    /* corrupt bytes */
    {
        void *bad = NULL;
        memcpy(bigger, buffer, size);
        EXPECT_ERROR(deserialize(c, buffer, size - 1, &bad));
        EXPECT_ERROR(deserialize(c, bigger, size + 1, &bad));
        EXPECT_ERROR(deserialize(c, buffer, 0, &bad));
        bigger[0] ^= 0x5a;
        EXPECT_ERROR(deserialize(c, bigger, size, &bad));
        CHECK(bad == NULL, "a refused deserialization returned a state");
        EXPECT_ERROR(serialize(c, s, second, size - 1));
        EXPECT_ERROR_STATUS(set_state(c, NULL));
    }
    /* freeing: NULL state pointers are ignored */
    {
        void *none = NULL;
        CHECK(free_state(c, &none) == 0, "free a NULL state");
    }
    CHECK(free_state(c, &s) == 0 && s == NULL, "free state");
    CHECK(free_state(c, &copy) == 0 && copy == NULL, "free copy");
    CHECK(free_state(other, &foreign) == 0, "free foreign");
    free_instance(other);
    /* reset, then the same launch again */
    {
        double *first = calloc(n, sizeof(double));
        CHECK(reset(c) == 0, "reset");
        CHECK(enter_init(c, 0, 0.0, 0.0) == 0 && exit_init(c) == 0, "initialize after reset");
        run_steps(c, 0.0, 150, first);
        CHECK(reset(c) == 0, "reset");
        CHECK(enter_init(c, 0, 0.0, 0.0) == 0 && exit_init(c) == 0, "initialize after reset");
        run_steps(c, 0.0, 150, again);
        CHECK(memcmp(first, again, n * sizeof(double)) == 0, "rerun after reset");
        free(first);
    }
    free_instance(c);
    /* model exchange: states, time and derivatives come back */
    {
        void *m = initialized(&mainOwner, "stateME", 1), *ms = NULL;
        double x[5] = {-4e-4, 0.01, -0.009, 0.8, 1e-9}, y[5] = {0, 0, 1e-3, 0, 0}, d1[5], d2[5];
        double back[5];
        CHECK(enter_ct(m) == 0, "enter continuous time");
        CHECK(set_time(m, 0.003) == 0 && set_states(m, x, 5) == 0, "set");
        CHECK(get_der(m, d1, 5) == 0, "derivatives");
        CHECK(get_state(m, &ms) == 0, "get ME state");
        CHECK(set_time(m, 0.01) == 0 && set_states(m, y, 5) == 0, "change");
        CHECK(set_state(m, ms) == 0, "set ME state");
        CHECK(get_der(m, d2, 5) == 0 && memcmp(d1, d2, sizeof d1) == 0, "ME derivatives back");
        CHECK(get_states(m, back, 5) == 0 && memcmp(back, x, sizeof x) == 0, "ME states back");
        CHECK(free_state(m, &ms) == 0, "free ME state");
        free_instance(m);
    }
    free(reference);
    free(again);
    free(buffer);
    free(second);
    free(bigger);
}

/* ---- 3. bad inputs ------------------------------------------------------------------------------ */

static void check_outputs_finite(void *c, const char *after) {
    double out[MAX_VARS];
    if (read_outputs(c, out) == 0) CHECK(all_finite(out, nOutputs), "NaN outputs after %s", after);
}

static void bad_values(void) {
    for (int i = 0; i < nVars; i++) {
        const Var *v = &vars[i];
        void *c;
        if (!(is(v, "parameter") || is(v, "input")) || v->type == 'B') continue;
        c = instantiate(&mainOwner, "bad", 0, guid, CB_FULL);
        if (v->type == 'R') {
            const double bad[] = {NAN, INFINITY, -INFINITY, v->min - fabs(v->min) - 1.0,
                                  v->max + fabs(v->max) + 1.0, -1e308, 1e308};
            for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
                REFUSED(c, EXPECT_ERROR_NAMING(set_real(c, &v->vr, 1, &bad[k]), v->name));
            }
        } else {
            const int bad[] = {(int)v->min - 1, (int)v->max + 1, INT_MIN, INT_MAX};
            for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
                if (bad[k] >= v->min && bad[k] <= v->max) continue;
                REFUSED(c, EXPECT_ERROR_NAMING(set_int(c, &v->vr, 1, &bad[k]), v->name));
            }
        }
        CHECK(enter_init(c, 0, 0.0, 0.0) == 0 && exit_init(c) == 0, "initialize after bad %s",
              v->name);
        check_outputs_finite(c, v->name);
        CHECK(do_step(c, 0.0, 1e-3) == 0, "step after bad %s", v->name);
        check_outputs_finite(c, v->name);
        free_instance(c);
    }
}

static void bad_calls(void) {
    void *c = instantiate(&mainOwner, "sequence", 0, guid, CB_FULL);
    double value = 1.0, out[MAX_VARS], x[8] = {0};
    const int one = 1;
    const unsigned unknown = 9999, mass = var("spider.mass")->vr;
    /* before initialization */
    REFUSED(c, EXPECT_ERROR(do_step(c, 0.0, 1e-3)));
    if (version == 2) REFUSED(c, EXPECT_ERROR(read_outputs(c, out))); /* FMI 3: start values */
    REFUSED(c, EXPECT_ERROR(exit_init(c)));
    REFUSED(c, EXPECT_ERROR(terminate_(c)));
    REFUSED(c, EXPECT_ERROR_NAMING(set_real(c, &unknown, 1, &value), "9999"));
    for (int i = 0; i < nVars; i++)
        if (vars[i].type == 'R' && !is(&vars[i], "parameter") && !is(&vars[i], "input"))
            REFUSED(c, EXPECT_ERROR_NAMING(set_real(c, &vars[i].vr, 1, &value), vars[i].name));
    CHECK(set_real(c, NULL, 0, NULL) == 0, "empty setReal with NULL arrays");
    REFUSED(c, EXPECT_ERROR(set_real(c, NULL, 1, &value)));
    REFUSED(c, EXPECT_ERROR_NAMING(set_int(c, &mass, 1, &one), "1"));
    /* initialization mode */
    CHECK(enter_init(c, 0, 0.0, 0.0) == 0, "enter initialization");
    REFUSED(c, EXPECT_ERROR_NAMING(get_real(c, &unknown, 1, &value), "9999"));
    REFUSED(c, EXPECT_ERROR(do_step(c, 0.0, 1e-3)));
    REFUSED(c, EXPECT_ERROR(enter_init(c, 0, 0.0, 0.0)));
    REFUSED(c, EXPECT_ERROR(set_time(c, 0.0))); /* ME function on a CS instance */
    REFUSED(c, EXPECT_ERROR(get_der(c, x, 5)));
    REFUSED(c, EXPECT_ERROR(get_ind(c, x, 3)));
    CHECK(exit_init(c) == 0, "exit initialization");
    /* step mode */
    REFUSED(c, EXPECT_ERROR(exit_init(c)));
    REFUSED(c, EXPECT_ERROR_NAMING(set_one_real(c, "spider.mass", 2e-6), "spider.mass"));
    REFUSED(c, EXPECT_ERROR(enter_event(c)));
    REFUSED(c, EXPECT_ERROR(enter_ct(c)));
    REFUSED(c, EXPECT_ERROR(set_states(c, x, 5)));
    REFUSED(c, EXPECT_ERROR(get_states(c, x, 5)));
    REFUSED(c, EXPECT_ERROR(get_nom(c, x, 5)));
    REFUSED(c, EXPECT_ERROR(completed(c)));
    REFUSED(c, EXPECT_ERROR(update_discrete(c)));
    REFUSED(c, EXPECT_ERROR_NAMING(do_step(c, 0.0, -1e-3), "communicationStepSize"));
    REFUSED(c, EXPECT_ERROR(do_step(c, 0.0, 0.0)));
    REFUSED(c, EXPECT_ERROR(do_step(c, 0.0, NAN)));
    REFUSED(c, EXPECT_ERROR(do_step(c, 0.0, INFINITY)));
    REFUSED(c, EXPECT_ERROR_NAMING(do_step(c, 0.5, 1e-3), "currentCommunicationPoint"));
    REFUSED(c, EXPECT_ERROR(do_step(c, NAN, 1e-3)));
    check_outputs_finite(c, "bad doStep");
    CHECK(do_step(c, 0.0, 1e-3) == 0, "doStep after the bad ones");
    CHECK(terminate_(c) == 0, "terminate");
    REFUSED(c, EXPECT_ERROR(do_step(c, 1e-3, 1e-3)));
    free_instance(c);
    /* model exchange instance: doStep refused, bad states refused */
    c = initialized(&mainOwner, "sequenceME", 1);
    REFUSED(c, EXPECT_ERROR(do_step(c, 0.0, 1e-3)));
    CHECK(enter_ct(c) == 0, "enter continuous time");
    x[1] = NAN;
    REFUSED(c, EXPECT_ERROR(set_states(c, x, 5)));
    x[1] = 0.0;
    REFUSED(c, EXPECT_ERROR(set_states(c, x, 4)));
    REFUSED(c, EXPECT_ERROR(get_der(c, x, 6)));
    REFUSED(c, EXPECT_ERROR(set_time(c, NAN)));
    EXPECT_ERROR_STATUS(set_states(c, NULL, 5));
    check_outputs_finite(c, "bad ME calls");
    free_instance(c);
    /* wrong and NULL GUID */
    for (int me = 0; me < 2; me++) {
        const long before = errorMessages;
        CHECK(instantiate(&mainOwner, "wrong", me, "{not-the-guid}", CB_FULL) == NULL,
              "wrong GUID accepted");
        CHECK(errorMessages > before, "no message for a wrong GUID");
        CHECK(instantiate(&mainOwner, "null", me, NULL, CB_FULL) == NULL, "NULL GUID accepted");
    }
    /* a NULL instance is refused, never dereferenced; freeing it is a no-op */
    EXPECT_ERROR_STATUS(do_step(NULL, 0.0, 1e-3));
    EXPECT_ERROR_STATUS(read_outputs(NULL, out));
    EXPECT_ERROR_STATUS(reset(NULL));
    free_instance(NULL);
    /* instances without a logger or (FMI 2) with the C library's allocators */
    for (int kind = CB_NO_ALLOCATORS; kind <= CB_NO_LOGGER; kind++) {
        c = instantiate(&mainOwner, "callbacks", 0, guid, kind);
        CHECK(c != NULL, "instantiate with callbacks kind %d", kind);
        if (!c) continue;
        value = NAN;
        REFUSED(c, CHECK(set_real(c, &mass, 1, &value) == 3,
                         "NaN mass accepted (callbacks kind %d)", kind));
        CHECK(enter_init(c, 0, 0.0, 0.0) == 0 && exit_init(c) == 0, "initialize");
        REFUSED(c, CHECK(do_step(c, 0.0, -1.0) == 3, "negative step accepted"));
        for (int k = 0; k < 50; k++) CHECK(do_step(c, k * 1e-3, 1e-3) == 0, "doStep");
        check_outputs_finite(c, "a run without a logger");
        {
            void *s = NULL;
            CHECK(get_state(c, &s) == 0 && free_state(c, &s) == 0, "state without a logger");
        }
        free_instance(c);
    }
}

/* ---- 3b. every exported function with a NULL instance and with bad arguments ---------------- */

/* The names of the functions called below, for --list-functions (the test compares them with
 * the library's exported symbols). */
enum { MAX_COVERED = 128 };
static const char *covered[MAX_COVERED];
static int nCovered;

static void cover(const char *name) {
    for (int i = 0; i < nCovered; i++)
        if (strcmp(covered[i], name) == 0) return;
    if (nCovered < MAX_COVERED) covered[nCovered++] = name;
}

/* `call` is a status-returning FMI call on the instance c: it must return a valid status, and
 * an error where c is NULL. */
#define ANY(name, call)                                                                         \
    do {                                                                                        \
        const int st_ = counted(call);                                                          \
        cover(name);                                                                            \
        if (!c) CHECK(st_ == 3, "%s with a NULL instance returned %d, not Error", name, st_);   \
    } while (0)

/* Every FMI 2 function taking an instance, with NULL for every pointer argument, sizes that do
 * not fit, and value references and enumerations out of range. */
static void every_function2(void *c) {
    static const fmi2ValueReference badVr[2] = {99999u, 0u};
    fmi2Real r[2] = {NAN, INFINITY};
    fmi2Integer i[2] = {INT_MIN, INT_MAX};
    fmi2Boolean b[2] = {7, -1};
    fmi2String str[2] = {NULL, "x"};
    fmi2String categories[2] = {NULL, "noSuchCategory"};
    fmi2FMUstate state = NULL;
    fmi2Boolean flag;
    fmi2Status status;
    fmi2Integer integer;
    fmi2String text;
    size_t size;
    char bytes[8] = {0};
    ANY("fmi2SetDebugLogging", f2SetDebugLogging(c, fmi2True, 2, NULL));
    ANY("fmi2SetDebugLogging", f2SetDebugLogging(c, fmi2True, 2, categories));
    ANY("fmi2SetupExperiment", f2SetupExperiment(c, fmi2True, NAN, INFINITY, fmi2True, -1.0));
    ANY("fmi2EnterInitializationMode", f2EnterInitializationMode(c));
    ANY("fmi2ExitInitializationMode", f2ExitInitializationMode(c));
    ANY("fmi2GetReal", f2GetReal(c, NULL, 2, NULL));
    ANY("fmi2GetReal", f2GetReal(c, badVr, 2, r));
    ANY("fmi2GetInteger", f2GetInteger(c, NULL, 2, NULL));
    ANY("fmi2GetInteger", f2GetInteger(c, badVr, 2, i));
    ANY("fmi2GetBoolean", f2GetBoolean(c, NULL, 2, NULL));
    ANY("fmi2GetBoolean", f2GetBoolean(c, badVr, 2, b));
    ANY("fmi2GetString", f2GetString(c, NULL, 2, NULL));
    ANY("fmi2GetString", f2GetString(c, badVr, 2, str));
    ANY("fmi2SetReal", f2SetReal(c, NULL, 2, NULL));
    ANY("fmi2SetReal", f2SetReal(c, badVr, 2, r));
    ANY("fmi2SetInteger", f2SetInteger(c, NULL, 2, NULL));
    ANY("fmi2SetInteger", f2SetInteger(c, badVr, 2, i));
    ANY("fmi2SetBoolean", f2SetBoolean(c, NULL, 2, NULL));
    ANY("fmi2SetBoolean", f2SetBoolean(c, badVr, 2, b));
    ANY("fmi2SetString", f2SetString(c, NULL, 2, NULL));
    ANY("fmi2SetString", f2SetString(c, badVr, 2, str));
    ANY("fmi2GetFMUstate", f2GetFMUstate(c, NULL));
    ANY("fmi2SetFMUstate", f2SetFMUstate(c, NULL));
    ANY("fmi2FreeFMUstate", f2FreeFMUstate(c, NULL));
    ANY("fmi2FreeFMUstate", f2FreeFMUstate(c, &state));
    ANY("fmi2SerializedFMUstateSize", f2SerializedFMUstateSize(c, NULL, NULL));
    ANY("fmi2SerializeFMUstate", f2SerializeFMUstate(c, NULL, NULL, 0));
    ANY("fmi2SerializeFMUstate", f2SerializeFMUstate(c, NULL, bytes, sizeof bytes));
    ANY("fmi2DeSerializeFMUstate", f2DeSerializeFMUstate(c, NULL, 0, NULL));
    ANY("fmi2DeSerializeFMUstate", f2DeSerializeFMUstate(c, bytes, sizeof bytes, &state));
    ANY("fmi2GetDirectionalDerivative", f2GetDirectionalDerivative(c, NULL, 2, NULL, 2, NULL, NULL));
    ANY("fmi2GetDirectionalDerivative", f2GetDirectionalDerivative(c, badVr, 2, badVr, 2, r, r));
    ANY("fmi2EnterEventMode", f2EnterEventMode(c));
    ANY("fmi2NewDiscreteStates", f2NewDiscreteStates(c, NULL));
    ANY("fmi2EnterContinuousTimeMode", f2EnterContinuousTimeMode(c));
    ANY("fmi2CompletedIntegratorStep", f2CompletedIntegratorStep(c, fmi2True, NULL, NULL));
    ANY("fmi2SetTime", f2SetTime(c, NAN));
    ANY("fmi2SetContinuousStates", f2SetContinuousStates(c, NULL, 5));
    ANY("fmi2SetContinuousStates", f2SetContinuousStates(c, r, 2));
    ANY("fmi2GetDerivatives", f2GetDerivatives(c, NULL, 5));
    ANY("fmi2GetDerivatives", f2GetDerivatives(c, r, 2));
    ANY("fmi2GetEventIndicators", f2GetEventIndicators(c, NULL, 3));
    ANY("fmi2GetEventIndicators", f2GetEventIndicators(c, r, 2));
    ANY("fmi2GetContinuousStates", f2GetContinuousStates(c, NULL, 5));
    ANY("fmi2GetContinuousStates", f2GetContinuousStates(c, r, 2));
    ANY("fmi2GetNominalsOfContinuousStates", f2GetNominalsOfContinuousStates(c, NULL, 5));
    ANY("fmi2GetNominalsOfContinuousStates", f2GetNominalsOfContinuousStates(c, r, 2));
    ANY("fmi2SetRealInputDerivatives", f2SetRealInputDerivatives(c, NULL, 2, NULL, NULL));
    ANY("fmi2GetRealOutputDerivatives", f2GetRealOutputDerivatives(c, NULL, 2, NULL, NULL));
    ANY("fmi2DoStep", f2DoStep(c, NAN, -1.0, fmi2True));
    ANY("fmi2CancelStep", f2CancelStep(c));
    ANY("fmi2GetStatus", f2GetStatus(c, (fmi2StatusKind)99, NULL));
    ANY("fmi2GetStatus", f2GetStatus(c, fmi2DoStepStatus, &status));
    ANY("fmi2GetRealStatus", f2GetRealStatus(c, fmi2LastSuccessfulTime, NULL));
    ANY("fmi2GetRealStatus", f2GetRealStatus(c, (fmi2StatusKind)99, r));
    ANY("fmi2GetIntegerStatus", f2GetIntegerStatus(c, fmi2DoStepStatus, NULL));
    ANY("fmi2GetIntegerStatus", f2GetIntegerStatus(c, fmi2DoStepStatus, &integer));
    ANY("fmi2GetBooleanStatus", f2GetBooleanStatus(c, fmi2Terminated, NULL));
    ANY("fmi2GetBooleanStatus", f2GetBooleanStatus(c, (fmi2StatusKind)99, &flag));
    ANY("fmi2GetStringStatus", f2GetStringStatus(c, fmi2PendingStatus, NULL));
    ANY("fmi2GetStringStatus", f2GetStringStatus(c, fmi2PendingStatus, &text));
    ANY("fmi2SerializedFMUstateSize", f2SerializedFMUstateSize(c, NULL, &size));
    ANY("fmi2Terminate", f2Terminate(c));
    ANY("fmi2Reset", f2Reset(c));
}

/* The same for FMI 3. */
static void every_function3(void *c) {
    static const fmi3ValueReference badVr[2] = {99999u, 0u};
    fmi3Float64 r[2] = {NAN, INFINITY};
    fmi3Float32 f[2] = {NAN, 1.0f};
    fmi3Int8 i8[2] = {0};
    fmi3UInt8 u8[2] = {0};
    fmi3Int16 i16[2] = {0};
    fmi3UInt16 u16[2] = {0};
    fmi3Int32 i32[2] = {INT_MIN, INT_MAX};
    fmi3UInt32 u32[2] = {0};
    fmi3Int64 i64[2] = {0};
    fmi3UInt64 u64[2] = {0};
    fmi3Boolean b[2] = {true, false};
    fmi3String str[2] = {NULL, "x"};
    fmi3String categories[2] = {NULL, "noSuchCategory"};
    fmi3Binary bin[2] = {NULL, NULL};
    size_t sizes[2] = {0, 0};
    fmi3Clock clocks[2] = {false, true};
    fmi3IntervalQualifier qualifiers[2];
    fmi3DependencyKind kinds[2];
    fmi3FMUState state = NULL;
    fmi3Byte bytes[8] = {0};
    ANY("fmi3SetDebugLogging", f3SetDebugLogging(c, true, 2, NULL));
    ANY("fmi3SetDebugLogging", f3SetDebugLogging(c, true, 2, categories));
    ANY("fmi3EnterInitializationMode", f3EnterInitializationMode(c, true, NAN, INFINITY, true, -1.0));
    ANY("fmi3ExitInitializationMode", f3ExitInitializationMode(c));
    ANY("fmi3EnterEventMode", f3EnterEventMode(c));
#define TYPED(Type, array)                                                                      \
    ANY("fmi3Get" #Type, f3Get##Type(c, NULL, 2, NULL, 2));                                     \
    ANY("fmi3Get" #Type, f3Get##Type(c, badVr, 2, array, 1));                                   \
    ANY("fmi3Set" #Type, f3Set##Type(c, NULL, 2, NULL, 2));                                     \
    ANY("fmi3Set" #Type, f3Set##Type(c, badVr, 2, array, 2))
    TYPED(Float32, f);
    TYPED(Float64, r);
    TYPED(Int8, i8);
    TYPED(UInt8, u8);
    TYPED(Int16, i16);
    TYPED(UInt16, u16);
    TYPED(Int32, i32);
    TYPED(UInt32, u32);
    TYPED(Int64, i64);
    TYPED(UInt64, u64);
    TYPED(Boolean, b);
    TYPED(String, str);
#undef TYPED
    ANY("fmi3GetBinary", f3GetBinary(c, NULL, 2, NULL, NULL, 2));
    ANY("fmi3GetBinary", f3GetBinary(c, badVr, 2, sizes, bin, 2));
    ANY("fmi3SetBinary", f3SetBinary(c, NULL, 2, NULL, NULL, 2));
    ANY("fmi3SetBinary", f3SetBinary(c, badVr, 2, sizes, (const fmi3Binary *)bin, 2));
    ANY("fmi3GetClock", f3GetClock(c, NULL, 2, NULL));
    ANY("fmi3GetClock", f3GetClock(c, badVr, 2, clocks));
    ANY("fmi3SetClock", f3SetClock(c, NULL, 2, NULL));
    ANY("fmi3SetClock", f3SetClock(c, badVr, 2, clocks));
    ANY("fmi3GetNumberOfVariableDependencies", f3GetNumberOfVariableDependencies(c, 99999u, NULL));
    ANY("fmi3GetVariableDependencies",
        f3GetVariableDependencies(c, 99999u, NULL, NULL, NULL, NULL, 2));
    ANY("fmi3GetVariableDependencies",
        f3GetVariableDependencies(c, 0u, sizes, (fmi3ValueReference *)u32, sizes, kinds, 2));
    ANY("fmi3GetFMUState", f3GetFMUState(c, NULL));
    ANY("fmi3SetFMUState", f3SetFMUState(c, NULL));
    ANY("fmi3FreeFMUState", f3FreeFMUState(c, NULL));
    ANY("fmi3FreeFMUState", f3FreeFMUState(c, &state));
    ANY("fmi3SerializedFMUStateSize", f3SerializedFMUStateSize(c, NULL, NULL));
    ANY("fmi3SerializeFMUState", f3SerializeFMUState(c, NULL, NULL, 0));
    ANY("fmi3SerializeFMUState", f3SerializeFMUState(c, NULL, bytes, sizeof bytes));
    ANY("fmi3DeserializeFMUState", f3DeserializeFMUState(c, NULL, 0, NULL));
    ANY("fmi3DeserializeFMUState", f3DeserializeFMUState(c, bytes, sizeof bytes, &state));
    ANY("fmi3GetDirectionalDerivative",
        f3GetDirectionalDerivative(c, NULL, 2, NULL, 2, NULL, 2, NULL, 2));
    ANY("fmi3GetDirectionalDerivative",
        f3GetDirectionalDerivative(c, badVr, 2, badVr, 2, r, 2, r, 1));
    ANY("fmi3GetDirectionalDerivative",
        f3GetDirectionalDerivative(c, badVr, 2, badVr, 2, r, 2, r, 2));
    ANY("fmi3GetAdjointDerivative", f3GetAdjointDerivative(c, NULL, 2, NULL, 2, NULL, 2, NULL, 2));
    ANY("fmi3EnterConfigurationMode", f3EnterConfigurationMode(c));
    ANY("fmi3ExitConfigurationMode", f3ExitConfigurationMode(c));
    ANY("fmi3GetIntervalDecimal", f3GetIntervalDecimal(c, NULL, 2, NULL, NULL));
    ANY("fmi3GetIntervalDecimal", f3GetIntervalDecimal(c, badVr, 2, r, qualifiers));
    ANY("fmi3GetIntervalFraction", f3GetIntervalFraction(c, NULL, 2, NULL, NULL, NULL));
    ANY("fmi3GetShiftDecimal", f3GetShiftDecimal(c, NULL, 2, NULL));
    ANY("fmi3GetShiftFraction", f3GetShiftFraction(c, NULL, 2, NULL, NULL));
    ANY("fmi3SetIntervalDecimal", f3SetIntervalDecimal(c, NULL, 2, NULL));
    ANY("fmi3SetIntervalFraction", f3SetIntervalFraction(c, NULL, 2, NULL, NULL));
    ANY("fmi3SetShiftDecimal", f3SetShiftDecimal(c, NULL, 2, NULL));
    ANY("fmi3SetShiftFraction", f3SetShiftFraction(c, NULL, 2, NULL, NULL));
    ANY("fmi3EvaluateDiscreteStates", f3EvaluateDiscreteStates(c));
    ANY("fmi3UpdateDiscreteStates", f3UpdateDiscreteStates(c, NULL, NULL, NULL, NULL, NULL, NULL));
    ANY("fmi3EnterContinuousTimeMode", f3EnterContinuousTimeMode(c));
    ANY("fmi3CompletedIntegratorStep", f3CompletedIntegratorStep(c, true, NULL, NULL));
    ANY("fmi3SetTime", f3SetTime(c, NAN));
    ANY("fmi3SetContinuousStates", f3SetContinuousStates(c, NULL, 5));
    ANY("fmi3SetContinuousStates", f3SetContinuousStates(c, r, 2));
    ANY("fmi3GetContinuousStateDerivatives", f3GetContinuousStateDerivatives(c, NULL, 5));
    ANY("fmi3GetContinuousStateDerivatives", f3GetContinuousStateDerivatives(c, r, 2));
    ANY("fmi3GetEventIndicators", f3GetEventIndicators(c, NULL, 3));
    ANY("fmi3GetEventIndicators", f3GetEventIndicators(c, r, 2));
    ANY("fmi3GetContinuousStates", f3GetContinuousStates(c, NULL, 5));
    ANY("fmi3GetContinuousStates", f3GetContinuousStates(c, r, 2));
    ANY("fmi3GetNominalsOfContinuousStates", f3GetNominalsOfContinuousStates(c, NULL, 5));
    ANY("fmi3GetNominalsOfContinuousStates", f3GetNominalsOfContinuousStates(c, r, 2));
    ANY("fmi3GetNumberOfEventIndicators", f3GetNumberOfEventIndicators(c, NULL));
    ANY("fmi3GetNumberOfContinuousStates", f3GetNumberOfContinuousStates(c, NULL));
    ANY("fmi3EnterStepMode", f3EnterStepMode(c));
    ANY("fmi3GetOutputDerivatives", f3GetOutputDerivatives(c, NULL, 2, NULL, NULL, 2));
    ANY("fmi3GetOutputDerivatives", f3GetOutputDerivatives(c, badVr, 2, i32, r, 1));
    ANY("fmi3DoStep", f3DoStep(c, NAN, -1.0, true, NULL, NULL, NULL, NULL));
    ANY("fmi3DoStep", f3DoStep(c, 0.0, 1e-3, true, NULL, NULL, NULL, NULL));
    ANY("fmi3ActivateModelPartition", f3ActivateModelPartition(c, 99999u, NAN));
    ANY("fmi3Terminate", f3Terminate(c));
    ANY("fmi3Reset", f3Reset(c));
}
#undef ANY

/* The functions that take no instance, with NULL and nonsense arguments. */
static void functions_without_instance(void) {
    if (version == 2) {
        cover("fmi2GetTypesPlatform");
        CHECK(strcmp(f2GetTypesPlatform(), fmi2TypesPlatform) == 0, "types platform");
        cover("fmi2GetVersion");
        CHECK(strcmp(f2GetVersion(), "2.0") == 0, "version");
        cover("fmi2Instantiate");
        CHECK(f2Instantiate(NULL, fmi2CoSimulation, guid, NULL, NULL, fmi2False, fmi2False) == NULL,
              "instantiate with no name and no callbacks accepted");
        CHECK(f2Instantiate("x", (fmi2Type)7, guid, NULL, NULL, fmi2False, fmi2False) == NULL,
              "instantiate with an unknown fmuType accepted");
        cover("fmi2FreeInstance");
        f2FreeInstance(NULL);
    } else {
        cover("fmi3GetVersion");
        CHECK(strncmp(f3GetVersion(), "3.", 2) == 0, "version");
        cover("fmi3InstantiateModelExchange");
        CHECK(f3InstantiateModelExchange(NULL, NULL, NULL, false, false, NULL, NULL) == NULL,
              "ME instantiate with a NULL token accepted");
        cover("fmi3InstantiateCoSimulation");
        CHECK(f3InstantiateCoSimulation(NULL, NULL, NULL, false, false, false, false, NULL, 3,
                                        NULL, NULL, NULL) == NULL,
              "CS instantiate with a NULL token accepted");
        cover("fmi3InstantiateScheduledExecution");
        CHECK(f3InstantiateScheduledExecution(NULL, guid, NULL, false, false, NULL, NULL, NULL,
                                              NULL, NULL) == NULL,
              "scheduled execution accepted");
        cover("fmi3FreeInstance");
        f3FreeInstance(NULL);
    }
}

/* Every function with a NULL instance, then on live instances (CS and ME) in each state of the
 * call sequence with bad arguments, and a launch afterwards on a reset instance still works. */
static void every_function(void) {
    functions_without_instance();
    if (version == 2) every_function2(NULL);
    else every_function3(NULL);
    for (int me = 0; me < 2; me++)
        for (int stage = 0; stage < 3; stage++) {
            void *c = instantiate(&mainOwner, "every", me, guid, CB_FULL);
            CHECK(c != NULL, "instantiate");
            if (!c) continue;
            if (stage >= 1) CHECK(enter_init(c, 0, 0.0, 0.0) == 0, "enter initialization");
            if (stage >= 2) CHECK(exit_init(c) == 0, "exit initialization");
            if (version == 2) every_function2(c);
            else every_function3(c);
            CHECK(reset(c) == 0, "reset after the bad calls");
            CHECK(enter_init(c, 0, 0.0, 0.0) == 0 && exit_init(c) == 0, "initialize after them");
            if (!me) CHECK(do_step(c, 0.0, 1e-3) == 0, "doStep after them: %s", lastMessage);
            free_instance(c);
        }
}

static void list_functions(void) {
    every_function();
    for (int i = 0; i < nCovered; i++) printf("%s\n", covered[i]);
}

/* ---- 4. random calls --------------------------------------------------------------------------- */

enum { SLOTS = 3, STATES = 4 };

typedef struct {
    void *s;
    int tainted; /* from mutated bytes the FMU accepted */
    int early;   /* taken before exitInitializationMode had run */
} Saved;

/* `broken`: a state taken before initialization was set into an initialized instance. Its
 * absolute tolerances are zero, and the FMU's doStep then loops for ever (step size 0; see
 * test_fmu_robustness.py::test_do_step_after_setting_a_state_from_before_initialization
 * _returns), so the random calls leave doStep out on such an instance. */
typedef struct {
    Owner owner;
    void *c;
    int me, tainted, initialized, broken;
    Saved saved[STATES];
    char *bytes; /* the last serialized state of this slot */
    size_t nBytes;
    int bytesTainted, bytesEarly;
} Slot;

static long skippedSteps;

static Slot slots[SLOTS];

static const Var *random_var(void) { return &vars[irand(nVars)]; }

static unsigned random_vr(void) {
    switch (irand(10)) {
    case 0: return (unsigned)irand(600);
    case 1: return 9999u;
    case 2: return UINT_MAX;
    default: return random_var()->vr;
    }
}

static const Var *find_vr(unsigned vr) {
    for (int i = 0; i < nVars; i++)
        if (vars[i].vr == vr) return &vars[i];
    return NULL;
}

static double random_real(const Var *v) {
    switch (irand(18)) {
    case 0: return NAN;
    case 1: return INFINITY;
    case 2: return -INFINITY;
    case 3: return 1e308;
    case 4: return -1e308;
    case 5: return 0.0;
    case 6: return -0.0;
    case 7: return -1.0;
    case 8: return 5e-324;
    case 9: return v && isfinite(v->min) ? v->min - fabs(v->min) - 1.0 : -1e3;
    case 10: return v && isfinite(v->max) ? v->max + fabs(v->max) + 1.0 : 1e3;
    default:
        /* an acceptable value near the start value, so random launches stay cheap to integrate */
        if (v && isfinite(v->start) && v->start != 0.0) return v->start * (0.5 + 1.5 * urand());
        return (urand() - 0.5) * 0.02;
    }
}

static int random_int(const Var *v) {
    switch (irand(9)) {
    case 0: return INT_MIN;
    case 1: return INT_MAX;
    case 2: return -1;
    case 3: return 0;
    case 4: return v && isfinite(v->min) ? (int)v->min - 1 : -5;
    case 5: return v && isfinite(v->max) ? (int)v->max + 1 : 5;
    case 6: return v && isfinite(v->start) ? (int)v->start : 1;
    default: return irand(21);
    }
}

static size_t random_count(void) {
    const int r = irand(10);
    return r < 2 ? 0 : (r < 8 ? 1 : (size_t)(2 + irand(5)));
}

static Slot *random_slot(void) { return &slots[irand(SLOTS)]; }

static void forget_saved(Slot *slot) {
    for (int i = 0; i < STATES; i++)
        if (slot->saved[i].s) {
            free_state(slot->c, &slot->saved[i].s);
            slot->saved[i].s = NULL;
        }
}

static void drop_instance(Slot *slot) {
    if (!slot->c) return;
    forget_saved(slot);
    free_instance(slot->c);
    slot->c = NULL;
}

static void fuzz_instantiate(Slot *slot) {
    static int serial;
    char name[32];
    const int me = irand(2), r = irand(20);
    const char *token = r == 0 ? "{wrong}" : (r == 1 ? NULL : guid);
    int cbKind = CB_FULL;
    if (irand(8) == 0) cbKind = version == 2 ? CB_NO_ALLOCATORS : CB_NO_LOGGER;
    drop_instance(slot);
    snprintf(name, sizeof name, "fuzz%d", serial++);
    slot->c = instantiate(&slot->owner, name, me, token, cbKind);
    if (token != guid) CHECK(slot->c == NULL, "instantiate accepted a bad GUID");
    slot->me = me;
    slot->tainted = slot->initialized = slot->broken = 0;
}

static void fuzz_set(Slot *slot) {
    unsigned vr[8];
    double r[8];
    int iv[8];
    const size_t n = random_count();
    const int type = irand(3);
    for (size_t i = 0; i < n; i++) {
        const Var *v;
        vr[i] = random_vr();
        v = find_vr(vr[i]);
        r[i] = random_real(v);
        iv[i] = type == 1 ? random_int(v) : irand(4) - 1 + (irand(8) == 0 ? 254 : 0);
    }
    if (type == 0) set_real(slot->c, n ? vr : NULL, n, n ? r : NULL);
    else if (type == 1) set_int(slot->c, n ? vr : NULL, n, n ? iv : NULL);
    else set_bool(slot->c, n ? vr : NULL, n, n ? iv : NULL);
}

static void fuzz_get(Slot *slot) {
    unsigned vr[8];
    double r[8];
    int iv[8];
    const size_t n = random_count();
    const int type = irand(4);
    for (size_t i = 0; i < n; i++) vr[i] = random_vr();
    if (type == 0) {
        double out[MAX_VARS];
        if (read_outputs(slot->c, out) == 0 && !all_finite(out, nOutputs)) nonfiniteReads++;
    } else if (type == 1) {
        if (get_real(slot->c, n ? vr : NULL, n, n ? r : NULL) == 0 && !all_finite(r, n))
            nonfiniteReads++;
    } else if (type == 2) {
        get_int(slot->c, n ? vr : NULL, n, n ? iv : NULL);
    } else {
        get_bool(slot->c, n ? vr : NULL, n, n ? iv : NULL);
    }
}

/* The FMU's time: FMI 3 declares the independent variable `time` (value reference 0); the FMI 2
 * model description leaves it out (it is optional there), but the binary answers the same
 * value reference. */
static double fmu_time(Slot *slot) {
    const unsigned vr = 0;
    double t = 0.0;
    if (get_real(slot->c, &vr, 1, &t) != 0) t = 0.0;
    return t;
}

static void fuzz_step(Slot *slot) {
    static const double sizes[] = {NAN, INFINITY, -INFINITY, -1e-3, 0.0, -0.0, 5e-324, 1e-300,
                                   1e-9, 1e-2, 2e-2};
    static const double times[] = {0.0, -1.0, NAN, INFINITY, 1e300, 0.1};
    double t = irand(4) ? fmu_time(slot) : times[irand(6)], h;
    if (slot->broken) {
        skippedSteps++;
        return;
    }
    if (slot->tainted)
        h = 1e-12 + 1e-9 * urand(); /* a state from mutated bytes: keep the integration short */
    else if (irand(3))
        h = 2e-3 * urand();
    else
        h = sizes[irand(sizeof sizes / sizeof sizes[0])];
    if (irand(10) == 0) t += 1e-3;
    do_step(slot->c, t, h);
}

static void fuzz_model_exchange(Slot *slot) {
    double x[8], values[8];
    const size_t n = irand(5) ? 5 : (size_t)irand(9);
    switch (irand(10)) {
    case 0: {
        static const double specials[] = {NAN, INFINITY, -1.0, 1e300};
        set_time(slot->c, irand(4) ? fmu_time(slot) + 1e-3 * urand() : specials[irand(4)]);
        break;
    }
    case 1:
        if (get_states(slot->c, x, 5) != 0)
            for (int i = 0; i < 5; i++) x[i] = 0.0;
        for (int i = 0; i < 8; i++) {
            if (i >= 5) x[i] = 0.0;
            if (irand(3) == 0) x[i] += (urand() - 0.5) * 1e-3;
            if (irand(20) == 0) x[i] = random_real(NULL);
        }
        set_states(slot->c, irand(30) ? x : NULL, n);
        break;
    case 2:
        if (get_der(slot->c, values, n) == 0 && !all_finite(values, n)) nonfiniteDerivatives++;
        break;
    case 3:
        if (get_ind(slot->c, values, irand(4) ? 3 : n) == 0 && !all_finite(values, 3))
            nonfiniteReads++;
        break;
    case 4: get_states(slot->c, values, n); break;
    case 5: get_nom(slot->c, values, n); break;
    case 6: enter_event(slot->c); break;
    case 7: update_discrete(slot->c); break;
    case 8: enter_ct(slot->c); break;
    default: completed(slot->c); break;
    }
}

static Saved *random_saved(Slot *slot, int wantUsed) {
    for (int tries = 0; tries < 8; tries++) {
        Saved *s = &slot->saved[irand(STATES)];
        if ((s->s != NULL) == wantUsed) return s;
    }
    return NULL;
}

static void keep_bytes(Slot *slot, const char *bytes, size_t n, const Saved *from) {
    free(slot->bytes);
    slot->bytes = malloc(n);
    memcpy(slot->bytes, bytes, n);
    slot->nBytes = n;
    slot->bytesTainted = from->tainted;
    slot->bytesEarly = from->early;
}

static void after_set_state(Slot *slot, const Saved *s) {
    slot->tainted = s->tainted;
    slot->broken = s->early && slot->initialized;
}

static void fuzz_state(Slot *slot) {
    switch (irand(6)) {
    case 0: { /* get into a new state, or overwrite an existing one */
        Saved *s = random_saved(slot, irand(3) != 0 ? 0 : 1);
        if (!s) break;
        if (get_state(slot->c, &s->s) == 0) {
            s->tainted = slot->tainted;
            s->early = !slot->initialized || slot->broken;
        }
        break;
    }
    case 1: { /* set */
        Saved *s = random_saved(slot, 1);
        if (s && set_state(slot->c, s->s) == 0) after_set_state(slot, s);
        if (!s && irand(4) == 0) set_state(slot->c, NULL);
        break;
    }
    case 2: { /* free; a NULL state pointer is ignored */
        Saved *s = random_saved(slot, 1);
        if (s) free_state(slot->c, &s->s);
        else {
            void *none = NULL;
            free_state(slot->c, &none);
        }
        break;
    }
    default: { /* serialize */
        Saved *s = random_saved(slot, 1);
        size_t size = 0, wanted;
        char *buffer;
        if (ser_size(slot->c, s ? s->s : NULL, &size) != 0 || !s) break;
        wanted = irand(8) ? size : (irand(2) ? size / 2 : size + 8);
        buffer = malloc(wanted + 1);
        if (serialize(slot->c, s->s, buffer, wanted) == 0) {
            CHECK(wanted >= size, "serialize accepted a buffer of %zu < %zu bytes", wanted, size);
            keep_bytes(slot, buffer, size, s);
        }
        free(buffer);
        break;
    }
    }
}

static void fuzz_deserialize(Slot *slot) {
    size_t n;
    char *bytes;
    int mutated = 0, randomBytes = 0;
    Saved *target;
    const int how = irand(10);
    if (!slot->bytes || how == 9) { /* random bytes, random length */
        randomBytes = 1;
        n = (size_t)irand(slot->nBytes ? (int)slot->nBytes * 2 : 1024);
        bytes = malloc(n + 1);
        for (size_t i = 0; i < n; i++) bytes[i] = (char)rnd();
        if (slot->bytes && n >= 16 && irand(2)) memcpy(bytes, slot->bytes, 16); /* header */
        mutated = 1;
    } else {
        n = slot->nBytes;
        bytes = malloc(n + 8);
        memcpy(bytes, slot->bytes, n);
        if (how >= 4 && how < 8) { /* flip 1..4 random bytes */
            const int k = 1 + irand(4);
            for (int i = 0; i < k; i++) bytes[irand((int)n)] ^= (char)(1 + irand(255));
            mutated = 1;
        } else if (how == 8) {
            n = irand(2) ? n - 1 - (size_t)irand(8) : n + (size_t)irand(8) + 1;
            for (size_t i = slot->nBytes; i < n; i++) bytes[i] = 0;
            mutated = 1;
        }
    }
    target = random_saved(slot, irand(5) == 0);
    if (target) {
        const int had = target->s != NULL;
        if (deserialize(slot->c, bytes, n, &target->s) == 0) {
            char *again = malloc(n);
            size_t size = 0;
            statesAccepted++;
            if (mutated) mutatedAccepted++;
            target->tainted = mutated || slot->bytesTainted;
            /* random bytes may hold zero tolerances as well */
            target->early = randomBytes || slot->bytesEarly;
            CHECK(ser_size(slot->c, target->s, &size) == 0 && size == n, "size after deserialize");
            CHECK(serialize(slot->c, target->s, again, n) == 0 && memcmp(again, bytes, n) == 0,
                  "an accepted state does not serialize back to its bytes");
            free(again);
        } else {
            CHECK(had == (target->s != NULL), "a refused deserialization changed the state");
        }
    }
    free(bytes);
}

static void fuzz_directional(Slot *slot) {
    static const unsigned candidates[] = {400, 401, 402, 403, 404, 300, 301, 302, 303, 304,
                                          310, 311, 352, 200, 201, 202, 1, 100, 9999};
    unsigned unknowns[8], knowns[8];
    double seed[8], sensitivity[8];
    const size_t nu = (size_t)irand(7), nk = (size_t)irand(7);
    for (size_t i = 0; i < 8; i++) {
        unknowns[i] = candidates[irand(sizeof candidates / sizeof candidates[0])];
        knowns[i] = candidates[irand(sizeof candidates / sizeof candidates[0])];
        seed[i] = irand(10) ? urand() : random_real(NULL);
    }
    if (dir_der(slot->c, nu ? unknowns : NULL, nu, nk ? knowns : NULL, nk, nk ? seed : NULL,
                nu ? sensitivity : NULL) == 0) {
        int finiteSeeds = 1;
        for (size_t i = 0; i < nk; i++) finiteSeeds &= isfinite(seed[i]);
        if (finiteSeeds && !all_finite(sensitivity, nu)) nonfiniteDerivatives++;
    }
}

static void fuzz_setup(Slot *slot) {
    static const double starts[] = {0.0, 0.0, 0.0, -1.0, 1e3, 1e300, NAN, INFINITY, 1e12};
    static const double tolerances[] = {1e-8, 1e-6, 0.0, -1.0, NAN, 1e-20, 1.0};
    enter_init(slot->c, irand(2), tolerances[irand(7)], starts[irand(9)]);
}

static void fuzz_misc2(Slot *slot) {
    void *c = slot->c;
    unsigned vr = random_vr();
    const char *categories[2] = {"logEvents", irand(2) ? "logStatusError" : "noSuchCategory"};
    switch (irand(12)) {
    case 0: counted(f2SetDebugLogging(c, irand(2), (size_t)irand(3), categories)); break;
    case 1: counted(f2SetDebugLogging(c, fmi2True, 0, NULL)); break;
    case 2: {
        fmi2String s[1] = {"text"};
        counted(irand(2) ? f2GetString(c, &vr, 1, s) : f2SetString(c, &vr, 1, s));
        break;
    }
    case 3: counted(f2GetString(c, NULL, 0, NULL)); break;
    case 4: {
        fmi2Status st;
        counted(f2GetStatus(c, (fmi2StatusKind)irand(4), &st));
        break;
    }
    case 5: {
        double r;
        counted(f2GetRealStatus(c, (fmi2StatusKind)irand(4), &r));
        break;
    }
    case 6: {
        int i;
        counted(f2GetIntegerStatus(c, (fmi2StatusKind)irand(4), &i));
        break;
    }
    case 7: {
        fmi2Boolean b;
        counted(f2GetBooleanStatus(c, (fmi2StatusKind)irand(4), &b));
        break;
    }
    case 8: {
        fmi2String s;
        counted(f2GetStringStatus(c, (fmi2StatusKind)irand(4), &s));
        break;
    }
    case 9: {
        const int order = 1;
        double value = 0.0;
        counted(irand(2) ? f2SetRealInputDerivatives(c, &vr, (size_t)irand(2), &order, &value)
                         : f2GetRealOutputDerivatives(c, &vr, (size_t)irand(2), &order, &value));
        break;
    }
    case 10: counted(f2CancelStep(c)); break;
    default:
        calls++;
        CHECK(strcmp(f2GetVersion(), "2.0") == 0 && strcmp(f2GetTypesPlatform(), "default") == 0,
              "version or types platform");
        break;
    }
}

static void fuzz_misc3(Slot *slot) {
    void *c = slot->c;
    unsigned vr = random_vr();
    const size_t n = (size_t)irand(2);
    union {
        double f64;
        float f32;
        int8_t i8;
        uint8_t u8;
        int16_t i16;
        uint16_t u16;
        uint32_t u32;
        int64_t i64;
        uint64_t u64;
        fmi3Boolean b;
        fmi3String s;
        fmi3Binary bin;
        fmi3Clock clock;
    } v;
    size_t sizes[1] = {0}, count = 0;
    uint64_t counters[1], resolutions[1];
    fmi3IntervalQualifier qualifier[1];
    memset(&v, 0, sizeof v);
    v.s = "text";
    switch (irand(26)) {
    case 0: counted(f3GetFloat32(c, &vr, n, &v.f32, n)); break;
    case 1: counted(f3SetFloat32(c, &vr, n, &v.f32, n)); break;
    case 2: counted(f3GetInt8(c, &vr, n, &v.i8, n)); break;
    case 3: counted(f3SetUInt8(c, &vr, n, &v.u8, n)); break;
    case 4: counted(f3GetInt16(c, &vr, n, &v.i16, n)); break;
    case 5: counted(f3SetUInt16(c, &vr, n, &v.u16, n)); break;
    case 6: counted(f3GetUInt32(c, &vr, n, &v.u32, n)); break;
    case 7: counted(f3SetInt64(c, &vr, n, &v.i64, n)); break;
    case 8: counted(f3GetUInt64(c, &vr, n, &v.u64, n)); break;
    case 9: counted(irand(2) ? f3GetString(c, &vr, n, &v.s, n) : f3SetString(c, &vr, n, &v.s, n)); break;
    case 10: counted(irand(2) ? f3GetBinary(c, &vr, n, sizes, &v.bin, n)
                              : f3SetBinary(c, &vr, n, sizes, &v.bin, n)); break;
    case 11: counted(irand(2) ? f3GetClock(c, &vr, n, &v.clock) : f3SetClock(c, &vr, n, &v.clock)); break;
    case 12: counted(f3GetNumberOfEventIndicators(c, &count)); break;
    case 13: counted(f3GetNumberOfContinuousStates(c, &count)); break;
    case 14: counted(f3GetNumberOfVariableDependencies(c, vr, &count)); break;
    case 15: counted(f3EnterStepMode(c)); break;
    case 16: {
        const int order = 1;
        counted(f3GetOutputDerivatives(c, &vr, n, &order, &v.f64, n));
        break;
    }
    case 17: counted(f3GetIntervalDecimal(c, &vr, n, &v.f64, qualifier)); break;
    case 18: counted(f3GetIntervalFraction(c, &vr, n, counters, resolutions, qualifier)); break;
    case 19: counted(f3SetShiftDecimal(c, &vr, n, &v.f64)); break;
    case 20: counted(f3EvaluateDiscreteStates(c)); break;
    case 21: counted(irand(2) ? f3EnterConfigurationMode(c) : f3ExitConfigurationMode(c)); break;
    case 22: { /* nValues must equal nValueReferences */
        double values[2];
        counted(f3GetFloat64(c, &vr, 1, values, 2));
        break;
    }
    case 23: {
        const char *categories[1] = {irand(2) ? "logEvents" : "unknown"};
        counted(f3SetDebugLogging(c, irand(2), (size_t)irand(2), categories));
        break;
    }
    case 24: {
        Env env = {ENV_MAGIC, ""};
        void *se = f3InstantiateScheduledExecution("se", guid, "", fmi3False, fmi3False, &env,
                                                   logger3, NULL, NULL, NULL);
        calls++;
        CHECK(se == NULL, "scheduled execution is not supported but was instantiated");
        break;
    }
    default:
        calls++;
        CHECK(strcmp(f3GetVersion(), "3.0") == 0, "fmi3GetVersion");
        break;
    }
}

/* Calls with a NULL instance: refused with an error status, never dereferenced. */
static void fuzz_null_instance(void) {
    double r[5];
    void *s = NULL;
    size_t size;
    int st;
    switch (irand(8)) {
    case 0: st = do_step(NULL, 0.0, 1e-3); break;
    case 1: st = read_outputs(NULL, r); break;
    case 2: st = enter_init(NULL, 0, 0.0, 0.0); break;
    case 3: st = get_state(NULL, &s); break;
    case 4: st = ser_size(NULL, NULL, &size); break;
    case 5: st = get_der(NULL, r, 5); break;
    case 6: st = reset(NULL); break;
    default: free_instance(NULL); return;
    }
    CHECK(st == 3, "a call with a NULL instance returned %d", st);
}

static void fuzz(long n) {
    for (int i = 0; i < SLOTS; i++) {
        slots[i].owner.env.magic = ENV_MAGIC;
        fuzz_instantiate(&slots[i]);
    }
    while (calls < n) {
        Slot *slot = random_slot();
        const int r = irand(100);
        alarm(60);
        if (!slot->c) {
            fuzz_instantiate(slot);
            continue;
        }
        if (r < 3) fuzz_instantiate(slot);
        else if (r < 5) drop_instance(slot);
        else if (r < 9) fuzz_setup(slot);
        else if (r < 13) {
            if (exit_init(slot->c) == 0) slot->initialized = 1, slot->broken = 0;
        } else if (r < 14) terminate_(slot->c);
        else if (r < 16) {
            if (reset(slot->c) == 0) slot->tainted = slot->initialized = slot->broken = 0;
        } else if (r < 31) fuzz_set(slot);
        else if (r < 45) fuzz_get(slot);
        else if (r < 60) fuzz_step(slot);
        else if (r < 72) fuzz_model_exchange(slot);
        else if (r < 80) fuzz_state(slot);
        else if (r < 86) fuzz_deserialize(slot);
        else if (r < 89) fuzz_directional(slot);
        else if (r < 98) {
            if (version == 2) fuzz_misc2(slot);
            else fuzz_misc3(slot);
        } else fuzz_null_instance();
    }
    alarm(0);
    for (int i = 0; i < SLOTS; i++) {
        drop_instance(&slots[i]);
        free(slots[i].bytes);
        slots[i].bytes = NULL;
    }
}

/* ---- main ------------------------------------------------------------------------------------ */

static void canary_overflow(void) {
    void *c = initialized(&mainOwner, "canary", 0);
    double *tooShort = malloc(2 * sizeof(double));
    const unsigned vr[3] = {var("position.x")->vr, var("position.y")->vr, var("velocity.y")->vr};
    printf("canary: reading 3 values into an array of 2\n");
    fflush(stdout);
    get_real(c, vr, 3, tooShort); /* AddressSanitizer must report a heap-buffer-overflow here */
    free(tooShort);
    free_instance(c);
}

int main(int argc, char **argv) {
    long n = 10000;
    if (argc < 5) {
        fprintf(stderr, "usage: %s VERSION LIBRARY GUID VARIABLES [SEED [CALLS [--strict]]]\n",
                argv[0]);
        return 2;
    }
    version = atoi(argv[1]);
    guid = argv[3];
    read_variables(argv[4]);
    collect_outputs();
    library = dlopen(argv[2], RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "dlopen %s: %s\n", argv[2], dlerror());
        return 2;
    }
    if (version == 2) load2();
    else if (version == 3) load3();
    else return 2;
    echo = getenv("HARNESS_ECHO") != NULL;
    if (argc > 5 && strcmp(argv[5], "--canary-overflow") == 0) {
        canary_overflow();
        return 0;
    }
    if (argc > 5 && strcmp(argv[5], "--list-functions") == 0) {
        list_functions();
        return failures ? 1 : 0;
    }
    if (argc > 5) rngState = strtoull(argv[5], NULL, 10) * 0x9E3779B97F4A7C15ULL + 1;
    if (argc > 6) n = atol(argv[6]);
    strict = argc > 7 && strcmp(argv[7], "--strict") == 0;

    signal(SIGALRM, on_alarm);
    alarm(300);
    phase = "launch_cs";
    launch_cs();
    phase = "launch_me";
    launch_me();
    phase = "state_checks";
    state_checks();
    phase = "bad_values";
    bad_values();
    phase = "bad_calls";
    bad_calls();
    phase = "every function with NULL and bad arguments";
    every_function();
    phase = "the random calls";
    printf("deterministic part: %ld calls, %ld check failures\n", calls, failures);
    {
        const long before = calls;
        calls = okCalls = errorCalls = 0;
        fuzz(n);
        printf("random part: %ld calls (%ld ok, %ld errors), %ld instances, %ld states "
               "deserialized (%ld from mutated bytes), %ld non-finite reads, %ld non-finite "
               "derivatives, %ld doSteps left out on instances with a pre-initialization state\n",
               calls, okCalls, errorCalls, instancesCreated, statesAccepted, mutatedAccepted,
               nonfiniteReads, nonfiniteDerivatives, skippedSteps);
        if (strict) CHECK(nonfiniteReads == 0 && nonfiniteDerivatives == 0, "non-finite values");
        calls += before;
    }
    printf("harness fmi%d: %ld calls, %ld messages (%ld errors), %ld check failures\n", version,
           calls, messages, errorMessages, failures);
    return failures ? 1 : 0;
}
