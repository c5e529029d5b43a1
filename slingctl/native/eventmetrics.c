/* Step-response metrics located as events on the solver's continuous output. */
#include "eventmetrics.h"

#include <math.h>

/* Each step is searched for zeros of vy on this many sub-intervals (a step spans a small part
 * of an oscillation, so two zeros of vy in one sub-interval do not occur). */
enum { VY_PIECES = 4 };

void eventmetrics_start(EventMetrics *m, double y0, double yEq, double tStart, double tStop,
                        double low, double high, const double band[N_BANDS]) {
    m->y0 = y0;
    m->step = yEq - y0;
    m->tStart = tStart;
    m->tStop = tStop;
    m->low = low;
    m->high = high;
    m->riseStart = m->riseEnd = m->paperTime = NAN;
    m->peak = m->minimum = m->end = 0.0;
    m->peakTime = tStart;
    for (int b = 0; b < N_BANDS; b++) {
        m->band[b] = band[b];
        m->lastCrossing[b] = NAN;
    }
    m->extremaAfterPeak = 0;
}

static double response(const EventMetrics *m, const DenseStep *s, double theta) {
    return (dense_component(s, IY, theta) - m->y0) / m->step;
}

/* theta in (lo, hi] where r crosses `level`, or -1 if r - level keeps its sign. */
static double crossing(const EventMetrics *m, const DenseStep *s, double level, double lo,
                       double hi, double rLo, double rHi) {
    if ((rLo < level) == (rHi < level)) return -1.0;
    return dense_root(s, IY, m->y0 + level * m->step, lo, hi);
}

static void extremum(EventMetrics *m, double time, double r) {
    if (r > m->peak) { /* a new main peak: the extrema after the old one do not count */
        m->peak = r;
        m->peakTime = time;
        m->extremaAfterPeak = 0;
        m->paperTime = NAN;
        return;
    }
    if (r < m->minimum) m->minimum = r;
    m->extremaAfterPeak++;
    if (isnan(m->paperTime) && fabs(r - 1.0) < m->band[1]) m->paperTime = time;
}

/* Level crossings on a piece [lo, hi] of the step on which r is monotone. */
static void monotone_piece(EventMetrics *m, const DenseStep *s, double lo, double hi) {
    const double rLo = response(m, s, lo), rHi = response(m, s, hi);
    double theta;
    if (isnan(m->riseStart) && (theta = crossing(m, s, m->low, lo, hi, rLo, rHi)) >= 0.0)
        m->riseStart = s->t + theta * s->h;
    if (isnan(m->riseEnd) && (theta = crossing(m, s, m->high, lo, hi, rLo, rHi)) >= 0.0)
        m->riseEnd = s->t + theta * s->h;
    for (int b = 0; b < N_BANDS; b++)
        for (int side = -1; side <= 1; side += 2)
            if ((theta = crossing(m, s, 1.0 + side * m->band[b], lo, hi, rLo, rHi)) >= 0.0 &&
                !(s->t + theta * s->h <= m->lastCrossing[b]))
                m->lastCrossing[b] = s->t + theta * s->h;
}

void eventmetrics_observe(void *context, const DenseStep *s) {
    EventMetrics *m = context;
    double end = 1.0, lo = 0.0, vLo;
    if (!(s->h > 0.0) || s->t >= m->tStop || m->step == 0.0) return;
    if (s->t + s->h > m->tStop) end = (m->tStop - s->t) / s->h;
    vLo = dense_component(s, IVY, 0.0);
    for (int k = 1; k <= VY_PIECES; k++) {
        const double hi = end * k / VY_PIECES, vHi = dense_component(s, IVY, hi);
        const bool turns = (vLo > 0.0 && vHi <= 0.0) || (vLo < 0.0 && vHi >= 0.0);
        if (turns && !(k == VY_PIECES && vHi == 0.0 && end < 1.0)) {
            const double theta = dense_root(s, IVY, 0.0, lo, hi);
            monotone_piece(m, s, lo, theta);
            extremum(m, s->t + theta * s->h, response(m, s, theta));
            lo = theta;
        }
        vLo = vHi;
    }
    monotone_piece(m, s, lo, end);
    m->end = response(m, s, end);
    if (m->end > m->peak) { /* still rising at the end of the record */
        m->peak = m->end;
        m->peakTime = s->t + end * s->h;
        m->extremaAfterPeak = 0;
        m->paperTime = NAN;
    }
    if (m->end < m->minimum) m->minimum = m->end;
}

double eventmetrics_settling(const EventMetrics *m, int b) {
    if (fabs(m->end - 1.0) >= m->band[b]) return NAN;
    return isnan(m->lastCrossing[b]) ? m->tStart : m->lastCrossing[b];
}
