"""How a launch of a parameter set is read as a step response: the one rule of every path.

Every path that turns a parameter set into step metrics (``slingctl metrics`` and ``report``, a
sweep's batch and grid launches on any executor, the Sobol study, the design search, the
dashboard) asks this module, with the launch's *own* values (the set over its base, the FMU's
defaults under both), never the base's:

release time
    Times are from the release as the FMU applies it: ``release.time``, or the start of the
    launch (t = 0) for a release.time before it (the spider then lets go at t = 0).
absolute band
    The paper's and the classical ±1 BL settling rules use the set's ``spider.bodyLength``.
final value
    The rest point y = 0, the web's only equilibrium (a step of ``-y0``; MODEL.md section 5),
    unless a caller asks for another.
rise limits, relative band
    10 % to 90 % of the step, and 2 % of it (:data:`RISE_LIMITS`, :data:`SETTLING_BAND`).
grid
    A launch read on output samples is read again on a finer grid when its rise time or the
    time between two successive extrema of its response (a swing of more than :data:`SWING` of
    the step) spans fewer than :data:`RISE_SAMPLES` intervals, or its time to the lower rise
    limit fewer than half as many, or its highest or lowest sample is a turn sharper than the
    grid (:func:`sharp_turns`) (:func:`shortest_feature`, :func:`refined_interval`,
    :func:`read_trajectory`): a web stiff in its tension line oscillates in a fraction of a
    millisecond after a rise of several, and a grid that only resolves the rise reads its peak
    between two oscillations; a line that snaps taut turns the spider within a few samples. The batch library needs no grid
    (its metrics are events on the solver's continuous output).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from .metrics import (CONVENTIONS, StepMetrics, event_metrics, extremum, local_extrema,
                      step_metrics)
from .parameters import release_time

#: The final value of a model launch: the rest point y = 0 (absolute).
REST_POINT = 0.0
#: Rise-time limits, fractions of the step.
RISE_LIMITS = (0.1, 0.9)
#: Half-width of the relative settling band, a fraction of the step.
SETTLING_BAND = 0.02
#: The parameter whose value is the half-width of the absolute settling band (m).
BODY_LENGTH = "spider.bodyLength"
#: A launch is read again on a finer grid when its rise time or its shortest swing spans fewer
#: output intervals than this.
RISE_SAMPLES = 16
#: The smallest swing between successive extrema the grid must resolve, a fraction of the step.
SWING = 1e-3
#: The time from the release to the lower rise limit needs this fraction of RISE_SAMPLES: a
#: line between samples reads the crossing of the t² start in 8 samples to 4e-4 of the step.
START_FRACTION = 0.5
#: A peak (or the lowest point) is resolved when the parabolas through its sample and the
#: neighbours one and two intervals away put its vertex within this fraction of the step.
TURN_AGREEMENT = 2e-4
#: A turn sharper than the grid is read again on a grid this many times finer.
TURN_REFINEMENT = 4
#: The finest grid a rerun uses, in samples per launch.
MAX_SAMPLES = 50_000
#: Most reruns of one launch on ever finer grids (a grid that aliases an oscillation shows it
#: slower than it is).
REFINEMENTS = 3


@dataclass(frozen=True)
class Readout:
    """How one launch is read.

    Attributes
    ----------
    release_time : float
        Time origin of the metrics, s (absolute, in the launch's time).
    absolute_band : float
        Half-width of the ±1 BL band, m.
    final_value : float or None
        ``y_eq`` (absolute, m); None reads the last sample (not for events).
    """

    release_time: float
    absolute_band: float
    final_value: float | None = REST_POINT

    def samples(self, t, y, convention: str = "interpolated") -> StepMetrics:
        """The metrics of a response sampled at `t` (launch time, s)."""
        return step_metrics(t, y, final_value=self.final_value, rise_limits=RISE_LIMITS,
                            settling_band=SETTLING_BAND, absolute_band=self.absolute_band,
                            convention=convention, t0=self.release_time)

    def conventions(self, t, y) -> dict[str, StepMetrics]:
        """:meth:`samples` in each convention, keyed by convention."""
        return {c: self.samples(t, y, c) for c in CONVENTIONS}

    def events(self, events: Mapping) -> StepMetrics:
        """The metrics of one batch launch's events (:meth:`slingctl.batch.BatchLauncher.events`,
        located with this readout's final value and bands)."""
        if self.final_value is None:
            raise ValueError("events are located for a given final value, not the last sample")
        return event_metrics(events, initial_value=events["initial"],
                             final_value=self.final_value, t0=self.release_time,
                             rise_limits=RISE_LIMITS, settling_band=SETTLING_BAND,
                             absolute_band=self.absolute_band)


def readout(values: Mapping, variables: Mapping, final_value: float | None = REST_POINT
            ) -> Readout:
    """How a launch of `values` is read.

    Parameters
    ----------
    values : mapping
        The launch's parameter values (the set over its base; those it does not hold are the
        FMU's defaults).
    variables : mapping of str to VariableInfo
        The FMU's variables (``Simulator.variables``), for those defaults.
    final_value : float or None
        ``y_eq``, absolute (default the rest point); None for the last sample.

    Returns
    -------
    Readout
    """
    band = values[BODY_LENGTH] if BODY_LENGTH in values else variables[BODY_LENGTH].start
    return Readout(release_time(values, variables), float(band), final_value)


def shortest_feature(t, y, how: Readout) -> float:
    """The shortest time a grid must resolve to read a sampled response: its rise time, the
    time from the release to the lower rise limit over :data:`START_FRACTION` (the response
    starts as t², whose crossings a line between samples reads badly), and the times between
    successive extrema (the release the first) that swing by more than :data:`SWING` of the
    step, and :data:`TURN_REFINEMENT` times less than the grid resolves where the highest or
    lowest sample is a sharp turn (:func:`sharp_turns`) (NaN if there is none).

    Parameters
    ----------
    t, y : array_like
        The samples (launch time, s; m).
    how : Readout
        How the launch is read.
    """
    metrics = how.samples(t, y)
    if metrics.step == 0.0:
        return math.nan
    t = np.asarray(t, dtype=float)
    r = (np.asarray(y, dtype=float) - metrics.initial_value) / metrics.step
    times, last = [], (how.release_time, 0.0)  # the release starts the first swing, at rest
    for k in local_extrema(r):
        if t[k] > how.release_time and abs(r[k] - last[1]) > SWING:
            times.append(t[k] - last[0])
            last = (t[k], r[k])
    # a time read as zero or less (a crossing put before the release, between the samples the
    # release falls between) is shorter than the grid can place: one interval
    spacing = float(t[1] - t[0])
    if sharp_turns(t, r):  # a turn sharper than the grid: a grid TURN_REFINEMENT times finer
        times.append(spacing * RISE_SAMPLES / TURN_REFINEMENT)
    features = (metrics.rise_time, metrics.rise_start_time / START_FRACTION, *times)
    finite = [v if v > 0.0 else spacing for v in features if math.isfinite(v)]
    return min(finite) if finite else math.nan


def sharp_turns(t, r) -> int:
    """How many of the response's highest and lowest samples (inside the record, two samples
    from either end) the grid does not resolve: where the parabolas through the sample and its
    neighbours one and two intervals away disagree on the vertex by more than
    :data:`TURN_AGREEMENT` (a line that snaps taut or goes slack at the turn).

    Parameters
    ----------
    t, r : array_like
        The sample times and the normalised response ``(y - y(0)) / step``.
    """
    t, r = np.asarray(t, dtype=float), np.asarray(r, dtype=float)
    sharp = 0
    for k in {int(np.argmax(r)), int(np.argmin(r))}:
        if 2 <= k < len(r) - 2:
            near = extremum(t, r, k)[1]
            wide = extremum(t[k - 2:k + 3:2], r[k - 2:k + 3:2], 1)[1]
            sharp += abs(near - wide) > TURN_AGREEMENT
    return sharp


def refined_interval(shortest: float, stop_time: float, output_interval: float,
                     rise_samples: int = RISE_SAMPLES) -> float | None:
    """A finer output interval if `shortest` (:func:`shortest_feature`) spans fewer than
    `rise_samples` of `output_interval`, else None.

    The finer grid gives it `rise_samples` intervals, with at most :data:`MAX_SAMPLES`
    samples per launch; ``rise_samples=0`` never refines.
    """
    if not (rise_samples and math.isfinite(shortest)):
        return None
    if shortest >= rise_samples * output_interval:
        return None
    steps = min(math.ceil(stop_time * rise_samples / shortest), MAX_SAMPLES)
    finer = stop_time / steps
    return finer if finer < output_interval else None


@dataclass(frozen=True, eq=False)
class Reading:
    """A launch read on output samples.

    Attributes
    ----------
    trajectory : Trajectory
        The launch on the grid it was read on.
    readout : Readout
        How it is read.
    output_interval : float
        That grid's spacing, s (finer than asked where the rise needed it).
    """

    trajectory: object
    readout: Readout
    output_interval: float

    def metrics(self, convention: str = "interpolated") -> StepMetrics:
        """The launch's step metrics in `convention`."""
        return self.readout.samples(self.trajectory.time, self.trajectory.y, convention)

    def conventions(self) -> dict[str, StepMetrics]:
        """The launch's step metrics in each convention."""
        return self.readout.conventions(self.trajectory.time, self.trajectory.y)


def launch_and_read(simulator, values: Mapping, *, stop_time: float, output_interval: float,
                    outputs: Sequence[str] | None = None, final_value: float | None = REST_POINT,
                    rise_samples: int = RISE_SAMPLES) -> Reading:
    """Launch `values` through the FMU and read it (:func:`read_trajectory`).

    Parameters
    ----------
    simulator : Simulator
        The FMU's runner.
    values : mapping
        The launch's parameter values (checked by the launch).
    stop_time, output_interval : float
        Horizon and the grid asked for, s.
    outputs : sequence of str, optional
        What to record (default every output); must include ``position.y``.
    final_value, rise_samples
        As for :func:`read_trajectory`.

    Returns
    -------
    Reading
    """
    trajectory = simulator.launch(values, stop_time=stop_time, output_interval=output_interval,
                                  outputs=outputs)
    return read_trajectory(simulator, trajectory, stop_time=stop_time,
                           output_interval=output_interval, outputs=outputs,
                           final_value=final_value, rise_samples=rise_samples)


def read_trajectory(simulator, trajectory, *, stop_time: float, output_interval: float,
                    outputs: Sequence[str] | None = None, final_value: float | None = REST_POINT,
                    rise_samples: int = RISE_SAMPLES) -> Reading:
    """Read a launch of `simulator` made on the grid `output_interval`, launching it again on a
    finer grid (up to :data:`REFINEMENTS` times) where :func:`refined_interval` asks for one.

    Parameters
    ----------
    simulator : Simulator
        The FMU's runner that made `trajectory`.
    trajectory : Trajectory
        The launch (to `stop_time`, on the grid `output_interval`, recording `outputs`).
    stop_time, output_interval : float
        Its horizon and grid, s.
    outputs : sequence of str, optional
        What the reruns record (default every output).
    final_value : float or None
        As for :func:`readout`.
    rise_samples : int
        As for :func:`refined_interval`; 0 never reruns.

    Returns
    -------
    Reading
    """
    how = readout(trajectory.parameters, simulator.variables, final_value)
    interval = output_interval
    for _ in range(REFINEMENTS):
        finer = refined_interval(shortest_feature(trajectory.time, trajectory.y, how),
                                 stop_time, interval, rise_samples)
        if finer is None:
            break
        interval = finer
        trajectory = simulator.launch(trajectory.parameters, stop_time=stop_time,
                                      output_interval=interval, outputs=outputs)
    return Reading(trajectory, how, interval)
