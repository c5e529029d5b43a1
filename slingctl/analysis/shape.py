"""Shape features of a launch about its rest point, for the paper's qualitative Fig. 6 claims.

The paper describes its curves in words: "overshoots to almost two body lengths above the
equilibrium", "bouncing into almost two body lengths below", "sharper peaks", "without any
oscillations".  These functions turn a sampled y(t) with a known final value into the numbers
behind those words.  Lengths are in body lengths (BL), times in s from the first sample.
"""

from __future__ import annotations

import math

import numpy as np

from ..metrics import local_extrema

#: Post-peak extrema closer than this to the final value (in BL) are not counted as oscillations.
OSCILLATION_FLOOR_BL = 0.1


def _crossings(t: np.ndarray, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Interpolated times of the sign changes of ``e`` and their direction (+1 upward)."""
    sign = np.sign(e)
    k = np.flatnonzero((sign[:-1] != 0) & (sign[1:] != sign[:-1]) & (sign[1:] != 0))
    frac = e[k] / (e[k] - e[k + 1])
    return t[k] + frac * (t[k + 1] - t[k]), np.sign(e[k + 1])


def shape_features(t, y, final_value: float, body_length: float) -> dict:
    """Numbers that describe a launch's approach to its final value.

    Parameters
    ----------
    t, y : array_like
        Sample times (s) and positions (m) of a launch along +y.
    final_value : float
        The rest point, in the unit of ``y``.
    body_length : float
        BL in m.

    Returns
    -------
    dict
        ``peak_above_bl``: how far the maximum lies above the final value (0 if it never gets
        there); ``trough_below_bl``: how far the lowest point after the maximum lies below the
        final value (0 if the response never reaches the final value or does not go back below
        it); ``first_crossing_time``: first time the response
        reaches the final value (the paper's Fig. 3 "rise time", NaN if never);
        ``time_above``: duration of that first excursion above the final value (NaN if it does
        not come back down within the record); ``time_below``: duration of the following
        excursion below (NaN if none completes); ``crossings_after_peak``: how many times the
        response crosses the final value after its maximum; ``oscillations``: local extrema
        after the maximum farther than `OSCILLATION_FLOOR_BL` from the final value;
        ``max_deviation_after_crossing_bl``: the largest |y - final| after the first crossing.
    """
    t = np.asarray(t, dtype=float)
    e = (np.asarray(y, dtype=float) - final_value) / body_length
    i_peak = int(np.argmax(e))
    times, directions = _crossings(t, e)
    ups = times[directions > 0]
    first_up = float(ups[0]) if ups.size else math.nan
    after_up = times[times > first_up] if ups.size else times[:0]
    time_above = float(after_up[0] - first_up) if after_up.size else math.nan
    time_below = float(after_up[1] - after_up[0]) if after_up.size > 1 else math.nan
    after_peak = e[i_peak:]
    extrema = [i for i in local_extrema(e) if i > i_peak]
    crossed = np.flatnonzero(t >= first_up) if ups.size else np.array([], dtype=int)
    return {
        "peak_above_bl": max(0.0, float(e[i_peak])),
        "trough_below_bl": max(0.0, -float(after_peak.min())) if ups.size else 0.0,
        "first_crossing_time": first_up,
        "time_above": time_above,
        "time_below": time_below,
        "crossings_after_peak": int(np.count_nonzero(times > t[i_peak])),
        "oscillations": int(sum(abs(e[i]) > OSCILLATION_FLOOR_BL for i in extrema)),
        "max_deviation_after_crossing_bl": float(np.abs(e[crossed]).max()) if crossed.size
        else 0.0,
    }
