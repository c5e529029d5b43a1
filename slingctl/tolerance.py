"""A design's worst case under a parameter tolerance: its requirements read at the nominal values
and at every toleranced set around them, launched as one sweep.

A tolerance of ``t`` (default :data:`DEFAULT_TOLERANCE`, 5 %) lets each toleranced parameter
take any value from ``(1 - t)`` to ``(1 + t)`` times its nominal one, independently. The sets
are either the box's ``2**n`` *corners* (every parameter at one end: the worst case where each
metric is monotonic in each parameter over the box, which holds for the stiffness and drag
scales over a few per cent), or *Monte Carlo*: ``N`` draws uniform in the box from
``numpy.random.default_rng(seed)``, which also sees the interior. The worst case of each
requirement is its smallest margin over the nominal design and every set; a launch that fails
or that :mod:`slingctl.validity` refuses meets no requirement (margin -1).

Every function takes and returns plain data (dicts of parameter values, requirement texts,
lists of dicts), so any evaluation can reuse them: :func:`worst_cases` launches the sets through
:func:`slingctl.sweep.run_sweep` (any executor) unless given its own ``evaluate``.

>>> from slingctl.tolerance import worst_case                        # doctest: +SKIP
>>> design = {"radial.stiffnessScale": 1.52, "tension.stiffnessScale": 1.18,
...           "web.dragScale": 1.99}
>>> worst_case(design, ["overshoot<10%", "rise<10ms"])["worst"]["overshoot<10%"]["value"]
... # doctest: +SKIP
0.131...
"""

from __future__ import annotations

import itertools
import math
import tempfile
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from .errors import SlingctlError
from .requirements import Requirement, parse_requirement
from .seeds import check_seed

#: Default tolerance of every toleranced parameter, as a fraction of its nominal value.
DEFAULT_TOLERANCE = 0.05
#: Most toleranced parameters of a corner evaluation (``2**12`` = 4,096 corners per design).
MAX_CORNER_PARAMETERS = 12


def perturbations(names: Sequence[str], tolerance: float = DEFAULT_TOLERANCE, *,
                  samples: int = 0, seed: int = 0) -> list[dict]:
    """The multipliers of the toleranced parameters, one dict per set.

    Parameters
    ----------
    names : sequence of str
        The toleranced parameters.
    tolerance : float
        Each multiplier lies from ``1 - tolerance`` to ``1 + tolerance`` (0 <= tolerance < 1).
    samples : int
        0: the ``2**len(names)`` corners (low end first, the last name varying fastest);
        otherwise that many Monte Carlo draws, uniform and independent.
    seed : int
        Seed of the Monte Carlo draws (``numpy.random.default_rng``, 0 to 2**32 - 1); unused
        for corners.

    Returns
    -------
    list of dict
        Name to multiplier.

    Raises
    ------
    SlingctlError
        For no names, a name twice, a tolerance outside [0, 1), a negative sample count, a bad
        seed, or corners of more than :data:`MAX_CORNER_PARAMETERS` parameters.

    Examples
    --------
    >>> perturbations(["a", "b"], 0.05)
    [{'a': 0.95, 'b': 0.95}, {'a': 0.95, 'b': 1.05}, {'a': 1.05, 'b': 0.95}, {'a': 1.05, 'b': 1.05}]
    >>> len(perturbations(["a", "b", "c"], 0.05, samples=64, seed=1))
    64
    """
    names = list(names)
    if not names:
        raise SlingctlError("a tolerance needs at least one parameter to apply to")
    if len(set(names)) != len(names):
        raise SlingctlError(f"a parameter is toleranced twice: {', '.join(names)}")
    if not 0.0 <= tolerance < 1.0:
        raise SlingctlError(f"a tolerance is a fraction of the nominal value from 0 to below 1, "
                            f"not {tolerance:g}")
    if samples < 0:
        raise SlingctlError(f"the number of Monte Carlo samples must be 0 (corners) or more, "
                            f"not {samples}")
    if samples == 0:
        if len(names) > MAX_CORNER_PARAMETERS:
            raise SlingctlError(f"{len(names)} toleranced parameters have 2**{len(names)} "
                                f"corners: tolerance at most {MAX_CORNER_PARAMETERS}, or use "
                                "Monte Carlo samples")
        ends = (1.0 - tolerance, 1.0 + tolerance)
        return [dict(zip(names, corner)) for corner in itertools.product(ends, repeat=len(names))]
    draws = np.random.default_rng(check_seed(seed)).uniform(1.0 - tolerance, 1.0 + tolerance,
                                                (samples, len(names)))
    return [dict(zip(names, row.tolist())) for row in draws]


def describe(names: Sequence[str], tolerance: float = DEFAULT_TOLERANCE, *, samples: int = 0,
             seed: int = 0) -> str:
    """How the worst case is evaluated, in words.

    Examples
    --------
    >>> describe(["web.dragScale", "radial.stiffnessScale"], 0.05)
    '+-5 % on web.dragScale, radial.stiffnessScale: the design and its 4 corners'
    >>> describe(["web.dragScale"], 0.05, samples=64, seed=3)
    '+-5 % on web.dragScale: the design and 64 Monte Carlo sets (uniform, seed 3)'
    """
    sets = (f"its {2 ** len(names)} corners" if samples == 0
            else f"{samples} Monte Carlo sets (uniform, seed {seed})")
    return f"+-{tolerance * 100:g} % on {', '.join(names)}: the design and {sets}"


def check_toleranced(names: Sequence[str], fmu, values: Mapping) -> None:
    """Refuse a toleranced parameter that is not a real parameter of the FMU, or whose value
    (in `values`, else the FMU's start value) is 0: a relative tolerance of 0 is none.

    Raises
    ------
    SlingctlError
        Naming the parameter and what to do instead.
    """
    from .parameters import parse_assignment, settable
    known = settable(Path(fmu))
    for name in names:
        if name not in known:
            parse_assignment(f"{name}=0", Path(fmu))  # raises the message with "did you mean"
        if known[name].type != "Real":
            raise SlingctlError(f"{name} takes {known[name].type.lower()} values: only real "
                                "parameters take a relative tolerance")
        if float(values.get(name, known[name].start or 0.0)) == 0.0:
            raise SlingctlError(f"{name} is 0 in the reference design: a relative tolerance of "
                                "it is none (tolerance a parameter with a nonzero value)")


def _requirements(requirements: Sequence) -> list[Requirement]:
    return [r if isinstance(r, Requirement) else parse_requirement(r) for r in requirements]


def _number(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def summarise(rows: Sequence[Mapping], requirements: Sequence, *, margin: float = 0.0,
              multipliers: Sequence[Mapping] | None = None) -> dict:
    """The worst case of launches: for each requirement, the set with the smallest margin.

    Parameters
    ----------
    rows : sequence of mapping
        One per set, as a sweep row: ``status`` ("ok"), ``valid``, the metric columns.
    requirements : sequence of str or Requirement
        E.g. ``"overshoot<10%"``.
    margin : float
        The margin (relative to each limit) every requirement must hold with for ``met``.
    multipliers : sequence of mapping, optional
        The sets' multipliers, aligned with `rows` (the worst sets are reported by them).

    Returns
    -------
    dict
        ``worst``: requirement text to ``{"metric", "value", "margin", "set", "multipliers"}``
        (``value`` NaN when the worst set's launch is not valid); ``worst_margin``; ``sets``;
        ``invalid`` (sets whose launch failed or is not valid) and the first one's ``note``;
        ``met``: every requirement held with `margin` by every set.

    Examples
    --------
    >>> rows = [{"status": "ok", "valid": True, "overshoot": 0.08},
    ...         {"status": "ok", "valid": True, "overshoot": 0.12}]
    >>> s = summarise(rows, ["overshoot<10%"])
    >>> s["worst"]["overshoot<10%"]["set"], round(s["worst_margin"], 6), s["met"]
    (1, -0.2, False)
    """
    requirements = _requirements(requirements)
    if not rows:
        raise SlingctlError("a worst case needs at least one launch")
    valid = [r.get("status") == "ok" and bool(r.get("valid")) for r in rows]
    worst = {}
    for requirement in requirements:
        values = [_number(row.get(requirement.column)) for row in rows]
        margins = [requirement.margin(v) if ok else -1.0 for v, ok in zip(values, valid)]
        k = int(np.argmin(margins))
        worst[requirement.text] = {
            "metric": requirement.column, "value": values[k] if valid[k] else math.nan,
            "margin": margins[k], "set": k,
            "multipliers": dict(multipliers[k]) if multipliers is not None else None}
    invalid = [k for k, ok in enumerate(valid) if not ok]
    note = "" if not invalid else str(rows[invalid[0]].get("invalid_reason")
                                      or rows[invalid[0]].get("error") or "not valid")
    worst_margin = min(w["margin"] for w in worst.values())
    met = all(r.met(_number(row.get(r.column))) for r in requirements for row in rows)
    return {"worst": worst, "worst_margin": worst_margin, "sets": len(rows),
            "invalid": len(invalid), "note": note,
            "met": bool(met and not invalid and worst_margin >= margin)}


def sweep_evaluator(base="sim1", *, fmu=None, executor=None, workers: int | None = None,
                    progress: bool = False, **options) -> Callable[[list], list]:
    """An ``evaluate`` for :func:`worst_cases`: the sets launched by
    :func:`slingctl.sweep.run_sweep` into a temporary file, their rows read back as dicts in
    the sets' order.

    Parameters
    ----------
    base : str or mapping
        What every set starts from (a preset name or parameter values).
    fmu, executor, workers, progress, options
        As for :func:`slingctl.sweep.run_sweep` (``output_interval``, ``stop_time``...).
    """
    from .sweep import run_sweep

    def evaluate(sets: list) -> list:
        with tempfile.TemporaryDirectory(prefix="slingctl-sweep-") as folder:
            result = run_sweep(sets, output=Path(folder) / "sets.csv", base=base,
                               executor=executor, workers=workers, progress=progress, fmu=fmu,
                               **options)
            return result.to_dataframe().sort_index().to_dict(orient="records")
    return evaluate


def worst_cases(designs: Sequence[Mapping], requirements: Sequence, *,
                tolerance: float = DEFAULT_TOLERANCE, parameters: Sequence[str] | None = None,
                samples: int = 0, seed: int = 0, margin: float = 0.0, base="sim1",
                evaluate: Callable[[list], list] | None = None, **sweep) -> list[dict]:
    """The worst case of each design under the tolerance, all sets launched together.

    Parameters
    ----------
    designs : sequence of mapping
        The nominal designs: parameter name to value (SI), over `base`.
    requirements : sequence of str or Requirement
        E.g. ``["overshoot<10%", "settling_abs<40ms"]``.
    tolerance : float
        Fraction of each toleranced parameter's nominal value (0.05: +-5 %).
    parameters : sequence of str, optional
        The toleranced parameters (default: each design's own). One that a design does not set
        takes its value from `base`.
    samples, seed : int
        0 for the corners, else that many Monte Carlo sets from `seed` (:func:`perturbations`;
        every design gets the same multipliers).
    margin : float
        The margin of ``met`` (:func:`summarise`).
    base : str or mapping
        What every launch starts from (a preset name or parameter values).
    evaluate : callable, optional
        Takes a list of parameter sets (dicts), returns one sweep row (dict) per set; default
        :func:`sweep_evaluator` of `base` and the `sweep` options.
    **sweep
        For the default evaluation: ``fmu``, ``executor``, ``workers``, ``output_interval``...

    Returns
    -------
    list of dict
        Per design, :func:`summarise`'s dict (set 0 is the nominal design, set ``k`` the
        ``k``-th perturbation) with ``nominal`` (the values), ``tolerance``, ``parameters``,
        ``method`` ("corners" or "monte carlo"), ``samples``, ``seed`` (None for corners) and
        ``description`` (:func:`describe`).
    """
    requirements = _requirements(requirements)
    if not designs:
        return []
    names = list(parameters) if parameters else list(designs[0])
    multipliers = [dict.fromkeys(names, 1.0)] + perturbations(names, tolerance, samples=samples,
                                                               seed=seed)
    base_values = _base_values(base, names, designs, sweep.get("fmu"))
    sets = []
    for design in designs:
        nominal = {name: float(design.get(name, base_values.get(name, math.nan)))
                   for name in names}
        sets += [{**design, **{n: nominal[n] * m[n] for n in names}} for m in multipliers]
    rows = (evaluate or sweep_evaluator(base, **sweep))(sets)
    if len(rows) != len(sets):
        raise SlingctlError(f"the evaluation returned {len(rows)} rows for {len(sets)} sets")
    how = {"tolerance": tolerance, "parameters": names,
           "method": "corners" if samples == 0 else "monte carlo", "samples": len(multipliers) - 1,
           "seed": None if samples == 0 else seed,
           "description": describe(names, tolerance, samples=samples, seed=seed)}
    n = len(multipliers)
    return [{**summarise(rows[k * n:(k + 1) * n], requirements, margin=margin,
                         multipliers=multipliers),
             "nominal": {name: sets[k * n][name] for name in names}, **how}
            for k in range(len(designs))]


def _base_values(base, names: Sequence[str], designs: Sequence[Mapping], fmu) -> dict:
    """The values in `base` (else the FMU's start values) of the toleranced `names` some design
    does not set."""
    missing = [n for n in names if any(n not in d for d in designs)]
    if not missing:
        return {}
    from .locate import fmu_path
    from .parameters import resolve, settable
    fmu = fmu_path() if fmu is None else Path(fmu)
    preset, overrides = (base, {}) if isinstance(base, str) else ("sim1", dict(base))
    values, known = resolve(fmu, preset, overrides), settable(fmu)
    unknown = [n for n in missing if n not in known]
    if unknown:
        raise SlingctlError(f"cannot tolerance {', '.join(unknown)}: not a parameter of the FMU "
                            "(`slingctl params` lists them)")
    return {n: float(values.get(n, known[n].start or 0.0)) for n in missing}


def worst_case(design: Mapping, requirements: Sequence, **options) -> dict:
    """:func:`worst_cases` of one design (same options)."""
    return worst_cases([design], requirements, **options)[0]
