"""Units: values given with a unit converted to the SI unit an FMU variable or an option declares.

One table serves every option that takes a quantity (``--set radial.E=4.5GPa``,
``--stop-time 200ms``, ``--final-value 5mm``, ``--rate 500mm/s``, ``--target 10%``, the sweep's
axes, the controller's terms); every option holding a real number is a :func:`quantity_type`.
Spellings are normalised first: the micro sign, the Greek mu and ``u`` are one prefix, and
``·``, ``*`` and ``.`` are one product (``µPa·s`` as the dashboard writes it, ``uPa.s``,
``mPa*s``).
"""

from __future__ import annotations

import argparse
import math
import re
from decimal import Decimal

from .errors import SlingctlError

_SI_PREFIXES = {"T": 1e12, "G": 1e9, "M": 1e6, "k": 1e3, "": 1.0, "m": 1e-3, "u": 1e-6,
                "n": 1e-9}


def _prefixed(unit: str, prefixes: str) -> dict[str, float]:
    return {f"{p}{unit}": _SI_PREFIXES[p] for p in ("", *prefixes)}


# accepted spellings (normalised, see _normalise) for each declared unit and their factor to it
_UNITS: dict[str, dict[str, float]] = {
    "m": {**_prefixed("m", "kmun"), "cm": 1e-2},  # "mm" is milli-metre, never mega
    "s": _prefixed("s", "mun"),
    "kg": {"kg": 1.0, "g": 1e-3, "mg": 1e-6, "ug": 1e-9},
    "Pa": _prefixed("Pa", "TGMkm"),
    "Pa.s": _prefixed("Pa.s", "mu"),
    "N": _prefixed("N", "kmun"),
    "N/m": _prefixed("N/m", "km"),
    "kg/s": {"kg/s": 1.0, "g/s": 1e-3, "mg/s": 1e-6},
    "kg/m": {"kg/m": 1.0, "g/m": 1e-3},
    "kg/m3": {"kg/m3": 1.0, "g/cm3": 1e3},
    "m/s": {"m/s": 1.0, "mm/s": 1e-3, "mm/ms": 1.0, "km/s": 1e3},
    "1/s": {"1/s": 1.0, "1/ms": 1e3, "rad/s": 1.0, "krad/s": 1e3},
    "1": {"1": 1.0, "x": 1.0, "%": 1e-2},
    "deg": {"deg": 1.0, "rad": math.degrees(1.0)},  # an angle (a phase margin)
}

#: What each unit is called in messages and column units (the declared SI spelling).
SI_UNITS = tuple(_UNITS)

_NUMBER_WITH_UNIT = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def _normalise(unit: str) -> str:
    """One spelling per unit: micro as ``u``, products as ``.``, powers without ``^``."""
    unit = unit.strip().replace("\u00b5", "u").replace("\u03bc", "u")
    unit = unit.replace("\u00b7", ".").replace("\u22c5", ".").replace("*", ".").replace(" ", ".")
    return unit.replace("^", "").replace("\u00b3", "3")


def to_declared_unit(value: float, unit: str, declared: str, name: str) -> float:
    """Return `value` given in `unit` expressed in `declared`, the variable's SI unit.

    Parameters
    ----------
    value : float
        The number as given.
    unit : str
        The unit it was given in ("" means already in the declared unit).
    declared : str
        The unit the FMU declares for the variable ("" or "1" for dimensionless).
    name : str
        Variable name, for the error message.
    """
    return value * _factor(unit, declared, name)


def _factor(unit: str, declared: str, name: str) -> float:
    """The factor from `unit` to `declared` (1 for no unit)."""
    given, target = _normalise(unit), _normalise(declared) or "1"
    if given in ("", target):
        return 1.0
    accepted = _UNITS.get(target, {target: 1.0})
    if given not in accepted:
        choices = ", ".join(u.replace("u", "µ", 1) if u.startswith("u") else u
                            for u in accepted)
        raise SlingctlError(f"{name} is in {declared or 'no unit'}: unit '{unit.strip()}' does "
                            f"not convert to it (use one of: {choices})")
    return accepted[given]


def parse_quantity(text: str, declared: str, name: str) -> float:
    """A number with an optional unit (``"200ms"``, ``"5 mm"``, ``"0.2"``) in `declared`.

    Raises
    ------
    SlingctlError
        If `text` is not a finite number with an optional unit that converts to `declared`.
    """
    match = _NUMBER_WITH_UNIT.match(str(text))
    if not match:
        raise SlingctlError(f"{name}: '{text}' is not a number (with an optional unit, e.g. "
                            f"{_example(declared)})")
    # in decimal, rounded once: "-1.8mm" is exactly the float -0.0018, as "-1.8e-3" is
    factor = _factor(match.group(2), declared, name)
    value = float(Decimal(match.group(1)) * Decimal(repr(factor)))
    if not math.isfinite(value):
        raise SlingctlError(f"{name}: '{text}' is not a finite number")
    return value


def _example(declared: str) -> str:
    spellings = list(_UNITS.get(_normalise(declared) or "1", {declared: 1.0}))
    return f"1.5{spellings[-1] if len(spellings) > 1 else declared}"


def quantity_type(declared: str, option: str):
    """An argparse ``type=`` for an option holding a quantity in `declared` (units accepted).

    A bad value is an argparse usage error: one line, exit status 2.
    """
    def convert(text: str) -> float:
        try:
            return parse_quantity(text, declared, option)
        except SlingctlError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    convert.__name__ = f"quantity in {declared}"
    convert.unit = declared  # marks the option as a quantity (tests find every one by it)
    return convert


def later_quantity_type(option: str):
    """An argparse ``type=`` for a quantity whose unit is known only later (a ``--sine``
    amplitude is in the unit of each input it drives): ``(number, unit as given)``, converted
    with :func:`to_declared_unit` once the unit is known. A value that is not a number with an
    optional unit is an argparse usage error."""
    def convert(text: str) -> tuple[float, str]:
        match = _NUMBER_WITH_UNIT.match(str(text))
        if not match or not math.isfinite(float(match.group(1))):
            raise argparse.ArgumentTypeError(f"{option}: '{text}' is not a number (with an "
                                             "optional unit, e.g. 0.2mN or 0.5mm)")
        return float(match.group(1)), match.group(2)
    convert.__name__ = "quantity"
    convert.unit = None  # a quantity option whose unit the command decides
    return convert


#: Units of the columns and keys slingctl itself names (the FMU declares its variables' own):
#: SI, "1" for a ratio (overshoot 0.125 is 12.5 %), "%" for the *_percent copies, "" for text.
COLUMN_UNITS = {
    "time": "s", "index": "", "status": "", "error": "", "reasons": "", "convention": "",
    "output_interval": "s", "valid": "", "invalid_reason": "",
    "rise_time": "s", "rise_start_time": "s", "rise_end_time": "s", "peak": "m",
    "peak_time": "s", "overshoot": "1", "undershoot": "1", "settling_time_relative": "s",
    "settling_time_absolute": "s", "settling_time_paper": "s", "final_value": "m",
    "initial_value": "m", "step": "m", "overshoot_percent": "%", "undershoot_percent": "%",
    "seed": "", "workers": "1",
}

#: Names made from another name, and their unit (None: the unit of the name they are made from).
DERIVED_NAMES = {"delta_": None, "_sigma": None, "_conf": None, "_capped": ""}
#: How a column whose unit changes from row to row names the column holding it.
PER_ROW = "per row: "
