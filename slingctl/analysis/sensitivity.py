"""Global sensitivity of the launch metrics: Sobol first-order and total indices.

Factors (`FACTORS`, each with the reason for its range): the two silk moduli (Kr and Kt are
proportional to them), the web drag through its scale factor, and the release point x0, y0.
The outputs are the step metrics about the rest point (MODEL.md section 5): 10-90 % rise time,
peak, peak time, overshoot and both settling times.

Runs whose settling time does not exist (the response never settles within the horizon, or
never reaches 90 %) cannot enter a variance decomposition as NaN.  They are handled explicitly:
the value is capped at the horizon (200 ms) and the run flagged (``<metric>_capped`` in
``runs.csv``); the summary gives the fraction capped per metric, so an index dominated by
capping can be read as such.

The launches run through `slingctl.sweep.run_sweep` (rows in ``runs.csv``).  Indices are
computed at every base size N, 2N, 4N, ... up to the largest from prefixes of one sample
(``convergence.csv``; figure ``convergence``); ``indices.csv``/``.md`` and the figure
``indices`` hold those at the largest size, with 95 % bootstrap confidence intervals.
"""

from __future__ import annotations

import concurrent.futures as cf
import math

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..errors import SlingctlError
from ..locate import fmu_path
from ..modeldesc import variables
from ..progress import SILENT, Progress
from ..provenance import unit_of
from ..seeds import seed_type
from ..sweep import run_sweep
from . import sobol
from .output import (markdown_table, results_folder, save_figure, write_csv, write_markdown,
                     write_summary)
from .runs import HORIZON

FACTORS = (
    sobol.Factor("Er", "radial.E", 1e9, 10e9, log=True, reason=(
        "radial silk Young's modulus: the paper's literature range for major-ampullate silk, "
        "1-10 GPa (strain rate, humidity, temperature); Kr is proportional to it. Log-uniform: "
        "the range spans a decade")),
    sobol.Factor("Et", "tension.E", 1e9, 10e9, log=True, reason=(
        "tension-line Young's modulus: the same 1-10 GPa range; Kt is proportional to it")),
    sobol.Factor("Cw", "web.dragScale", 0.1, 2.0, log=True, reason=(
        "web drag as a multiple of the reference Cw: from the paper's own slender-body Stokes "
        "drag with its 1/ln(L/D) factor (ln(45 mm / 1 um) = 10.7, i.e. 0.09 x; the reference "
        "omits the factor) to twice the reference for web area the lumped model leaves out. "
        "Through the air viscosity instead, Cw would move only +-5 % (1.75-1.95e-5 Pa s over "
        "0-40 C): the uncertainty is in the drag model, not in mu")),
    sobol.Factor("x0", "release.x0", -2.0e-3, 0.0, reason=(
        "release offset across the web, m: from the 1-D case (0) past Simulation 2 (-1.8 mm; "
        "Table 1 -1.85 mm); the field x-excursions reach +-1.1 mm. The geometry is mirror "
        "symmetric in x, so one sign suffices")),
    sobol.Factor("y0", "release.y0", -15e-3, -10e-3, reason=(
        "release height, m: the paper's launches travel 10-15 mm along y (n = 5)")),
)
OUTPUTS = ("rise_time", "peak", "peak_time", "overshoot", "settling_time_absolute",
           "settling_time_paper")
#: Outputs that do not exist for some runs: capped at the horizon.
CAPPED = ("rise_time", "settling_time_absolute", "settling_time_paper")
#: Units of the columns and keys this analysis names (`slingctl.provenance.unit_of`; Sobol
#: indices are fractions of the variance, ``X_conf`` is in the unit of X).
UNITS = {**sobol.INDEX_UNITS, "n": "1", "runs": "1", "sizes": "1", "n_max": "1", "levels": "1",
         "launches": "1", "confidence": "1", "capped_value": "s", "capped_fraction": "1",
         "converged_if_change_below": "1", "change_S1": "1", "change_ST": "1",
         "widest_S1_conf": "1", "widest_ST_conf": "1"}
FORMULATIONS = {"reference": "sim1", "consistent": "consistent"}
#: Indices count as converged when none moves more than this between the two largest sizes.
CONVERGED = 0.05


def sizes(n_max: int, levels: int) -> list[int]:
    """Base sample sizes n_max / 2**(levels-1), ..., n_max / 2, n_max."""
    if levels < 2:
        raise SlingctlError(f"the convergence check needs at least 2 sample sizes, not {levels}")
    if n_max >> (levels - 1) < 2:
        raise SlingctlError(f"n_max = {n_max} is too small for {levels} sizes")
    return [n_max >> k for k in range(levels - 1, -1, -1)]


def capped_outputs(frame: pd.DataFrame) -> tuple[dict, dict]:
    """The outputs with undefined values capped at the horizon, and the capped fractions.

    Returns
    -------
    outputs : dict of str to ndarray
    capped : dict of str to ndarray of bool
        Which runs were capped, per capped output.
    """
    failed = frame[frame.status != "ok"]
    if len(failed):
        raise SlingctlError(f"{len(failed)} launches failed, e.g.: {failed.error.iloc[0]}")
    outputs, capped = {}, {}
    for name in OUTPUTS:
        values = frame[name].to_numpy(dtype=float)
        if name in CAPPED:
            capped[name] = ~np.isfinite(values)
            values = np.where(capped[name], HORIZON, values)
        outputs[name] = values
    return outputs, capped


def launch_sample(points: np.ndarray, path, formulation: str, fmu, workers: int,
                  progress: Progress = SILENT) -> pd.DataFrame:
    """Run the sample through the sweep runner (its bar on `progress`); rows in sample order."""
    executor = cf.ThreadPoolExecutor(max_workers=1) if workers == 1 else None
    try:
        result = run_sweep(sobol.parameter_sets(FACTORS, points), output=path,
                           base=FORMULATIONS[formulation], executor=executor, workers=workers,
                           overwrite=True, progress=progress.shown, stop_time=HORIZON, fmu=fmu)
    finally:
        if executor is not None:
            executor.shutdown()
    return result.to_dataframe().sort_index()


def indices_figure(table: pd.DataFrame) -> Figure:
    """Bar chart of S1 and ST with their confidence intervals, one panel per output."""
    fig = Figure(figsize=(14, 7), layout="constrained")
    axes = fig.subplots(2, math.ceil(len(OUTPUTS) / 2), sharey=True).ravel()
    names = [f.name for f in FACTORS]
    x = np.arange(len(names))
    for ax, output in zip(axes, OUTPUTS):
        part = table[table.output == output].set_index("factor").loc[names]
        ax.bar(x - 0.2, part.S1, 0.4, yerr=part.S1_conf, capsize=3, label="first order S1")
        ax.bar(x + 0.2, part.ST, 0.4, yerr=part.ST_conf, capsize=3, label="total ST")
        ax.set_xticks(x, names)
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_title(output)
    axes[0].legend(fontsize=8)
    axes[0].set_ylabel("Sobol index (95 % CI)")
    return fig


def convergence_figure(history: pd.DataFrame) -> Figure:
    """Total indices against the base sample size, with their confidence bands."""
    fig = Figure(figsize=(14, 7), layout="constrained")
    axes = fig.subplots(2, math.ceil(len(OUTPUTS) / 2), sharex=True, sharey=True).ravel()
    for ax, output in zip(axes, OUTPUTS):
        for factor in (f.name for f in FACTORS):
            part = history[(history.output == output) & (history.factor == factor)]
            line, = ax.plot(part.n, part.ST, marker="o", ms=3, label=factor)
            ax.fill_between(part.n, part.ST - part.ST_conf, part.ST + part.ST_conf,
                            color=line.get_color(), alpha=0.15)
        ax.set_xscale("log", base=2)
        ax.set_title(f"{output}: ST")
        ax.set_xlabel("base sample size N")
    axes[0].legend(fontsize=8)
    return fig


def markdown(table: pd.DataFrame, fractions: dict, n: int, runs: int) -> str:
    """The indices at the largest size as a Markdown table, factors' ranges first."""
    factor_rows = [[f.name, f.parameter, f"{f.low:g}", f"{f.high:g}",
                    "log-uniform" if f.log else "uniform", f.reason] for f in FACTORS]
    rows = [[r.output, r.factor, f"{r.S1:.3f} ± {r.S1_conf:.3f}", f"{r.ST:.3f} ± {r.ST_conf:.3f}"]
            for r in table.itertuples()]
    capped = "; ".join(f"{k}: {v:.1%}" for k, v in fractions.items())
    return ("# Sobol indices of the launch metrics\n\n"
            + markdown_table(["factor", "parameter", "low", "high", "sampling", "why"],
                             factor_rows)
            + f"\nBase sample N = {n} ({runs} launches). Undefined values capped at the "
            f"{HORIZON * 1e3:.0f} ms horizon: {capped}.\n\n"
            + markdown_table(["output", "factor", "S1 (95 % CI)", "ST (95 % CI)"], rows))


def add_arguments(parser) -> None:
    """--n-max, --levels, --seed, --workers, --formulation."""
    parser.add_argument("--n-max", type=int, default=None,
                        help="largest base sample size, a power of 2 (default 4096; quick 64)")
    parser.add_argument("--levels", type=int, default=None,
                        help="sample sizes in the convergence check (default 5; quick 3)")
    parser.add_argument("--seed", type=seed_type, default=1,
                        help="seed of the sample and of the bootstrap (default 1)")
    parser.add_argument("--workers", type=int, default=1,
                        help="launch processes (default 1: in this process)")
    parser.add_argument("--formulation", choices=list(FORMULATIONS), default="reference",
                        help="model formulation (default: reference)")


def run(out=None, *, quick: bool = False, fmu=None, n_max: int | None = None,
        levels: int | None = None, seed: int = 1, workers: int = 1,
        formulation: str = "reference", progress: Progress = SILENT) -> dict:
    """Sobol indices with a convergence check; see the module docstring."""
    if workers < 1:
        raise SlingctlError(f"the number of workers must be at least 1, not {workers}")
    steps = sizes(n_max or (64 if quick else 4096), levels or (3 if quick else 5))
    points = sobol.sample(FACTORS, steps[-1], seed)
    folder = results_folder("sensitivity", out)
    progress(f"launching the Saltelli sample: {len(points)} launches")
    frame = launch_sample(points, folder / "runs.csv", formulation, fmu, workers, progress)
    outputs, capped = capped_outputs(frame)
    progress(f"Sobol indices at {len(steps)} sample sizes (bootstrap intervals)")
    history = sobol.convergence(FACTORS, outputs, steps, seed)
    table = history[history.n == steps[-1]].drop(columns=["n", "runs"])
    change = sobol.largest_change(history)
    change["converged"] = (change.change_S1 <= CONVERGED) & (change.change_ST <= CONVERGED)
    fractions = {k: float(v.mean()) for k, v in capped.items()}
    flagged = frame.assign(**{f"{k}_capped": v for k, v in capped.items()}).reset_index()
    runs = len(points)
    caveat = caveats(quick, steps[-1], change)
    progress("drawing the figures")
    files = [write_csv(flagged, folder / "runs.csv"), write_csv(history, folder / "convergence.csv"),
             write_csv(table, folder / "indices.csv"),
             write_markdown(folder / "indices.md", (f"> {caveat}\n\n" if caveat else "")
                            + markdown(table, fractions, steps[-1], runs)),
             *save_figure(indices_figure(table), folder, "indices"),
             *save_figure(convergence_figure(history), folder, "convergence")]
    declared = variables(fmu or fmu_path())
    factor_units = [unit_of(f.parameter, declared) for f in FACTORS]
    summary = {"folder": str(folder), "formulation": formulation, "sizes": steps,
               "launches": runs, "seed": seed, "confidence": sobol.CONFIDENCE,
               "factors": [{**vars(f), "unit": unit} for f, unit in zip(FACTORS, factor_units)],
               "capped_fraction": fractions,
               "capped_value": HORIZON, "converged_if_change_below": CONVERGED,
               "indices": table.to_dict(orient="records"),
               "convergence": change.reset_index().to_dict(orient="records"),
               "quick": quick, "caveat": caveat}
    files.append(write_summary(folder / "sensitivity.json", summary))
    top = table.loc[table.groupby("output").ST.idxmax()]
    headlines = [f"{r.output}: largest ST {r.factor} = {r.ST:.2f} ± {r.ST_conf:.2f}"
                 + ("" if change.converged[r.output] else " (not converged)")
                 for r in top.itertuples()]
    headlines.append("capped at the horizon (never reached 90 % or never settled): "
                     + ", ".join(f"{k} {100 * v:.1f} %" for k, v in fractions.items()))
    return {**summary, "files": [str(f) for f in files],
            "headlines": ([caveat] if caveat else []) + headlines}


def caveats(quick: bool, n: int, change: pd.DataFrame) -> str:
    """What makes the indices no numbers to use: a quick run, or outputs not converged ("")."""
    moving = [output for output, converged in change.converged.items() if not converged]
    if quick:
        return (f"QUICK RUN (N = {n}): a smoke test of the pipeline; these indices are not "
                "converged and not meaningful (intervals as wide as the indices): run without "
                "--quick for numbers")
    if moving:
        return (f"not converged at N = {n} (an index moved by more than {CONVERGED:g} between "
                f"the two largest sizes): {', '.join(moving)}; raise --n-max")
    return ""
