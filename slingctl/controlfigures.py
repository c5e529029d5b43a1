"""Figures of the control-design toolkit: Bode plots, parameter root loci, feasibility maps and
the launch/halt Pareto front. Plain functions from data to a :class:`matplotlib.figure.Figure`,
as :mod:`slingctl.figures`; :func:`save` writes one atomically."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure

from .fileio import check_figure_path
from .figures import _s_plane_grid, write_figure


def save(fig: Figure, path, dpi: int = 110, outputs=None) -> Path:
    """Write `fig` to `path` (PNG, SVG or PDF by suffix), atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : path-like
        Where to write it (checked by :func:`check_figure_path`).
    dpi : int
        Resolution of a PNG, dots per inch.
    outputs : slingctl.outputs.Outputs, optional
        The outputs of the command, which claimed `path`: the figure is written beside it and
        takes its place when the command ends.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    path = check_figure_path(path)
    if outputs is None:
        return write_figure(fig, path, dpi=dpi)
    with outputs.staged(path) as tmp:
        write_figure(fig, tmp, path.suffix[1:], dpi=dpi)
    return path


def bode_figure(responses: Sequence, title: str = "Frequency response") -> Figure:
    """Magnitude (dB re the output/input units) and phase against frequency, one curve per
    :class:`~slingctl.frequency.PairResponse`, resonance peaks marked.

    Parameters
    ----------
    responses : sequence of PairResponse
        From :func:`slingctl.frequency.pair_response` (frequencies in rad/s).
    title : str
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .frequency import BANDWIDTH_DROP_DB   # python-control: only with a Bode plot
    fig = Figure(figsize=(8.5, 6.0), layout="constrained")
    mag_ax, phase_ax = fig.subplots(2, 1, sharex=True)
    for k, r in enumerate(responses):
        if not np.any(r.magnitude > 0):
            continue
        colour = f"C{k % 10}"
        label = f"{r.point}: {r.input.removeprefix('input.')} -> {r.output}"
        with np.errstate(divide="ignore"):
            mag_ax.semilogx(r.omega, 20 * np.log10(r.magnitude), color=colour, label=label)
        phase_ax.semilogx(r.omega, r.phase_deg, color=colour)
        if math.isfinite(r.peak_frequency) and r.peak_frequency > 0:
            mag_ax.plot(r.peak_frequency, 20 * math.log10(r.peak_gain), "v", color=colour)
        if math.isfinite(r.bandwidth):
            mag_ax.plot(r.bandwidth, 20 * math.log10(abs(r.dc_gain)) + BANDWIDTH_DROP_DB, "|",
                        color=colour, ms=10)
    mag_ax.set_ylabel("magnitude (dB, SI units)")
    phase_ax.set_ylabel("phase (deg)")
    phase_ax.set_xlabel("omega (rad/s)")
    mag_ax.set_title(f"{title} (v: resonance peak, |: -3 dB bandwidth)", fontsize=9)
    mag_ax.legend(fontsize=6.5, loc="lower left")
    for ax in (mag_ax, phase_ax):
        ax.grid(True, which="both", lw=0.3)
    return fig


def root_locus_figure(locus, title: str | None = None) -> Figure:
    """The poles of each operating point as the parameter varies, on a zeta/wn grid.

    Parameters
    ----------
    locus : slingctl.rootlocus.RootLocus
        Poles per point and parameter value; the reference value is marked with a black ring.
    title : str, optional
        The figure's title (default: the parameter's name).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = Figure(figsize=(9.5, 6.0), layout="constrained")
    ax = fig.add_subplot()
    every = np.concatenate([p.ravel() for p in locus.poles.values()])
    every = every[np.isfinite(every)]
    # the view: the reference poles and the crossings with room around them, not the far ends
    marked = np.concatenate([np.asarray(p, dtype=complex).ravel()
                             for p in locus.reference_poles.values()]
                            + [np.asarray(c.poles, dtype=complex) for c in locus.crossings]
                            + [np.zeros(0, complex)])
    radius = 1.1 * float(np.abs(every).max()) if every.size else 1.0
    if marked.size:
        radius = min(radius, 1.6 * float(np.abs(marked).max()))
    beyond = int(np.sum(np.abs(every) > radius))
    every = every[np.abs(every) <= radius]
    low = min(float(every.real.min()), -0.05 * radius) if every.size else -radius
    high = max(float(every.real.max()), 0.0) if every.size else 0.0
    span = high - low
    ax.set_xlim(low - 0.05 * span, high + 0.1 * span)
    ax.set_ylim(-radius, radius)
    ax.set_aspect("equal", adjustable="box")  # one scale: zeta rays true, wn circles round
    _s_plane_grid(ax, radius)
    values = np.asarray(locus.values, dtype=float)
    norm = (LogNorm(values.min(), values.max()) if locus.log and values.min() > 0
            else Normalize(values.min(), values.max()))
    markers = "os^Dvp*hX<>"
    for k, (point, poles) in enumerate(locus.poles.items()):
        colours = np.repeat(values, poles.shape[1])
        flat = poles.ravel()
        keep = np.isfinite(flat)
        scatter = ax.scatter(flat.real[keep], flat.imag[keep], c=colours[keep], cmap="viridis",
                             norm=norm, s=18, marker=markers[k % len(markers)])
        ax.plot([], [], markers[k % len(markers)], color="0.4", label=point)
        reference = locus.reference_poles.get(point)
        if reference is not None:
            ax.plot(reference.real, reference.imag, "o", mfc="none", mec="black", ms=9, mew=1.2)
    labels = []
    for c in locus.crossings:
        if c.kind != "exact":
            continue
        p = np.array(c.poles)
        ax.plot(p.real, p.imag, "x", color="red", ms=8, mew=1.5)
        top = p[np.argmax(p.imag)]
        labels.append(ax.annotate(
            f"zeta={c.level:g} at x{c.multiple:.3g}" if math.isfinite(c.multiple)
            else f"zeta={c.level:g} at {c.value:.3g}", (top.real, top.imag),
            textcoords="offset points", xytext=(6, 2), fontsize=6.5, color="red", ha="left",
            va="center"))
    ax.plot([], [], "x", color="red", label="damping-ratio crossing")
    fig.colorbar(scatter, ax=ax, label=locus.parameter)
    ax.plot([], [], "o", mfc="none", mec="black", label=f"reference ({locus.parameter} = "
            f"{locus.reference_value:g})")
    ax.legend(fontsize=7, loc="upper left", title="operating point (marker)", title_fontsize=7)
    ax.set_xlabel("Re s (1/s)")
    ax.set_ylabel("Im s (rad/s)")
    hidden = f" ({beyond} poles beyond |s| = {radius:.0f} not shown)" if beyond else ""
    ax.set_title((title or f"Root locus of the web's regimes as {locus.parameter} varies")
                 + hidden, fontsize=10)
    _unstack(fig, labels)
    return fig


def _unstack(fig: Figure, labels: list, step: float = 8.0) -> None:
    """Move annotations up, `step` points at a time, until none overlaps an earlier one or
    another text of its axes (crossings of several points at one damping level fall close
    together, and near the grid's labels)."""
    canvas = FigureCanvasAgg(fig)
    canvas.draw()  # the final layout (constrained, colour bar), so the boxes are the shown ones
    renderer = canvas.get_renderer()
    placed = [t.get_window_extent(renderer) for ax in fig.axes for t in ax.texts
              if t not in labels and t.get_text()]
    for label in sorted(labels, key=lambda a: a.xy[1]):
        for _ in range(40):
            box = label.get_window_extent(renderer)
            if not any(box.overlaps(other) for other in placed):
                break
            x, y = label.xyann
            label.xyann = (x, y + step)
        placed.append(label.get_window_extent(renderer))


def feasibility_figure(maps: Sequence, reference: Mapping, answer: Mapping | None) -> Figure:
    """One panel per pair of varied parameters: feasible grid points filled, infeasible ones
    coloured by their worst requirement margin; the reference and the answer marked.

    Parameters
    ----------
    maps : sequence of slingctl.design.FeasibilityMap
    reference, answer : mapping
        Parameter values of the reference and of the design found (None if none).
    """
    fig = Figure(figsize=(4.2 * max(1, len(maps)), 4.2), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, max(1, len(maps))))
    for ax, m in zip(axes, maps):
        x, y = np.meshgrid(m.x_values, m.y_values, indexing="ij")
        worst = np.ma.masked_where(~m.valid, np.clip(m.worst_margin, -1.0, 1.0))
        ax.set_facecolor("0.55")  # invalid launches (slingctl.validity) show through in grey
        mesh = ax.pcolormesh(x, y, worst, cmap="RdYlGn", vmin=-1, vmax=1, shading="nearest")
        ax.contour(x, y, m.worst_margin, levels=[0.0], colors="black", linewidths=1.0)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.plot(reference[m.x_name], reference[m.y_name], "k+", ms=12, mew=2, label="reference")
        if answer is not None:
            ax.plot(answer[m.x_name], answer[m.y_name], "*", color="blue", ms=12,
                    label="nearest feasible")
        ax.set_xlabel(m.x_name)
        ax.set_ylabel(m.y_name)
        others = ", ".join(f"{k} = {v:.3g}" for k, v in m.fixed.items())
        ax.set_title(f"{others}" if others else "", fontsize=7.5)
        ax.legend(fontsize=7, loc="lower right")
    fig.colorbar(mesh, ax=list(axes), label="worst requirement margin (> 0: all met)")
    fig.suptitle("Feasibility of the specification (black line: the boundary; grey: launch not "
                 "valid)", fontsize=10)
    return fig


def pareto_figure(front, x_label: str, y_label: str) -> Figure:
    """Every design of the sweep, its non-dominated front, and the named designs placed on it.

    Parameters
    ----------
    front : slingctl.design.ParetoFront
        The designs, their front and the placed designs.
    x_label, y_label : str
        Axis labels (with units) of the two objectives.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = Figure(figsize=(7.5, 5.2), layout="constrained")
    ax = fig.add_subplot()
    ax.scatter(front.objectives[:, 0] * 1e3, front.objectives[:, 1] * 1e3, s=8, color="0.7",
               label="designs of the sweep")
    order = np.argsort(front.objectives[front.front, 0])
    best = front.objectives[front.front][order]
    ax.plot(best[:, 0] * 1e3, best[:, 1] * 1e3, "o-", color="tab:red", ms=4,
            label="non-dominated (Pareto) front")
    for k, (name, point) in enumerate(front.placed.items()):
        ax.plot(point[0] * 1e3, point[1] * 1e3, "*", ms=13, color=f"C{k}", mec="black",
                label=name)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    ax.set_title("Launch against halt: ultrafast launches and speedy halts", fontsize=10)
    ax.legend(fontsize=7.5)
    ax.grid(True, lw=0.3)
    return fig
