/* A small FMI 2 / FMI 3 master, cross-compiled so the tests can run the FMU's Windows DLL under
 * wine and its aarch64 library under qemu-aarch64 (tests/test_platforms_run.py).
 *
 *   fmi_master VERSION MODE LIBRARY TOKEN STOP STEP OUTPUTS EXTRA [T:VR=VALUE ...]
 *
 * VERSION 2 or 3; MODE "cs" (Co-Simulation, its own doStep loop), "loop" (Co-Simulation stepped
 * by slingctl's native loop: EXTRA is that library, handed the FMU's own function pointers) or
 * "me" (Model Exchange smoke run: forward Euler, EXTRA is "NX:SUBSTEPS", the number of states
 * and of Euler steps per output interval; EXTRA is ignored in "cs" mode). LIBRARY is the FMU's
 * binary, TOKEN its GUID / instantiation token. OUTPUTS is a comma-separated list of Real value
 * references; each T:VR=VALUE
 * sets a start value of type T (r Real, i Integer, b Boolean). Prints one line per sample time,
 * "t v1 v2 ...", with 17 significant digits; exits 1 with a message on an FMI error.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

#if defined(_WIN32)
#include <windows.h>
static void *open_library(const char *path) { return (void *)LoadLibraryA(path); }
static void *symbol(void *library, const char *name) {
    return (void *)GetProcAddress((HMODULE)library, name);
}
#else
#include <dlfcn.h>
static void *open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(void *library, const char *name) { return dlsym(library, name); }
#endif

#define MAX_VALUES 64

typedef int gridTYPE(void *instance, void *doStep, void *getReal, void *getBoolean,
                     const double *times, size_t nTimes, const unsigned *realVrs, size_t nReal,
                     double *reals, const unsigned *boolVrs, size_t nBool, void *bools,
                     size_t *rows);

static void *library;

static void *function(const char *name) {
    void *address = symbol(library, name);
    if (!address) {
        fprintf(stderr, "fmi_master: %s is not exported\n", name);
        exit(1);
    }
    return address;
}

static void check(int status, const char *call) {
    if (status > 1) { /* worse than Warning, same value in FMI 2 and 3 */
        fprintf(stderr, "fmi_master: %s returned status %d\n", call, status);
        exit(1);
    }
}

#define CALL(expr) check((int)(expr), #expr)

static void fmi2_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                        fmi2String category, fmi2String message, ...) {
    (void)env; (void)name; (void)category;
    fprintf(stderr, "[fmi2 %d] %s\n", (int)status, message);
}

static void fmi3_logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                        fmi3String message) {
    (void)env; (void)category;
    fprintf(stderr, "[fmi3 %d] %s\n", (int)status, message);
}

/* the command line, parsed */
static int version;
static const char *mode, *token, *extra;
static double stop, step;
static unsigned outVrs[MAX_VALUES];
static size_t nOut;
static char setTypes[MAX_VALUES];
static unsigned setVrs[MAX_VALUES];
static double setValues[MAX_VALUES];
static size_t nSet;

static void parse(int argc, char **argv) {
    if (argc < 9) {
        fprintf(stderr, "usage: fmi_master VERSION MODE LIBRARY TOKEN STOP STEP OUTPUTS EXTRA "
                        "[T:VR=VALUE ...]\n");
        exit(2);
    }
    version = atoi(argv[1]);
    mode = argv[2];
    library = open_library(argv[3]);
    if (!library) {
        fprintf(stderr, "fmi_master: cannot load %s\n", argv[3]);
        exit(1);
    }
    token = argv[4];
    stop = atof(argv[5]);
    step = atof(argv[6]);
    for (char *item = strtok(argv[7], ","); item && nOut < MAX_VALUES; item = strtok(NULL, ","))
        outVrs[nOut++] = (unsigned)strtoul(item, NULL, 10);
    extra = argv[8];
    for (int i = 9; i < argc && nSet < MAX_VALUES; i++, nSet++) {
        setTypes[nSet] = argv[i][0];
        setVrs[nSet] = (unsigned)strtoul(argv[i] + 2, NULL, 10);
        setValues[nSet] = atof(strchr(argv[i], '=') + 1);
    }
}

static void print_row(double t, const double *values) {
    printf("%.17g", t);
    for (size_t i = 0; i < nOut; i++) printf(" %.17g", values[i]);
    printf("\n");
}

static size_t sample_count(void) { return (size_t)(stop / step + 0.5) + 1; }

/* slingctl's loop library stepping the grid with the FMU's own functions */
static void run_loop(void *instance, void *doStep, void *getReal, void *getBoolean) {
    void *loops = library;
    size_t n = sample_count(), rows = 0;
    double *times = malloc(n * sizeof(double)), *reals = malloc(n * nOut * sizeof(double));
    library = open_library(extra);
    if (!library || !times || !reals) {
        fprintf(stderr, "fmi_master: cannot load %s\n", extra);
        exit(1);
    }
    gridTYPE *grid = (gridTYPE *)function(version == 2 ? "slingctl_fmi2_grid"
                                                        : "slingctl_fmi3_grid");
    for (size_t k = 0; k < n; k++) times[k] = k * step;
    CALL(grid(instance, doStep, getReal, getBoolean, times, n, outVrs, nOut, reals, NULL, 0,
              NULL, &rows));
    for (size_t k = 0; k < rows; k++) print_row(times[k], reals + k * nOut);
    library = loops;
    free(times);
    free(reals);
}

static void fmi2_set(fmi2Component c) {
    fmi2SetRealTYPE *setReal = (fmi2SetRealTYPE *)function("fmi2SetReal");
    fmi2SetIntegerTYPE *setInteger = (fmi2SetIntegerTYPE *)function("fmi2SetInteger");
    fmi2SetBooleanTYPE *setBoolean = (fmi2SetBooleanTYPE *)function("fmi2SetBoolean");
    for (size_t i = 0; i < nSet; i++) {
        fmi2Integer integer = (fmi2Integer)setValues[i];
        fmi2Boolean boolean = setValues[i] != 0.0;
        if (setTypes[i] == 'r') CALL(setReal(c, &setVrs[i], 1, &setValues[i]));
        if (setTypes[i] == 'i') CALL(setInteger(c, &setVrs[i], 1, &integer));
        if (setTypes[i] == 'b') CALL(setBoolean(c, &setVrs[i], 1, &boolean));
    }
}

static void fmi3_set(fmi3Instance c) {
    fmi3SetFloat64TYPE *setFloat64 = (fmi3SetFloat64TYPE *)function("fmi3SetFloat64");
    fmi3SetInt32TYPE *setInt32 = (fmi3SetInt32TYPE *)function("fmi3SetInt32");
    fmi3SetBooleanTYPE *setBoolean = (fmi3SetBooleanTYPE *)function("fmi3SetBoolean");
    for (size_t i = 0; i < nSet; i++) {
        fmi3Int32 integer = (fmi3Int32)setValues[i];
        fmi3Boolean boolean = setValues[i] != 0.0;
        if (setTypes[i] == 'r') CALL(setFloat64(c, &setVrs[i], 1, &setValues[i], 1));
        if (setTypes[i] == 'i') CALL(setInt32(c, &setVrs[i], 1, &integer, 1));
        if (setTypes[i] == 'b') CALL(setBoolean(c, &setVrs[i], 1, &boolean, 1));
    }
}

/* Model Exchange: forward Euler with SUBSTEPS steps per output interval, NX states */
static void euler_sizes(size_t *nx, size_t *substeps) {
    if (sscanf(extra, "%zu:%zu", nx, substeps) != 2 || *nx == 0 || *nx > MAX_VALUES) {
        fprintf(stderr, "fmi_master: me mode needs EXTRA = NX:SUBSTEPS, not %s\n", extra);
        exit(2);
    }
}

static void run_fmi2(void) {
    fmi2CallbackFunctions callbacks = {fmi2_logger, calloc, free, NULL, NULL};
    int me = strcmp(mode, "me") == 0;
    fmi2Component c = ((fmi2InstantiateTYPE *)function("fmi2Instantiate"))(
        "master", me ? fmi2ModelExchange : fmi2CoSimulation, token, NULL, &callbacks, fmi2False,
        fmi2False);
    fmi2GetRealTYPE *getReal = (fmi2GetRealTYPE *)function("fmi2GetReal");
    double values[MAX_VALUES];
    if (!c) {
        fprintf(stderr, "fmi_master: fmi2Instantiate failed\n");
        exit(1);
    }
    fmi2_set(c);
    CALL(((fmi2SetupExperimentTYPE *)function("fmi2SetupExperiment"))(c, fmi2False, 0.0, 0.0,
                                                                      fmi2True, stop));
    CALL(((fmi2EnterInitializationModeTYPE *)function("fmi2EnterInitializationMode"))(c));
    CALL(((fmi2ExitInitializationModeTYPE *)function("fmi2ExitInitializationMode"))(c));
    if (strcmp(mode, "loop") == 0) {
        run_loop(c, function("fmi2DoStep"), getReal, function("fmi2GetBoolean"));
    } else if (!me) {
        fmi2DoStepTYPE *doStep = (fmi2DoStepTYPE *)function("fmi2DoStep");
        for (size_t k = 0; k < sample_count(); k++) {
            if (k > 0) CALL(doStep(c, (k - 1) * step, step, fmi2True));
            CALL(getReal(c, outVrs, nOut, values));
            print_row(k * step, values);
        }
    } else {
        size_t nx, substeps;
        double x[MAX_VALUES], dx[MAX_VALUES];
        fmi2EventInfo info = {fmi2True, fmi2False, fmi2False, fmi2False, fmi2False, 0.0};
        fmi2Boolean enterEventMode, terminate;
        euler_sizes(&nx, &substeps);
        while (info.newDiscreteStatesNeeded)
            CALL(((fmi2NewDiscreteStatesTYPE *)function("fmi2NewDiscreteStates"))(c, &info));
        CALL(((fmi2EnterContinuousTimeModeTYPE *)function("fmi2EnterContinuousTimeMode"))(c));
        CALL(((fmi2GetContinuousStatesTYPE *)function("fmi2GetContinuousStates"))(c, x, nx));
        for (size_t k = 0; k < sample_count(); k++) {
            CALL(getReal(c, outVrs, nOut, values));
            print_row(k * step, values);
            for (size_t j = 0; j < substeps && k + 1 < sample_count(); j++) {
                double h = step / substeps;
                CALL(((fmi2GetDerivativesTYPE *)function("fmi2GetDerivatives"))(c, dx, nx));
                for (size_t i = 0; i < nx; i++) x[i] += h * dx[i];
                CALL(((fmi2SetTimeTYPE *)function("fmi2SetTime"))(c, k * step + (j + 1) * h));
                CALL(((fmi2SetContinuousStatesTYPE *)function("fmi2SetContinuousStates"))(c, x, nx));
                CALL(((fmi2CompletedIntegratorStepTYPE *)function("fmi2CompletedIntegratorStep"))(
                    c, fmi2True, &enterEventMode, &terminate));
            }
        }
    }
    CALL(((fmi2TerminateTYPE *)function("fmi2Terminate"))(c));
    ((fmi2FreeInstanceTYPE *)function("fmi2FreeInstance"))(c);
}

static void run_fmi3(void) {
    int me = strcmp(mode, "me") == 0;
    fmi3Instance c = me
        ? ((fmi3InstantiateModelExchangeTYPE *)function("fmi3InstantiateModelExchange"))(
              "master", token, NULL, fmi3False, fmi3False, NULL, fmi3_logger)
        : ((fmi3InstantiateCoSimulationTYPE *)function("fmi3InstantiateCoSimulation"))(
              "master", token, NULL, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0, NULL,
              fmi3_logger, NULL);
    fmi3GetFloat64TYPE *getFloat64 = (fmi3GetFloat64TYPE *)function("fmi3GetFloat64");
    double values[MAX_VALUES];
    if (!c) {
        fprintf(stderr, "fmi_master: fmi3Instantiate failed\n");
        exit(1);
    }
    fmi3_set(c);
    CALL(((fmi3EnterInitializationModeTYPE *)function("fmi3EnterInitializationMode"))(
        c, fmi3False, 0.0, 0.0, fmi3True, stop));
    CALL(((fmi3ExitInitializationModeTYPE *)function("fmi3ExitInitializationMode"))(c));
    if (strcmp(mode, "loop") == 0) {
        run_loop(c, function("fmi3DoStep"), getFloat64, function("fmi3GetBoolean"));
    } else if (!me) {
        fmi3DoStepTYPE *doStep = (fmi3DoStepTYPE *)function("fmi3DoStep");
        fmi3Boolean eventNeeded, terminate, earlyReturn;
        fmi3Float64 lastTime;
        for (size_t k = 0; k < sample_count(); k++) {
            if (k > 0)
                CALL(doStep(c, (k - 1) * step, step, fmi3True, &eventNeeded, &terminate,
                            &earlyReturn, &lastTime));
            CALL(getFloat64(c, outVrs, nOut, values, nOut));
            print_row(k * step, values);
        }
    } else {
        size_t nx, substeps;
        double x[MAX_VALUES], dx[MAX_VALUES], nextTime;
        fmi3Boolean update = fmi3True, terminate, nominals, valuesChanged, nextDefined, enter;
        euler_sizes(&nx, &substeps);
        while (update)
            CALL(((fmi3UpdateDiscreteStatesTYPE *)function("fmi3UpdateDiscreteStates"))(
                c, &update, &terminate, &nominals, &valuesChanged, &nextDefined, &nextTime));
        CALL(((fmi3EnterContinuousTimeModeTYPE *)function("fmi3EnterContinuousTimeMode"))(c));
        CALL(((fmi3GetContinuousStatesTYPE *)function("fmi3GetContinuousStates"))(c, x, nx));
        for (size_t k = 0; k < sample_count(); k++) {
            CALL(getFloat64(c, outVrs, nOut, values, nOut));
            print_row(k * step, values);
            for (size_t j = 0; j < substeps && k + 1 < sample_count(); j++) {
                double h = step / substeps;
                CALL(((fmi3GetContinuousStateDerivativesTYPE *)function(
                    "fmi3GetContinuousStateDerivatives"))(c, dx, nx));
                for (size_t i = 0; i < nx; i++) x[i] += h * dx[i];
                CALL(((fmi3SetTimeTYPE *)function("fmi3SetTime"))(c, k * step + (j + 1) * h));
                CALL(((fmi3SetContinuousStatesTYPE *)function("fmi3SetContinuousStates"))(c, x, nx));
                CALL(((fmi3CompletedIntegratorStepTYPE *)function("fmi3CompletedIntegratorStep"))(
                    c, fmi3True, &enter, &terminate));
            }
        }
    }
    CALL(((fmi3TerminateTYPE *)function("fmi3Terminate"))(c));
    ((fmi3FreeInstanceTYPE *)function("fmi3FreeInstance"))(c);
}

int main(int argc, char **argv) {
    parse(argc, argv);
    if (version == 2) run_fmi2();
    else if (version == 3) run_fmi3();
    else {
        fprintf(stderr, "fmi_master: VERSION must be 2 or 3\n");
        return 2;
    }
    return 0;
}
