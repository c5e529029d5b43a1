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

/* The seven stage derivatives of a step (the first at its start, the last at its end). */
typedef double Stages[7][N_STATES];

/* First step when neither the derivatives nor the span bound it (pastEnd, a state at rest or an
 * infinite rate): the error test and the step-size control take it from there. */
static const double FIRST_STEP_UNBOUNDED = 1e-6;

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
                      Point *b, Stages k) {
    double *k2 = k[1], *k3 = k[2], *k4 = k[3], *k5 = k[4], *k6 = k[5];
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
    memcpy(k[0], a->ds, sizeof k[0]);
    memcpy(k[6], b->ds, sizeof k[6]);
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

/* Fraction of the step in (lo, hi] at which line `line` changes sign (Illinois regula falsi on
 * the interpolant), taken on the far side of the switch so its sign has already changed there.
 * glo and ghi are the line's stretch at lo and hi, of opposite signs (glo may be 0). */
static double locate_switch(const SolverProblem *pr, const Point *a, const Point *b, double h,
                            int line, double lo, double hi, double glo, double ghi) {
    const int startSign = sign_of(ghi) == 1 ? -1 : 1; /* the side before the switch */
    int side = 0;
    for (int it = 0; it < MAX_SWITCH_ITERATIONS && hi - lo > 1e-15; it++) {
        double theta = (lo * ghi - hi * glo) / (ghi - glo);
        double s[N_STATES], g[N_LINES];
        if (!(theta > lo && theta < hi)) theta = 0.5 * (lo + hi);
        hermite(a, b, h, theta, s);
        pr->events(pr->context, s, g);
        if (sign_of(g[line]) != -startSign) {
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

/* Where the cubic through (0, g0), (1/3, g1), (2/3, g2), (1, g3) has a stationary point inside
 * (0, 1) whose value lies on the other side of zero from `sign`; the fraction, or -1 if none. */
static double opposite_extremum(double g0, double g1, double g2, double g3, int sign) {
    /* Newton form on the nodes 0, 1/3, 2/3, 1, turned into p(x) = c0 + c1 x + c2 x^2 + c3 x^3 */
    const double d1 = 3.0 * (g1 - g0), d2 = 4.5 * (g2 - 2.0 * g1 + g0);
    const double d3 = 4.5 * (g3 - 3.0 * g2 + 3.0 * g1 - g0);
    const double c1 = d1 - d2 / 3.0 + 2.0 * d3 / 9.0, c2 = d2 - d3, c3 = d3;
    double roots[2];
    int n = 0;
    /* p'(x) = c1 + 2 c2 x + 3 c3 x^2 */
    if (fabs(c3) > 1e-12 * (fabs(c2) + fabs(c1))) {
        const double disc = c2 * c2 - 3.0 * c3 * c1;
        if (disc >= 0.0) {
            const double q = -(c2 + copysign(sqrt(disc), c2));
            roots[n++] = q / (3.0 * c3);
            if (q != 0.0) roots[n++] = c1 / q;
        }
    } else if (c2 != 0.0) {
        roots[n++] = -c1 / (2.0 * c2);
    }
    for (int i = 0; i < n; i++) {
        const double x = roots[i];
        if (x > 0.0 && x < 1.0) {
            const double value = g0 + x * (c1 + x * (c2 + x * c3));
            if (sign_of(value) == -sign) return x;
        }
    }
    return -1.0;
}

/* Earliest switch within the step a -> b as a fraction of h (2 when there is none); *line is the
 * line that switches there and *side the sign of its stretch after the switch. A line is compared
 * against its side at the start of the step: sides[i] where that is not 0 (the side a line was
 * found to cross to at the end of the previous step, even where its stretch at a is a rounding
 * error on the other side), else the sign of its stretch at a (where that is exactly 0, the side
 * it moves to). A switch no later than minFraction is the start point itself and needs no cut.
 * Besides a sign change between the nodes 0, 1/3, 2/3, 1 of the interpolant, a line that goes
 * slack and taut again inside the step is found at the extremum of its stretch along the
 * interpolant. */
static double first_switch(const SolverProblem *pr, const Point *a, const Point *b, double h,
                           double minFraction, const int sides[N_LINES], int *line, int *side) {
    static const double nodes[4] = {0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0};
    double g[4][N_LINES], first = 2.0;
    pr->events(pr->context, a->s, g[0]);
    for (int k = 1; k < 3; k++) {
        double s[N_STATES];
        hermite(a, b, h, nodes[k], s);
        pr->events(pr->context, s, g[k]);
    }
    pr->events(pr->context, b->s, g[3]);
    for (int i = 0; i < N_LINES; i++) {
        int start = sides[i];
        double lo = 0.0, hi = -1.0, glo, ghi = 0.0;
        for (int k = 0; k < 4 && start == 0; k++) start = sign_of(g[k][i]);
        if (start == 0) continue;
        glo = sign_of(g[0][i]) == start ? g[0][i] : 0.0;
        for (int k = 1; k < 4 && hi < 0.0; k++) {
            if (sign_of(g[k][i]) == -start) {
                hi = nodes[k];
                ghi = g[k][i];
            } else {
                lo = nodes[k];
                glo = g[k][i];
            }
        }
        if (hi < 0.0) { /* no sign change at the nodes: look between them */
            const double x = opposite_extremum(g[0][i], g[1][i], g[2][i], g[3][i], start);
            double s[N_STATES], gx[N_LINES];
            if (x < 0.0) continue;
            hermite(a, b, h, x, s);
            pr->events(pr->context, s, gx);
            if (sign_of(gx[i]) != -start) continue;
            hi = x;
            ghi = gx[i];
            lo = x < nodes[1] ? 0.0 : (x < nodes[2] ? nodes[1] : nodes[2]);
            glo = g[lo == 0.0 ? 0 : (lo == nodes[1] ? 1 : 2)][i];
        }
        {
            const double theta = locate_switch(pr, a, b, h, i, lo, hi, glo, ghi);
            if (theta > minFraction && theta < first) {
                first = theta;
                *line = i;
                *side = -start;
            }
        }
    }
    return first;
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
        const double capped = h > 0.0 ? fmin(h, span) : span; /* an infinite rate: let the */
        return isfinite(capped) ? capped : FIRST_STEP_UNBOUNDED; /* error test decide */
    }
}

SolverStatus solver_advance(const SolverProblem *pr, SolverMemory *m, double *t,
                            double s[N_STATES], double tEnd) {
    Point a, b;
    Stages k;
    const double minStep = 1e-14 * fmax(1.0, fabs(tEnd));
    int sides[N_LINES] = {0, 0, 0};
    const bool atLastEnd = m->steps > 0 && memcmp(s, m->last.s1, sizeof a.s) == 0;
    memcpy(a.s, s, sizeof a.s);
    if (atLastEnd && pr->continues && m->haveEndDerivative)
        memcpy(a.ds, m->endDerivative, sizeof a.ds); /* first same as last, across calls too */
    else
        eval(pr, m, a.s, a.ds);
    m->haveEndDerivative = false; /* until this call ends */
    if (!all_finite(a.ds, N_STATES)) return SOLVER_NOT_FINITE;
    if (atLastEnd) memcpy(sides, m->sides, sizeof sides); /* where the last call ended */
    /* with pastEnd the first step does not depend on where this call ends either */
    if (!(m->hNext > 0.0)) m->hNext = initial_step(pr, &a, pr->pastEnd ? INFINITY : tEnd - *t);
    for (long taken = 0; *t < tEnd; taken++) {
        const double remaining = tEnd - *t;
        const bool last = !pr->pastEnd && m->hNext >= remaining;
        const double h = last ? remaining : m->hNext;
        double err;
        /* give up only on evidence: the budget is spent, or (below) the step underflows */
        if (taken >= MAX_STEPS_PER_CALL) return SOLVER_TOO_MANY_STEPS;
        if (!(h > 0.0)) return SOLVER_STEP_TOO_SMALL;
        err = dp_step(pr, m, &a, h, &b, k);
        if (!(err <= 1.0)) {
            m->rejectedSteps++;
            m->hNext = h * (isfinite(err) ? fmax(0.2, 0.9 * pow(err, -0.2)) : 0.2);
            if (m->hNext < minStep) return isfinite(err) ? SOLVER_STEP_TOO_SMALL : SOLVER_NOT_FINITE;
            continue;
        }
        {
            int line = -1, side = 0;
            const double theta = first_switch(pr, &a, &b, h, minStep / h, sides, &line, &side);
            const double grow = err > 0.0 ? fmin(5.0, 0.9 * pow(err, -0.2)) : 5.0;
            const bool cut = theta < 1.0;
            const double hTaken = cut ? theta * h : h;
            const double tStart = *t;
            if (cut) {
                /* redo the step to end on the switch: no step integrates across a kink */
                dp_step(pr, m, &a, hTaken, &b, k);
                if (!all_finite(b.s, N_STATES)) return SOLVER_NOT_FINITE;
                m->switches++;
            }
            for (int i = 0; i < N_LINES; i++) sides[i] = cut && i == line ? side : 0;
            m->steps++;
            *t = (last && !cut) ? tEnd : *t + hTaken;
            dense_build(&m->last, tStart, *t - tStart, a.s, b.s, (const double(*)[N_STATES])k);
            if (pr->observe) pr->observe(pr->observerContext, &m->last);
            a = b;
            /* a step clipped to the communication point keeps the size proposed before it */
            if (cut)
                m->hNext = h;
            else if (!(last && h < m->hNext))
                m->hNext = h * grow;
        }
    }
    memcpy(m->sides, sides, sizeof sides);
    memcpy(m->endDerivative, a.ds, sizeof a.ds);
    m->haveEndDerivative = m->steps > 0;
    memcpy(s, a.s, sizeof a.s);
    return SOLVER_OK;
}
