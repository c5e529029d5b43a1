"""Reference versus consistent formulation: how far each artefact of MODEL.md section 4 moves
the metrics, each switched on its own and all together.

The artefacts are the four settings of the ``consistent`` preset (true tension direction, drag
opposing the velocity, signed quadratic drag, kx = 1).  Each variant is launched from Simulation
1 and from Simulation 2 and read about the rest point.  ``formulations.csv`` holds every metric
of every variant and its change from the reference; ``formulations.md`` the same as a table;
``formulations.png/svg`` y(t) and x(t) of the variants.
"""

from __future__ import annotations

import math

import pandas as pd
from matplotlib.figure import Figure

from ..parameters import PRESETS
from ..progress import SILENT, Progress
from .output import (markdown_table, results_folder, save_figure, write_csv, write_markdown,
                     write_summary)
from .runs import ROW_UNITS, Launcher

#: Units of the columns and keys this analysis names (`slingctl.provenance.unit_of`;
#: ``delta_X`` is in the unit of X).
UNITS = {**ROW_UNITS, "base": "", "variant": "", "y_end": "m"}

BASES = {"Simulation 1": "sim1", "Simulation 2": "sim2"}
LABELS = {"formulation.trueTensionDirection": "true tension direction",
          "formulation.dragOpposesVelocity": "drag opposes velocity",
          "formulation.signedQuadraticDrag": "signed quadratic drag",
          "radial.xFactor": "kx = 1"}
#: Columns of the table: name, heading, factor to the shown unit, format.
SHOWN = (("rise_time", "rise (ms)", 1e3, ".2f"), ("peak", "peak (mm)", 1e3, ".2f"),
         ("peak_time", "peak time (ms)", 1e3, ".2f"), ("overshoot", "overshoot (%)", 1e2, ".1f"),
         ("settling_time_absolute", "settling ±1 BL (ms)", 1e3, ".1f"),
         ("settling_time_paper", "settling, paper (ms)", 1e3, ".1f"),
         ("settling_time_relative", "settling 2 % (ms)", 1e3, ".1f"),
         ("x_max", "max abs x (mm)", 1e3, ".2f"), ("y_end", "y at 200 ms (mm)", 1e3, ".3f"))


def variants() -> dict:
    """Variant name -> overrides: the reference, each consistent switch alone, all of them."""
    switches = PRESETS["consistent"]
    return {"reference": {},
            **{LABELS[name]: {name: value} for name, value in switches.items()},
            "all (consistent)": dict(switches)}


def compare(fmu=None, output_interval: float = 2e-4,
            progress: Progress = SILENT) -> tuple[pd.DataFrame, dict]:
    """Launch every variant from every base (the launches shown on `progress`).

    Returns
    -------
    frame : DataFrame
        One row per base and variant: the metrics of `runs.response_row`, ``y_end`` (y at the
        horizon, m) and ``delta_<metric>`` (change from the reference of the same base).
    curves : dict
        ``base -> {variant: Trajectory}``.
    """
    rows, curves = [], {}
    with progress.bar(len(BASES) * len(variants()), "launches") as bar:
        for base, preset in BASES.items():
            curves[base] = {}
            with Launcher(preset, fmu=fmu, output_interval=output_interval,
                          bar=bar) as launcher:
                for name, overrides in variants().items():
                    row, trajectory = launcher.row(overrides)
                    rows.append({"base": base, "variant": name,
                                 **{k: v for k, v in row.items() if k not in overrides},
                                 "y_end": float(trajectory.y[-1])})
                    curves[base][name] = trajectory
    frame = pd.DataFrame(rows)
    for column, *_ in SHOWN:
        reference = frame[frame.variant == "reference"].set_index("base")[column]
        frame[f"delta_{column}"] = frame[column] - frame.base.map(reference)
    return frame, curves


def _cell(value: float, delta: float, factor: float, fmt: str, is_reference: bool) -> str:
    if not math.isfinite(value):
        return "not settled"
    text = f"{value * factor:{fmt}}"
    if is_reference or not math.isfinite(delta):
        return text
    return f"{text} ({delta * factor:+{fmt}})"


def markdown(frame: pd.DataFrame) -> str:
    """The comparison table: each metric with its change from the reference in brackets."""
    header = ["base", "variant"] + [heading for _, heading, _, _ in SHOWN]
    rows = [[r.base, r.variant] + [_cell(r[c], r[f"delta_{c}"], f, fmt, r.variant == "reference")
                                   for c, _, f, fmt in SHOWN] for _, r in frame.iterrows()]
    return ("# Reference versus consistent formulation\n\nEach artefact of MODEL.md section 4 "
            "switched off on its own, then all together; change from the reference in brackets. "
            "Final value: the rest point.\n\n" + markdown_table(header, rows))


def figure(curves: dict) -> Figure:
    """y(t) and x(t) of every variant, one column per base."""
    fig = Figure(figsize=(13, 8), layout="constrained")
    axes = fig.subplots(2, len(curves), sharex=True)
    for j, (base, runs) in enumerate(curves.items()):
        for name, trajectory in runs.items():
            style = {"lw": 2.2, "color": "black"} if name == "reference" else {"lw": 1.1}
            t = trajectory.time * 1e3
            axes[0, j].plot(t, trajectory.y * 1e3, label=name, **style)
            axes[1, j].plot(t, trajectory.x * 1e3, label=name, **style)
        axes[0, j].set(title=f"{base}: y", ylabel="y (mm, rest point 0)")
        axes[1, j].set(title=f"{base}: x", ylabel="x (mm)", xlabel="time from release (ms)")
        axes[0, j].axhline(0.0, color="0.6", lw=0.6)
        axes[0, j].legend(fontsize=7)
    return fig


def add_arguments(parser) -> None:
    """No options beyond --out, --quick and --fmu."""


def run(out=None, *, quick: bool = False, fmu=None, progress: Progress = SILENT) -> dict:
    """Compare the formulations; see the module docstring. `quick` samples at 1 ms."""
    folder = results_folder("formulations", out)
    frame, curves = compare(fmu, output_interval=1e-3 if quick else 2e-4, progress=progress)
    progress("drawing the figure")
    files = [write_csv(frame, folder / "formulations.csv"),
             write_markdown(folder / "formulations.md", markdown(frame)),
             *save_figure(figure(curves), folder, "formulations")]
    every = frame[frame.variant == "all (consistent)"]
    headlines = [f"{r.base}: consistent overshoot {r.overshoot * 100:.1f} % "
                 f"({r.delta_overshoot * 100:+.1f} points)" for _, r in every.iterrows()]
    summary = {"folder": str(folder), "quick": quick, "variants": variants(),
               "rows": frame.to_dict(orient="records")}
    files.append(write_summary(folder / "formulations.json", summary))
    return {**summary, "files": [str(f) for f in files], "headlines": headlines}
