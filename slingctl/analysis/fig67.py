"""Paper Fig. 6 and 7: one-at-a-time sweeps of Kr, Kt and Cw about Simulation 2, and its claims.

Each of the three web parameters is multiplied by factors from 0.01 to 100 (log spaced, plus
0.5 and 2, which the paper's Fig. 6 discusses, and Kt = 0, "no tension line") with the others
at Simulation 2's values, in the reference formulation and in the physically consistent one
(MODEL.md section 4, at Simulation 2's release point).  Every launch is read about the rest
point (final value y_eq = 0, MODEL.md section 5); a run that never settles is reported as not
settled, drawn at the horizon with its own marker.

Writes ``sweep.csv`` (one row per launch: multiple, step metrics, shape features, flags),
``fig6`` (displacement curves in body lengths), ``fig7`` (metrics against the multiples),
``claims.json`` and ``claims.md`` (each claim of the paper about these figures against the
sweep: holds or not, with the numbers) and ``summary.json``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from . import claims as claims_module
from ..progress import SILENT, Progress
from .output import (results_folder, save_figure, write_csv, write_json, write_markdown,
                     write_summary)
from .runs import HORIZON, REST_POINT, ROW_UNITS, Launcher
from .shape import shape_features

#: Units of the columns and keys this analysis names (`slingctl.provenance.unit_of`); shape
#: features in body lengths (BL, spider.bodyLength).
UNITS = {**ROW_UNITS, "formulation": "", "parameter": "", "multiple": "1", "multiples": "1",
         "peak_above_bl": "BL", "trough_below_bl": "BL", "first_crossing_time": "s",
         "time_above": "s", "time_below": "s", "crossings_after_peak": "1", "oscillations": "1",
         "max_deviation_after_crossing_bl": "BL", "deviation_before_crossing": "m",
         "runs": "1", "holds": "1", "fails": "1", "not_settled": "1", "passed_an_anchor": "1",
         "not_valid": "1"}

#: The swept web parameters: the paper's symbol and the FMU's scale factor.
SWEPT = {"Kr": "radial.stiffnessScale", "Kt": "tension.stiffnessScale", "Cw": "web.dragScale"}
#: The formulations compared, as (preset, overrides): both at Simulation 2's release point.
FORMULATIONS = {"reference": ("sim2", {}),
                "consistent": ("consistent", {"release.x0": -1.8e-3})}
#: Multiples the paper's Fig. 6 discusses; always in the sweep.
CURVE_MULTIPLES = (0.1, 0.5, 1.0, 2.0, 10.0)


@dataclass(frozen=True)
class Curves:
    """The y(t) of one formulation and parameter, by multiple, with what normalises them."""

    time: np.ndarray
    y: dict
    y0: float
    body_length: float


def multiples(quick: bool = False) -> np.ndarray:
    """The multiples swept: 0.01 to 100, 10 (quick: 2) per decade, plus `CURVE_MULTIPLES`."""
    grid = np.logspace(-2, 2, 9 if quick else 41)
    return np.unique(np.round(np.concatenate([grid, CURVE_MULTIPLES]), 12))


def _deviation_before_crossing(curves: dict, time: np.ndarray) -> dict:
    """Largest |y - y_ref| before the reference run (multiple 1) first reaches the rest point."""
    reference = curves[1.0]
    reached = np.flatnonzero(reference >= REST_POINT)
    end = int(reached[0]) if reached.size else len(time)
    return {m: float(np.max(np.abs(y[:end] - reference[:end]))) for m, y in curves.items()}


def sweep(grid: np.ndarray, fmu=None,
          progress: Progress = SILENT) -> tuple[pd.DataFrame, dict]:
    """Launch every formulation x parameter x multiple.

    Parameters
    ----------
    grid : array of float
        Multiples to sweep (must contain 1); Kt also gets 0.
    fmu : path, optional
        The FMU.
    progress : Progress
        Where the launches are shown (default: nowhere).

    Returns
    -------
    frame : DataFrame
        One row per launch: ``formulation``, ``parameter``, ``multiple``, the metrics of
        `runs.response_row`, the features of `shape.shape_features` and
        ``deviation_before_crossing`` (m, against the multiple-1 run of the same family).
    curves : dict
        ``(formulation, parameter) -> Curves``.
    """
    rows, curves = [], {}
    launches = len(FORMULATIONS) * (len(SWEPT) * len(grid) + 1)  # Kt also at 0
    with progress.bar(launches, "launches") as bar:
        for formulation, (preset, fixed) in FORMULATIONS.items():
            _sweep_formulation(formulation, preset, fixed, grid, fmu, bar, rows, curves)
    return pd.DataFrame(rows), curves


def _sweep_formulation(formulation, preset, fixed, grid, fmu, bar, rows, curves) -> None:
    """The launches of one formulation: its rows appended to `rows`, its curves to `curves`."""
    with Launcher(preset, fixed, fmu, bar=bar) as launcher:
        base = launcher.values()
        y0 = launcher.parameter("release.y0", base)
        body_length = launcher.parameter("spider.bodyLength", base)
        for symbol, name in SWEPT.items():
            family = np.concatenate([[0.0], grid]) if symbol == "Kt" else grid
            ys, family_rows = {}, []
            for m in family:
                row, trajectory = launcher.row({name: float(m)})
                row.pop(name)
                row.update(shape_features(trajectory.time, trajectory.y, REST_POINT,
                                          body_length))
                family_rows.append({"formulation": formulation, "parameter": symbol,
                                    "multiple": float(m), **row})
                ys[float(m)] = trajectory.y
                time = trajectory.time
            deviation = _deviation_before_crossing(ys, time)
            for row in family_rows:
                row["deviation_before_crossing"] = deviation[row["multiple"]]
            rows += family_rows
            curves[(formulation, symbol)] = Curves(time, ys, y0, body_length)


def figure6(curves: dict) -> Figure:
    """Displacement from release in body lengths for the Fig. 6 multiples, per formulation."""
    fig = Figure(figsize=(13, 7), layout="constrained")
    axes = fig.subplots(len(FORMULATIONS), len(SWEPT), sharex=True, sharey=True)
    colours = dict(zip(CURVE_MULTIPLES, ("tab:purple", "tab:blue", "black", "tab:orange",
                                         "tab:red")))
    for i, formulation in enumerate(FORMULATIONS):
        for j, symbol in enumerate(SWEPT):
            ax = axes[i, j]
            family = curves[(formulation, symbol)]
            bl = family.body_length
            equilibrium = (REST_POINT - family.y0) / bl
            shown = ((0.0,) if symbol == "Kt" else ()) + CURVE_MULTIPLES
            for m in shown:
                label = f"{symbol} = 0" if m == 0 else f"{m:g} × {symbol},ss"
                ax.plot(family.time * 1e3, (family.y[m] - family.y0) / bl,
                        color=colours.get(m, "tab:green"),
                        lw=2.0 if m == 1 else 1.2, ls="--" if m == 0 else "-", label=label)
            ax.axhspan(equilibrium - 1, equilibrium + 1, color="0.9", zorder=0)
            ax.axhline(equilibrium, color="0.5", lw=0.8)
            ax.set_title(f"{formulation}: {symbol}")
            ax.legend(fontsize=7, loc="lower right")
            if i == len(FORMULATIONS) - 1:
                ax.set_xlabel("time from release (ms)")
            if j == 0:
                ax.set_ylabel("displacement (BL)")
    fig.suptitle("Fig. 6: displacement from release in body lengths (grey: rest point ± 1 BL)")
    return fig


#: Rows of Fig. 7: column, axis label, factor to the plotted unit.
FIG7_ROWS = (("rise_time", "rise time 10–90 % (ms)", 1e3),
             ("overshoot", "overshoot (%)", 1e2),
             ("peak_time", "peak time (ms)", 1e3),
             ("settling_time_paper", "settling, paper's rule (ms)", 1e3),
             ("settling_time_absolute", "settling, ±1 BL (ms)", 1e3))
STYLES = {"reference": ("tab:red", "o"), "consistent": ("tab:blue", "s")}


def figure7(frame: pd.DataFrame) -> Figure:
    """Metrics against the multiples; undefined times drawn at the horizon with an x."""
    fig = Figure(figsize=(13, 14), layout="constrained")
    axes = fig.subplots(len(FIG7_ROWS), len(SWEPT), sharex=True)
    for j, symbol in enumerate(SWEPT):
        for i, (column, label, factor) in enumerate(FIG7_ROWS):
            ax = axes[i, j]
            for formulation, (colour, marker) in STYLES.items():
                part = frame[(frame.formulation == formulation) & (frame.parameter == symbol)
                             & (frame.multiple > 0)].sort_values("multiple")
                values = part[column].to_numpy() * factor
                ax.plot(part.multiple, values, color=colour, marker=marker, ms=3, lw=1,
                        label=formulation)
                missing = ~np.isfinite(values)
                ax.plot(part.multiple[missing], np.full(missing.sum(), HORIZON * 1e3), "x",
                        color=colour, label=f"{formulation}: undefined (drawn at 200 ms)")
                off = ~part.valid.to_numpy(dtype=bool)
                ax.plot(part.multiple[off], values[off], "o", mfc="none", mec=colour, ms=8,
                        label=f"{formulation}: outside the formulation (past an anchor, "
                              "energy created: slingctl.validity)")
            ax.axvline(1.0, color="0.6", lw=0.8)
            ax.set_xscale("log")
            if i == 0:
                ax.set_title(f"multiple of {symbol},ss")
            if j == 0:
                ax.set_ylabel(label)
            if i == len(FIG7_ROWS) - 1:
                ax.set_xlabel(f"{symbol} / {symbol},ss")
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="outside lower center", ncols=3)
    fig.suptitle("Fig. 7: step metrics about the rest point against the web parameters "
                 "(Simulation 2 base)")
    return fig


def add_arguments(parser) -> None:
    """No options beyond --out, --quick and --fmu."""


def run(out=None, *, quick: bool = False, fmu=None, progress: Progress = SILENT) -> dict:
    """Sweep, draw Fig. 6 and 7, check the paper's claims; see the module docstring."""
    folder = results_folder("fig67", out)
    frame, curves = sweep(multiples(quick), fmu, progress)
    progress("checking the paper's claims, drawing Fig. 6 and 7")
    results = claims_module.evaluate(frame)
    files = [write_csv(frame, folder / "sweep.csv")]
    files += save_figure(figure6(curves), folder, "fig6")
    files += save_figure(figure7(frame), folder, "fig7")
    files.append(write_json(folder / "claims.json", results))
    files.append(write_markdown(folder / "claims.md", claims_module.markdown(results)))
    counts = claims_module.tally(results)
    summary = {"folder": str(folder), "quick": quick, "multiples": multiples(quick),
               "runs": len(frame), "claims": counts,
               "not_settled": int((~frame.settled).sum()),
               "passed_an_anchor": int(frame.left_web.sum()),
               "not_valid": int((~frame.valid.astype(bool)).sum())}
    files.append(folder / "summary.json")
    summary["files"] = [str(f) for f in files]
    write_summary(folder / "summary.json", summary)
    summary["headlines"] = [f"{name}: {n['holds']} hold, {n['fails']} do not hold"
                            for name, n in counts.items()]
    return summary
