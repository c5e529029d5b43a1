"""Convert a value given with a unit to the SI unit an FMU variable declares."""

from __future__ import annotations

from .errors import SlingctlError

# accepted spellings for each declared unit and their factor to it
_UNITS: dict[str, dict[str, float]] = {
    "m": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "nm": 1e-9},
    "s": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6},
    "kg": {"kg": 1.0, "g": 1e-3, "mg": 1e-6},
    "Pa": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9},
    "Pa.s": {"Pa.s": 1.0, "Pa*s": 1.0, "mPa.s": 1e-3, "uPa.s": 1e-6, "µPa.s": 1e-6},
    "N": {"N": 1.0, "mN": 1e-3, "uN": 1e-6, "µN": 1e-6},
    "N/m": {"N/m": 1.0, "mN/m": 1e-3},
    "kg/s": {"kg/s": 1.0, "g/s": 1e-3, "mg/s": 1e-6},
    "kg/m": {"kg/m": 1.0},
    "kg/m3": {"kg/m3": 1.0, "g/cm3": 1e3},
    "1": {"1": 1.0, "x": 1.0},
}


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
    if unit in ("", declared):
        return value
    accepted = _UNITS.get(declared or "1", {declared: 1.0})
    if unit not in accepted:
        choices = ", ".join(accepted)
        raise SlingctlError(f"{name} is in {declared or 'no unit'}: unit '{unit}' does not "
                            f"convert to it (use one of: {choices})")
    return value * accepted[unit]
