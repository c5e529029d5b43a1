/* A Model Exchange master on SUNDIALS CVODE with root finding on the FMU's event indicators
 * (tests/test_fmu_cvode.py), built against Debian's libsundials-dev.
 *
 *   cvode_me_master VERSION LIBRARY TOKEN NX NZ STOP TOLERANCES INTERVALS
 *
 * VERSION 2 or 3; LIBRARY the FMU's binary, TOKEN its GUID / instantiation token, NX and NZ its
 * numbers of states and event indicators (from modelDescription.xml); TOLERANCES and INTERVALS
 * comma-separated lists. For each (tolerance, output interval) pair it runs the FMU
 * from 0 to STOP: CVODE's BDF method with a dense difference-quotient Jacobian, the relative
 * tolerance, absolute tolerances of the tolerance times the FMU's state nominals, and the event
 * indicators as CVODE's root functions (CVodeRootInit). CVODE stops at every output point, root
 * and time event; at a root or time event the FMU's event iteration runs, and CVODE carries on
 * without being reinitialised unless the FMU says its states changed (what fmusim does, and what
 * exposes indicators that are exactly zero at two nearby states). Prints one line per pair:
 *
 *   TOLERANCE INTERVAL ok|failed TIME_REACHED POSITION_Y EVENTS [CVODE's or the FMU's message]
 *
 * with 17 significant digits; exits 0 when every line could be written.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

enum { MAX_STATES = 16, MAX_INDICATORS = 16, MAX_RUNS = 64, VR_POSITION_Y = 302 };

static void *library;
static char failure[512]; /* the first message of the run that failed */

static void fail(const char *format, ...) {
    va_list args;
    if (failure[0]) return;
    va_start(args, format);
    vsnprintf(failure, sizeof failure, format, args);
    va_end(args);
}

static void *function(const char *name) {
    void *address = dlsym(library, name);
    if (!address) {
        fprintf(stderr, "cvode_me_master: %s is not exported\n", name);
        exit(1);
    }
    return address;
}

/* ---- one FMU instance, whatever its FMI version ------------------------------------------ */

typedef struct {
    int version;
    void *instance;
    size_t nx, nz;
} Model;

/* An FMI status worse than Warning (the same values in FMI 2 and 3) fails the run. */
static bool ok(int status, const char *call) {
    if (status <= 1) return true;
    fail("%s returned status %d", call, status);
    return false;
}

#define FMI(model, name2, name3, args2, args3)                                                  \
    ((model)->version == 2 ? ok((int)((name2##TYPE *)function(#name2)) args2, #name2)          \
                           : ok((int)((name3##TYPE *)function(#name3)) args3, #name3))

static bool set_time(Model *m, double t) {
    return FMI(m, fmi2SetTime, fmi3SetTime, (m->instance, t), (m->instance, t));
}
static bool set_states(Model *m, const double *x) {
    return FMI(m, fmi2SetContinuousStates, fmi3SetContinuousStates, (m->instance, x, m->nx),
               (m->instance, x, m->nx));
}
static bool get_states(Model *m, double *x) {
    return FMI(m, fmi2GetContinuousStates, fmi3GetContinuousStates, (m->instance, x, m->nx),
               (m->instance, x, m->nx));
}
static bool get_derivatives(Model *m, double *dx) {
    return FMI(m, fmi2GetDerivatives, fmi3GetContinuousStateDerivatives,
               (m->instance, dx, m->nx), (m->instance, dx, m->nx));
}
static bool get_indicators(Model *m, double *z) {
    return FMI(m, fmi2GetEventIndicators, fmi3GetEventIndicators, (m->instance, z, m->nz),
               (m->instance, z, m->nz));
}
static bool get_nominals(Model *m, double *nominal) {
    return FMI(m, fmi2GetNominalsOfContinuousStates, fmi3GetNominalsOfContinuousStates,
               (m->instance, nominal, m->nx), (m->instance, nominal, m->nx));
}

/* The FMU's event iteration (the instance in event mode); ends in continuous-time mode. */
static bool event_iteration(Model *m, bool *statesChanged, double *nextEvent) {
    bool again = true;
    *statesChanged = false;
    *nextEvent = 1e300;
    while (again) {
        if (m->version == 2) {
            fmi2EventInfo info;
            if (!ok(((fmi2NewDiscreteStatesTYPE *)function("fmi2NewDiscreteStates"))(m->instance,
                                                                                      &info),
                    "fmi2NewDiscreteStates"))
                return false;
            again = info.newDiscreteStatesNeeded;
            *statesChanged |= info.valuesOfContinuousStatesChanged != fmi2False;
            if (info.nextEventTimeDefined) *nextEvent = info.nextEventTime;
        } else {
            fmi3Boolean needed, terminate, nominals, values, defined;
            double next;
            if (!ok(((fmi3UpdateDiscreteStatesTYPE *)function("fmi3UpdateDiscreteStates"))(
                        m->instance, &needed, &terminate, &nominals, &values, &defined, &next),
                    "fmi3UpdateDiscreteStates"))
                return false;
            again = needed;
            *statesChanged |= values;
            if (defined) *nextEvent = next;
        }
    }
    return FMI(m, fmi2EnterContinuousTimeMode, fmi3EnterContinuousTimeMode, (m->instance),
               (m->instance));
}

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                    fmi2String category, fmi2String message, ...) {
    (void)env, (void)name, (void)category;
    if (status > fmi2Warning) fail("the FMU says: %s", message);
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                    fmi3String message) {
    (void)env, (void)category;
    if (status > fmi3Warning) fail("the FMU says: %s", message);
}

/* Instantiates, initialises with the tolerance and the stop time, and runs the initial event
 * iteration: the instance ends in continuous-time mode. */
static bool start(Model *m, const char *token, double tolerance, double stop,
                  double *nextEvent) {
    static fmi2CallbackFunctions callbacks = {logger2, calloc, free, NULL, NULL};
    bool changed;
    if (m->version == 2) {
        m->instance = ((fmi2InstantiateTYPE *)function("fmi2Instantiate"))(
            "cvode", fmi2ModelExchange, token, NULL, &callbacks, fmi2False, fmi2True);
        if (!m->instance) return ok(3, "fmi2Instantiate");
        if (!ok(((fmi2SetupExperimentTYPE *)function("fmi2SetupExperiment"))(
                    m->instance, fmi2True, tolerance, 0.0, fmi2True, stop),
                "fmi2SetupExperiment") ||
            !ok(((fmi2EnterInitializationModeTYPE *)function("fmi2EnterInitializationMode"))(
                    m->instance),
                "fmi2EnterInitializationMode"))
            return false;
    } else {
        m->instance = ((fmi3InstantiateModelExchangeTYPE *)function(
            "fmi3InstantiateModelExchange"))("cvode", token, NULL, fmi3False, fmi3True, NULL,
                                             logger3);
        if (!m->instance) return ok(3, "fmi3InstantiateModelExchange");
        if (!ok(((fmi3EnterInitializationModeTYPE *)function("fmi3EnterInitializationMode"))(
                    m->instance, fmi3True, tolerance, 0.0, fmi3True, stop),
                "fmi3EnterInitializationMode"))
            return false;
    }
    return FMI(m, fmi2ExitInitializationMode, fmi3ExitInitializationMode, (m->instance),
               (m->instance)) &&
           event_iteration(m, &changed, nextEvent);
}

static void finish(Model *m) {
    if (!m->instance) return;
    if (m->version == 2) {
        ((fmi2TerminateTYPE *)function("fmi2Terminate"))(m->instance);
        ((fmi2FreeInstanceTYPE *)function("fmi2FreeInstance"))(m->instance);
    } else {
        ((fmi3TerminateTYPE *)function("fmi3Terminate"))(m->instance);
        ((fmi3FreeInstanceTYPE *)function("fmi3FreeInstance"))(m->instance);
    }
    m->instance = NULL;
}

static double position_y(Model *m) {
    const unsigned vr = VR_POSITION_Y;
    double y = 0.0;
    if (m->version == 2)
        ((fmi2GetRealTYPE *)function("fmi2GetReal"))(m->instance, &vr, 1, &y);
    else
        ((fmi3GetFloat64TYPE *)function("fmi3GetFloat64"))(m->instance, &vr, 1, &y, 1);
    return y;
}

/* ---- CVODE's callbacks: the state goes into the FMU, its derivatives and indicators out ---- */

static int rhs(sunrealtype t, N_Vector x, N_Vector dx, void *user) {
    Model *m = user;
    return set_time(m, t) && set_states(m, N_VGetArrayPointer(x)) &&
                   get_derivatives(m, N_VGetArrayPointer(dx))
               ? 0
               : -1;
}

static int roots(sunrealtype t, N_Vector x, sunrealtype *g, void *user) {
    Model *m = user;
    return set_time(m, t) && set_states(m, N_VGetArrayPointer(x)) && get_indicators(m, g) ? 0
                                                                                          : -1;
}

static void cvode_error(int code, const char *module, const char *where, char *message,
                        void *user) {
    (void)code, (void)module, (void)user;
    fail("CVODE %s: %s", where, message);
}

/* One run from 0 to stop; returns whether it got there, with the time reached and the number of
 * events. */
static bool run(Model *m, const char *token, double stop, double tolerance, double interval,
                double *reached, long *events) {
    SUNContext context = NULL;
    N_Vector x = NULL, abstol = NULL;
    SUNMatrix A = NULL;
    SUNLinearSolver solver = NULL;
    void *cvode = NULL;
    double nextEvent = 1e300;
    bool done = false;
    *reached = 0.0;
    *events = 0;
    failure[0] = '\0';
    if (!start(m, token, tolerance, stop, &nextEvent) || SUNContext_Create(NULL, &context))
        goto end;
    x = N_VNew_Serial((sunindextype)m->nx, context);
    abstol = N_VNew_Serial((sunindextype)m->nx, context);
    if (!get_states(m, N_VGetArrayPointer(x)) || !get_nominals(m, N_VGetArrayPointer(abstol)))
        goto end;
    N_VScale(tolerance, abstol, abstol);
    cvode = CVodeCreate(CV_BDF, context);
    A = SUNDenseMatrix((sunindextype)m->nx, (sunindextype)m->nx, context);
    solver = SUNLinSol_Dense(x, A, context);
    if (!cvode || CVodeInit(cvode, rhs, 0.0, x) || CVodeSVtolerances(cvode, tolerance, abstol) ||
        CVodeSetUserData(cvode, m) || CVodeSetErrHandlerFn(cvode, cvode_error, NULL) ||
        CVodeSetLinearSolver(cvode, solver, A) || CVodeSetMaxNumSteps(cvode, 100000) ||
        CVodeRootInit(cvode, (int)m->nz, roots)) {
        fail("CVODE could not be set up");
        goto end;
    }
    for (long k = 1; *reached < stop;) {
        const double point = k * interval < stop ? k * interval : stop;
        const double tout = nextEvent < point ? nextEvent : point;
        sunrealtype t;
        const int flag = CVode(cvode, tout, x, &t, CV_NORMAL);
        bool changed;
        if (flag < 0) {
            fail("CVode returned %d at t = %.17g", flag, t);
            goto end;
        }
        *reached = t;
        if (!set_time(m, t) || !set_states(m, N_VGetArrayPointer(x))) goto end;
        if (t >= point) k++;
        if (flag == CV_ROOT_RETURN || t >= nextEvent) {
            ++*events;
            if (!FMI(m, fmi2EnterEventMode, fmi3EnterEventMode, (m->instance), (m->instance)) ||
                !event_iteration(m, &changed, &nextEvent))
                goto end;
            if (changed && (!get_states(m, N_VGetArrayPointer(x)) || CVodeReInit(cvode, t, x)))
                goto end;
        }
    }
    done = true;
end:
    if (cvode) CVodeFree(&cvode);
    if (solver) SUNLinSolFree(solver);
    if (A) SUNMatDestroy(A);
    if (x) N_VDestroy(x);
    if (abstol) N_VDestroy(abstol);
    if (context) SUNContext_Free(&context);
    return done;
}

static size_t parse_list(char *text, double *values) {
    size_t n = 0;
    for (char *item = strtok(text, ","); item && n < MAX_RUNS; item = strtok(NULL, ","))
        values[n++] = atof(item);
    return n;
}

int main(int argc, char **argv) {
    double tolerances[MAX_RUNS], intervals[MAX_RUNS];
    size_t nTolerances, nIntervals;
    Model m = {0, NULL, 0, 0};
    if (argc != 9) {
        fprintf(stderr, "usage: cvode_me_master VERSION LIBRARY TOKEN NX NZ STOP TOLERANCES "
                        "INTERVALS\n");
        return 2;
    }
    m.version = atoi(argv[1]);
    m.nx = (size_t)atoi(argv[4]);
    m.nz = (size_t)atoi(argv[5]);
    if (m.nx < 1 || m.nx > MAX_STATES || m.nz > MAX_INDICATORS) {
        fprintf(stderr, "cvode_me_master: NX must be 1..%d and NZ 0..%d\n", MAX_STATES,
                MAX_INDICATORS);
        return 2;
    }
    library = dlopen(argv[2], RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "cvode_me_master: cannot load %s\n", argv[2]);
        return 1;
    }
    nTolerances = parse_list(argv[7], tolerances);
    nIntervals = parse_list(argv[8], intervals);
    for (size_t i = 0; i < nTolerances; i++)
        for (size_t j = 0; j < nIntervals; j++) {
            double reached, y;
            long events;
            const bool done = run(&m, argv[3], atof(argv[6]), tolerances[i], intervals[j],
                                  &reached, &events);
            y = m.instance ? position_y(&m) : 0.0;
            printf("%.17g %.17g %s %.17g %.17g %ld %s\n", tolerances[i], intervals[j],
                   done ? "ok" : "failed", reached, y, events, failure);
            finish(&m);
        }
    return 0;
}
