"""The candidate models of the field analysis: which formulation, which parameters are free.

Every candidate fits the radial and tension stiffness scales, the web drag scale, the release
point (x0, y0) and the release time t0 (`BASE_FREE`).  On top of that it chooses

- the formulation: the reference, or the consistent one (MODEL.md section 4), each with the
  radial x-factor kx (``radial.xFactor``) fixed at its formulation's value or free;
- the radial lines: symmetric as in MODEL.md; with a stiffness asymmetry a (radial 1 carries
  (1 + a) Kr/2, radial 2 (1 - a) Kr/2); pretensioned (both rest lengths shortened by the same
  dL, so the lines pull at the rest point); or each radial's rest length free (dL1, dL2);

and, from the symmetric reference, each switch of MODEL.md section 4 on its own.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..parameters import PRESETS
from .formulations import LABELS

#: Parameters every candidate fits.
BASE_FREE = ("Kr", "Kt", "Cw", "x0", "y0", "t0")
#: Formulation -> preset it starts from.
FORMULATIONS = {"reference": "sim2", "consistent": "consistent"}
#: Radial variant -> (key suffix, its free parameters).
RADIALS = {"symmetric radials": ("", ()), "stiffness asymmetry": ("+a", ("a",)),
           "pretensioned radials": ("+dL", ("dL",)),
           "each radial's rest length": ("+dL1dL2", ("dL1", "dL2"))}


@dataclass(frozen=True)
class Candidate:
    """One model of the field launch.

    Attributes
    ----------
    key : str
        Short name, e.g. ``reference+kx+dL``.
    label : str
        The model in words.
    preset : str
        The parameter preset it starts from.
    overrides : dict
        Settings on top of the preset (formulation switches).
    free : tuple of str
        The fitted parameters (names of `slingctl.analysis.fitting.FIT_PARAMETERS`).
    """

    key: str
    label: str
    preset: str
    overrides: dict = field(default_factory=dict)
    free: tuple = BASE_FREE

    def to_dict(self) -> dict:
        return {"key": self.key, "label": self.label, "preset": self.preset,
                "overrides": dict(self.overrides), "free": list(self.free)}


def _switch_key(name: str, value) -> str:
    return "kx=1" if name == "radial.xFactor" else name.split(".")[-1]


def candidates() -> list[Candidate]:
    """Every candidate, fewest free parameters first within each family."""
    result = []
    for formulation, preset in FORMULATIONS.items():
        for kx_free in (False, True):
            for radials, (suffix, extra) in RADIALS.items():
                kx = ("kx",) if kx_free else ()
                result.append(Candidate(
                    f"{formulation}{'+kx' if kx_free else ''}{suffix}",
                    f"{formulation}, {'kx free' if kx_free else 'kx fixed'}, {radials}",
                    preset, {}, BASE_FREE + kx + extra))
    for name, value in PRESETS["consistent"].items():
        result.append(Candidate(f"reference+{_switch_key(name, value)}",
                                f"reference with {LABELS[name]} only", "sim2", {name: value}))
    return sorted(result, key=lambda c: len(c.free))


def by_key(keys) -> list[Candidate]:
    """The candidates of these keys, in the order of `candidates`."""
    wanted = set(keys)
    known = candidates()
    return [c for c in known if c.key in wanted]
