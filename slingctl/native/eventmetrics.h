/* Step-response metrics of a launch located as events on the solver's continuous output.
 *
 * The response is r(t) = (y(t) - y(0)) / (y_eq - y(0)). Fed every accepted solver step, the
 * tracker finds the first upward crossings of the rise limits, the extrema (zeros of vy), the
 * last crossings of the settling-band edges and the paper's first in-band extremum after the
 * main peak, each at the root of the step's interpolant rather than on a sample. Times are
 * absolute (the caller subtracts the release time).
 */
#ifndef SLINGCTL_EVENTMETRICS_H
#define SLINGCTL_EVENTMETRICS_H

#include "dense.h"

enum { N_BANDS = 2 }; /* settling bands: relative, absolute */

typedef struct {
    /* set by eventmetrics_start */
    double y0, step, tStart, tStop, low, high, band[N_BANDS];
    /* results */
    double riseStart, riseEnd;     /* NaN until reached */
    double peak, peakTime, minimum; /* of r, first time of the maximum */
    double lastCrossing[N_BANDS];  /* last time r crossed a band edge; NaN if never */
    double end;                    /* r at tStop */
    double paperTime;              /* first extremum after the main peak inside band[1] */
    long extremaAfterPeak;
} EventMetrics;

/* Starts tracking a launch from y(tStart) = y0 to tStop with final value yEq; rise limits
 * low/high and the band half-widths as fractions of the step. */
void eventmetrics_start(EventMetrics *m, double y0, double yEq, double tStart, double tStop,
                        double low, double high, const double band[N_BANDS]);

/* A SolverObserver: feeds one accepted step (the parts after tStop are ignored). */
void eventmetrics_observe(void *context, const DenseStep *step);

/* The settling time of band b (NaN when r ends outside it). */
double eventmetrics_settling(const EventMetrics *m, int b);

#endif
