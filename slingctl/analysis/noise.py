"""Measurement noise of a recorded coordinate: the residual of a local-polynomial smoothing fit.

A Savitzky-Golay filter (a polynomial of degree `ORDER` fitted by least squares to each window
of `WINDOW` frames) follows the smooth motion and leaves the frame-to-frame scatter of the
tracking.  The filter is linear, ``s = H v``, so its residual ``r = (I - H) v`` has
``dof = trace((I - H)ᵀ(I - H))`` degrees of freedom for white noise, and the noise estimate is
``sigma = sqrt(|r|² / dof)`` (the residual variance corrected for what the smoother absorbs).
Nine frames at 1057 frames per second are 7.6 ms, short against the launch's 20 ms rise to the
first peak, so a quartic follows the motion and the residual is the tracking's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import savgol_filter

from ..errors import SlingctlError

#: Frames per smoothing window and the degree of the local polynomial.
WINDOW, ORDER = 9, 4
#: Largest relative spread of the frame intervals the smoother accepts (it assumes even frames).
SPACING_TOLERANCE = 1e-3


@dataclass(frozen=True)
class NoiseEstimate:
    """The noise of one recorded coordinate.

    Attributes
    ----------
    sigma : float
        Standard deviation of the measurement noise, in the coordinate's unit.
    dof : float
        Degrees of freedom of the smoothing residual.
    window, order : int
        The smoother: frames per window and polynomial degree.
    """

    sigma: float
    dof: float
    window: int
    order: int

    def to_dict(self) -> dict:
        """The estimate as JSON-able data, with the method in words."""
        return {"sigma": self.sigma, "unit": "m", "dof": self.dof, "window": self.window,
                "order": self.order,
                "method": f"residual of a degree-{self.order} Savitzky-Golay smoothing over "
                          f"{self.window} frames, divided by its degrees of freedom"}


def smoothing_noise(t, values, window: int = WINDOW, order: int = ORDER) -> NoiseEstimate:
    """The noise of evenly spaced samples `values` at times `t` (see the module docstring).

    Raises
    ------
    SlingctlError
        If the frames are not evenly spaced or fewer than the window.
    """
    t, values = np.asarray(t, dtype=float), np.asarray(values, dtype=float)
    steps = np.diff(t)
    if values.size < window or np.ptp(steps) > SPACING_TOLERANCE * np.mean(steps):
        raise SlingctlError(f"the noise estimate needs at least {window} evenly spaced frames; "
                            f"this recording has {values.size} with intervals from "
                            f"{steps.min():.4g} to {steps.max():.4g} s")
    hat = savgol_filter(np.eye(values.size), window, order, axis=0)
    leftover = np.eye(values.size) - hat
    residual = leftover @ values
    dof = float(np.trace(leftover.T @ leftover))
    return NoiseEstimate(math.sqrt(float(residual @ residual) / dof), dof, window, order)
