"""Step-response metrics of a sampled response.

The launch is read as a step response of ``y(t) - y(0)`` that settles at a
final value ``y_eq`` (MODEL.md section 5).  :func:`step_metrics` computes the
classical metrics (rise time, peak, overshoot, settling time as MATLAB
``stepinfo`` and python-control ``step_info`` define them) and the paper's
settling rule (the first local extremum after the main peak that lies within
a band about ``y_eq``), in one of two conventions:

``"on-sample"``
    Every time and value is that of a recorded sample, as ``stepinfo`` and
    ``control.step_info`` read them.  The paper's Table 2 field column uses
    this convention.
``"interpolated"``
    Level crossings are interpolated linearly between the two samples that
    bracket them, and extrema are refined by the vertex of the parabola
    through the extremal sample and its two neighbours.

Metrics that do not exist for a response (it never reaches 90 %, never
settles, has no extremum after its peak) are NaN, and
:attr:`StepMetrics.reasons` says why.  The module also holds the analytic
second-order relations used to read the metrics as an equivalent damping
ratio.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from types import MappingProxyType
from typing import Mapping

import numpy as np

from .argcheck import flag, real, real_array

CONVENTIONS = ("on-sample", "interpolated")

# Metrics that are undefined when the response has no step (y_eq == y(0)).
_STEP_DEPENDENT = (
    "rise_time",
    "rise_start_time",
    "rise_end_time",
    "peak",
    "peak_time",
    "overshoot",
    "undershoot",
    "settling_time_relative",
    "settling_time_absolute",
    "settling_time_paper",
)


@dataclass(frozen=True)
class StepMetrics:
    """Step-response metrics of one response.

    Times are in the unit of ``t`` measured from ``t0`` (the release);
    ``peak``, ``final_value``, ``initial_value`` and ``step`` in the unit of
    ``y``.

    Attributes
    ----------
    rise_time : float
        ``rise_end_time - rise_start_time``.
    rise_start_time, rise_end_time : float
        Times of the first crossing of the lower and upper rise limits
        (10 % and 90 % of the step by default).
    peak : float
        Peak displacement from the initial value, ``y_peak - y(0)``, where
        ``y_peak`` is the extreme of the response in the direction of the
        step (the maximum for a positive step).  Signed like ``step``.
    peak_time : float
        Time of the peak (the first one if the maximum repeats).
    overshoot : float
        ``(y_peak - y_eq) / step`` as a fraction, 0 if the response never
        passes ``y_eq``.
    undershoot : float
        How far the response goes the wrong way, as a fraction of ``step``
        (0 if it never does).
    settling_time_relative : float
        Classical settling time for a band of ``settling_band * |step|``.
    settling_time_absolute : float
        Classical settling time for the absolute band ``absolute_band``.
    settling_time_paper : float
        Time of the first local extremum after the main peak that lies
        within ``absolute_band`` of ``y_eq`` (the paper's rule).
    final_value : float
        ``y_eq``, the value the response settles at (absolute).
    initial_value : float
        ``y(0)``, the first sample (absolute).
    step : float
        ``final_value - initial_value``.
    convention : str
        ``"on-sample"`` or ``"interpolated"``.
    reasons : Mapping[str, str]
        For every field that is NaN, a human-readable reason.
    """

    rise_time: float
    rise_start_time: float
    rise_end_time: float
    peak: float
    peak_time: float
    overshoot: float
    undershoot: float
    settling_time_relative: float
    settling_time_absolute: float
    settling_time_paper: float
    final_value: float
    initial_value: float
    step: float
    convention: str
    reasons: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "reasons", MappingProxyType(dict(self.reasons)))

    @property
    def overshoot_percent(self) -> float:
        """Overshoot in percent."""
        return 100.0 * self.overshoot

    @property
    def undershoot_percent(self) -> float:
        """Undershoot in percent."""
        return 100.0 * self.undershoot

    def to_dict(self) -> dict:
        """Return the metrics as a plain dict.

        Returns
        -------
        dict
            Every field (``reasons`` as a plain dict) plus
            ``overshoot_percent`` and ``undershoot_percent``.
        """
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["reasons"] = dict(self.reasons)
        out["overshoot_percent"] = self.overshoot_percent
        out["undershoot_percent"] = self.undershoot_percent
        return out


def step_metrics(
    t,
    y,
    *,
    final_value=None,
    rise_limits=(0.1, 0.9),
    settling_band=0.02,
    absolute_band=1.75e-3,
    convention="interpolated",
    t0=None,
) -> StepMetrics:
    """Step-response metrics of a sampled response.

    The response is normalised as ``r = (y - y(0)) / step`` with
    ``step = y_eq - y(0)``, so it starts at 0 and settles at 1 whatever the
    sign of the step.

    Parameters
    ----------
    t : array_like
        Sample times, 1-D, strictly increasing, at least 3 samples.
    y : array_like
        Response samples, 1-D, same length as ``t``; ``y[0]`` is the value
        at release.
    final_value : float, optional
        ``y_eq`` as an absolute value of ``y`` (e.g. 0, the rest point, for
        a model run released at ``y0 = -0.012``).  Default: the last sample.
    rise_limits : tuple of float, optional
        Lower and upper rise limits as fractions of the step,
        ``0 <= low < high <= 1``.
    settling_band : float, optional
        Half-width of the band for ``settling_time_relative``, as a fraction
        of ``|step|``, ``0 < settling_band < 1`` (default 2 %).
    absolute_band : float, optional
        Half-width, in the unit of ``y``, of the band for
        ``settling_time_absolute`` and ``settling_time_paper`` (default one
        body length, 1.75e-3 m).
    convention : {"interpolated", "on-sample"}, optional
        How times and values are read from the samples; see Notes.
    t0 : float, optional
        Time origin of the reported times (the release).  Default ``t[0]``.
        It only shifts the times; the initial value is always ``y[0]``.

    Returns
    -------
    StepMetrics
        The metrics; metrics that do not exist are NaN with a reason.

    Raises
    ------
    ValueError
        Naming the argument, if one is malformed: not a real number (a
        string or a bool is none), not finite, out of its range, arrays of
        the wrong shape, non-increasing time, an unknown convention; or if
        the values overflow the float range (``y`` spanning more than the
        largest float, times less ``t0`` beyond it): give them in a larger
        unit.  The metrics are computed in units of a power of two near
        ``max |y|`` (exact), so any representable response is measured.

    Notes
    -----
    A sample is *outside* a band of half-width ``b`` when
    ``|y - y_eq| >= b`` (as in ``control.step_info``), and inside otherwise.

    On-sample convention (reproduces ``control.step_info`` and MATLAB
    ``stepinfo`` on the same samples, and the paper's field column):

    * rise limit crossing: time of the first sample at or above the limit;
    * peak: the extremal sample (the first if it repeats);
    * settling time: time of the first sample after the last sample outside
      the band, i.e. the sample from which the response stays inside
      (``step_info``'s rule); ``t0`` (the release; ``t[0]`` by default) if no
      sample is outside, NaN if the last sample is outside;
    * paper's settling time: time of the first local-extremum sample after
      the main peak whose value lies inside the band.

    Interpolated convention:

    * rise limit crossing: linear interpolation between the last sample
      below the limit and the first at or above it;
    * peak, undershoot and each candidate extremum of the paper's rule:
      vertex of the parabola through the extremal sample and its two
      neighbours (the sample itself at either end of the record); the
      paper's band test uses the refined value;
    * settling time: linear interpolation of the crossing of the band edge
      between the last sample outside and the next one.

    Local extrema are the samples where the sign of the slope changes
    (first sample of a plateau), so measurement jitter counts as extrema;
    this is the paper's rule taken literally.

    For the field launch (final value = last sample, band 1 BL) the
    on-sample convention gives the paper's rise 9.46 ms, peak 14.58 mm at
    20.81 ms, overshoot 17.93 %, settling 37.84 ms (paper's rule) and
    23.65 ms (classical, +-1 BL); the interpolated one rise 9.84 ms, peak
    14.587 mm at 20.52 ms and the settling extremum at 37.85 ms.
    """
    t, y = _validated_samples(t, y)
    convention = _convention(convention)
    low, high, settling_band, absolute_band = _limits_and_bands(rise_limits, settling_band,
                                                                absolute_band)
    t0 = float(t[0]) if t0 is None else real("t0", t0)
    _check_time_span(t, t0)
    y_eq = float(y[-1]) if final_value is None else real("final_value", final_value)
    y0 = float(y[0])
    # in units of a power of two near the largest |y| (exact), so that no difference of two
    # values overflows; the values in the unit of y are checked to exist as floats
    scale = _power_of_two(max(float(np.max(np.abs(y))), abs(y_eq)))
    y_s, y_eq_s, y0_s = y / scale, y_eq / scale, y0 / scale
    span = (max(float(np.max(y_s)), y_eq_s) - min(float(np.min(y_s)), y_eq_s)) * scale
    if not math.isfinite(span):
        raise ValueError("y and final_value span more than the largest float (their range "
                         "overflows): give y in a larger unit")
    step_s = y_eq_s - y0_s
    step = step_s * scale
    interpolate = convention == "interpolated"

    values = dict.fromkeys(_STEP_DEPENDENT, math.nan)
    reasons = {}
    if step == 0.0:
        for name in _STEP_DEPENDENT:
            reasons[name] = _ZERO_STEP
    else:
        with np.errstate(over="ignore"):  # an overflow is the error raised just below
            r = (y_s - y0_s) / step_s
        if not np.all(np.isfinite(r)):
            raise ValueError(f"the step final_value - y(0) = {step!r} is too small for these "
                             "samples: y departs from y(0) by more than the largest float "
                             "times the step")
        band_s = absolute_band / scale / abs(step_s)
        _rise(t, r, low, high, interpolate, values, reasons)
        _peak(t, r, step, interpolate, values)
        values["settling_time_relative"] = _settling(
            t, r, settling_band, interpolate, t0, "settling_time_relative",
            _relative_band_text(settling_band), reasons)
        values["settling_time_absolute"] = _settling(
            t, r, band_s, interpolate, t0, "settling_time_absolute",
            _absolute_band_text(absolute_band), reasons)
        values["settling_time_paper"] = _first_extremum_in_band(
            t, r, band_s, absolute_band, interpolate, reasons)

    for name in ("rise_start_time", "rise_end_time", "peak_time", "settling_time_relative",
                 "settling_time_absolute", "settling_time_paper"):
        values[name] -= t0
    return StepMetrics(**values, final_value=y_eq, initial_value=y0, step=step,
                       convention=convention, reasons=reasons)


def _convention(convention) -> str:
    if not isinstance(convention, str) or convention not in CONVENTIONS:
        raise ValueError(f"convention must be one of {CONVENTIONS}, got {convention!r}")
    return convention


def _limits_and_bands(rise_limits, settling_band, absolute_band):
    """The checked rise limits and bands: ``(low, high, settling_band, absolute_band)``."""
    if isinstance(rise_limits, (str, bytes)) or not hasattr(rise_limits, "__len__") or \
            len(rise_limits) != 2:
        raise ValueError(f"rise_limits must be a pair (low, high) of fractions, got "
                         f"{rise_limits!r}")
    low, high = (real(f"rise_limits[{k}]", v, low=0.0, high=1.0)
                 for k, v in enumerate(rise_limits))
    if not low < high:
        raise ValueError(f"rise_limits must satisfy 0 <= low < high <= 1, got {rise_limits!r}")
    return (low, high,
            real("settling_band", settling_band, low=0.0, high=1.0, low_open=True,
                 high_open=True),
            real("absolute_band", absolute_band, low=0.0, low_open=True))


def _check_time_span(t, t0: float) -> None:
    """Refuse times whose differences (between samples, or from `t0`) overflow."""
    if not (math.isfinite(float(t[-1]) - float(t[0])) and math.isfinite(float(t[0]) - t0)
            and math.isfinite(float(t[-1]) - t0)):
        raise ValueError(f"t (from {t[0]!r} to {t[-1]!r}) and t0 = {t0!r} span more than the "
                         "largest float: give the times in a larger unit")


def _power_of_two(magnitude: float) -> float:
    """The largest power of two not above `magnitude` (1 for 0); dividing by it is exact."""
    return math.ldexp(1.0, math.frexp(magnitude)[1] - 1) if magnitude > 0.0 else 1.0


def _validated_samples(t, y):
    t = real_array("t", t)
    y = real_array("y", y)
    if t.ndim != 1 or y.ndim != 1 or t.shape != y.shape:
        raise ValueError(f"t and y must be 1-D arrays of the same length, got shapes "
                         f"{t.shape} and {y.shape}")
    if t.size < 3:
        raise ValueError(f"need at least 3 samples, got {t.size}")
    if np.any(np.diff(t) <= 0):
        k = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
        raise ValueError(f"t must be strictly increasing; t[{k}] = {t[k]!r} follows "
                         f"t[{k - 1}] = {t[k - 1]!r}")
    return t, y


def _crossing(t, r, level, interpolate):
    """Time of the first upward crossing of ``level``, or None if never."""
    above = np.flatnonzero(r >= level)
    if above.size == 0:
        return None
    k = int(above[0])
    if not interpolate or k == 0:
        return float(t[k])
    frac = (level - r[k - 1]) / (r[k] - r[k - 1])
    return float(t[k - 1] + frac * (t[k] - t[k - 1]))


def _rise(t, r, low, high, interpolate, values, reasons):
    start = _crossing(t, r, low, interpolate)
    end = _crossing(t, r, high, interpolate)
    if end is not None:  # reaching the upper limit implies reaching the lower one
        values.update(rise_start_time=start, rise_end_time=end, rise_time=end - start)
        return

    def never(level):
        return _never_reaches(level, r.max())

    if start is None:
        reasons["rise_start_time"] = never(low)
    else:
        values["rise_start_time"] = start
    reasons["rise_end_time"] = never(high)
    reasons["rise_time"] = never(low if start is None else high)


def extremum(t, r, i, interpolate=True):
    """Time and value of the extremum at sample ``i`` of ``r(t)``, refined to the vertex of the
    parabola through it and its two neighbours if `interpolate` (the sample itself at either end
    of the record, or where the three lie on a line)."""
    if not interpolate or i == 0 or i == len(r) - 1:
        return float(t[i]), float(r[i])
    # the parabola a u^2 + b u + c through the three samples, u = time - t[i] (closed form)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        u0, u2, c = t[i - 1] - t[i], t[i + 1] - t[i], r[i]
        slope0, slope2 = (r[i - 1] - c) / u0, (r[i + 1] - c) / u2
        a = (slope2 - slope0) / (u2 - u0)
        b = slope0 - a * u0
        if a == 0.0:
            return float(t[i]), float(r[i])
        time, value = float(t[i] - b / (2.0 * a)), float(c - b * b / (4.0 * a))
    if not (math.isfinite(time) and math.isfinite(value)):  # beyond the float range
        return float(t[i]), float(r[i])
    return time, value


def _peak(t, r, step, interpolate, values):
    peak_time, r_peak = extremum(t, r, int(np.argmax(r)), interpolate)
    _, r_min = extremum(t, r, int(np.argmin(r)), interpolate)
    values["peak"] = r_peak * step
    values["peak_time"] = peak_time
    values["overshoot"] = max(0.0, r_peak - 1.0)
    values["undershoot"] = max(0.0, -r_min)


def _settling(t, r, band, interpolate, t0, name, band_text, reasons):
    """Time from which ``|r - 1| < band`` holds to the end (`t0`, the release, if it always
    does), or NaN."""
    error = r - 1.0
    outside = np.flatnonzero(np.abs(error) >= band)
    if outside.size == 0:
        return t0
    k = int(outside[-1])
    if k == len(r) - 1:
        reasons[name] = _never_settles(band_text)
        return math.nan
    if not interpolate:
        return float(t[k + 1])
    edge = math.copysign(band, error[k])
    frac = (edge - error[k]) / (error[k + 1] - error[k])
    return float(t[k] + frac * (t[k + 1] - t[k]))


def local_extrema(r):
    """Indices of interior local extrema (first sample of a plateau).

    Parameters
    ----------
    r : array_like
        A sampled response, 1-D (any unit).

    Returns
    -------
    numpy.ndarray
        Indices of the samples where the sign of the slope changes, increasing.

    Raises
    ------
    ValueError
        If `r` is not a 1-D array of finite real numbers.

    Examples
    --------
    >>> local_extrema([0.0, 1.0, 2.0, 1.5, 1.5, 1.8, 1.0])
    array([2, 3, 5])
    """
    r = real_array("r", r)
    if r.ndim != 1:
        raise ValueError(f"r must be 1-D, got shape {r.shape}")
    slope = np.sign(np.diff(r))
    moving = np.flatnonzero(slope)
    turns = slope[moving[1:]] != slope[moving[:-1]]
    return moving[:-1][turns] + 1


def _first_extremum_in_band(t, r, band, absolute_band, interpolate, reasons):
    name = "settling_time_paper"
    i_peak = int(np.argmax(r))
    after = [int(i) for i in local_extrema(r) if i > i_peak]
    if not after:
        reasons[name] = _no_extremum_after_peak(t[i_peak])
        return math.nan
    for i in after:
        time, value = extremum(t, r, i, interpolate)
        if abs(value - 1.0) < band:
            return time
    reasons[name] = _no_extremum_in_band(len(after), absolute_band)
    return math.nan


_ZERO_STEP = "zero step: the final value equals the initial value y(0)"


def _relative_band_text(settling_band):
    return f"{settling_band:.1%} of the step"


def _absolute_band_text(absolute_band):
    return f"+-{absolute_band:g} about the final value"


def _never_reaches(level, r_max):
    return f"the response never reaches {level:.0%} of the step (it reaches {r_max:.1%} at most)"


def _never_settles(band_text):
    return (f"never settles: the response is still outside the band ({band_text}) at the end "
            "of the record")


def _no_extremum_after_peak(peak_time):
    return (f"no local extremum after the main peak at t = {peak_time:g}: "
            "the response does not turn back within the record")


def _no_extremum_in_band(count, absolute_band):
    return (f"none of the {count} local extrema after the main peak lies "
            f"within +-{absolute_band:g} of the final value")


def both_conventions(t, y, **options) -> dict[str, StepMetrics]:
    """:func:`step_metrics` in each convention, keyed by convention.

    Parameters
    ----------
    t, y : array_like
        Sample times (s) and the response (m).
    **options
        Further keywords of :func:`step_metrics`.

    Returns
    -------
    dict of str to StepMetrics
        ``"interpolated"`` and ``"on-sample"``.
    """
    if "convention" in options:
        raise ValueError("both_conventions computes every convention: give no convention "
                         "(step_metrics takes one)")
    return {c: step_metrics(t, y, convention=c, **options) for c in CONVENTIONS}


#: The events :func:`event_metrics` reads, and whether each may be NaN (an event that never
#: happened).
_EVENTS = {"rise_start": True, "rise_end": True, "peak_time": False, "settling_relative": True,
           "settling_absolute": True, "settling_paper": True, "peak": False, "minimum": False,
           "extrema_after_peak": False}


def _checked_events(events) -> dict:
    """`events` with every entry a float, checked (see :func:`event_metrics`)."""
    if not isinstance(events, Mapping):
        raise ValueError(f"events must be a mapping of event names to numbers, got "
                         f"{type(events).__name__}")
    missing = [name for name in _EVENTS if name not in events]
    if missing:
        raise ValueError(f"events lacks {', '.join(missing)}")
    checked = {}
    for name, may_be_nan in _EVENTS.items():
        value = real(f"events[{name!r}]", events[name], finite=False)
        if math.isinf(value) or (math.isnan(value) and not may_be_nan):
            raise ValueError(f"events[{name!r}] must be finite{' or NaN' if may_be_nan else ''}"
                             f", got {value!r}")
        checked[name] = value
    count = checked["extrema_after_peak"]
    if count < 0 or count != int(count):
        raise ValueError(f"events['extrema_after_peak'] must be a whole number >= 0, got "
                         f"{count!r}")
    return checked


def event_metrics(events, *, initial_value, final_value, t0=0.0, rise_limits=(0.1, 0.9),
                  settling_band=0.02, absolute_band=1.75e-3) -> StepMetrics:
    """Step metrics from events located on a continuous response (convention ``"events"``).

    slingctl's batch launches find these on the solver's continuous output: each is the exact
    time of its event (crossing, zero of the velocity), not read from samples, with the same
    definitions as :func:`step_metrics` (the interpolated convention converges to them).

    Parameters
    ----------
    events : mapping
        Absolute times ``rise_start``, ``rise_end`` (the first upward crossings of the rise
        limits; NaN if never), ``peak_time``, ``settling_relative``, ``settling_absolute``
        (the last crossing of the band edge, or the start if never outside; NaN if the response
        ends outside), ``settling_paper`` (the paper's first in-band extremum after the main
        peak; NaN if none), the normalised response ``r = (y - y(0)) / step`` at its maximum
        ``peak`` and minimum ``minimum``, and ``extrema_after_peak``, how many extrema follow
        the main peak.
    initial_value, final_value : float
        ``y(0)`` and ``y_eq`` (absolute).
    t0 : float
        Time origin of the reported times (the release).
    rise_limits, settling_band, absolute_band
        As for :func:`step_metrics` (the events were located with them).

    Returns
    -------
    StepMetrics
        With ``convention == "events"``; metrics that do not exist are NaN with a reason.

    Raises
    ------
    ValueError
        Naming the argument (or the event) that is missing, not a real number, not finite
        (an event that may not have happened may be NaN) or out of range, as for
        :func:`step_metrics`.
    """
    initial_value = real("initial_value", initial_value)
    final_value = real("final_value", final_value)
    t0 = real("t0", t0)
    low, high, settling_band, absolute_band = _limits_and_bands(rise_limits, settling_band,
                                                                absolute_band)
    step = final_value - initial_value
    if not math.isfinite(step):
        raise ValueError("final_value - initial_value overflows the largest float: give the "
                         "values in a larger unit")
    values = dict.fromkeys(_STEP_DEPENDENT, math.nan)
    reasons = {}
    if step == 0.0:
        reasons.update(dict.fromkeys(_STEP_DEPENDENT, _ZERO_STEP))
    else:
        events = _checked_events(events)
        times = [events[k] - t0 for k in ("rise_start", "rise_end", "peak_time",
                                            "settling_relative", "settling_absolute",
                                            "settling_paper")]
        if any(math.isinf(v) for v in times) or math.isinf(events["peak"] * step):
            raise ValueError("the events, less t0, or the peak overflow the largest float: "
                             "give the times and values in larger units")
        start, end = events["rise_start"] - t0, events["rise_end"] - t0
        r_peak, r_min = float(events["peak"]), float(events["minimum"])
        if math.isnan(start):
            reasons["rise_start_time"] = _never_reaches(low, r_peak)
        if math.isnan(end):
            reasons["rise_end_time"] = _never_reaches(high, r_peak)
            reasons["rise_time"] = _never_reaches(low if math.isnan(start) else high, r_peak)
        values.update(rise_start_time=start, rise_end_time=end, rise_time=end - start,
                      peak=r_peak * step, peak_time=events["peak_time"] - t0,
                      overshoot=max(0.0, r_peak - 1.0), undershoot=max(0.0, -r_min))
        for name, key, text in (
                ("settling_time_relative", "settling_relative", _relative_band_text(settling_band)),
                ("settling_time_absolute", "settling_absolute", _absolute_band_text(absolute_band))):
            values[name] = events[key] - t0
            if math.isnan(values[name]):
                reasons[name] = _never_settles(text)
        values["settling_time_paper"] = events["settling_paper"] - t0
        if math.isnan(values["settling_time_paper"]):
            count = int(events["extrema_after_peak"])
            reasons["settling_time_paper"] = (
                _no_extremum_in_band(count, absolute_band) if count
                else _no_extremum_after_peak(events["peak_time"]))
    return StepMetrics(**{k: float(v) for k, v in values.items()}, final_value=float(final_value),
                       initial_value=float(initial_value), step=step, convention="events",
                       reasons=reasons)


def second_order_overshoot(zeta):
    """Fractional overshoot of a standard second-order step response.

    ``OS = exp(-pi zeta / sqrt(1 - zeta**2))`` for ``0 <= zeta < 1`` and 0
    for ``zeta >= 1``, for ``wn**2 / (s**2 + 2 zeta wn s + wn**2)``.

    Parameters
    ----------
    zeta : float or array_like
        Damping ratio, ``>= 0``.

    Returns
    -------
    float or numpy.ndarray
        Overshoot as a fraction (0.163 for ``zeta = 0.5``).

    Raises
    ------
    ValueError
        If `zeta` is not a finite real number (or array of them) ``>= 0``.

    Examples
    --------
    >>> round(float(second_order_overshoot(0.5)), 4)
    0.163
    """
    z = _damping_ratio(zeta)
    under = z < 1.0
    zu = np.where(under, z, 0.0)
    result = np.where(under, np.exp(-np.pi * zu / np.sqrt(1.0 - zu**2)), 0.0)
    return _scalar_or_array(result)


def second_order_peak_time(zeta, wn):
    """Peak time of a standard second-order step response.

    ``tp = pi / (wn sqrt(1 - zeta**2))`` for ``0 <= zeta < 1``; ``inf`` for
    ``zeta >= 1`` (the response approaches its final value monotonically).

    Parameters
    ----------
    zeta : float or array_like
        Damping ratio, ``>= 0``.
    wn : float or array_like
        Natural frequency in rad per unit time, ``> 0``.

    Returns
    -------
    float or numpy.ndarray
        Time of the first peak.

    Raises
    ------
    ValueError
        If `zeta` is not finite and ``>= 0``, `wn` not finite and ``> 0`` (real numbers or
        arrays of them), or the peak time overflows the float range.
    """
    z = _damping_ratio(zeta)
    wn = real_array("wn", wn)
    if np.any(~(wn > 0)):
        raise ValueError(f"wn must be positive, got {wn!r}")
    under = z < 1.0
    zu = np.where(under, z, 0.0)
    with np.errstate(over="ignore", divide="ignore"):
        result = np.where(under, np.pi / (wn * np.sqrt(1.0 - zu**2)), np.inf)
    if np.any(under & ~np.isfinite(result)):
        raise ValueError(f"the peak time pi / (wn sqrt(1 - zeta**2)) overflows the largest "
                         f"float for wn = {wn!r}, zeta = {zeta!r}: give wn in a smaller time "
                         "unit")
    return _scalar_or_array(result)


def zeta_from_overshoot(overshoot):
    """Damping ratio of the second-order system with a given overshoot.

    ``zeta = -ln(OS) / sqrt(pi**2 + ln(OS)**2)``, the inverse of
    :func:`second_order_overshoot`; ``OS = 0`` gives 1 (the least damping
    without overshoot).

    Parameters
    ----------
    overshoot : float or array_like
        Overshoot as a fraction, ``0 <= OS < 1``.

    Returns
    -------
    float or numpy.ndarray
        Damping ratio (about 0.48 for the field launch's 0.1793).

    Raises
    ------
    ValueError
        If `overshoot` is not a real number (or array of them) in ``[0, 1)``.

    Examples
    --------
    >>> round(float(zeta_from_overshoot(0.1793)), 3)
    0.48
    >>> round(float(zeta_from_overshoot(second_order_overshoot(0.3))), 12)
    0.3
    """
    os_ = real_array("overshoot", overshoot)
    if np.any(~((os_ >= 0) & (os_ < 1))):
        raise ValueError(f"overshoot must be a fraction in [0, 1), got {overshoot!r}")
    positive = os_ > 0
    log_os = np.log(np.where(positive, os_, 1.0))
    result = np.where(positive, -log_os / np.sqrt(np.pi**2 + log_os**2), 1.0)
    return _scalar_or_array(result)


def log_decrement_zeta(peaks, *, half_period=False):
    """Damping ratio from the logarithmic decrement of successive peaks.

    With amplitudes ``a_0 .. a_n`` of successive peaks about the final value,
    ``delta = ln(a_0 / a_n) / n`` and ``zeta = delta / sqrt(4 pi**2 + delta**2)``
    (peaks one period apart, i.e. successive maxima).  With
    ``half_period=True`` the amplitudes are of successive extrema (maxima and
    minima alternately, half a period apart) and
    ``zeta = delta / sqrt(pi**2 + delta**2)``.  A growing oscillation gives a
    negative ``zeta``.

    Parameters
    ----------
    peaks : array_like
        Amplitudes ``|y_peak - y_eq|`` of at least two successive peaks, all
        positive.
    half_period : bool, optional
        Whether the peaks are half a period apart (default: a full period).

    Returns
    -------
    float
        Damping ratio.

    Raises
    ------
    ValueError
        If `peaks` is not a 1-D sequence of at least two positive finite real numbers, or
        `half_period` not a bool.
    """
    a = real_array("peaks", peaks)
    if a.ndim != 1 or a.size < 2:
        raise ValueError(f"peaks must be a 1-D sequence of at least 2 amplitudes, got {peaks!r}")
    if np.any(~(a > 0)):
        raise ValueError(f"peaks must be positive amplitudes, got {peaks!r}")
    # the ratio in logarithms: a[0] / a[-1] overflows for amplitudes far apart
    delta = (math.log(a[0]) - math.log(a[-1])) / (a.size - 1)
    cycle = math.pi if flag("half_period", half_period) else 2.0 * math.pi
    return delta / math.sqrt(cycle**2 + delta**2)


def _damping_ratio(zeta):
    z = real_array("zeta", zeta)
    if np.any(~(z >= 0)):
        raise ValueError(f"zeta must be >= 0 (a stable second-order system), got {zeta!r}")
    return z


def _scalar_or_array(result):
    return float(result) if result.ndim == 0 else result
