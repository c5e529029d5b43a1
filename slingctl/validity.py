"""Whether a launch stays inside what its formulation can represent, and why not.

One function, :func:`check_launch`, decides it for every part of slingctl (the dashboard's
banner, the report, ``slingctl metrics``, sweep rows, the Fig. 6-7 analysis). A launch is
*not valid* when

``anchor``
    the spider goes past a radial anchor, ``|x| > Lre`` (or is released there): the two radial
    lines then pull it outwards and the model's geometry no longer describes a web;
``energy``
    kinetic + elastic + dissipated energy, less the work of the input forces, grows beyond the
    elastic energy stored at the release by more than :data:`ENERGY_GAIN_LIMIT` of the energy
    the launch holds (that stored energy, and the largest work of the input forces): the model
    created energy the web never held. (A web released at rest and pushed by a force holds
    only the force's work: measured against a stored energy of almost nothing, the solver's
    error in that work alone would seem to create energy.) The reference formulation is not
    exactly conservative (its ``kx`` factor and tension direction move the balance by 2 % for
    Simulation 1 and 12 % for Simulation 2, more when an input force stretches the lines far),
    so only a larger gain counts; the consistent formulation balances to 1e-6, input forces
    included;
``dissipation``
    the energy dissipated by drag so far becomes negative (by more than
    :data:`DISSIPATION_TOLERANCE` of the stored energy): drag pushed the spider along. The
    reference formulation's drag projection does that to x while y < 0 (MODEL.md section 4);
``solver``
    the launch failed (the FMU's solver or a check refused it): :func:`check_failure`.

Each problem carries the reason, with the numbers, and what to do about it; the advice
depends on the formulation (switch the drag to oppose the velocity in the reference one)
and names every parameter that differs from the preset the launch started from. The work of
the input forces (held constant over a launch) counts in the energy balance.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .parameters import PRESETS
from .trajectory import Trajectory

#: Largest gain of total energy over the elastic energy at release, as a fraction of the energy
#: the launch holds (that energy and the largest work of the input forces).
ENERGY_GAIN_LIMIT = 0.25
#: Largest negative dissipated energy, as a fraction of the energy the launch holds.
DISSIPATION_TOLERANCE = 1e-6
#: The parameters the check reads (from the launch's values, else the FMU's defaults).
RADIAL_REST_LENGTH = "radial.restLength"
DRAG_SWITCH = "formulation.dragOpposesVelocity"
ENERGIES = ("energy.kinetic", "energy.elastic", "energy.dissipated")
RELEASE_X = "release.x0"
#: The inputs whose work enters the energy balance (held constant over a launch).
FORCE_INPUTS = ("input.force.x", "input.force.y")

_REFERENCE_ADVICE = (
    "the reference formulation is not conservative (MODEL.md section 4): its tension direction "
    "and kx factor create energy when the lines stretch far, and its drag, projected on the "
    "radial lines, anti-damps x while y < 0: choose the consistent preset, or switch on "
    "formulation.trueTensionDirection, formulation.dragOpposesVelocity (drag opposes the "
    "velocity vector) and radial.xFactor = 1")
_SOLVER_ADVICE = "tighten solver.tolerance"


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
        Largest (total energy - elastic energy at release) / (elastic energy at release +
        largest |work| of the input forces) (NaN if the energies were not recorded).
    lowest_dissipation : float
        Smallest dissipated energy over that same energy the launch holds (NaN likewise).
    """

    problems: tuple = ()
    x_max: float = float("nan")
    energy_gain: float = float("nan")
    lowest_dissipation: float = float("nan")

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
        """Plain data: ``valid``, ``reason``, ``advice``, ``x_max``, ``energy_gain``,
        ``lowest_dissipation`` and
        ``problems`` (key, reason, advice of each)."""
        return {"valid": self.valid, "reason": self.reason, "advice": self.advice,
                "x_max": self.x_max, "energy_gain": self.energy_gain,
                "lowest_dissipation": self.lowest_dissipation,
                "problems": [{"key": p.key, "reason": p.reason, "advice": p.advice}
                             for p in self.problems]}


def check_launch(trajectory: Trajectory, defaults: Mapping, preset: str | None = None) -> Validity:
    """Whether a launch stays inside what its formulation represents.

    Parameters
    ----------
    trajectory : Trajectory
        The launch; it must have recorded ``position.x``; the energy checks run when it
        recorded the three energies (and ``position.y``, for the work of the input forces).
    defaults : mapping
        The FMU's values of parameters the launch did not set: ``Simulator.variables``
        (name to VariableInfo) or name to value. Read: ``radial.restLength``,
        ``formulation.dragOpposesVelocity`` and, if there, the input forces and
        ``release.x0``.
    preset : str, optional
        The preset the launch's values started from: the advice names the parameters that
        differ from it (default: the preset from which the fewest differ).

    Returns
    -------
    Validity
    """
    x = np.asarray(trajectory.x, dtype=float)
    x_max = float(np.max(np.abs(x)))
    energies = None
    if all(name in trajectory.names for name in ENERGIES):
        kinetic, elastic, dissipated = (np.asarray(trajectory[n], dtype=float) for n in ENERGIES)
        values = _Values(trajectory.parameters, defaults)
        force_x, force_y = (values.get(name, 0.0) for name in FORCE_INPUTS)
        y = np.asarray(trajectory.y, dtype=float)
        # the inputs are held from initialisation on, so their work is force x displacement
        work = force_x * (x - x[0]) + force_y * (y - y[0])
        energies = (float(elastic[0]), float(np.max(kinetic + elastic + dissipated - work)),
                    float(np.min(dissipated)), float(np.max(np.abs(work))))
    return check_extremes(x_max, energies, trajectory.parameters, defaults, preset=preset,
                          x_release=float(x[0]))


class _Values:
    """A launch's parameter values over the FMU's defaults (VariableInfo or plain numbers)."""

    def __init__(self, parameters: Mapping, defaults: Mapping) -> None:
        self.parameters, self.defaults = parameters, defaults

    def get(self, name: str, fallback: float | None = None) -> float:
        if name in self.parameters:
            return float(self.parameters[name])
        if name not in self.defaults and fallback is not None:
            return fallback
        default = self.defaults[name]
        return float(getattr(default, "start", default) or 0.0)


def changed_parameters(parameters: Mapping, defaults: Mapping,
                       preset: str | None = None) -> dict[str, tuple[float, float]]:
    """The parameters whose value differs from the preset's: name -> (value, preset's value).

    Parameters
    ----------
    parameters : mapping
        The launch's parameter values.
    defaults : mapping
        As for :func:`check_launch` (a name missing from it and from the preset is left out).
    preset : str, optional
        A key of :data:`slingctl.parameters.PRESETS`; default: the preset from which the
        fewest values differ (the first of them on a tie).
    """
    if preset is None:
        preset = closest_preset(parameters, defaults)
    reference = PRESETS[preset]
    values = _Values(reference, defaults)
    changed = {}
    for name, value in parameters.items():
        if name not in reference and name not in defaults:
            continue
        if float(value) != values.get(name):
            changed[name] = (float(value), values.get(name))
    return changed


def closest_preset(parameters: Mapping, defaults: Mapping) -> str:
    """The preset from which the fewest of `parameters` differ (the first on a tie)."""
    return min(PRESETS, key=lambda name: len(changed_parameters(parameters, defaults, name)))


def _changed_advice(changed: Mapping, label: str, defaults: Mapping) -> str:
    """What the user changed from the preset `label`, as advice: bring it back towards it."""
    if not changed:
        return f"nothing differs from {label}"

    def shown(name, number):
        info = defaults.get(name)
        if getattr(info, "type", "") == "Boolean":
            return "true" if number else "false"
        unit = getattr(info, "unit", "") or ""
        return f"{number:.4g}" + ("" if unit in ("", "1") else f" {unit}")

    items = ", ".join(f"{name} = {shown(name, value)} ({label}: {shown(name, before)})"
                      for name, (value, before) in changed.items())
    return f"you changed {items}: bring {'it' if len(changed) == 1 else 'them'} back towards " \
           f"{label}"


def check_extremes(x_max: float, energies, parameters: Mapping, defaults: Mapping, *,
                   preset: str | None = None, x_release: float | None = None) -> Validity:
    """:func:`check_launch` on the extremes of a launch rather than its samples.

    Parameters
    ----------
    x_max : float
        Largest |x| of the launch, m.
    energies : tuple of float or None
        Elastic energy at release, largest kinetic + elastic + dissipated energy less the work
        the input forces did, smallest dissipated energy and largest |work| of the input
        forces (J); None skips the energy checks.
    parameters : mapping
        The launch's parameter values.
    defaults : mapping
        As for :func:`check_launch`.
    preset : str, optional
        As for :func:`check_launch`.
    x_release : float, optional
        x at the release, m (default: ``release.x0``).
    """
    values = _Values(parameters, defaults)
    lre = values.get(RADIAL_REST_LENGTH)
    x0 = values.get(RELEASE_X, 0.0) if x_release is None else x_release
    preset = preset or closest_preset(parameters, defaults)
    differences = changed_parameters(parameters, defaults, preset)
    changed = _changed_advice(differences, preset, defaults)
    if not values.get(DRAG_SWITCH):
        mechanism = _REFERENCE_ADVICE + "; "
    else:
        mechanism = "" if differences else _SOLVER_ADVICE + "; "
    problems = []
    if abs(x0) > lre:
        problems.append(Problem(
            "anchor", f"the spider is released past a radial anchor: |release.x0| = "
            f"{abs(x0) * 1e3:.4g} mm on a web of Lre = {lre * 1e3:.4g} mm",
            f"release it on the web, |release.x0| < {lre * 1e3:.4g} mm; {changed}"))
    elif x_max > lre:
        problems.append(Problem(
            "anchor", f"the spider goes past a radial anchor: |x| reaches {x_max * 1e3:.4g} mm "
            f"on a web of Lre = {lre * 1e3:.4g} mm", mechanism + changed))
    gain = lowest_fraction = float("nan")
    forced = [name for name in FORCE_INPUTS if values.get(name, 0.0) != 0.0]
    work = f", less the work of {' and '.join(forced)}," if forced else ""
    if energies is not None:
        stored, total_max, lowest, work_max = energies
        held = stored + work_max
        if held > 0.0:
            gain, lowest_fraction = (total_max - stored) / held, lowest / held
            if gain > ENERGY_GAIN_LIMIT:
                growth = (f"grows by {gain:.3g} times the energy the launch holds "
                          f"({held * 1e6:.3g} µJ: {stored * 1e6:.3g} released, the inputs' work "
                          f"up to {work_max * 1e6:.3g})" if work_max else
                          f"grows to {1 + gain:.3g} times the elastic energy released "
                          f"({stored * 1e6:.3g} µJ)")
                problems.append(Problem(
                    "energy", f"the energy{work} {growth}: the model created energy the web "
                    "never held", mechanism + changed))
            if lowest_fraction < -DISSIPATION_TOLERANCE:
                problems.append(Problem(
                    "dissipation", f"the dissipated energy goes negative ({lowest * 1e6:.3g} "
                    "µJ): drag pushed the spider instead of braking it", mechanism + changed))
    return Validity(tuple(problems), x_max, gain, lowest_fraction)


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


#: Young's modulus of spider silk, Pa: the paper's range (MODEL.md section 3, "The paper's
#: Young's-modulus range for silk is 1-10 GPa").
SILK_MODULUS = (1e9, 10e9)
SILK_SOURCE = "MODEL.md section 3: the paper's Young's-modulus range for silk"
#: The lines whose stiffness the bound applies to: (modulus, stiffness multiple, what it is).
SILK_LINES = (("radial.E", "radial.stiffnessScale", "radial lines'"),
              ("tension.E", "tension.stiffnessScale", "tension line's"))


def outside_silk(parameters: Mapping, defaults: Mapping) -> list[str]:
    """The lines whose stiffness no silk can give, one sentence each (empty: all can).

    A line's stiffness is ``scale x E A / L`` (MODEL.md section 2): its effective modulus
    ``scale x E`` must lie within :data:`SILK_MODULUS`. This is a flag on the design, apart
    from :func:`check_launch` (the model still describes such a web; no spider builds it).

    Parameters
    ----------
    parameters : mapping
        The launch's parameter values (SI).
    defaults : mapping
        As for :func:`check_launch`, for the values not set.
    """
    values = _Values(parameters, defaults)
    low, high = SILK_MODULUS
    out = []
    for modulus, scale, what in SILK_LINES:
        effective = values.get(modulus) * values.get(scale, 1.0)
        if not low <= effective <= high:
            out.append(f"the {what} stiffness needs a silk modulus of {effective / 1e9:.3g} GPa "
                       f"({scale} x {modulus}), outside {low / 1e9:g}-{high / 1e9:g} GPa "
                       f"({SILK_SOURCE}): no spider's silk makes this web")
    return out
