"""Whether a launch stays inside what its formulation can represent, and why not.

One function, :func:`check_launch`, decides it for every part of slingctl (the dashboard's
banner, the report, ``slingctl metrics``, sweep rows, the Fig. 6-7 analysis). A launch is
*not valid* when

``anchor``
    the spider goes past a radial anchor, ``|x| > Lre``: the two radial lines then pull it
    outwards and the model's geometry no longer describes a web;
``energy``
    kinetic + elastic + dissipated energy grows beyond the elastic energy stored at the release
    by more than :data:`ENERGY_GAIN_LIMIT`: the web gave out energy it never held. The
    reference formulation is not exactly conservative (its ``kx`` factor and tension direction
    move the balance by 2 % for Simulation 1 and 12 % for Simulation 2), so only a larger gain
    counts; the consistent formulation balances to 1e-6;
``dissipation``
    the energy dissipated by drag so far becomes negative (by more than
    :data:`DISSIPATION_TOLERANCE` of the stored energy): drag pushed the spider along. The
    reference formulation's drag projection does that to x while y < 0 (MODEL.md section 4);
``solver``
    the launch failed (the FMU's solver or a check refused it): :func:`check_failure`.

Each problem carries the reason, with the numbers, and what to do about it; the advice
depends on the formulation (switch the drag to oppose the velocity in the reference one).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .trajectory import Trajectory

#: Largest gain of total energy over the elastic energy at release, as a fraction of it.
ENERGY_GAIN_LIMIT = 0.25
#: Largest negative dissipated energy, as a fraction of the elastic energy at release.
DISSIPATION_TOLERANCE = 1e-6
#: The parameters the check reads (from the launch's values, else the FMU's defaults).
RADIAL_REST_LENGTH = "radial.restLength"
DRAG_SWITCH = "formulation.dragOpposesVelocity"
ENERGIES = ("energy.kinetic", "energy.elastic", "energy.dissipated")

_DRAG_ADVICE = ("the reference formulation's drag is projected on the radial lines and "
                "anti-damps x while y < 0 (MODEL.md section 4): switch on 'drag opposes the "
                "velocity vector' (or choose the consistent preset), or bring the web drag "
                "back towards its reference")


@dataclass(frozen=True)
class Problem:
    """One reason a launch is not valid.

    Attributes
    ----------
    key : str
        ``"anchor"``, ``"energy"``, ``"dissipation"`` or ``"solver"``.
    reason : str
        What happened, with the numbers.
    advice : str
        What to change.
    """

    key: str
    reason: str
    advice: str


@dataclass(frozen=True)
class Validity:
    """The verdict on one launch.

    Attributes
    ----------
    problems : tuple of Problem
        Empty for a valid launch.
    x_max : float
        Largest |x| of the launch, m (NaN if it failed or did not record x).
    energy_gain : float
        Largest (total energy - elastic energy at release) / elastic energy at release
        (NaN if the energies were not recorded).
    """

    problems: tuple = ()
    x_max: float = float("nan")
    energy_gain: float = float("nan")

    @property
    def valid(self) -> bool:
        """Whether the launch has no problem."""
        return not self.problems

    @property
    def failed(self) -> bool:
        """Whether the launch itself failed (no trajectory)."""
        return any(p.key == "solver" for p in self.problems)

    @property
    def reason(self) -> str:
        """Every problem's reason, joined ("" for a valid launch)."""
        return "; ".join(p.reason for p in self.problems)

    @property
    def advice(self) -> str:
        """What to do, each distinct advice once ("" for a valid launch)."""
        return " ".join(dict.fromkeys(p.advice for p in self.problems))

    def to_dict(self) -> dict:
        """Plain data: ``valid``, ``reason``, ``advice``, ``x_max``, ``energy_gain`` and
        ``problems`` (key, reason, advice of each)."""
        return {"valid": self.valid, "reason": self.reason, "advice": self.advice,
                "x_max": self.x_max, "energy_gain": self.energy_gain,
                "problems": [{"key": p.key, "reason": p.reason, "advice": p.advice}
                             for p in self.problems]}


def check_launch(trajectory: Trajectory, defaults: Mapping) -> Validity:
    """Whether a launch stays inside what its formulation represents.

    Parameters
    ----------
    trajectory : Trajectory
        The launch; it must have recorded ``position.x``; the energy checks run when it
        recorded the three energies.
    defaults : mapping
        The FMU's values of parameters the launch did not set: ``Simulator.variables``
        (name to VariableInfo) or name to value. Read: ``radial.restLength`` and
        ``formulation.dragOpposesVelocity``.

    Returns
    -------
    Validity
    """
    x_max = float(np.max(np.abs(np.asarray(trajectory.x, dtype=float))))
    energies = None
    if all(name in trajectory.names for name in ENERGIES):
        kinetic, elastic, dissipated = (np.asarray(trajectory[n], dtype=float) for n in ENERGIES)
        energies = (float(elastic[0]), float(np.max(kinetic + elastic + dissipated)),
                    float(np.min(dissipated)))
    return check_extremes(x_max, energies, trajectory.parameters, defaults)


def check_extremes(x_max: float, energies, parameters: Mapping, defaults: Mapping) -> Validity:
    """:func:`check_launch` on the extremes of a launch rather than its samples.

    Parameters
    ----------
    x_max : float
        Largest |x| of the launch, m.
    energies : tuple of float or None
        Elastic energy at release, largest kinetic + elastic + dissipated energy, smallest
        dissipated energy (J); None skips the energy checks.
    parameters : mapping
        The launch's parameter values.
    defaults : mapping
        As for :func:`check_launch`.
    """
    def value(name):
        if name in parameters:
            return float(parameters[name])
        default = defaults[name]
        return float(getattr(default, "start", default) or 0.0)

    lre = value(RADIAL_REST_LENGTH)
    consistent_drag = bool(value(DRAG_SWITCH))
    fix = ("the drag already opposes the velocity: reduce |release.x0| or the drag, or "
           "tighten solver.tolerance")
    advice = fix if consistent_drag else _DRAG_ADVICE
    problems = []
    if x_max > lre:
        problems.append(Problem(
            "anchor", f"the spider goes past a radial anchor: |x| reaches {x_max * 1e3:.4g} mm "
            f"on a web of Lre = {lre * 1e3:.4g} mm", advice))
    gain = float("nan")
    if energies is not None:
        stored, total_max, lowest = energies
        if stored > 0.0:
            gain = (total_max - stored) / stored
            if gain > ENERGY_GAIN_LIMIT:
                problems.append(Problem(
                    "energy", f"the energy grows to {1 + gain:.3g} times the elastic energy "
                    f"released ({stored * 1e6:.3g} µJ): the web gave out energy it never held",
                    advice))
            if lowest < -DISSIPATION_TOLERANCE * stored:
                problems.append(Problem(
                    "dissipation", f"the dissipated energy goes negative ({lowest * 1e6:.3g} "
                    "µJ): drag pushed the spider instead of braking it", advice))
    return Validity(tuple(problems), x_max, gain)


def check_failure(message: str) -> Validity:
    """The verdict on a launch that failed with `message` (e.g. a SlingctlError's text)."""
    reason = message if message.startswith("the launch failed") else \
        f"the launch failed: {message}"
    return Validity((Problem(
        "solver", reason.rstrip(". "),
        "undo the last change or bring it back towards the reference (multiples near 1); "
        "values far outside the physical range make the solver give up"),))


def sweep_columns(validity: Validity) -> dict:
    """A sweep row's flag columns: ``valid`` (bool) and ``invalid_reason`` (None if valid)."""
    return {"valid": validity.valid, "invalid_reason": validity.reason or None}
