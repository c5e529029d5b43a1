"""Paper Fig. 4 and 5: Simulations 1 and 2 against the field launch, and their forces.

Both simulations (reference formulation; x0 = -0.45 mm and -1.8 mm) are drawn over the measured
launch as displacement from the release point: y(t), x(t) and the x-y path; and the forces on the
spider over time (radial lines, tension line, web and spider drag; y and x components).

Numbers (``fig45.json``, ``metrics.csv``, ``field_vs_simulations.csv``): the step metrics of each
simulation (final value the rest point) and of the field launch (final value its last sample, in
both conventions of MODEL.md section 5); the RMS distance of each simulated y(t) and x(t) from
the field frames; and the force features the paper quotes for Fig. 4b (the initial combined
radial y-force, "~7.5e-4 N"; the time the tension line becomes taut, "~14-15 ms"; the spider drag
against the web drag, "negligible").
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..fielddata import FieldTrajectory, shared_recording_text
from ..progress import SILENT, Progress
from .field import load_field
from .output import results_folder, save_figure, write_csv, write_json
from .runs import ROW_UNITS, Launcher, metrics_as_field

#: Units of the columns and keys this analysis names (`slingctl.provenance.unit_of`).
UNITS = {**ROW_UNITS, "run": "", "field_x": "m", "field_y": "m", "simulation1_x": "m",
         "simulation1_y": "m", "simulation2_x": "m", "simulation2_y": "m",
         "initial_radial_force_y": "N", "max_radial_force_y": "N", "tension_taut_time": "s",
         "max_web_drag_y": "N", "max_spider_drag_y": "N", "spider_to_web_drag": "1",
         "rms_y_against_field": "m", "rms_x_against_field": "m"}

SIMULATIONS = {"Simulation 1": "sim1", "Simulation 2": "sim2"}
COLOURS = {"field": "black", "Simulation 1": "tab:blue", "Simulation 2": "tab:red"}
#: Force outputs summed over the two radial lines, and the others, by legend label.
FORCE_GROUPS = {"radial lines": ("force.radial1", "force.radial2"),
                "tension line": ("force.tension",), "web drag": ("force.webDrag",),
                "spider drag": ("force.spiderDrag",)}


def _force(trajectory, group: str, axis: str) -> np.ndarray:
    return sum(trajectory[f"{name}.{axis}"] for name in FORCE_GROUPS[group])


def force_features(trajectory) -> dict:
    """The Fig. 4b numbers the paper quotes, from one launch with every output recorded."""
    radial_y = _force(trajectory, "radial lines", "y")
    taut = np.flatnonzero(trajectory["taut.tension"])
    spider = np.max(np.abs(trajectory["force.spiderDrag.y"]))
    web = np.max(np.abs(trajectory["force.webDrag.y"]))
    return {"initial_radial_force_y": float(np.abs(radial_y[0])),
            "max_radial_force_y": float(np.max(np.abs(radial_y))),
            "tension_taut_time": float(trajectory.time[taut[0]]) if taut.size else float("nan"),
            "max_web_drag_y": float(web), "max_spider_drag_y": float(spider),
            "spider_to_web_drag": float(spider / web)}


def field_metrics(field: FieldTrajectory) -> dict:
    """Step metrics of the field launch (final value its last sample), in both conventions."""
    return {convention: metrics_as_field(field.t, field.y, convention)
            for convention in ("on-sample", "interpolated")}


def rms_against_field(trajectory, field: FieldTrajectory, axis: str) -> float:
    """RMS distance (m) of the simulated displacement along `axis` from the field frames."""
    simulated = getattr(trajectory, axis) - getattr(trajectory, axis)[0]
    measured = getattr(field, axis)
    return float(np.sqrt(np.mean((np.interp(field.t, trajectory.time, simulated) - measured)**2)))


def displacement_figure(runs: dict, field: FieldTrajectory) -> Figure:
    """y(t), x(t) and the x-y path from the release, both simulations over the field launch."""
    fig = Figure(figsize=(15, 4.6), layout="constrained")
    ax_y, ax_x, ax_path = fig.subplots(1, 3)
    ax_y.plot(field.t * 1e3, field.y * 1e3, "o", ms=3, color=COLOURS["field"], label="field")
    ax_x.plot(field.t * 1e3, field.x * 1e3, "o", ms=3, color=COLOURS["field"], label="field")
    ax_path.plot(field.x * 1e3, field.y * 1e3, "o-", ms=3, lw=0.6, color=COLOURS["field"],
                 label="field")
    for label, trajectory in runs.items():
        t, x, y = trajectory.time * 1e3, (trajectory.x - trajectory.x[0]) * 1e3, (
            trajectory.y - trajectory.y[0]) * 1e3
        ax_y.plot(t, y, color=COLOURS[label], label=label)
        ax_x.plot(t, x, color=COLOURS[label], label=label)
        shown = t <= field.t[-1] * 1e3
        ax_path.plot(x[shown], y[shown], color=COLOURS[label], label=f"{label} (to 85 ms)")
    ax_y.set(xlabel="time from release (ms)", ylabel="y - y(0) (mm)", title="a  y(t)")
    ax_x.set(xlabel="time from release (ms)", ylabel="x - x(0) (mm)", title="b  x(t)")
    ax_path.set(xlabel="x - x(0) (mm)", ylabel="y - y(0) (mm)", title="c  x-y path")
    for ax in (ax_y, ax_x, ax_path):
        ax.legend(fontsize=8)
    fig.suptitle("Fig. 4/5: Simulations 1 and 2 (reference formulation) against the field launch")
    return fig


def forces_figure(runs: dict) -> Figure:
    """Forces on the spider over time: y (top) and x (bottom) components, one column per run."""
    fig = Figure(figsize=(12, 7), layout="constrained")
    axes = fig.subplots(2, len(runs), sharex=True)
    for j, (label, trajectory) in enumerate(runs.items()):
        t = trajectory.time * 1e3
        for i, axis in enumerate(("y", "x")):
            ax = axes[i, j]
            for group in FORCE_GROUPS:
                ax.plot(t, _force(trajectory, group, axis) * 1e3, label=group)
            ax.axhline(0.0, color="0.6", lw=0.6)
            ax.set(ylabel=f"force along {axis} (mN)", title=f"{label}: {axis} components")
            ax.legend(fontsize=8)
        axes[1, j].set_xlabel("time from release (ms)")
    fig.suptitle("Forces on the spider (radial x-forces as they enter the equation of motion)")
    return fig


def add_arguments(parser) -> None:
    """--field: the measured launch."""
    parser.add_argument("--field", default=None, metavar="PATH",
                        help="field trajectory, .csv or .mat (default: "
                             f"{shared_recording_text()})")


def run(out=None, *, quick: bool = False, fmu=None, field=None,
        progress: Progress = SILENT) -> dict:
    """Simulations 1 and 2 against the field launch; see the module docstring.

    `quick` samples the launches at 0.5 ms instead of 0.1 ms.
    """
    measured = load_field(field)
    folder = results_folder("fig45", out)
    runs, rows, numbers = {}, [], {"field_metrics": field_metrics(measured), "simulations": {}}
    for label, preset in SIMULATIONS.items():
        progress(f"launching {label}")
        with Launcher(preset, fmu=fmu, output_interval=5e-4 if quick else 1e-4) as launcher:
            trajectory = launcher.launch(outputs=None)
            metrics = launcher.metrics(trajectory)
        runs[label] = trajectory
        rows.append({"run": label, **metrics})
        numbers["simulations"][label] = {
            "preset": preset, "metrics": metrics, "forces": force_features(trajectory),
            "rms_y_against_field": rms_against_field(trajectory, measured, "y"),
            "rms_x_against_field": rms_against_field(trajectory, measured, "x")}
    for convention, metrics in numbers["field_metrics"].items():
        rows.append({"run": f"field ({convention}, final value = last sample)", **metrics})
    series = pd.DataFrame({"time": measured.t, "field_x": measured.x, "field_y": measured.y})
    for label, trajectory in runs.items():
        key = label.lower().replace(" ", "")
        for axis in ("x", "y"):
            values = getattr(trajectory, axis)
            series[f"{key}_{axis}"] = np.interp(measured.t, trajectory.time, values - values[0])
    progress("drawing the figures")
    files = [write_csv(pd.DataFrame(rows), folder / "metrics.csv"),
             write_csv(series, folder / "field_vs_simulations.csv"),
             *save_figure(displacement_figure(runs, measured), folder, "fig45_displacement"),
             *save_figure(forces_figure(runs), folder, "fig45_forces")]
    numbers["field"] = str(measured.source)
    files.append(write_json(folder / "fig45.json", numbers))
    headlines = [f"{label}: RMS y error {s['rms_y_against_field'] * 1e3:.2f} mm, overshoot "
                 f"{s['metrics']['overshoot'] * 100:.1f} %, tension taut at "
                 f"{s['forces']['tension_taut_time'] * 1e3:.1f} ms"
                 for label, s in numbers["simulations"].items()]
    return {"folder": str(folder), "files": [str(f) for f in files], "headlines": headlines,
            **numbers}
