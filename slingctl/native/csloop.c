/* A co-simulation launch on a time grid in one foreign call.
 *
 * slingctl's Simulator calls these with the FMU's own FMI function pointers (from the library
 * fmpy loaded), so a launch of N samples costs one ctypes call instead of 2N-3N. The loop is a
 * plain FMI master: doStep from times[k-1] to times[k], then read the outputs into row k.
 * Nothing of the model is here. Returns the worst FMI status of its calls (it stops at the first
 * one worse than Warning); *rows is the number of rows filled.
 */
#include <stddef.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

/* Portable export: a DLL export on Windows, default visibility where the library is compiled
 * with -fvisibility=hidden (GCC, Clang), nothing elsewhere. */
#if defined(_WIN32)
#define EXPORT __declspec(dllexport)
#elif defined(__GNUC__)
#define EXPORT __attribute__((visibility("default")))
#else
#define EXPORT
#endif

/* The worse of two FMI statuses (the same order in FMI 2 and 3: OK, Warning, Discard, ...). */
static int worse(int a, int b) { return a > b ? a : b; }

EXPORT int slingctl_fmi2_grid(fmi2Component instance, fmi2DoStepTYPE *doStep,
                              fmi2GetRealTYPE *getReal, fmi2GetBooleanTYPE *getBoolean,
                              const double *times, size_t nTimes, const fmi2ValueReference *realVrs,
                              size_t nReal, double *reals, const fmi2ValueReference *boolVrs,
                              size_t nBool, fmi2Boolean *bools, size_t *rows) {
    int worst = fmi2OK, status;
    *rows = 0;
    for (size_t k = 0; k < nTimes; k++) {
        if (k > 0) {
            status = doStep(instance, times[k - 1], times[k] - times[k - 1], fmi2True);
            if (status > fmi2Warning) return status;
            worst = worse(worst, status);
        }
        status = getReal(instance, realVrs, nReal, reals + k * nReal);
        if (status <= fmi2Warning && nBool > 0)
            status = worse(status, (int)getBoolean(instance, boolVrs, nBool, bools + k * nBool));
        if (status > fmi2Warning) return status;
        worst = worse(worst, status);
        *rows = k + 1;
    }
    return worst;
}

EXPORT int slingctl_fmi3_grid(fmi3Instance instance, fmi3DoStepTYPE *doStep,
                              fmi3GetFloat64TYPE *getFloat64, fmi3GetBooleanTYPE *getBoolean,
                              const double *times, size_t nTimes,
                              const fmi3ValueReference *realVrs, size_t nReal, double *reals,
                              const fmi3ValueReference *boolVrs, size_t nBool, fmi3Boolean *bools,
                              size_t *rows) {
    int worst = fmi3OK, status;
    fmi3Boolean eventHandlingNeeded, terminateSimulation, earlyReturn;
    fmi3Float64 lastSuccessfulTime;
    *rows = 0;
    for (size_t k = 0; k < nTimes; k++) {
        if (k > 0) {
            status = doStep(instance, times[k - 1], times[k] - times[k - 1], fmi3True,
                            &eventHandlingNeeded, &terminateSimulation, &earlyReturn,
                            &lastSuccessfulTime);
            if (status > fmi3Warning) return status;
            worst = worse(worst, status);
        }
        status = getFloat64(instance, realVrs, nReal, reals + k * nReal, nReal);
        if (status <= fmi3Warning && nBool > 0)
            status = worse(status,
                           (int)getBoolean(instance, boolVrs, nBool, bools + k * nBool, nBool));
        if (status > fmi3Warning) return status;
        worst = worse(worst, status);
        *rows = k + 1;
    }
    return worst;
}
