"""Figures of a launch: plain functions from data to a :class:`matplotlib.figure.Figure`.

Each builder makes its own ``Figure`` (no pyplot, so no global figure state) and returns it;
:func:`to_png` renders one with the Agg backend.  Displacements are drawn from the release point
(``y - y(0)``, ``x - x(0)``) in mm and times from the release in ms, for the model and for the
field recording alike.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from .fielddata import FieldTrajectory
from .fileio import atomic_path
from .metrics import StepMetrics
from .ownership import figure_metadata
from .trajectory import Trajectory

SIZE = (7.5, 4.2)
MODEL_COLOUR = "tab:blue"
FIELD_COLOUR = "black"
#: Forces on the spider drawn by :func:`forces_figure`, with their legend labels.
FORCES = {"radial1": "radial 1", "radial2": "radial 2", "tension": "tension line",
          "webDrag": "web drag", "spiderDrag": "spider drag"}
#: Damping ratios of the s-plane grid lines.
ZETA_GRID = (0.1, 0.2, 0.4, 0.6, 0.8)
MODE_MARKERS = {"x-like": "x", "y-like": "o", "real": "s"}


def _figure(size=SIZE) -> Figure:
    return Figure(figsize=size, layout="constrained")


def _label(ax, xlabel: str, ylabel: str, title: str, fontsize: float = 8, **legend) -> None:
    """Axis labels, title, a light grid and the legend: the finish every panel shares."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=fontsize, **legend)


def _release_ms(trajectory: Trajectory) -> np.ndarray:
    return (trajectory.time - trajectory.release_time) * 1e3


def _plot_field(ax, horizontal: np.ndarray, vertical: np.ndarray) -> None:
    """The field recording's trace (s or m, drawn in ms or mm) in the style every panel shares."""
    ax.plot(horizontal * 1e3, vertical * 1e3, "o-", color=FIELD_COLOUR, ms=2.5, lw=0.8,
            label="field data")


def response_figure(trajectory: Trajectory, metrics: StepMetrics,
                    field: FieldTrajectory | None = None, *,
                    band: float = 1.75e-3) -> Figure:
    """y(t) from release with the step-response metrics marked, and the field launch over it.

    Parameters
    ----------
    trajectory : Trajectory
        The model launch.
    metrics : StepMetrics
        Its metrics (times from the release); the markers show the 10 % and 90 % crossings,
        the peak, the final value, the settling band and both settling times.
    field : FieldTrajectory, optional
        The measured launch, drawn from its first frame.
    band : float
        Half-width of the settling band drawn about the final value, m (``absolute_band`` of
        the metrics; one body length by default).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _figure()
    ax = fig.add_subplot()
    t = _release_ms(trajectory)
    step_mm = metrics.step * 1e3
    ax.axhspan(step_mm - band * 1e3, step_mm + band * 1e3, color="tab:green", alpha=0.12,
               label=f"settling band +-{band * 1e3:g} mm")
    ax.axhline(step_mm, color="tab:green", lw=0.8, ls="--",
               label=f"final value {step_mm:.2f} mm")
    ax.plot(t, (trajectory.y - trajectory.y[0]) * 1e3, color=MODEL_COLOUR, lw=1.6, label="model")
    if field is not None:
        _plot_field(ax, field.t, field.y)
    rise = [(metrics.rise_start_time, 0.1), (metrics.rise_end_time, 0.9)]
    ax.plot([r[0] * 1e3 for r in rise], [r[1] * step_mm for r in rise], "D", color="tab:orange",
            ms=6, label=f"rise 10-90 %: {metrics.rise_time * 1e3:.2f} ms")
    ax.plot(metrics.peak_time * 1e3, metrics.peak * 1e3, "v", color="tab:red", ms=8,
            label=f"peak {metrics.peak * 1e3:.2f} mm at {metrics.peak_time * 1e3:.2f} ms")
    for value, style, name in ((metrics.settling_time_paper, "-", "paper's rule"),
                               (metrics.settling_time_absolute, ":", "classical")):
        if math.isfinite(value):
            ax.axvline(value * 1e3, color="tab:purple", ls=style, lw=1.0,
                       label=f"settling ({name}) {value * 1e3:.1f} ms")
    _label(ax, "time from release (ms)", "y - y(0) (mm)", "Launch as a step response",
           fontsize=7.5, loc="lower right")
    return fig


def x_figure(trajectory: Trajectory, field: FieldTrajectory | None = None) -> Figure:
    """x(t) from release, model and (if given) field launch.

    Parameters
    ----------
    trajectory : Trajectory
        A launch with every output (times in s, positions in m).
    field : FieldTrajectory, optional
        The measured launch to overlay.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _figure()
    ax = fig.add_subplot()
    ax.plot(_release_ms(trajectory), (trajectory.x - trajectory.x[0]) * 1e3,
            color=MODEL_COLOUR, label="model")
    if field is not None:
        _plot_field(ax, field.t, field.x)
    ax.axhline(-trajectory.x[0] * 1e3, color="tab:green", lw=0.8, ls="--",
               label="rest point (model)")
    _label(ax, "time from release (ms)", "x - x(0) (mm)", "Sideways motion")
    return fig


def path_figure(trajectory: Trajectory, field: FieldTrajectory | None = None) -> Figure:
    """The x-y path from the release point, model and (if given) field launch.

    Parameters
    ----------
    trajectory : Trajectory
        A launch with every output (times in s, positions in m).
    field : FieldTrajectory, optional
        The measured launch to overlay.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _figure()
    ax = fig.add_subplot()
    x0, y0 = trajectory.x[0], trajectory.y[0]
    ax.plot((trajectory.x - x0) * 1e3, (trajectory.y - y0) * 1e3, color=MODEL_COLOUR, lw=1.0,
            label="model")
    if field is not None:
        _plot_field(ax, field.x, field.y)
    ax.plot(0.0, 0.0, "o", color="tab:orange", ms=7, label="release")
    ax.plot(-x0 * 1e3, -y0 * 1e3, "+", color="tab:green", ms=12, mew=2,
            label="rest point (model)")
    _label(ax, "x - x(0) (mm)", "y - y(0) (mm)", "Path in the x-y plane")
    return fig


def forces_figure(trajectory: Trajectory) -> Figure:
    """The forces on the spider over time, x and y components in two panels, mN.

    Parameters
    ----------
    trajectory : Trajectory
        A launch with every output (forces in N, energies in J).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _figure((7.5, 5.6))
    top, bottom = fig.subplots(2, 1, sharex=True)
    t = _release_ms(trajectory)
    for axis, ax in (("x", top), ("y", bottom)):
        for name, label in FORCES.items():
            ax.plot(t, trajectory[f"force.{name}.{axis}"] * 1e3, lw=1.1, label=label)
        ax.set_ylabel(f"F{axis} on the spider (mN)")
        ax.grid(alpha=0.3)
    top.set_title("Forces on the spider")
    top.legend(fontsize=8, ncol=3)
    bottom.set_xlabel("time from release (ms)")
    return fig


def energy_figure(trajectory: Trajectory) -> Figure:
    """Kinetic, elastic and dissipated energy and their sum over time, uJ.

    Parameters
    ----------
    trajectory : Trajectory
        A launch with every output (forces in N, energies in J).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _figure()
    ax = fig.add_subplot()
    t = _release_ms(trajectory)
    parts = {name: trajectory[f"energy.{name}"] * 1e6
             for name in ("kinetic", "elastic", "dissipated")}
    for name, values in parts.items():
        ax.plot(t, values, lw=1.2, label=name)
    ax.plot(t, sum(parts.values()), "k--", lw=1.2, label="sum")
    _label(ax, "time from release (ms)", "energy (uJ)", "Energy balance")
    return fig


def poles_figure(operating_points: Sequence) -> Figure:
    """The s-plane with every operating point's poles, coloured by regime, on a zeta/wn grid.

    Parameters
    ----------
    operating_points : sequence of OperatingPoint
        From :func:`slingctl.linearise.linearise`; each has ``regime`` and ``modes`` (whose
        ``label`` picks the marker and ``poles`` the positions).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _figure((9.5, 5.6))
    ax = fig.add_subplot()
    poles = np.array([p for op in operating_points for m in op.modes for p in m.poles]
                     + [0j])
    radius = 1.15 * float(np.abs(poles).max()) or 1.0
    span = max(0.1 * radius, float(poles.real.max() - poles.real.min()))
    ax.set_xlim(poles.real.min() - 0.3 * span, poles.real.max() + 0.2 * span)
    ax.set_ylim(-radius, radius)
    ax.set_aspect("equal", adjustable="box")  # one scale: zeta rays true, wn circles round
    _s_plane_grid(ax, radius)
    colours = {}
    for op in operating_points:
        colour = colours.setdefault(op.regime, f"C{len(colours) % 10}")
        for mode in op.modes:
            p = np.array(mode.poles)
            ax.plot(p.real, p.imag, MODE_MARKERS.get(mode.label, "o"), color=colour, ms=7,
                    mfc="none" if mode.label == "y-like" else colour, mew=1.5)
    fig.legend(handles=[Line2D([], [], color=c, marker="o", ls="", label=r)
                        for r, c in colours.items()],
               fontsize=7, loc="outside right upper", title="regime", title_fontsize=7.5)
    fig.legend(handles=[Line2D([], [], color="grey", marker=m, ls="", label=label)
                        for label, m in MODE_MARKERS.items()],
               fontsize=7, loc="outside right lower", title="mode", title_fontsize=7.5)
    ax.set_xlabel("Re s (1/s)")
    ax.set_ylabel("Im s (rad/s)")
    ax.set_title("Poles of the linearised web at the operating points")
    return fig


def _s_plane_grid(ax, radius: float) -> None:
    """Constant-zeta rays and constant-wn arcs in the left half-plane, and the axes.

    The axis limits must be set first: each zeta label sits where its ray leaves the view.
    """
    ax.axhline(0.0, color="grey", lw=0.6)
    ax.axvline(0.0, color="grey", lw=0.6)
    left, top = ax.get_xlim()[0], ax.get_ylim()[1]
    for zeta in ZETA_GRID:
        wd = math.sqrt(1.0 - zeta**2)
        for sign in (1.0, -1.0):
            ax.plot([0.0, -zeta * radius], [0.0, sign * wd * radius], color="grey", lw=0.5,
                    ls=":")
        height = min(0.92 * top, 0.95 * left * -wd / zeta) if left < 0 else 0.92 * top
        ax.annotate(f"zeta={zeta:g}", (-zeta / wd * height, height), fontsize=6.5,
                    color="grey", ha="left", va="bottom")
    angles = np.linspace(math.pi / 2, 3 * math.pi / 2, 91)
    for wn in _nice_steps(radius):
        ax.plot(wn * np.cos(angles), wn * np.sin(angles), color="grey", lw=0.5, ls=":")
        ax.annotate(f"wn={wn:g}", (0.0, wn), fontsize=6.5, color="grey", ha="left",
                    va="bottom")


def _nice_steps(radius: float) -> list[float]:
    """About four round values below `radius` (e.g. 100, 200, 300 for 350)."""
    raw = radius / 4.0
    magnitude = 10.0 ** math.floor(math.log10(raw))
    step = min((m * magnitude for m in (1, 2, 5, 10)), key=lambda s: abs(s - raw))
    return [k * step for k in range(1, int(radius / step) + 1) if k * step < radius]


def to_png(fig: Figure, dpi: int = 110) -> bytes:
    """The figure rendered as PNG bytes (Agg).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        Any figure (pyplot or not).
    dpi : int
        Resolution, dots per inch.

    Returns
    -------
    bytes
        The PNG file's content.
    """
    FigureCanvasAgg(fig)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, metadata=figure_metadata("png"))
    return buffer.getvalue()


def write_figure(fig: Figure, path, fmt: str | None = None, dpi: int = 110) -> Path:
    """Write `fig` to the file `path` atomically, marked as slingctl's (:mod:`slingctl.ownership`)
    and without a date, so the same figure is the same bytes.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        Any figure (pyplot or not).
    path : path-like
        The file.
    fmt : str, optional
        png, svg or pdf (default: `path`'s suffix).
    dpi : int
        Resolution of a PNG, dots per inch.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    fmt = (fmt or Path(path).suffix[1:]).lower()
    FigureCanvasAgg(fig)
    with atomic_path(path) as tmp, rc_context({"svg.hashsalt": "slingctl"}):
        fig.savefig(tmp, format=fmt, dpi=dpi, metadata=figure_metadata(fmt))
    return Path(path)
