/* A discrete PID controller with a filtered derivative on the measurement, output travel and
 * rate limits, and conditional integration (anti-windup).
 *
 * Plain C with no FMI types and no global state, like the web's model.c. The law, evaluated at
 * every sample instant k (sample period Ts) from the measured position y and velocity v:
 *
 *   e     = setpoint - y
 *   P     = kp e
 *   D     = a D_prev - (1 - a) kp td v,   a = exp(-Ts / tf)   (0 when tf = 0)
 *   I     = I_prev + kp Ts / ti e          (only when ti > 0 and the output is not pushed
 *                                           further into a limit)
 *   u     = clamp(P + I + D, outputMin, outputMax), then |u - u_prev| <= rateLimit Ts
 */
#ifndef SLINGSHOT_PID_H
#define SLINGSHOT_PID_H

/* with a function prefix (fmu_prefix.h) */
#include "fmu_prefix.h"
#define pid_check_parameters FMU_NAME(pid_check_parameters)
#define pid_initial_state FMU_NAME(pid_initial_state)
#define pid_sample FMU_NAME(pid_sample)

#include <stdbool.h>

typedef struct {
    double kp, ti, td, tf, samplePeriod, setpoint, outputMin, outputMax, rateLimit, enableTime;
} PidParameters;

typedef struct {
    double position, velocity;
} PidInputs;

/* What the controller carries from one sample to the next. */
typedef struct {
    double integral, derivative, output;
    long samples; /* samples taken so far; the next one is at startTime + samples * Ts */
    bool saturated;
} PidState;

/* Checks the parameters; NULL when they describe a controller, else a static reason. */
const char *pid_check_parameters(const PidParameters *p);

/* The state before the first sample: everything zero, the output 0 (the line as it is). */
void pid_initial_state(PidState *x);

/* One sample of the law at time t (before p->enableTime the output stays 0). */
void pid_sample(const PidParameters *p, const PidInputs *u, double t, PidState *x);

#endif
