"""A candidate model fitted to both axes of a recorded launch, weighted by their noise.

The data are the recording's x and y displacements from its first frame, concatenated (x, then
y); each value is weighted by its axis's measurement noise (`noise.smoothing_noise`).  The model
is the FMU's displacement from its release point at the frame times, released at t0
(`fitting.DisplacementModel`, launched through the batch library).  The least-squares surface
has several minima (kx and the radial rest lengths trade the x- and y-frequencies against each
other), so a candidate is fitted from several starts and the best fit kept: its preset, the
optimum of every candidate it contains (`nested_in`: the same model with fewer parameters
free, so the larger model fits at least as well), and from the best of those and from the
preset with each new probed parameter set to each of its `PROBES`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..batch import BatchLauncher
from ..errors import SlingctlError
from ..fielddata import FieldTrajectory
from ..locate import fmu_path
from .candidates import Candidate
from .fitting import (FIT_PARAMETERS, TIME_SHIFT, DisplacementModel, FitResult, fit,
                      fit_parameters)
from .likelihood import Information, ar1_covariance, ar1_information, information
from .noise import smoothing_noise
from .runs import Launcher

#: The axes of the data vector, in order.
AXES = ("x", "y")
#: Output spacing of the launcher (the batch library samples the frames themselves; this only
#: sets the launch horizon's rounding).
OUTPUT_INTERVAL = 1e-4
#: Start values tried for a parameter the best contained fit does not have, by group (the
#: members of a group take the same value); the product over groups is tried.
PROBES = {("kx",): (0.03, 0.3), ("dL", "dL1", "dL2"): (-2e-3, -6e-3)}


@dataclass(frozen=True)
class FieldData:
    """A recorded launch as the fits see it.

    Attributes
    ----------
    trajectory : FieldTrajectory
    noise : dict of str to NoiseEstimate
        The measurement noise of each axis.
    """

    trajectory: FieldTrajectory
    noise: dict

    @classmethod
    def of(cls, trajectory: FieldTrajectory) -> "FieldData":
        """The recording with each axis's noise estimated from it."""
        return cls(trajectory, {axis: smoothing_noise(trajectory.t, getattr(trajectory, axis))
                                for axis in AXES})

    def values(self, mask=None) -> np.ndarray:
        """The data vector (x, then y), of the frames in `mask` (default all)."""
        keep = slice(None) if mask is None else mask
        return np.concatenate([getattr(self.trajectory, a)[keep] for a in AXES])

    def sigma(self, mask=None) -> np.ndarray:
        """Each data value's noise, in the order of `values`."""
        count = self.trajectory.t.size if mask is None else int(np.count_nonzero(mask))
        return np.concatenate([np.full(count, self.noise[a].sigma) for a in AXES])


@dataclass(frozen=True)
class CandidateFit:
    """The best fit of one candidate.

    Attributes
    ----------
    candidate : Candidate
    result : FitResult
        Values, uncertainties and correlations of the fitted parameters.
    parameters : dict
        The FMU parameter values at the optimum (the preset's, the overrides and the fitted).
    shift : float
        The fitted release time t0 (s from the first frame).
    displacements : dict
        ``{"x": ..., "y": ...}`` of the model at the fitted frames, m.
    x_rms, y_rms : float
        Root mean square residual of each axis, m.
    likelihood : Information
        Log-likelihood, AIC and BIC with autocorrelated errors (the selection's).
    independent : Information
        The same with independent errors.
    covariance : ndarray
        Covariance of the fitted coordinates (log for the scales) under the autocorrelated
        errors: the least-squares sandwich (JᵀJ)⁻¹ JᵀΣJ (JᵀJ)⁻¹ with Σ their covariance
        (`likelihood.ar1_covariance`).  It exceeds the independent-error covariance of
        ``result`` by about (1 + rho) / (1 - rho).
    starts : int
        Starts tried.
    """

    candidate: Candidate
    result: FitResult
    parameters: dict
    shift: float
    displacements: dict
    x_rms: float
    y_rms: float
    likelihood: Information
    independent: Information
    covariance: np.ndarray
    starts: int

    @property
    def values(self) -> dict:
        """Fitted value of each free parameter, by name."""
        return dict(zip(self.result.names, map(float, self.result.values)))

    @property
    def sigma(self) -> np.ndarray:
        """Standard error of each fitted value (its unit) under the autocorrelated errors."""
        sigma = np.sqrt(np.diag(self.covariance))
        return np.where([FIT_PARAMETERS[n].log for n in self.result.names],
                        self.result.values * sigma, sigma)

    @property
    def correlation(self) -> np.ndarray:
        """Correlation matrix of the fitted coordinates under the autocorrelated errors."""
        sigma = np.sqrt(np.diag(self.covariance))
        return self.covariance / np.outer(sigma, sigma)


class FieldFitter:
    """Fits candidates to a recording, one launcher per candidate, through one FMU.

    Parameters
    ----------
    data : FieldData
    fmu : path, optional
        The web FMU (default: the built one); the batch library must have been built with it.
    """

    def __init__(self, data: FieldData, fmu=None) -> None:
        self.data = data
        self.fmu = fmu_path() if fmu is None else fmu
        self.batch = BatchLauncher(self.fmu)
        self._launchers: dict[str, Launcher] = {}

    def launcher(self, candidate: Candidate) -> Launcher:
        """The launcher of a candidate's fixed settings (opened on first use)."""
        if candidate.key not in self._launchers:
            self._launchers[candidate.key] = Launcher(
                candidate.preset, fixed=candidate.overrides, fmu=self.fmu,
                output_interval=OUTPUT_INTERVAL)
        return self._launchers[candidate.key]

    def model(self, candidate: Candidate, times=None, hold=None) -> DisplacementModel:
        """The candidate's displacement model at `times` (default the recording's frames),
        with the free parameters in `hold` (name -> value) held at those values."""
        times = self.data.trajectory.t if times is None else times
        hold = dict(hold or {})
        fixed = {name: value for n, value in hold.items() if n != "t0"
                 for name in (FIT_PARAMETERS[n].parameter, *FIT_PARAMETERS[n].also)}
        return DisplacementModel(self.launcher(candidate),
                                 fit_parameters([n for n in candidate.free if n not in hold]),
                                 times, AXES, batch=self.batch, release_time=hold.get("t0", 0.0),
                                 fixed=fixed)

    def default_start(self, candidate: Candidate) -> list[float]:
        """The candidate's preset values of its free parameters (release at the first frame)."""
        launcher = self.launcher(candidate)
        return start_from(candidate, launcher.values(), 0.0, launcher)

    def fit(self, candidate: Candidate, contained: Sequence[CandidateFit] = (), *,
            mask=None, data=None, extra_starts: Sequence[Sequence[float]] = (),
            search: bool = True, hold=None) -> CandidateFit:
        """The best fit of `candidate` over its starts (see the module docstring).

        Parameters
        ----------
        candidate : Candidate
        contained : sequence of CandidateFit
            Fits of other candidates; those `nested_in` this one are starts.
        mask : array of bool, optional
            Fit only these frames (default all).
        data : array, optional
            Data to fit instead of the recording's (same layout, e.g. synthetic).
        extra_starts : sequence of start vectors
            Further starts (physical values of the candidate's free parameters).
        search : bool
            Also start from the preset, the contained fits and the probes; without, from
            `extra_starts` only.
        hold : mapping, optional
            Free parameters held at given values (a profile); their entries of the starts
            are ignored.
        """
        hold = dict(hold or {})
        times = self.data.trajectory.t if mask is None else self.data.trajectory.t[mask]
        model = self.model(candidate, times, hold)
        launcher = self.launcher(candidate)
        values = self.data.values(mask) if data is None else np.asarray(data, dtype=float)
        noise = self.data.sigma(mask)
        starts = [list(s) for s in extra_starts]
        if search:
            parents = [c for c in contained if nested_in(c, candidate, launcher)]
            starts.append(self.default_start(candidate))
            starts += [start_from(candidate, c.parameters, c.shift, launcher) for c in parents]
            best_parent = min(parents, key=lambda c: c.result.chi2, default=None)
            starts += probe_starts(candidate, best_parent, launcher)
            if best_parent is not None:
                starts += probe_starts(candidate, None, launcher)
        kept = [i for i, n in enumerate(candidate.free) if n not in hold]
        starts = _distinct([[s[i] for i in kept] for s in starts])
        best = None
        for start in starts:
            try:
                result = fit(model, values, start, noise=noise, bounded=True, singular_ok=True)
            except SlingctlError:
                continue  # a start from which the FMU refused a launch: the others remain
            if best is None or result.chi2 < best.chi2:
                best = result
        if best is None:
            raise SlingctlError(f"no start of the candidate {candidate.key} could be fitted")
        return self.candidate_fit(candidate, best, model, values, noise, len(starts))

    def candidate_fit(self, candidate: Candidate, result: FitResult, model: DisplacementModel,
                      values: np.ndarray, noise: np.ndarray, starts: int) -> CandidateFit:
        """The `CandidateFit` of a fit result."""
        launcher = self.launcher(candidate)
        displacements = model.displacements(result.values)
        half = values.size // 2
        residual = values - np.concatenate([displacements[a] for a in AXES])
        by_axis, noise_by_axis = (residual[:half], residual[half:]), (noise[0], noise[half])
        parameters = len(result.names)
        likelihood = ar1_information(by_axis, noise_by_axis, parameters)
        return CandidateFit(
            candidate, result, launcher.values(model.overrides(result.values)),
            model.shift(result.values), displacements, rms(by_axis[0]), rms(by_axis[1]),
            likelihood, information(residual, noise, parameters),
            sandwich(result.jacobian, ar1_covariance((half, half), likelihood.rho,
                                                     likelihood.scale)), starts)

    def close(self) -> None:
        """Unload every launcher's FMU."""
        for launcher in self._launchers.values():
            launcher.close()
        self._launchers.clear()

    def __enter__(self) -> "FieldFitter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def sandwich(jacobian: np.ndarray, covariance: np.ndarray) -> np.ndarray:
    """Covariance of least-squares estimates whose residuals have `covariance`:
    (JᵀJ)⁻¹ JᵀΣJ (JᵀJ)⁻¹ (NaN where JᵀJ is singular)."""
    try:
        inverse = np.linalg.inv(jacobian.T @ jacobian)
    except np.linalg.LinAlgError:
        return np.full((jacobian.shape[1],) * 2, np.nan)
    return inverse @ jacobian.T @ covariance @ jacobian @ inverse


def start_from(candidate: Candidate, parameters: dict, shift: float,
               launcher: Launcher) -> list[float]:
    """The candidate's free parameters read from a full parameter set and release time."""
    return [shift if FIT_PARAMETERS[n].parameter == TIME_SHIFT
            else launcher.parameter(FIT_PARAMETERS[n].parameter, parameters)
            for n in candidate.free]


def fitted_names(candidate: Candidate) -> set:
    """The FMU parameters a candidate fits."""
    return {name for n in candidate.free for name in
            (FIT_PARAMETERS[n].parameter, *FIT_PARAMETERS[n].also)} - {TIME_SHIFT}


def nested_in(fitted: CandidateFit, candidate: Candidate, launcher: Launcher) -> bool:
    """Whether `fitted`'s optimum is a model of `candidate`: every parameter the candidate
    holds fixed has that value there (so the candidate can only fit better)."""
    if fitted.candidate.key == candidate.key:
        return False
    own = launcher.values()
    free = fitted_names(candidate)
    names = (set(own) | set(fitted.parameters)) - free
    return all(math.isclose(launcher.parameter(n, fitted.parameters), launcher.parameter(n, own),
                            rel_tol=0.0, abs_tol=1e-15) for n in names)


def probe_starts(candidate: Candidate, parent: CandidateFit | None,
                 launcher: Launcher) -> list[list[float]]:
    """Starts from a contained fit (None: the preset) with the candidate's probed parameters
    that it does not fit set to their `PROBES`, every combination."""
    have = fitted_names(parent.candidate) if parent is not None else set()
    base = (start_from(candidate, parent.parameters, parent.shift, launcher) if parent
            else start_from(candidate, launcher.values(), 0.0, launcher))
    groups = [(members, probes) for members, probes in PROBES.items()
              if any(n in candidate.free and FIT_PARAMETERS[n].parameter not in have
                     for n in members)]
    starts = []
    for combination in itertools.product(*(probes for _, probes in groups)):
        start = list(base)
        for (members, _), value in zip(groups, combination):
            for i, name in enumerate(candidate.free):
                if name in members:
                    start[i] = value
        starts.append(start)
    return starts if groups else []


def _distinct(starts) -> list[list[float]]:
    seen, result = set(), []
    for start in starts:
        key = tuple(float(f"{v:.12g}") for v in start)
        if key not in seen:
            seen.add(key)
            result.append(list(start))
    return result


def rms(values) -> float:
    """Root mean square of values."""
    return float(np.sqrt(np.mean(np.square(values))))
