/* The FMU's own function names when its sources are linked together with other FMUs.
 *
 * As a shared library the FMU exports only the fmi2* / fmi3* functions (it is compiled with
 * -fvisibility=hidden), so its other functions cannot clash with anything. An importer that links
 * several source FMUs into one program instead compiles each with FMI2_FUNCTION_PREFIX or
 * FMI3_FUNCTION_PREFIX defined as its model identifier and an underscore (FMI 2.0.5 section 2.1.1,
 * FMI 3.0.2 section 2.2.2): the FMI headers then prefix the fmi* functions, and this header
 * prefixes every other function with external linkage the same way. Each header lists its own
 * functions (#define name FMU_NAME(name)), so the glue that the web and the controller share, and
 * each model's functions, exist once per FMU in such a program. Without a prefix, FMU_NAME(name) is
 * name.
 */
#ifndef SLINGSHOT_FMU_PREFIX_H
#define SLINGSHOT_FMU_PREFIX_H

/* The prefix the FMI headers give the fmi* functions: FMIx_ACTUAL_FUNCTION_PREFIX where the
 * importer overrides FMIx_FUNCTION_PREFIX (FMIx_OVERRIDE_FUNCTION_PREFIX), else the latter. */
#if defined(FMI3_OVERRIDE_FUNCTION_PREFIX)
#ifdef FMI3_ACTUAL_FUNCTION_PREFIX
#define FMU_NAME_PREFIX FMI3_ACTUAL_FUNCTION_PREFIX
#endif
#elif defined(FMI3_FUNCTION_PREFIX)
#define FMU_NAME_PREFIX FMI3_FUNCTION_PREFIX
#elif defined(FMI2_OVERRIDE_FUNCTION_PREFIX)
#ifdef FMI2_ACTUAL_FUNCTION_PREFIX
#define FMU_NAME_PREFIX FMI2_ACTUAL_FUNCTION_PREFIX
#endif
#elif defined(FMI2_FUNCTION_PREFIX)
#define FMU_NAME_PREFIX FMI2_FUNCTION_PREFIX
#endif

#ifdef FMU_NAME_PREFIX
#define FMU_NAME_PASTE(prefix, name) prefix##name
#define FMU_NAME_JOIN(prefix, name) FMU_NAME_PASTE(prefix, name)
#define FMU_NAME(name) FMU_NAME_JOIN(FMU_NAME_PREFIX, name)
#else
#define FMU_NAME(name) name
#endif

#endif
