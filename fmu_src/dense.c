/* Continuous output of the Dormand-Prince 5(4) solver, and event location on it. */
#include "dense.h"

#include <math.h>
#include <string.h>

/* Shampine's dense-output weights for the Dormand-Prince pair (stage 2 has weight 0). */
static const double D1 = -12715105075.0 / 11282082432.0, D3 = 87487479700.0 / 32700410799.0,
                    D4 = -10690763975.0 / 1880347072.0, D5 = 701980252875.0 / 199316789632.0,
                    D6 = -1453857185.0 / 822651844.0, D7 = 69997945.0 / 29380423.0;

enum { MAX_ROOT_ITERATIONS = 100 };

void dense_set_inverse(DenseStep *step) { step->invH = step->h > 0.0 ? 1.0 / step->h : 0.0; }

void dense_build(DenseStep *step, double t, double h, const double s0[N_STATES],
                 const double s1[N_STATES], const double k[7][N_STATES]) {
    step->t = t;
    step->h = h;
    dense_set_inverse(step);
    memcpy(step->s0, s0, sizeof step->s0);
    memcpy(step->s1, s1, sizeof step->s1);
    for (int i = 0; i < N_STATES; i++) {
        const double change = s1[i] - s0[i];
        const double start = h * k[0][i] - change;
        step->c[0][i] = start;
        step->c[1][i] = change - h * k[6][i] - start;
        step->c[2][i] = h * (D1 * k[0][i] + D3 * k[2][i] + D4 * k[3][i] + D5 * k[4][i] +
                             D6 * k[5][i] + D7 * k[6][i]);
    }
}

/* Component i of the interpolant at theta strictly inside the step (u = 1 - theta). */
static double inside(const DenseStep *step, int i, double theta, double u) {
    return step->s0[i] +
           theta * (step->s1[i] - step->s0[i] +
                    u * (step->c[0][i] + theta * (step->c[1][i] + u * step->c[2][i])));
}

double dense_component(const DenseStep *step, int i, double theta) {
    if (theta <= 0.0) return step->s0[i];
    if (theta >= 1.0) return step->s1[i];
    return inside(step, i, theta, 1.0 - theta);
}

/* The ends are tested once for the whole state, not per component. */
void dense_state(const DenseStep *step, double time, double s[N_STATES]) {
    const double theta = step->h > 0.0 ? (time - step->t) * step->invH : 1.0;
    if (theta <= 0.0) {
        memcpy(s, step->s0, sizeof step->s0);
    } else if (theta >= 1.0) {
        memcpy(s, step->s1, sizeof step->s1);
    } else {
        const double u = 1.0 - theta;
        for (int i = 0; i < N_STATES; i++) s[i] = inside(step, i, theta, u);
    }
}

double dense_root(const DenseStep *step, int i, double level, double lo, double hi) {
    double glo = dense_component(step, i, lo) - level, ghi = dense_component(step, i, hi) - level;
    int side = 0;
    if (ghi == 0.0) return hi;
    for (int it = 0; it < MAX_ROOT_ITERATIONS && hi - lo > 1e-16 * fmax(1.0, hi); it++) {
        double theta = (lo * ghi - hi * glo) / (ghi - glo), g;
        if (!(theta > lo && theta < hi)) theta = 0.5 * (lo + hi);
        g = dense_component(step, i, theta) - level;
        if (g == 0.0) return theta;
        if ((g > 0.0) == (glo > 0.0)) {
            lo = theta;
            glo = g;
            if (side == -1) ghi *= 0.5; /* Illinois: the stale end's value is halved */
            side = -1;
        } else {
            hi = theta;
            ghi = g;
            if (side == 1) glo *= 0.5;
            side = 1;
        }
    }
    return fabs(glo) < fabs(ghi) ? lo : hi;
}
