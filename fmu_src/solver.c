/* Dormand-Prince 5(4) with error control and location of the lines' slack/taut switches. */
#include "solver.h"

#include <math.h>
#include <string.h>

/* Dormand-Prince coefficients (Hairer, Norsett, Wanner, Solving ODEs I, table 5.2) */
static const double A21 = 1.0 / 5.0;
static const double A31 = 3.0 / 40.0, A32 = 9.0 / 40.0;
static const double A41 = 44.0 / 45.0, A42 = -56.0 / 15.0, A43 = 32.0 / 9.0;
static const double A51 = 19372.0 / 6561.0, A52 = -25360.0 / 2187.0, A53 = 64448.0 / 6561.0,
                    A54 = -212.0 / 729.0;
static const double A61 = 9017.0 / 3168.0, A62 = -355.0 / 33.0, A63 = 46732.0 / 5247.0,
                    A64 = 49.0 / 176.0, A65 = -5103.0 / 18656.0;
static const double B1 = 35.0 / 384.0, B3 = 500.0 / 1113.0, B4 = 125.0 / 192.0,
                    B5 = -2187.0 / 6784.0, B6 = 11.0 / 84.0;
/* difference between the 5th- and the embedded 4th-order weights */
static const double E1 = 71.0 / 57600.0, E3 = -71.0 / 16695.0, E4 = 71.0 / 1920.0,
                    E5 = -17253.0 / 339200.0, E6 = 22.0 / 525.0, E7 = -1.0 / 40.0;

enum { MAX_SWITCH_ITERATIONS = 80 };

/* Internal steps one call may take before it gives up (a few seconds of work). */
static const long MAX_STEPS_PER_CALL = 2000000;

typedef struct {
    double s[N_STATES], ds[N_STATES];
} Point;

static bool all_finite(const double *v, int n) {
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i])) return false;
    return true;
}

static void eval(const SolverProblem *pr, SolverMemory *m, const double s[N_STATES],
                 double ds[N_STATES]) {
    pr->rhs(pr->context, s, ds);
    m->rhsCalls++;
}

/* One Dormand-Prince step of size h from a; the new point goes to b, the scaled error norm is
 * returned (<= 1 passes the error test). */
static double dp_step(const SolverProblem *pr, SolverMemory *m, const Point *a, double h,
                      Point *b) {
    double k2[N_STATES], k3[N_STATES], k4[N_STATES], k5[N_STATES], k6[N_STATES];
    double tmp[N_STATES];
    const double *k1 = a->ds;
    double err = 0.0;
    int i;
    for (i = 0; i < N_STATES; i++) tmp[i] = a->s[i] + h * A21 * k1[i];
    eval(pr, m, tmp, k2);
    for (i = 0; i < N_STATES; i++) tmp[i] = a->s[i] + h * (A31 * k1[i] + A32 * k2[i]);
    eval(pr, m, tmp, k3);
    for (i = 0; i < N_STATES; i++)
        tmp[i] = a->s[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
    eval(pr, m, tmp, k4);
    for (i = 0; i < N_STATES; i++)
        tmp[i] = a->s[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
    eval(pr, m, tmp, k5);
    for (i = 0; i < N_STATES; i++)
        tmp[i] = a->s[i] +
                 h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
    eval(pr, m, tmp, k6);
    for (i = 0; i < N_STATES; i++)
        b->s[i] = a->s[i] +
                  h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
    eval(pr, m, b->s, b->ds); /* FSAL: k7 is the derivative at the new point */
    for (i = 0; i < N_STATES; i++) {
        const double e = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] +
                              E7 * b->ds[i]);
        const double scale =
            pr->absTol[i] + pr->relTol * fmax(fabs(a->s[i]), fabs(b->s[i]));
        const double r = scale > 0.0 ? fabs(e) / scale : (e == 0.0 ? 0.0 : INFINITY);
        if (r > err) err = r;
    }
    if (!all_finite(b->s, N_STATES) || !all_finite(b->ds, N_STATES)) return INFINITY;
    return err;
}

/* Cubic Hermite interpolation between a and b at fraction theta of the step h. */
static void hermite(const Point *a, const Point *b, double h, double theta, double s[N_STATES]) {
    const double t2 = theta * theta, t3 = t2 * theta;
    const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + theta;
    const double h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
    for (int i = 0; i < N_STATES; i++)
        s[i] = h00 * a->s[i] + h10 * h * a->ds[i] + h01 * b->s[i] + h11 * h * b->ds[i];
}

static int sign_of(double v) { return v > 0.0 ? 1 : (v < 0.0 ? -1 : 0); }

/* Fraction of the step at which line `line` first changes sign (Illinois regula falsi on the
 * interpolant), taken on the far side of the switch so its sign has already changed there. */
static double locate_switch(const SolverProblem *pr, const Point *a, const Point *b, double h,
                            int line, double gA, double gB) {
    double lo = 0.0, hi = 1.0, glo = gA, ghi = gB;
    int side = 0;
    for (int it = 0; it < MAX_SWITCH_ITERATIONS && hi - lo > 1e-15; it++) {
        double theta = (lo * ghi - hi * glo) / (ghi - glo);
        double s[N_STATES], g[N_LINES];
        if (!(theta > lo && theta < hi)) theta = 0.5 * (lo + hi);
        hermite(a, b, h, theta, s);
        pr->events(pr->context, s, g);
        if (sign_of(g[line]) == sign_of(gA)) {
            lo = theta;
            glo = g[line];
            if (side == -1) ghi *= 0.5;
            side = -1;
        } else {
            hi = theta;
            ghi = g[line];
            if (side == 1) glo *= 0.5;
            side = 1;
        }
    }
    return hi;
}

/* Earliest switch within the step a -> b as a fraction of h (2 when there is none); *line is the
 * line that switches there. */
static double first_switch(const SolverProblem *pr, const Point *a, const Point *b, double h,
                           const int signs[N_LINES], int *line) {
    double gA[N_LINES], gB[N_LINES], first = 2.0;
    pr->events(pr->context, a->s, gA);
    pr->events(pr->context, b->s, gB);
    for (int i = 0; i < N_LINES; i++) {
        const int newSign = sign_of(gB[i]);
        if (newSign != 0 && signs[i] != 0 && newSign != signs[i]) {
            /* the stored sign is the side the solution is on, even where |gA| is tiny */
            const double g0 = sign_of(gA[i]) == signs[i] ? gA[i] : 0.0;
            const double theta = g0 == 0.0 ? 0.0 : locate_switch(pr, a, b, h, i, g0, gB[i]);
            if (theta < first) {
                first = theta;
                *line = i;
            }
        }
    }
    return first;
}

/* Signs of the stretches at a point, keeping the stored sign where a stretch is exactly 0. */
static void update_signs(const SolverProblem *pr, const Point *p, int signs[N_LINES]) {
    double g[N_LINES];
    pr->events(pr->context, p->s, g);
    for (int i = 0; i < N_LINES; i++)
        if (sign_of(g[i]) != 0) signs[i] = sign_of(g[i]);
}

static double initial_step(const SolverProblem *pr, const Point *a, double span) {
    /* step whose first-order change is about the tolerance-scaled size of each state */
    double rate = 0.0;
    for (int i = 0; i < N_STATES; i++) {
        const double scale = pr->absTol[i] + pr->relTol * fabs(a->s[i]);
        const double r = fabs(a->ds[i]) / scale;
        if (r > rate) rate = r;
    }
    {
        const double h = rate > 0.0 ? 0.01 * pow(pr->relTol, 0.2) / (rate * pr->relTol) : span;
        return h > 0.0 ? fmin(h, span) : span; /* an infinite rate: let the error test decide */
    }
}

SolverStatus solver_advance(const SolverProblem *pr, SolverMemory *m, double *t,
                            double s[N_STATES], double tEnd) {
    Point a, b;
    int signs[N_LINES] = {0, 0, 0};
    const double minStep = 1e-14 * fmax(1.0, fabs(tEnd));
    memcpy(a.s, s, sizeof a.s);
    eval(pr, m, a.s, a.ds);
    if (!all_finite(a.ds, N_STATES)) return SOLVER_NOT_FINITE;
    update_signs(pr, &a, signs);
    if (!(m->hNext > 0.0)) m->hNext = initial_step(pr, &a, tEnd - *t);
    for (long taken = 0; *t < tEnd; taken++) {
        const double remaining = tEnd - *t;
        const bool last = m->hNext >= remaining;
        const double h = last ? remaining : m->hNext;
        double err;
        if (taken >= MAX_STEPS_PER_CALL) return SOLVER_TOO_MANY_STEPS;
        if (!(h > 0.0)) return SOLVER_STEP_TOO_SMALL;
        err = dp_step(pr, m, &a, h, &b);
        if (!(err <= 1.0)) {
            m->rejectedSteps++;
            m->hNext = h * (isfinite(err) ? fmax(0.2, 0.9 * pow(err, -0.2)) : 0.2);
            if (m->hNext < minStep) return isfinite(err) ? SOLVER_STEP_TOO_SMALL : SOLVER_NOT_FINITE;
            continue;
        }
        {
            int line = -1;
            const double theta = first_switch(pr, &a, &b, h, signs, &line);
            const double grow = err > 0.0 ? fmin(5.0, 0.9 * pow(err, -0.2)) : 5.0;
            const bool cut = theta < 1.0 && theta * h > minStep;
            const double hTaken = cut ? theta * h : h;
            if (cut) {
                /* redo the step to end on the switch: no step integrates across a kink */
                const int crossed = -signs[line];
                dp_step(pr, m, &a, hTaken, &b);
                if (!all_finite(b.s, N_STATES)) return SOLVER_NOT_FINITE;
                update_signs(pr, &b, signs);
                signs[line] = crossed;
                m->switches++;
            } else {
                update_signs(pr, &b, signs);
            }
            m->steps++;
            *t = (last && !cut) ? tEnd : *t + hTaken;
            a = b;
            /* a step clipped to the communication point keeps the size proposed before it */
            if (cut)
                m->hNext = h;
            else if (!(last && h < m->hNext))
                m->hNext = h * grow;
        }
    }
    memcpy(s, a.s, sizeof a.s);
    return SOLVER_OK;
}
