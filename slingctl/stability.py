"""Stability verdicts of linear models, with one stated tolerance for "on the imaginary axis".

Computed poles are never exactly on the imaginary axis or at the origin, and some that are
nearly there come from where a model is taken rather than from the web: just below the rest
point the radial lines' y-stiffness is cubic in y, so the linearisation 12 um below it has a
pole at -0.009 s^-1 beside the drag's -76 s^-1 (and the x-mode 0.013 +- 204j s^-1). So a pole
counts as **on the imaginary axis** when ``|Re p| <= AXIS_TOLERANCE * rho`` and **at the
origin** when ``|p| <= AXIS_TOLERANCE * rho``, with ``rho`` the largest pole magnitude of the
same model (its fastest dynamics). The verdicts:

- ``"stable"``: every pole left of the axis (asymptotically stable);
- ``"marginally stable"``: no pole right of the axis, some on it (within the tolerance), none of
  those repeated: the response neither decays nor grows on the model's time scale;
- ``"unstable"``: a pole right of the axis, or a repeated pole on it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Poles within this fraction of the model's largest pole magnitude of the imaginary axis (or
#: of the origin) count as on it (at it): a time constant over 10^4 times the fastest one's.
AXIS_TOLERANCE = 1e-4

STABLE, MARGINAL, UNSTABLE = "stable", "marginally stable", "unstable"


def axis_tolerance(poles) -> float:
    """``AXIS_TOLERANCE`` times the largest pole magnitude, s^-1 (0 for no poles or all at 0).

    Parameters
    ----------
    poles : array_like
        Every pole of one model, s^-1.

    Returns
    -------
    float
        The distance from the imaginary axis within which a pole counts as on it.
    """
    p = np.asarray(poles, dtype=complex).reshape(-1)
    return AXIS_TOLERANCE * float(np.abs(p).max()) if p.size else 0.0


@dataclass(frozen=True)
class Stability:
    """A model's stability verdict.

    Attributes
    ----------
    verdict : str
        ``"stable"``, ``"marginally stable"`` or ``"unstable"`` (module docstring).
    tolerance : float
        The tolerance used, s^-1: poles with ``|Re p|`` up to it count as on the axis.
    on_axis : numpy.ndarray
        The poles counted as on the imaginary axis.
    unstable : numpy.ndarray
        The poles right of the axis (beyond the tolerance).
    """

    verdict: str
    tolerance: float
    on_axis: np.ndarray
    unstable: np.ndarray

    @property
    def stable(self) -> bool:
        """Asymptotically stable: every pole left of the axis."""
        return self.verdict == STABLE

    def describe(self) -> str:
        """The verdict with its reason, e.g. ``"marginally stable (0 +- 144.3j s^-1 within
        0.0204 s^-1 of the imaginary axis)"``."""
        if self.verdict == STABLE:
            return f"stable (every pole left of Re s = -{self.tolerance:.3g} s^-1)"
        if self.unstable.size:
            return (f"unstable (poles {_poles_text(self.unstable)} s^-1 right of the "
                    f"imaginary axis)")
        axis = (f"{_poles_text(self.on_axis)} s^-1 within {self.tolerance:.3g} s^-1 of the "
                "imaginary axis")
        if self.verdict == UNSTABLE:
            return f"unstable (repeated poles {axis})"
        return f"marginally stable ({axis})"


def _poles_text(poles: np.ndarray) -> str:
    shown = [p for p in poles if p.imag >= 0.0]
    return ", ".join(f"{p.real:.3g} +- {p.imag:.4g}j" if p.imag else f"{p.real:.3g}"
                     for p in shown)


def _repeated(poles: np.ndarray, tolerance: float) -> bool:
    return any(np.sum(np.abs(poles - p) <= tolerance) > 1 for p in poles)


def stability(poles) -> Stability:
    """The verdict on a model from all its poles.

    Parameters
    ----------
    poles : array_like
        Every pole of the model (state matrix eigenvalues), s^-1.

    Returns
    -------
    Stability

    Examples
    --------
    >>> stability([-1.0, -2.0 + 3.0j, -2.0 - 3.0j]).verdict
    'stable'
    >>> stability([144.3j, -144.3j, -37.6 + 113.6j, -37.6 - 113.6j]).verdict
    'marginally stable'
    >>> stability([0.0, 0.0, -5.0]).verdict
    'unstable'
    """
    p = np.asarray(poles, dtype=complex).reshape(-1)
    tolerance = axis_tolerance(p)
    on_axis = p[np.abs(p.real) <= tolerance]
    unstable = p[p.real > tolerance]
    if unstable.size or _repeated(on_axis, tolerance):
        verdict = UNSTABLE
    elif on_axis.size:
        verdict = MARGINAL
    else:
        verdict = STABLE
    return Stability(verdict, tolerance, on_axis, unstable)


def at_origin(poles, tolerance: float) -> np.ndarray:
    """Which of `poles` count as at the origin: ``|p| <= tolerance``.

    Parameters
    ----------
    poles : array_like
        Poles, s^-1.
    tolerance : float
        From :func:`axis_tolerance` of the whole model.

    Returns
    -------
    numpy.ndarray of bool
    """
    return np.abs(np.asarray(poles, dtype=complex)) <= tolerance
