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
    lower, upper : float
        Range the fit keeps the value in (physical units; positive for a log-fitted one).
    also : tuple of str
        Further FMU parameters that take the same value (one value for both radials).
    """

    name: str
    parameter: str
    log: bool
    unit: str
    lower: float
    upper: float
    also: tuple = ()

    def coordinate(self, value: float) -> float:
        """The fitted coordinate of a value."""
        return math.log(value) if self.log else value

    def value(self, coordinate: float) -> float:
        """The value of a fitted coordinate."""
        return math.exp(coordinate) if self.log else coordinate

    def bounds(self) -> tuple[float, float]:
        """The range of the fitted coordinate."""
        return self.coordinate(self.lower), self.coordinate(self.upper)


#: The `FitParameter.parameter` of the release time.
TIME_SHIFT = "time shift"
#: Extra horizon of a launch beyond the last frame, s: room for a release before the first frame.
SHIFT_ROOM = 5e-3

#: Range of the stiffness and drag scales in a fit: the paper's sweeps, 0.01x to 100x.
SCALE_RANGE = (1e-2, 1e2)
#: Most pre-strain a radial line may have at the rest point in a fit: of the order of the
#: breaking strain of dragline silk (20-30 %), so its rest length is at least Lre / 1.3.
MAX_PRESTRAIN = 0.3
#: Most a radial's rest length may shrink or grow in a fit, m (from the reference Lre, 33.95 mm).
RADIAL_SHORTENING = 0.03395 * MAX_PRESTRAIN / (1.0 + MAX_PRESTRAIN)
RADIAL_LENGTHENING = 0.1 * 0.03395

FIT_PARAMETERS = {
    "Kr": FitParameter("Kr", "radial.stiffnessScale", True, "x Kr,ref", *SCALE_RANGE),
    "Kt": FitParameter("Kt", "tension.stiffnessScale", True, "x Kt,ref", *SCALE_RANGE),
    "Cw": FitParameter("Cw", "web.dragScale", True, "x Cw,ref", *SCALE_RANGE),
    "x0": FitParameter("x0", "release.x0", False, "m", -5e-3, 5e-3),
    "y0": FitParameter("y0", "release.y0", False, "m", -30e-3, -5e-3),
    "t0": FitParameter("t0", TIME_SHIFT, False, "s", -0.6 * SHIFT_ROOM, 0.6 * SHIFT_ROOM),
    "kx": FitParameter("kx", "radial.xFactor", True, "1", 1e-3, 10.0),
    "a": FitParameter("a", "radial.stiffnessAsymmetry", False, "1", -0.95, 0.95),
    "dL": FitParameter("dL", "radial1.restLengthChange", False, "m", -RADIAL_SHORTENING,
                       RADIAL_LENGTHENING, also=("radial2.restLengthChange",)),
    "dL1": FitParameter("dL1", "radial1.restLengthChange", False, "m", -RADIAL_SHORTENING,
                        RADIAL_LENGTHENING),
    "dL2": FitParameter("dL2", "radial2.restLengthChange", False, "m", -RADIAL_SHORTENING,
                        RADIAL_LENGTHENING),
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
    batch : slingctl.batch.BatchLauncher, optional
        Launch through the batch library, sampled at the times themselves from the solver's
        continuous output; without it, through the launcher's FMU on its output grid,
        interpolated linearly.
    release_time : float
        The release time t0 when it is not among the fitted parameters, s.
    fixed : mapping, optional
        FMU parameter values held on top of the launcher's (e.g. a profiled parameter).
    """

    def __init__(self, launcher: Launcher, fitted: Sequence[FitParameter], times,
                 axes: Sequence[str] = ("y",), batch=None, release_time: float = 0.0,
                 fixed=None) -> None:
        self.launcher, self.fitted, self.axes = launcher, list(fitted), tuple(axes)
        self.times = np.asarray(times, dtype=float)
        self.batch, self.release_time = batch, float(release_time)
        self.fixed = dict(fixed or {})
        interval = launcher.output_interval
        self.stop_time = interval * math.ceil((self.times[-1] + SHIFT_ROOM) / interval)

    def overrides(self, values: Sequence[float]) -> dict:
        """The FMU parameter values of fitted values and the held ones (the time shift is
        none)."""
        return {**self.fixed, **{name: float(v) for p, v in zip(self.fitted, values)
                                 if p.parameter != TIME_SHIFT for name in (p.parameter, *p.also)}}

    def shift(self, values: Sequence[float]) -> float:
        """The release time t0 among fitted values (`release_time` if it is not fitted)."""
        return next((float(v) for p, v in zip(self.fitted, values)
                     if p.parameter == TIME_SHIFT), self.release_time)

    def positions(self, values: Sequence[float], times) -> dict:
        """``{"x": ..., "y": ...}`` positions at `times` from the release (the release point
        before it) for fitted values."""
        parameters = self.launcher.values(self.overrides(values))
        times = np.asarray(times, dtype=float)
        if self.batch is None:
            trajectory = self.launcher.simulator.launch(
                parameters, stop_time=self.stop_time,
                output_interval=self.launcher.output_interval,
                outputs=["position.x", "position.y"])  # np.interp holds the release value
            return {axis: np.interp(times, trajectory.time, getattr(trajectory, axis))
                    for axis in ("x", "y")}
        after = times > 0.0
        sampled, where = np.unique(times[after], return_inverse=True)
        states = self.batch.trajectory(parameters, sampled, stop_time=self.stop_time)
        result = {}
        for axis, column, release in (("x", 0, "release.x0"), ("y", 2, "release.y0")):
            track = np.full(times.shape, self.launcher.parameter(release, parameters))
            track[after] = states[where, column]
            result[axis] = track
        return result

    def displacements(self, values: Sequence[float]) -> dict:
        """``{axis: displacement at self.times}`` for fitted values (physical, not coordinates)."""
        shift = self.shift(values)
        track = self.positions(values, np.append(self.times - shift, -shift))
        return {axis: track[axis][:-1] - track[axis][-1] for axis in self.axes}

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
        s = sqrt(|r / noise|² / (n - p)): without a noise, the root mean square residual in the
        data's unit (the noise estimate); with one, the factor by which the residuals exceed it.
    chi2 : float
        |r / noise|², the weighted sum of squares (|r|² without a noise).
    at_bound : ndarray of bool
        Which values ended on the edge of their range (their sigma is then not a standard error).
    jacobian : ndarray
        Derivatives of the weighted residuals by the fitted coordinates at the optimum.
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
    chi2: float
    at_bound: np.ndarray
    jacobian: np.ndarray
    condition: float
    success: bool
    message: str
    evaluations: int

    def table(self) -> list[dict]:
        """One dict per fitted parameter: name, value, sigma."""
        return [{"name": n, "value": float(v), "sigma": float(s)}
                for n, v, s in zip(self.names, self.values, self.sigma)]


#: A value this close to an edge of its range (relative to the range's width in the fitted
#: coordinate) counts as on it.
BOUND_MARGIN = 1e-6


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


def fit(model: DisplacementModel, data: np.ndarray, start: Sequence[float], *, noise=None,
        bounded: bool = False, singular_ok: bool = False) -> FitResult:
    """Fit the model to data by least squares (trust-region reflective).

    Parameters
    ----------
    model : DisplacementModel
    data : array
        Measured values in the order of the model output.
    start : sequence of float
        Starting values (physical).
    noise : array, optional
        Standard deviation of each data value's measurement noise: the residuals are divided
        by it (default 1: unweighted).
    bounded : bool
        Keep each value in its parameter's fit range (`FitParameter.lower`, ``upper``) too;
        without, only in the FMU's declared range (`coordinate_bounds`). The start is
        clipped into the range.
    singular_ok : bool
        Return a fit whose parameters the data cannot tell apart (singular JᵀJ) with NaN
        uncertainties instead of refusing it.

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
    weights = 1.0 / np.broadcast_to(1.0 if noise is None else np.asarray(noise, float), data.shape)
    n, p = data.size, len(fitted)
    if n <= p:
        raise SlingctlError(f"{n} data values cannot determine {p} parameters")
    evaluations = 0

    def residuals(theta):
        nonlocal evaluations
        evaluations += 1
        values = [q.value(c) for q, c in zip(fitted, theta)]
        try:
            return (data - model(values)) * weights
        except SlingctlError as exc:  # the optimiser's trial, not a value the user gave
            trial = ", ".join(f"{q.name} = {v:.4g}" for q, v in zip(fitted, values))
            raise SlingctlError(f"the fit failed: the model could not be launched at a trial "
                                f"point of the search ({trial}): {exc}. The data may be no "
                                "launch the model can follow; fit fewer parameters "
                                "(--parameters)") from None

    low, high = coordinate_bounds(fitted, model.launcher.simulator.variables)
    if bounded:
        own = np.array([q.bounds() for q in fitted]).T
        low, high = np.maximum(low, own[0]), np.minimum(high, own[1])
    theta0 = np.clip([q.coordinate(v) for q, v in zip(fitted, start)],
                     np.nextafter(low, np.inf), np.nextafter(high, -np.inf))
    result = least_squares(residuals, theta0, method="trf", diff_step=DIFF_STEP, x_scale="jac",
                           bounds=(low, high))
    chi2 = float(result.fun @ result.fun)
    normal = result.jac.T @ result.jac
    try:
        covariance = chi2 / (n - p) * np.linalg.inv(normal)
    except np.linalg.LinAlgError:
        if not singular_ok:
            raise SlingctlError("the fitted parameters are not identifiable from these data "
                                "(singular Jacobian): fit fewer of them") from None
        covariance = np.full((p, p), np.nan)
    sigma_theta = np.sqrt(np.diag(covariance))
    values = np.array([q.value(c) for q, c in zip(fitted, result.x)])
    sigma = np.where([q.log for q in fitted], values * sigma_theta, sigma_theta)
    width = high - low
    margin = np.where(np.isfinite(width), BOUND_MARGIN * width, 0.0)
    return FitResult(names=[q.name for q in fitted], values=values, sigma=sigma,
                     covariance=covariance,
                     correlation=covariance / np.outer(sigma_theta, sigma_theta),
                     residuals=result.fun / weights, rms=math.sqrt(chi2 / (n - p)), chi2=chi2,
                     at_bound=(result.x <= low + margin) | (result.x >= high - margin),
                     jacobian=result.jac, condition=float(np.linalg.cond(normal)),
                     success=bool(result.success),
                     message=str(result.message), evaluations=evaluations)
