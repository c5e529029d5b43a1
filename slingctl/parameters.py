"""Presets and parameter assignments, checked against what the FMU declares."""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Mapping

from .errors import SlingctlError
from .modeldesc import VariableInfo, settable_variables
from .units import parse_quantity

Value = float | int | bool

#: Named starting points (MODEL.md sections 3 and 4); everything else keeps the FMU's defaults.
PRESETS: dict[str, dict[str, Value]] = {
    "sim1": {},
    "sim2": {"release.x0": -1.8e-3},
    "consistent": {"formulation.trueTensionDirection": True,
                   "formulation.dragOpposesVelocity": True,
                   "formulation.signedQuadraticDrag": True,
                   "radial.xFactor": 1.0},
    "1d": {"release.x0": 0.0},
}

PRESET_DESCRIPTIONS = {
    "sim1": "Simulation 1 of the paper: the reference formulation, x0 = -0.45 mm",
    "sim2": "Simulation 2: as sim1 with x0 = -1.8 mm (4 x Simulation 1)",
    "consistent": "the physically consistent formulation (MODEL.md section 4) at Simulation 1",
    "1d": "the paper's 1-D limiting case: x0 = 0",
}


def settable(fmu: Path) -> dict[str, VariableInfo]:
    """Parameters and inputs of the FMU, by name.

    Parameters
    ----------
    fmu : pathlib.Path
        The FMU file.

    Returns
    -------
    dict of str to VariableInfo
        Every variable a user may set, with its type, unit (SI), start value and range.
    """
    return settable_variables(fmu)


def _unknown(name: str, known: Mapping[str, VariableInfo]) -> SlingctlError:
    close = difflib.get_close_matches(name, list(known), n=3)
    hint = f" (did you mean {', '.join(close)}?)" if close else " (`slingctl params` lists them)"
    return SlingctlError(f"unknown parameter '{name}'{hint}")


def _plain(value) -> str:
    """A value as a user wrote it: no numpy repr (``np.float64(0.1)`` reads ``0.1``)."""
    if hasattr(value, "item"):
        value = value.item()
    return repr(value) if isinstance(value, (float, int, bool)) else f"'{value}'"


def check_value(info: VariableInfo, value: Value) -> Value:
    """Return `value` converted to the variable's type, or raise naming the valid range.

    Parameters
    ----------
    info : VariableInfo
        The variable (from :func:`settable`).
    value : float, int or bool
        The value in the variable's SI unit.

    Returns
    -------
    float, int or bool
        `value` as the variable's type.

    Raises
    ------
    SlingctlError
        If the value is not of the type, not finite, or outside ``[info.min, info.max]``.
    """
    if info.type == "Boolean":
        if not isinstance(value, (bool, int)) or value not in (0, 1, True, False):
            raise SlingctlError(f"{info.name} is a switch: give true or false, not {_plain(value)}")
        return bool(value)
    if info.type == "Integer":
        if isinstance(value, bool) or not math.isfinite(float(value)) or \
                float(value) != int(value):
            raise SlingctlError(f"{info.name} is a whole number: {_plain(value)} is not")
        value = int(value)
    else:
        value = float(value)
    unit = f" {info.unit}" if info.unit and info.unit != "1" else ""
    if not math.isfinite(value) or (info.min is not None and value < info.min) or (
            info.max is not None and value > info.max):
        raise SlingctlError(f"{info.name} = {_plain(value)}{unit} is outside its valid range "
                            f"[{info.min:g}, {info.max:g}]{unit}")
    return value


def parse_assignment(text: str, fmu: Path) -> tuple[str, Value]:
    """Parse ``NAME=VALUE [UNIT]`` (e.g. ``radial.E=4.5 GPa``, ``release.x0=-1.8 mm``).

    Parameters
    ----------
    text : str
        The assignment; a unit, if given, must convert to the variable's SI unit.
    fmu : pathlib.Path
        The FMU whose variables are known.

    Returns
    -------
    tuple of (str, value)
        The name and the checked value in SI units.

    Raises
    ------
    SlingctlError
        For a malformed assignment, an unknown name (with close matches), a wrong unit or a
        value out of range.
    """
    if "=" not in text:
        raise SlingctlError(f"'{text}' is not NAME=VALUE (e.g. radial.E=4.5GPa)")
    name, raw = (part.strip() for part in text.split("=", 1))
    known = settable(fmu)
    if name not in known:
        raise _unknown(name, known)
    info = known[name]
    if info.type == "Boolean":
        lowered = raw.lower()
        if lowered not in ("true", "false", "1", "0", "on", "off", "yes", "no"):
            raise SlingctlError(f"{name} is a switch: give true or false, not '{raw}'")
        return name, lowered in ("true", "1", "on", "yes")
    return name, check_value(info, parse_quantity(raw, info.unit, name))


def checked_values(values: Mapping[str, Value | str], known: Mapping[str, VariableInfo],
                   fmu: Path) -> dict[str, Value]:
    """`values` checked against `known` (from :func:`settable`), each as the variable's type.

    Parameters
    ----------
    values : mapping
        Name to value (SI number, or a string with a unit such as ``"4.5GPa"``).
    known : mapping of str to VariableInfo
        The settable variables of `fmu`.
    fmu : pathlib.Path
        The FMU (for values given as strings).

    Raises
    ------
    SlingctlError
        For an unknown name (with close matches), a wrong unit or a value out of range.
    """
    checked: dict[str, Value] = {}
    for name, value in values.items():
        if name not in known:
            raise _unknown(name, known)
        if isinstance(value, str):  # a value with a unit, e.g. "4.5GPa", or a switch "true"
            checked[name] = parse_assignment(f"{name}={value}", fmu)[1]
        else:
            checked[name] = check_value(known[name], value)
    return checked


def release_time(values: Mapping[str, Value], variables: Mapping[str, VariableInfo]) -> float:
    """When the spider lets go (s) in a launch with parameter `values`: their
    ``release.time``, else the FMU's start value of it (`variables` of that FMU); a release
    time before the launch's start, 0, lets go at the start."""
    return max(0.0, float(values.get("release.time", variables["release.time"].start or 0.0)))


def check_release(values: Mapping[str, Value], variables: Mapping[str, VariableInfo],
                  stop_time: float) -> None:
    """Refuse a launch whose spider lets go at or after its stop time (nothing is launched).

    Raises
    ------
    SlingctlError
        Naming the release time and the stop time, and what to change.
    """
    released = release_time(values, variables)
    if not released < stop_time:
        raise SlingctlError(f"release.time = {released:g} s is not before the stop time "
                            f"{stop_time:g} s: the spider would never let go within the launch; "
                            f"give a release.time below {stop_time:g} s or a later stop time "
                            "(--stop-time)")


def resolve(fmu: Path, preset: str = "sim1", overrides: Mapping[str, Value] | None = None,
            assignments: list[str] | tuple[str, ...] = ()) -> dict[str, Value]:
    """The parameter values of a launch: a preset, then overrides, then NAME=VALUE strings.

    Every value is checked against the FMU's declared type and range before any launch; an
    override may be a number or a string with a unit (``{"radial.E": "4.5GPa"}``).

    Parameters
    ----------
    fmu : pathlib.Path
        The FMU whose variables are known.
    preset : str
        A key of :data:`PRESETS` (``sim1``, ``sim2``, ``consistent``, ``1d``).
    overrides : mapping, optional
        Name to value (SI number, or a string with a unit).
    assignments : sequence of str
        ``NAME=VALUE[UNIT]`` strings, applied last; each name at most once.

    Returns
    -------
    dict
        Name to checked value (SI units) of every parameter the preset, overrides and
        assignments set; the FMU's defaults apply to the others.
    """
    if preset not in PRESETS:
        raise SlingctlError(f"unknown preset '{preset}' (choose from {', '.join(PRESETS)})")
    values = checked_values({**PRESETS[preset], **(overrides or {})}, settable(fmu), fmu)
    given: dict[str, str] = {}
    for text in assignments:
        name, value = parse_assignment(text, fmu)
        if name in given:
            raise SlingctlError(f"{name} is set twice ('{given[name]}' and '{text.strip()}'): "
                                "set each parameter once")
        given[name] = text.strip()
        values[name] = value
    return values
