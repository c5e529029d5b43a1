"""Monte Carlo of a closed loop over the web's parameter tolerances.

The loop (an SSP system of the web and the controller, :mod:`slingctl.closedloop`) is
co-simulated in slingctl's master once at its nominal web parameters and once per Monte Carlo
set: each toleranced parameter drawn uniform and independent from ``(1 - t)`` to ``(1 + t)``
times its nominal value (:func:`slingctl.tolerance.perturbations`), the controller as it is.
The sets, their worst case per requirement and the check that every set ran come from
:func:`slingctl.tolerance.worst_case`, with an ``evaluate`` that runs one co-simulation per
set on an executor (this process, a local process pool, or a Dask cluster: any
``concurrent.futures`` executor, as the sweep's). On top of the worst case this module reports
each metric's distribution over the Monte Carlo sets and the share of the sets that meets every
requirement, with its 95 % Wilson interval (scipy's ``binomtest``).

A set counts as run when its co-simulation completes; :mod:`slingctl.validity`'s energy check
does not apply to a loop whose controller drives the line (it feeds energy in), so it is not
made.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
from contextlib import nullcontext
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from . import closedloop as cl
from .errors import SlingctlError
from .progress import SILENT, Progress, advance
from .requirements import Requirement, parse_requirement
from .ssp import System, check_system
from .tolerance import DEFAULT_TOLERANCE, check_toleranced, worst_case

#: Web parameters toleranced by default: the spider's mass, both silks' moduli and the web's
#: drag.
DEFAULT_TOLERANCED = ("spider.mass", "radial.E", "tension.E", "web.dragScale")
#: Requirements checked by default: the closed-loop design target.
DEFAULT_REQUIREMENTS = (f"overshoot<{cl.TARGET_OVERSHOOT:.0%}",)
#: The metrics of a co-simulated set (fields of :class:`slingctl.closedloop.Achieved`).
METRICS = tuple(cl.Achieved.__dataclass_fields__)
#: Quantiles of each metric's distribution.
QUANTILES = (0.05, 0.5, 0.95)


@dataclass(frozen=True)
class LoopRun:
    """One co-simulation of a loop, as plain picklable data for any executor.

    Attributes
    ----------
    web_fmu, controller_fmu : str
        Absolute paths (a Dask worker must see them at these paths).
    web, controller : dict
        The two components' parameter values.
    step, stop_time : float
        Communication step and horizon, s.
    """

    web_fmu: str
    controller_fmu: str
    web: dict
    controller: dict
    step: float
    stop_time: float


def run_loop(run: LoopRun) -> dict:
    """Co-simulate `run`'s loop; its row: ``status`` ("ok" or "failed"), ``valid``, the
    metrics (:data:`METRICS`) or the ``error``."""
    from .master import run_system

    try:
        loop = cl.system(run.web, run.controller, stop_time=run.stop_time,
                         web=Path(run.web_fmu), controller=Path(run.controller_fmu))
        check_system(loop)
        result = run_system(loop, run.step, run.stop_time, cl.RECORD)
        band = float(run.web.get("spider.bodyLength", _start(run.web_fmu, "spider.bodyLength")))
        metrics = cl.achieved(result.time, result["web.position.y"],
                              result["controller.output"], band,
                              sample_period=run.controller.get(
                                  "controller.samplePeriod",
                                  _start(run.controller_fmu, "controller.samplePeriod")),
                              limits=cl.Limits.of(run.controller))
    except SlingctlError as exc:
        return {"status": "failed", "valid": False, "error": str(exc)}
    return {"status": "ok", "valid": True, **asdict(metrics)}


def _start(fmu: str, name: str) -> float:
    from .parameters import settable
    return float(settable(Path(fmu))[name].start)


def _executor(executor, workers: int | None, runs: int):
    """The executor to use and whether to shut it down: `executor` as given (a Dask client
    through its executor), or a new local one (this process for a single run)."""
    from .sweep.executors import InlineExecutor, as_executor, process_pool
    if executor is not None:
        return nullcontext(as_executor(executor))
    return InlineExecutor() if workers is None or runs <= 1 else process_pool(workers)


def co_simulation_evaluator(loop: System, step: float, stop_time: float, *, executor=None,
                            workers: int | None = None, progress: Progress = SILENT):
    """An ``evaluate`` for :func:`slingctl.tolerance.worst_case`: each set of web parameter
    values co-simulated over the loop's web values, with its controller.

    Parameters
    ----------
    loop : System
        The nominal loop (components ``web`` and ``controller``).
    step, stop_time : float
        Communication step and horizon, s.
    executor : concurrent.futures.Executor or distributed.Client, optional
        Where the co-simulations run (not shut down). Default: this process, or a local
        process pool of `workers`.
    workers : int, optional
        Processes of the default pool (none: this process).
    progress : Progress
        Counts the co-simulations on stderr.
    """
    web, controller = loop.component("web"), loop.component("controller")

    def evaluate(sets: list) -> list:
        runs = [LoopRun(str(web.fmu), str(controller.fmu), {**web.parameters, **s},
                        dict(controller.parameters), step, stop_time) for s in sets]
        with _executor(executor, workers, len(runs)) as runner, \
                progress.bar(len(runs), "co-simulations", unit="run") as bar:
            futures = [runner.submit(run_loop, r) for r in runs]
            try:
                for future in cf.as_completed(futures):
                    future.result()
                    advance(bar)
            finally:
                for future in futures:
                    future.cancel()
            return [f.result() for f in futures]
    return evaluate


def check_requirements(requirements: Sequence) -> list[Requirement]:
    """The requirements, parsed; an error for a metric a co-simulated loop does not report."""
    parsed = [r if isinstance(r, Requirement) else parse_requirement(r) for r in requirements]
    known = {"overshoot", "rise", "settling_abs", "settling_rel"}
    for r in parsed:
        if r.column not in METRICS:
            raise SlingctlError(f"the closed loop's Monte Carlo reports {', '.join(sorted(known))}"
                                f", not {r.name} (in '{r.text}')")
    return parsed


def distribution(rows: Sequence[Mapping], metric: str) -> dict:
    """A metric over the rows that ran: count, mean, std, min, max and :data:`QUANTILES`
    (NaN where no row has a finite value; ``missing`` counts those without one).

    Examples
    --------
    >>> d = distribution([{"status": "ok", "overshoot": v} for v in (0.1, 0.2, 0.3)],
    ...                  "overshoot")
    >>> d["count"], round(d["mean"], 6), round(d["q50"], 6), d["missing"]
    (3, 0.2, 0.2, 0)
    """
    values = np.array([float(r.get(metric, math.nan)) for r in rows if r.get("status") == "ok"])
    finite = values[np.isfinite(values)]
    stats = {"count": int(finite.size), "missing": int(len(rows) - finite.size)}
    if finite.size == 0:
        return {**stats, "mean": math.nan, "std": math.nan, "min": math.nan, "max": math.nan,
                **{f"q{round(q * 100):02d}": math.nan for q in QUANTILES}}
    return {**stats, "mean": float(finite.mean()), "std": float(finite.std(ddof=0)),
            "min": float(finite.min()), "max": float(finite.max()),
            **{f"q{round(q * 100):02d}": float(np.quantile(finite, q)) for q in QUANTILES}}


def share_meeting(rows: Sequence[Mapping], requirements: Sequence[Requirement]) -> dict:
    """How many rows ran and meet every requirement, their share and its 95 % Wilson interval.

    Examples
    --------
    >>> rows = [{"status": "ok", "overshoot": v} for v in (0.05, 0.08, 0.12, 0.09)]
    >>> s = share_meeting(rows, [parse_requirement("overshoot<10%")])
    >>> s["meeting"], s["sets"], s["share"]
    (3, 4, 0.75)
    """
    from scipy.stats import binomtest
    meeting = sum(r.get("status") == "ok" and all(q.met(float(r.get(q.column, math.nan)))
                                                  for q in requirements) for r in rows)
    n = len(rows)
    low, high = binomtest(meeting, n).proportion_ci(0.95, method="wilson") if n else (
        math.nan, math.nan)
    return {"meeting": int(meeting), "sets": n, "share": meeting / n if n else math.nan,
            "ci95": [float(low), float(high)]}


def monte_carlo(loop: System, *, samples: int, step: float, stop_time: float,
                requirements: Sequence = DEFAULT_REQUIREMENTS,
                tolerance: float = DEFAULT_TOLERANCE,
                parameters: Sequence[str] = DEFAULT_TOLERANCED, seed: int = 0,
                executor=None, workers: int | None = None,
                progress: Progress = SILENT) -> dict:
    """The loop at its nominal web values and at `samples` Monte Carlo sets.

    Parameters
    ----------
    loop : System
        Components ``web`` and ``controller`` (e.g. :func:`slingctl.closedloop.system`).
    samples : int
        Monte Carlo sets (at least 1).
    step, stop_time : float
        Communication step and horizon, s.
    requirements : sequence of str or Requirement
        What the sets must meet (metrics: overshoot, rise, settling_abs, settling_rel).
    tolerance : float
        Each toleranced parameter from ``(1 - t)`` to ``(1 + t)`` times its nominal value.
    parameters : sequence of str
        The toleranced web parameters (Real, nonzero).
    seed : int
        Seed of the draws.
    executor, workers, progress
        As for :func:`co_simulation_evaluator`.

    Returns
    -------
    dict
        :func:`slingctl.tolerance.worst_case`'s dict (set 0 the nominal loop), with
        ``rows`` (each set's ``multipliers`` and metrics, in the sets' order),
        ``distribution`` (metric to :func:`distribution` over the Monte Carlo sets, the
        nominal left out) and ``share_meeting`` (:func:`share_meeting` of those sets).

    Raises
    ------
    SlingctlError
        For fewer than one sample, an unknown or non-real toleranced parameter, a requirement
        on a metric the loop does not report.
    """
    if samples < 1:
        raise SlingctlError(f"a Monte Carlo needs at least 1 set, not {samples}")
    parsed = check_requirements(requirements)
    web = loop.component("web")
    check_toleranced(parameters, web.fmu, web.parameters)
    sets: list = []
    rows: list = []
    evaluate = co_simulation_evaluator(loop, step, stop_time, executor=executor,
                                       workers=workers, progress=progress)

    def keep(given: list) -> list:
        sets.extend(given)
        rows.extend(evaluate(given))
        return rows

    summary = worst_case({}, parsed, tolerance=tolerance, parameters=list(parameters),
                         samples=samples, seed=seed, base=dict(web.parameters), evaluate=keep,
                         fmu=web.fmu)
    nominal = summary["nominal"]
    drawn = rows[1:]
    return {**summary,
            "rows": [{"set": k, "values": dict(values),
                      "multipliers": {n: values[n] / nominal[n] for n in nominal}, **row}
                     for k, (values, row) in enumerate(zip(sets, rows))],
            "distribution": {m: distribution(drawn, m) for m in METRICS},
            "share_meeting": share_meeting(drawn, parsed)}


#: The histograms of :func:`figure`: (metric, axis label, factor to the shown unit).
HISTOGRAMS = (("overshoot", "overshoot (%)", 1e2),
              ("settling_time_absolute", "settling time, 1 body length (ms)", 1e3))


def figure(result: Mapping):
    """Histograms of the Monte Carlo sets' overshoot and settling time, with the nominal loop
    and the limits of the requirements on them.

    Parameters
    ----------
    result : mapping
        :func:`monte_carlo`'s dict.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .figures import _figure, _label

    fig = _figure((9.0, 3.8))
    axes = fig.subplots(1, len(HISTOGRAMS))
    rows = result["rows"]
    limits = [(r["metric"], parse_requirement(text).limit) for text, r in result["worst"].items()]
    for ax, (metric, label, factor) in zip(axes, HISTOGRAMS):
        values = [row[metric] * factor for row in rows[1:]
                  if row.get("status") == "ok" and math.isfinite(row.get(metric, math.nan))]
        ax.hist(values, bins=max(5, min(30, len(values) // 3)), color="tab:blue", alpha=0.7,
                label=f"{len(values)} Monte Carlo sets")
        nominal = rows[0].get(metric, math.nan)
        if rows[0].get("status") == "ok" and math.isfinite(nominal):
            ax.axvline(nominal * factor, color="black", lw=1.2, label="nominal")
        for column, limit in limits:
            if column == metric:
                ax.axvline(limit * factor, color="tab:red", ls="--", label="requirement")
        _label(ax, label, "sets", "")
    share = result["share_meeting"]
    fig.suptitle(f"{result['description']}\n{share['meeting']} of {share['sets']} Monte Carlo "
                 f"sets meet {', '.join(result['worst'])}", fontsize=9)
    return fig
