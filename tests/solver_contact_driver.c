/* Drives fmu_src/solver.c on a contact problem, independent of the web model.
 *
 * A unit harmonic oscillator x'' = -x with amplitude 1 touches two one-sided springs of stiffness
 * k placed at x = +c and x = -c (c just below 1), so near every peak the stretch x - c (or
 * -c - x) is positive for a short while: a line that goes taut and slack again within what would
 * be one solver step. States 2..4 of the solver's vector are unused (their derivatives are 0); the
 * third event indicator is constant.
 *
 *   solver_contact_driver TOLERANCE T_END K C COMMUNICATION_STEP
 *
 * prints "x v switches steps" at T_END.
 */
#include <stdio.h>
#include <stdlib.h>

#include "solver.h"

typedef struct {
    double k, c;
} Contact;

static void rhs(void *context, const double s[N_STATES], double ds[N_STATES]) {
    const Contact *p = context;
    double force = -s[0];
    if (s[0] > p->c) force -= p->k * (s[0] - p->c);
    if (s[0] < -p->c) force -= p->k * (s[0] + p->c);
    ds[0] = s[1];
    ds[1] = force;
    ds[2] = ds[3] = ds[4] = 0.0;
}

static void events(void *context, const double s[N_STATES], double g[N_LINES]) {
    const Contact *p = context;
    g[0] = s[0] - p->c;
    g[1] = -p->c - s[0];
    g[2] = 1.0;
}

int main(int argc, char **argv) {
    Contact contact;
    SolverProblem problem;
    SolverMemory memory = {0};
    double s[N_STATES] = {0.0, 1.0, 0.0, 0.0, 0.0}, t = 0.0, tol, tEnd, h;
    if (argc != 6) {
        fprintf(stderr, "usage: %s TOLERANCE T_END K C COMMUNICATION_STEP\n", argv[0]);
        return 2;
    }
    tol = atof(argv[1]);
    tEnd = atof(argv[2]);
    contact.k = atof(argv[3]);
    contact.c = atof(argv[4]);
    h = atof(argv[5]);
    problem.rhs = rhs;
    problem.events = events;
    problem.context = &contact;
    problem.relTol = tol;
    for (int i = 0; i < N_STATES; i++) problem.absTol[i] = tol;
    for (long n = 1; t < tEnd; n++) {
        const double next = n * h < tEnd ? n * h : tEnd;
        const SolverStatus status = solver_advance(&problem, &memory, &t, s, next);
        if (status != SOLVER_OK) {
            fprintf(stderr, "solver failed with status %d at t = %g\n", (int)status, t);
            return 1;
        }
    }
    printf("%.17g %.17g %ld %ld\n", s[0], s[1], memory.switches, memory.steps);
    return 0;
}
