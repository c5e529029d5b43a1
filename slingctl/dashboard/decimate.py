"""Traces at screen resolution: keep the first, the last and the extrema of each pixel column.

A line trace of n samples drawn in a plot w pixels wide needs at most two points per pixel
column, its lowest and its highest, in their order of time: the drawn line then touches every
extremum the full trace touches (peaks, overshoot, the settling band's exits) and looks the
same, whatever n is.
"""

from __future__ import annotations

import numpy as np

#: Pixel columns of the widest plot area of the page (a figure alone in a 1500 px window).
COLUMNS = 1000


def minmax_indices(x: np.ndarray, y: np.ndarray, columns: int = COLUMNS) -> np.ndarray:
    """Indices of the samples to draw: first, last, and min and max of y per column of x.

    Parameters
    ----------
    x : numpy.ndarray
        Sample abscissae, non-decreasing (time).
    y : numpy.ndarray
        Sample values.
    columns : int
        Number of equal columns the x-range is cut into.

    Returns
    -------
    numpy.ndarray
        Sorted, unique indices; all of them when there are no more samples than
        ``2 * columns``.
    """
    n = len(x)
    if n <= 2 * columns:
        return np.arange(n)
    span = float(x[-1] - x[0]) or 1.0
    column = np.minimum(((x - x[0]) / span * columns).astype(int), columns - 1)
    order = np.lexsort((y, column))  # by column, then by value within it
    first = np.flatnonzero(np.r_[True, column[order][1:] != column[order][:-1]])
    last = np.r_[first[1:] - 1, n - 1]
    return np.unique(np.concatenate([[0, n - 1], order[first], order[last]]))


def decimate(x, y, columns: int = COLUMNS) -> tuple[np.ndarray, np.ndarray]:
    """``x`` and ``y`` at the :func:`minmax_indices`."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    keep = minmax_indices(x, y, columns)
    return x[keep], y[keep]
