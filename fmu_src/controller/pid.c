/* The discrete PID law of pid.h. */
#include "pid.h"

#include <math.h>
#include <string.h>

static double clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

const char *pid_check_parameters(const PidParameters *p) {
    if (!(p->outputMin <= 0.0 && 0.0 <= p->outputMax))
        return "controller.outputMin <= 0 <= controller.outputMax is required (the controller "
               "starts from the line as it is, output 0)";
    if (!(p->outputMin < p->outputMax))
        return "controller.outputMin must be smaller than controller.outputMax";
    if (p->tf > 0.0 && p->td == 0.0)
        return "controller.tf > 0 filters a derivative term that is off (controller.td = 0)";
    return NULL;
}

void pid_initial_state(PidState *x) { memset(x, 0, sizeof *x); }

void pid_sample(const PidParameters *p, const PidInputs *u, double t, PidState *x) {
    const double Ts = p->samplePeriod;
    const double a = p->tf > 0.0 ? exp(-Ts / p->tf) : 0.0;
    const double e = p->setpoint - u->position;
    double integral = x->integral, unlimited, limited, step;
    x->samples++;
    if (t < p->enableTime) return;
    x->derivative = a * x->derivative - (1.0 - a) * p->kp * p->td * u->velocity;
    if (p->ti > 0.0) integral += p->kp * Ts / p->ti * e;
    unlimited = p->kp * e + integral + x->derivative;
    limited = clamp(unlimited, p->outputMin, p->outputMax);
    step = p->rateLimit * Ts;
    limited = clamp(limited, x->output - step, x->output + step);
    x->saturated = limited != unlimited;
    /* conditional integration: keep the new integral unless it drives further into a limit */
    if (!x->saturated || (unlimited - limited) * e < 0.0) x->integral = integral;
    x->output = limited;
}
