"""Least-squares fit of launch parameters to a measured trajectory, with Jacobian uncertainties.

The model of the data is the FMU's displacement from the release point, y(t) - y0 (and
optionally x(t) - x0), at the measured frame times.  Positive scale factors (Kr, Kt, Cw) are
fitted in natural log, so the search cannot leave their domain; offsets (x0, y0) as they are.
The release time t0 (when the spider lets go, from the first frame; negative if before it) is
a shift of the model's time axis: the data at frame time t are compared with the model's
y(t - t0) - y(-t0), the spider holding still at the release point before t0.

Uncertainty: with residual vector r (n values) and the Jacobian J of r with respect to the fitted
coordinates θ at the optimum (p of them), s² = |r|² / (n - p) and cov(θ) = s² (JᵀJ)⁻¹.  A
log-fitted value v = exp(θ) has σ_v = v σ_θ (first order).  These are the usual local,
independent-Gaussian-error estimates: the field residuals are correlated in time (model error,
not noise), so on the field data they understate the true uncertainty.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.optimize import least_squares

from ..errors import SlingctlError
from .runs import Launcher

#: Relative finite-difference step of the Jacobian: large against the FMU solver's 1e-8
#: tolerance, small against the parameters' scale.
DIFF_STEP = 1e-4


@dataclass(frozen=True)
class FitParameter:
    """A parameter that can be fitted.

    Attributes
    ----------
    name : str
        Short name (``Kr``).
    parameter : str
        The FMU parameter it sets (`TIME_SHIFT` for the release time, which shifts the model's
        time axis instead).
    log : bool
        Fit its natural log (a positive scale factor).
    unit : str
        Unit of the value, for reports.
    """

    name: str
    parameter: str
    log: bool
    unit: str

    def coordinate(self, value: float) -> float:
        """The fitted coordinate of a value."""
        return math.log(value) if self.log else value

    def value(self, coordinate: float) -> float:
        """The value of a fitted coordinate."""
        return math.exp(coordinate) if self.log else coordinate


#: The `FitParameter.parameter` of the release time.
TIME_SHIFT = "time shift"
#: Extra horizon of a launch beyond the last frame, s: room for a release before the first frame.
SHIFT_ROOM = 5e-3

FIT_PARAMETERS = {
    "Kr": FitParameter("Kr", "radial.stiffnessScale", True, "x Kr,ref"),
    "Kt": FitParameter("Kt", "tension.stiffnessScale", True, "x Kt,ref"),
    "Cw": FitParameter("Cw", "web.dragScale", True, "x Cw,ref"),
    "x0": FitParameter("x0", "release.x0", False, "m"),
    "y0": FitParameter("y0", "release.y0", False, "m"),
    "t0": FitParameter("t0", TIME_SHIFT, False, "s"),
}


def fit_parameters(names: Sequence[str]) -> list[FitParameter]:
    """The `FitParameter` of each name, in order; SlingctlError for an unknown or repeated one."""
    unknown = [n for n in names if n not in FIT_PARAMETERS]
    if unknown or not names or len(set(names)) != len(names):
        raise SlingctlError(f"parameters to fit must be distinct names from "
                            f"{', '.join(FIT_PARAMETERS)}, not {', '.join(names) or 'none'}")
    return [FIT_PARAMETERS[n] for n in names]


class DisplacementModel:
    """Simulated displacement from release at given times, as a function of the fitted values.

    Parameters
    ----------
    launcher : Launcher
        The base parameter set and the FMU.
    fitted : sequence of FitParameter
    times : array
        Times from the release at which to compare, s.
    axes : sequence of {"y", "x"}
        Which displacements form the model output (concatenated in this order).
    """

    def __init__(self, launcher: Launcher, fitted: Sequence[FitParameter], times,
                 axes: Sequence[str] = ("y",)) -> None:
        self.launcher, self.fitted, self.axes = launcher, list(fitted), tuple(axes)
        self.times = np.asarray(times, dtype=float)
        interval = launcher.output_interval
        self.stop_time = interval * math.ceil((self.times[-1] + SHIFT_ROOM) / interval)

    def overrides(self, values: Sequence[float]) -> dict:
        """The FMU parameter values of fitted values (the time shift is none)."""
        return {p.parameter: float(v) for p, v in zip(self.fitted, values)
                if p.parameter != TIME_SHIFT}

    def shift(self, values: Sequence[float]) -> float:
        """The release time t0 among fitted values (0 if it is not fitted)."""
        return next((float(v) for p, v in zip(self.fitted, values)
                     if p.parameter == TIME_SHIFT), 0.0)

    def displacements(self, values: Sequence[float]) -> dict:
        """``{axis: displacement at self.times}`` for fitted values (physical, not coordinates)."""
        launcher = self.launcher
        trajectory = launcher.simulator.launch(
            launcher.values(self.overrides(values)), stop_time=self.stop_time,
            output_interval=launcher.output_interval, outputs=["position.x", "position.y"])
        shift, result = self.shift(values), {}
        for axis in self.axes:
            track = getattr(trajectory, axis)  # np.interp holds the release value before 0
            start = np.interp(-shift, trajectory.time, track)
            result[axis] = np.interp(self.times - shift, trajectory.time, track) - start
        return result

    def __call__(self, values: Sequence[float]) -> np.ndarray:
        """The model output vector for fitted values."""
        d = self.displacements(values)
        return np.concatenate([d[axis] for axis in self.axes])


@dataclass(frozen=True)
class FitResult:
    """A least-squares fit and its local uncertainty.

    Attributes
    ----------
    names : list of str
    values, sigma : ndarray
        Fitted values and their standard errors (same units).
    covariance : ndarray
        Covariance of the fitted *coordinates* (log for scale factors).
    correlation : ndarray
        Correlation matrix of the coordinates.
    residuals : ndarray
        Data minus model at the optimum.
    rms : float
        Root mean square residual, s = sqrt(|r|² / (n - p)) (the noise estimate).
    condition : float
        Condition number of JᵀJ.
    success : bool
    message : str
    evaluations : int
        Model runs used (the Jacobian's included).
    """

    names: list
    values: np.ndarray
    sigma: np.ndarray
    covariance: np.ndarray
    correlation: np.ndarray
    residuals: np.ndarray
    rms: float
    condition: float
    success: bool
    message: str
    evaluations: int

    def table(self) -> list[dict]:
        """One dict per fitted parameter: name, value, sigma."""
        return [{"name": n, "value": float(v), "sigma": float(s)}
                for n, v, s in zip(self.names, self.values, self.sigma)]


def coordinate_bounds(fitted: Sequence[FitParameter], variables) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of the fitted coordinates: each FMU parameter's declared range (in log for a
    scale factor), so that the search only tries values the FMU accepts; none for the time
    shift."""
    low, high = [], []
    for p in fitted:
        info = variables.get(p.parameter)
        lo = -math.inf if info is None or info.min is None else float(info.min)
        hi = math.inf if info is None or info.max is None else float(info.max)
        if p.log:
            lo, hi = (math.log(lo) if lo > 0 else -math.inf), math.log(hi)
        low.append(lo)
        high.append(hi)
    return np.array(low), np.array(high)


def fit(model: DisplacementModel, data: np.ndarray, start: Sequence[float]) -> FitResult:
    """Fit the model to data by least squares (trust-region reflective).

    Parameters
    ----------
    model : DisplacementModel
    data : array
        Measured values in the order of the model output.
    start : sequence of float
        Starting values (physical).

    Returns
    -------
    FitResult

    Raises
    ------
    SlingctlError
        If the model cannot be launched at a point of the search (the message gives the
        point as the search's, not the user's), or the data cannot determine the parameters.
    """
    fitted = model.fitted
    data = np.asarray(data, dtype=float)
    evaluations = 0

    def residuals(theta):
        nonlocal evaluations
        evaluations += 1
        values = [p.value(c) for p, c in zip(fitted, theta)]
        try:
            return data - model(values)
        except SlingctlError as exc:  # the optimiser's trial, not a value the user gave
            trial = ", ".join(f"{p.name} = {v:.4g}" for p, v in zip(fitted, values))
            raise SlingctlError(f"the fit failed: the model could not be launched at a trial "
                                f"point of the search ({trial}): {exc}. The data may be no "
                                "launch the model can follow; fit fewer parameters "
                                "(--parameters)") from None

    theta0 = np.array([p.coordinate(v) for p, v in zip(fitted, start)])
    low, high = coordinate_bounds(fitted, model.launcher.simulator.variables)
    theta0 = np.clip(theta0, np.nextafter(low, np.inf), np.nextafter(high, -np.inf))
    result = least_squares(residuals, theta0, method="trf", diff_step=DIFF_STEP, x_scale="jac",
                           bounds=(low, high))
    n, p = data.size, theta0.size
    if n <= p:
        raise SlingctlError(f"{n} data values cannot determine {p} parameters")
    s2 = float(result.fun @ result.fun) / (n - p)
    normal = result.jac.T @ result.jac
    try:
        covariance = s2 * np.linalg.inv(normal)
    except np.linalg.LinAlgError:
        raise SlingctlError("the fitted parameters are not identifiable from these data "
                            "(singular Jacobian): fit fewer of them") from None
    sigma_theta = np.sqrt(np.diag(covariance))
    values = np.array([q.value(c) for q, c in zip(fitted, result.x)])
    sigma = np.where([q.log for q in fitted], values * sigma_theta, sigma_theta)
    return FitResult(names=[q.name for q in fitted], values=values, sigma=sigma,
                     covariance=covariance,
                     correlation=covariance / np.outer(sigma_theta, sigma_theta),
                     residuals=result.fun, rms=math.sqrt(s2),
                     condition=float(np.linalg.cond(normal)), success=bool(result.success),
                     message=str(result.message), evaluations=evaluations)
