"""A parameter's range, as the root-locus and design commands take it: ``NAME=LO:HI[:N]``.

Both ends may carry units (``radial.E=1GPa:10GPa``) and are checked against the FMU's declared
range, so a range that crosses a bound is refused before any launch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import SlingctlError
from .parameters import parse_assignment, settable


@dataclass(frozen=True)
class ParameterRange:
    """A checked range of one Real parameter.

    Attributes
    ----------
    name : str
    low, high : float
        In the parameter's declared unit, ``low < high``.
    n : int
        Number of values of :meth:`values`.
    log : bool
        Log spacing (needs ``low > 0``).
    """

    name: str
    low: float
    high: float
    n: int
    log: bool

    def values(self) -> np.ndarray:
        """The `n` values from `low` to `high`, log- or linearly spaced."""
        space = np.geomspace if self.log else np.linspace
        return space(self.low, self.high, self.n)


def parse_range(text: str, fmu: Path, *, default_n: int, scale: str = "auto",
                option: str = "--vary") -> ParameterRange:
    """``NAME=LO:HI[:N]`` as a :class:`ParameterRange`.

    Parameters
    ----------
    text : str
        e.g. ``"tension.stiffnessScale=0.01:100"`` or ``"radial.E=1GPa:10GPa:21"``.
    fmu : path
        The FMU whose parameters and ranges apply.
    default_n : int
        Number of values when ``:N`` is not given.
    scale : {"auto", "log", "lin"}
        ``auto``: log when ``LO > 0`` and ``HI/LO >= 10``, else linear.
    option : str
        The option's name for messages.
    """
    form = f"{option} NAME=LO:HI[:N] (e.g. tension.stiffnessScale=0.01:100)"
    if "=" not in text:
        raise SlingctlError(f"{option} '{text}' is not {form}")
    name, spec = (part.strip() for part in text.split("=", 1))
    known = settable(fmu)
    if name in known and known[name].type != "Real":
        raise SlingctlError(f"{name} is not a real-valued parameter: it has no range to vary")
    parts = spec.split(":")
    if len(parts) not in (2, 3):
        raise SlingctlError(f"{option} '{text}' is not {form}")
    low = float(parse_assignment(f"{name}={parts[0]}", fmu)[1])
    high = float(parse_assignment(f"{name}={parts[1]}", fmu)[1])
    if not low < high:
        raise SlingctlError(f"{name}: a range needs LO < HI, not {parts[0]}:{parts[1]}")
    n = default_n
    if len(parts) == 3:
        try:
            n = int(parts[2])
        except ValueError:
            raise SlingctlError(f"{option} '{text}': N must be a whole number, not "
                                f"'{parts[2]}'") from None
        if n < 2:
            raise SlingctlError(f"{option} '{text}': N must be at least 2")
    if scale not in ("auto", "log", "lin"):
        raise SlingctlError(f"scale must be auto, log or lin, not {scale!r}")
    log = scale == "log" or (scale == "auto" and low > 0.0 and high / low >= 10.0)
    if log and not low > 0.0:
        raise SlingctlError(f"{name}: a log-spaced range needs LO > 0, not {low:g}")
    if not math.isfinite(high):
        raise SlingctlError(f"{name}: the range must be finite")
    return ParameterRange(name, low, high, n, log)
