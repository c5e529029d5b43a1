/* Two source FMUs linked into one program, as FMI 2.0.5 section 2.1.1 and FMI 3.0.2 section
 * 2.2.2 allow (tests/test_fmu_static_link.py): the web and the controller, each compiled with
 * FMI<v>_FUNCTION_PREFIX = <modelIdentifier>_, run in a closed loop with a fixed step.
 *
 *   two_fmus WEB_TOKEN PID_TOKEN STEPS STEP  Y VY DL  POS VEL OUT  [VR=VALUE ...]
 *
 * Compiled with -DFMI_MAJOR=2 or 3, -DWEB=<web identifier>_ and -DPID=<controller identifier>_.
 * Y, VY are the web's position and velocity outputs, DL its line input; POS, VEL the controller's
 * measurement inputs, OUT its output; each VR=VALUE sets a Real parameter of the controller. At
 * each step (Jacobi): read both FMUs' outputs at t, set the other's inputs, doStep both from
 * t = k STEP. Prints "t y out" for every communication point with 17 significant digits; exits 1
 * with a message on an FMI error.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if FMI_MAJOR == 2
#include "fmi2FunctionTypes.h"
#else
#include "fmi3FunctionTypes.h"
#endif

#define PASTE(prefix, name) prefix##name
#define NAMED(prefix, name) PASTE(prefix, name)

/* The functions this master calls, declared once per FMU under its prefix. */
#if FMI_MAJOR == 2
#define FUNCTIONS(prefix)                                                                       \
    fmi2InstantiateTYPE NAMED(prefix, fmi2Instantiate);                                         \
    fmi2SetupExperimentTYPE NAMED(prefix, fmi2SetupExperiment);                                 \
    fmi2EnterInitializationModeTYPE NAMED(prefix, fmi2EnterInitializationMode);                 \
    fmi2ExitInitializationModeTYPE NAMED(prefix, fmi2ExitInitializationMode);                   \
    fmi2SetRealTYPE NAMED(prefix, fmi2SetReal);                                                 \
    fmi2GetRealTYPE NAMED(prefix, fmi2GetReal);                                                 \
    fmi2DoStepTYPE NAMED(prefix, fmi2DoStep);                                                   \
    fmi2TerminateTYPE NAMED(prefix, fmi2Terminate);                                             \
    fmi2FreeInstanceTYPE NAMED(prefix, fmi2FreeInstance);
#else
#define FUNCTIONS(prefix)                                                                       \
    fmi3InstantiateCoSimulationTYPE NAMED(prefix, fmi3InstantiateCoSimulation);                 \
    fmi3EnterInitializationModeTYPE NAMED(prefix, fmi3EnterInitializationMode);                 \
    fmi3ExitInitializationModeTYPE NAMED(prefix, fmi3ExitInitializationMode);                   \
    fmi3SetFloat64TYPE NAMED(prefix, fmi3SetFloat64);                                           \
    fmi3GetFloat64TYPE NAMED(prefix, fmi3GetFloat64);                                           \
    fmi3DoStepTYPE NAMED(prefix, fmi3DoStep);                                                   \
    fmi3TerminateTYPE NAMED(prefix, fmi3Terminate);                                             \
    fmi3FreeInstanceTYPE NAMED(prefix, fmi3FreeInstance);
#endif
FUNCTIONS(WEB)
FUNCTIONS(PID)

static void check(int status, const char *call) {
    if (status > 1) { /* worse than Warning, the same value in FMI 2 and 3 */
        fprintf(stderr, "two_fmus: %s returned status %d\n", call, status);
        exit(1);
    }
}
#define CALL(expr) check((int)(expr), #expr)

#if FMI_MAJOR == 2
static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    fprintf(stderr, "[%s %d %s] %s\n", name, (int)status, category, message);
}
static const fmi2CallbackFunctions CALLBACKS = {logger, calloc, free, NULL, NULL};
typedef fmi2Component Instance;
#define INSTANTIATE(prefix, name, token)                                                        \
    NAMED(prefix, fmi2Instantiate)(name, fmi2CoSimulation, token, NULL, &CALLBACKS, fmi2False,  \
                                   fmi2False)
#define INITIALIZE(prefix, c)                                                                   \
    CALL(NAMED(prefix, fmi2SetupExperiment)(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));          \
    CALL(NAMED(prefix, fmi2EnterInitializationMode)(c))
#define EXIT_INITIALIZATION(prefix, c) CALL(NAMED(prefix, fmi2ExitInitializationMode)(c))
#define SET(prefix, c, vr, v) CALL(NAMED(prefix, fmi2SetReal)(c, vr, 1, v))
#define GET(prefix, c, vr, v) CALL(NAMED(prefix, fmi2GetReal)(c, vr, 1, v))
#define STEP(prefix, c, t, h) CALL(NAMED(prefix, fmi2DoStep)(c, t, h, fmi2True))
#define FINISH(prefix, c)                                                                       \
    CALL(NAMED(prefix, fmi2Terminate)(c));                                                      \
    NAMED(prefix, fmi2FreeInstance)(c)
#else
static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message) {
    fprintf(stderr, "[%s %d %s] %s\n", (const char *)env, (int)status, category, message);
}
typedef fmi3Instance Instance;
#define INSTANTIATE(prefix, name, token)                                                        \
    NAMED(prefix, fmi3InstantiateCoSimulation)(name, token, NULL, fmi3False, fmi3False,         \
                                               fmi3False, fmi3False, NULL, 0, (void *)name,     \
                                               logger, NULL)
#define INITIALIZE(prefix, c)                                                                   \
    CALL(NAMED(prefix, fmi3EnterInitializationMode)(c, fmi3False, 0.0, 0.0, fmi3False, 0.0))
#define EXIT_INITIALIZATION(prefix, c) CALL(NAMED(prefix, fmi3ExitInitializationMode)(c))
#define SET(prefix, c, vr, v) CALL(NAMED(prefix, fmi3SetFloat64)(c, vr, 1, v, 1))
#define GET(prefix, c, vr, v) CALL(NAMED(prefix, fmi3GetFloat64)(c, vr, 1, v, 1))
#define STEP(prefix, c, t, h)                                                                   \
    do {                                                                                        \
        fmi3Boolean event, terminate, early;                                                    \
        fmi3Float64 reached;                                                                    \
        CALL(NAMED(prefix, fmi3DoStep)(c, t, h, fmi3True, &event, &terminate, &early,           \
                                       &reached));                                              \
    } while (0)
#define FINISH(prefix, c)                                                                       \
    CALL(NAMED(prefix, fmi3Terminate)(c));                                                      \
    NAMED(prefix, fmi3FreeInstance)(c)
#endif

int main(int argc, char **argv) {
    unsigned y, vy, dl, pos, vel, out;
    long steps;
    double h;
    Instance web, pid;
    if (argc < 11) {
        fprintf(stderr, "usage: two_fmus WEB_TOKEN PID_TOKEN STEPS STEP Y VY DL POS VEL OUT "
                        "[VR=VALUE ...]\n");
        return 2;
    }
    steps = atol(argv[3]);
    h = atof(argv[4]);
    y = (unsigned)atol(argv[5]);
    vy = (unsigned)atol(argv[6]);
    dl = (unsigned)atol(argv[7]);
    pos = (unsigned)atol(argv[8]);
    vel = (unsigned)atol(argv[9]);
    out = (unsigned)atol(argv[10]);
    web = INSTANTIATE(WEB, "web", argv[1]);
    pid = INSTANTIATE(PID, "pid", argv[2]);
    if (!web || !pid) {
        fprintf(stderr, "two_fmus: instantiation failed\n");
        return 1;
    }
    for (int i = 11; i < argc; i++) {
        const unsigned vr = (unsigned)atol(argv[i]);
        const char *equals = strchr(argv[i], '=');
        const double value = equals ? atof(equals + 1) : 0.0;
        SET(PID, pid, &vr, &value);
    }
    INITIALIZE(WEB, web);
    INITIALIZE(PID, pid);
    EXIT_INITIALIZATION(WEB, web);
    EXIT_INITIALIZATION(PID, pid);
    for (long k = 0; k <= steps; k++) {
        const double t = (double)k * h;
        double position, velocity, line;
        GET(WEB, web, &y, &position);
        GET(WEB, web, &vy, &velocity);
        GET(PID, pid, &out, &line);
        printf("%.17g %.17g %.17g\n", t, position, line);
        if (k == steps) break;
        SET(PID, pid, &pos, &position);
        SET(PID, pid, &vel, &velocity);
        SET(WEB, web, &dl, &line);
        STEP(WEB, web, t, h);
        STEP(PID, pid, t, h);
    }
    FINISH(WEB, web);
    FINISH(PID, pid);
    return 0;
}
