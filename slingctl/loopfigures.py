"""Figures of the loop analysis (:mod:`slingctl.loopanalysis`) and of the models' structure
(:mod:`slingctl.structure`): Evans root locus, Nyquist, Nichols, sensitivity, and linear
responses beside the nonlinear launch. Plain functions from data to a
:class:`matplotlib.figure.Figure`, as :mod:`slingctl.controlfigures`.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from .figures import _s_plane_grid

#: Half-width of the Nyquist view around the critical point -1.
NYQUIST_VIEW = 2.5


def _closed(analyses: Sequence) -> list:
    return [a for a in analyses if not a.open]


def _title(ax, text: str) -> None:
    ax.set_title(text, fontsize=9)


def gain_locus_figure(analyses: Sequence, controller_text: str) -> Figure:
    """Evans root locus of ``k L`` per operating point: the closed-loop poles as the gain
    multiple k runs over the analysis's range, L's poles (x) and zeros (o), k = 1 (the
    controller as given, filled dots) and the poles the loop cannot move (grey squares).

    Parameters
    ----------
    analyses : sequence of LoopAnalysis
        Their planes must agree (all continuous or all sampled).
    controller_text : str
        The controller as given, for the title.
    """
    fig = Figure(figsize=(8.5, 6.5), layout="constrained")
    ax = fig.add_subplot()
    shown = _closed(analyses)
    plane = shown[0].plane if shown else "s"
    marks = []
    for k, a in enumerate(shown):
        colour = f"C{k % 10}"
        poles = np.asarray(a.locus_poles, dtype=complex)
        ax.plot(poles.real.ravel(), poles.imag.ravel(), ".", ms=1.5, color=colour,
                label=f"{a.point}")
        unit = poles[int(np.argmin(np.abs(a.locus_gains - 1.0)))]
        ax.plot(unit.real, unit.imag, "o", color=colour, ms=6, mec="black", mew=0.5)
        ax.plot(a.loop_poles.real, a.loop_poles.imag, "x", color=colour, ms=8, mew=1.5)
        ax.plot(a.loop_zeros.real, a.loop_zeros.imag, "o", mfc="none", mec=colour, ms=8)
        ax.plot(a.crossing_poles.real, a.crossing_poles.imag, "+", color="red", ms=10, mew=1.5)
        if plane == "s" and a.unreached.size:
            ax.plot(a.unreached.real, a.unreached.imag, "s", color="0.5", ms=6)
        marks.extend([*a.loop_poles, *a.loop_zeros, *unit, *a.unreached])
    ax.plot([], [], "o", color="0.6", mec="black", mew=0.5, label="k = 1 (the controller)")
    ax.plot([], [], "x", color="0.3", label="open-loop poles of L")
    ax.plot([], [], "o", mfc="none", mec="0.3", label="zeros of L")
    ax.plot([], [], "+", color="red", label="at the gain margin (k = GM)")
    if plane == "s":
        ax.plot([], [], "s", color="0.5", label="not reached by the line (unchanged)")
        marks = np.asarray(marks, dtype=complex)
        radius = 1.3 * float(np.abs(marks[np.isfinite(marks)]).max()) if marks.size else 1.0
        ax.set_xlim(-radius, 0.25 * radius)
        ax.set_ylim(-radius, radius)
        _s_plane_grid(ax, radius)
        ax.set_xlabel("Re s (1/s)")
        ax.set_ylabel("Im s (rad/s)")
    else:
        angles = np.linspace(0.0, 2.0 * math.pi, 361)
        ax.plot(np.cos(angles), np.sin(angles), color="grey", lw=0.8, label="unit circle")
        ax.set_xlim(-1.3, 1.3)
        ax.set_ylim(-1.3, 1.3)
        ax.set_aspect("equal")
        ax.set_xlabel("Re z")
        ax.set_ylabel("Im z")
    ax.legend(fontsize=7, loc="upper left", title="operating point", title_fontsize=7)
    gains = shown[0].locus_gains if shown else np.array([1.0])
    _title(ax, f"Evans root locus of k L, k = {gains.min():g} .. {gains.max():g} x the "
               f"controller {controller_text} (u = -k K y)")
    return fig


def nyquist_figure(analyses: Sequence, controller_text: str) -> Figure:
    """L(j omega) for omega >= 0 (solid) and its mirror (dotted) near the critical point -1,
    with the circle of radius 1/Ms around it (where the curve comes closest)."""
    fig = Figure(figsize=(7.5, 7.0), layout="constrained")
    ax = fig.add_subplot()
    angles = np.linspace(0.0, 2.0 * math.pi, 361)
    for k, a in enumerate(_closed(analyses)):
        colour = f"C{k % 10}"
        L = a.loop
        ax.plot(L.real, L.imag, color=colour, label=f"{a.point}: N = {a.encirclements}, "
                f"P = {a.open_loop_unstable}, Ms = {a.ms:.3g}")
        ax.plot(L.real, -L.imag, color=colour, ls=":")
        r = 1.0 / a.ms
        ax.plot(-1.0 + r * np.cos(angles), r * np.sin(angles), color=colour, lw=0.6, ls="--")
    ax.plot(np.cos(angles), np.sin(angles), color="grey", lw=0.5)
    ax.plot([-1.0], [0.0], "+", color="red", ms=12, mew=2, label="-1")
    ax.set_xlim(-1.0 - NYQUIST_VIEW, -1.0 + NYQUIST_VIEW)
    ax.set_ylim(-NYQUIST_VIEW, NYQUIST_VIEW)
    ax.set_aspect("equal")
    ax.axhline(0.0, color="grey", lw=0.5)
    ax.axvline(0.0, color="grey", lw=0.5)
    ax.set_xlabel("Re L")
    ax.set_ylabel("Im L")
    ax.legend(fontsize=7, loc="lower left")
    _title(ax, f"Nyquist diagram of L, {controller_text} (dashed: distance 1/Ms from -1; "
               "Z = N + P)")
    return fig


def nichols_figure(analyses: Sequence, controller_text: str) -> Figure:
    """|L| (dB) against its phase (deg), with python-control's Nichols grid (closed-loop
    magnitude and phase contours) and the critical point (-180 deg, 0 dB)."""
    import control
    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    ax = fig.add_subplot()
    low, high = -40.0, 40.0
    for k, a in enumerate(_closed(analyses)):
        colour = f"C{k % 10}"
        with np.errstate(divide="ignore"):
            mag = 20.0 * np.log10(np.abs(a.loop))
        phase = np.degrees(np.unwrap(np.angle(a.loop)))
        phase -= 360.0 * math.floor((phase[0] + 180.0) / 360.0)   # start in (-180, 180]
        ax.plot(phase, mag, color=colour, label=f"{a.point}: GM {a.margins.gain_margin_db:.3g} "
                f"dB, PM {a.margins.phase_margin:.3g} deg")
    ax.set_xlim(-360.0, 0.0)
    ax.set_ylim(low, high)
    control.nichols_grid(ax=ax)
    ax.plot([-180.0], [0.0], "+", color="red", ms=12, mew=2)
    ax.set_xlim(-360.0, 0.0)
    ax.set_ylim(low, high)
    ax.set_xlabel("phase of L (deg)")
    ax.set_ylabel("|L| (dB)")
    ax.legend(fontsize=7, loc="upper left")
    _title(ax, f"Nichols chart of L, {controller_text} (grid: closed-loop |T| in dB)")
    return fig


def sensitivity_figure(analyses: Sequence, controller_text: str) -> Figure:
    """|S| and |T| (dB) against frequency per operating point, Ms and Mt marked."""
    fig = Figure(figsize=(8.5, 5.5), layout="constrained")
    ax = fig.add_subplot()
    for k, a in enumerate(_closed(analyses)):
        colour = f"C{k % 10}"
        ax.semilogx(a.omega, 20.0 * np.log10(np.abs(a.sensitivity)), color=colour,
                    label=f"{a.point}: |S|, Ms = {a.ms:.3g} ({20 * math.log10(a.ms):.2f} dB)")
        ax.semilogx(a.omega, 20.0 * np.log10(np.abs(a.complementary)), color=colour, ls="--",
                    label=f"{a.point}: |T|, Mt = {a.mt:.3g} ({20 * math.log10(a.mt):.2f} dB)")
        for value, w in ((a.ms, a.ms_frequency), (a.mt, a.mt_frequency)):
            if w > 0.0:
                ax.plot(w, 20.0 * math.log10(value), "v", color=colour)
        if a.sample_period:
            ax.axvline(math.pi / a.sample_period, color="grey", lw=0.6, ls=":")
    ax.axhline(0.0, color="grey", lw=0.6)
    ax.set_ylim(bottom=-40.0)
    ax.set_xlabel("omega (rad/s)")
    ax.set_ylabel("magnitude (dB)")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=6.5, loc="lower left")
    _title(ax, f"Sensitivity S = 1/(1+L) and complementary sensitivity T = L/(1+L), "
               f"{controller_text}")
    return fig


def responses_figure(launch, predictions: Sequence, steps: Sequence) -> Figure:
    """Left: the nonlinear launch's position.y and, from each snapshot, its linear model's
    initial-condition response; right: the unit-step responses of the pairs per regime.

    Parameters
    ----------
    launch : slingctl.trajectory.Trajectory
        The nonlinear launch.
    predictions : sequence of slingctl.structure.LaunchPrediction
    steps : sequence of (label, time array, response array, note)
        Step responses to draw, each over its final value.
    """
    fig = Figure(figsize=(11.0, 4.8), layout="constrained")
    left, right = fig.subplots(1, 2)
    left.plot(launch.time * 1e3, launch["position.y"] * 1e3, color="black", lw=2.0,
              label="nonlinear launch (FMU)")
    for k, p in enumerate(predictions):
        left.plot(p.time * 1e3, p.position_y * 1e3, color=f"C{k % 10}", ls="--",
                  label=f"linear at {p.point} (from {p.start * 1e3:.2f} ms)")
        left.plot(p.start * 1e3, p.position_y[0] * 1e3, "o", color=f"C{k % 10}", ms=4)
    left.axhline(0.0, color="grey", lw=0.6)
    low, high = np.nanmin(launch["position.y"]), np.nanmax(launch["position.y"])
    span = high - low
    left.set_ylim((low - 0.3 * span) * 1e3, (high + 0.3 * span) * 1e3)
    if predictions:
        left.set_xlim(0.0, 1.5e3 * max(p.time[-1] for p in predictions))
    left.set_xlabel("time (ms)")
    left.set_ylabel("position.y (mm)")
    left.legend(fontsize=6.5, loc="lower right")
    left.grid(alpha=0.3)
    _title(left, "Each regime's linear model (initial-condition response) beside the launch")
    for k, (label, t, y, unit) in enumerate(steps):
        right.plot(t * 1e3, y, color=f"C{k % 10}", label=f"{label} ({unit})")
    right.set_xlabel("time (ms)")
    right.set_ylabel("unit-step response / its final value")
    right.grid(alpha=0.3)
    right.legend(fontsize=6.5)
    _title(right, "Unit-step responses of the minimal realisations")
    return fig
