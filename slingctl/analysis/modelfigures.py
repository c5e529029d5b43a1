"""Figures of the field analysis: the fits over the recording, the criteria, the profiles."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure


#: Colours of the curves, the selected model's first.
COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:purple", "tab:brown")


def fits_figure(field, fits: dict, keys) -> Figure:
    """x(t) and y(t) of the recording with the candidates `keys` (the selected one first;
    at most five) over it (top), and their residuals (bottom)."""
    fig = Figure(figsize=(13, 7), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    ms = field.t * 1e3
    keys = list(keys)[:len(COLOURS)]
    for j, axis in enumerate(("y", "x")):
        data = getattr(field, axis)
        axes[0, j].plot(ms, data * 1e3, "o", ms=3, color="black", label="field")
        for i, (key, colour) in enumerate(zip(keys, COLOURS)):
            curve = fits[key].displacements[axis]
            label = f"{key} (selected)" if i == 0 else key
            axes[0, j].plot(ms, curve * 1e3, color=colour, lw=2.0 if i == 0 else 1.1,
                            label=label)
            axes[1, j].plot(ms, (data - curve) * 1e3, "o-", ms=2, lw=0.8, color=colour)
        axes[0, j].set(ylabel=f"{axis} - {axis}(first frame) (mm)", title=f"{axis}(t)")
        axes[1, j].set(ylabel="field - model (mm)", xlabel="time from the first frame (ms)")
        axes[1, j].axhline(0.0, color="0.6", lw=0.6)
        axes[0, j].legend(fontsize=8)
    return fig


def criteria_figure(entries: list, baselines: dict, y_limit: float) -> Figure:
    """Per candidate: ΔBIC and ΔAIC (left, symmetric-log axis) and the x and y RMS (right)
    with the no-motion and constant baselines."""
    fig = Figure(figsize=(13, 0.32 * len(entries) + 2), layout="constrained")
    left, right = fig.subplots(1, 2, sharey=True)
    keys = [e["key"] for e in entries]
    rows = np.arange(len(keys))
    for offset, column, colour in ((-0.2, "delta_bic", "tab:red"), (0.2, "delta_aic", "tab:blue")):
        left.barh(rows + offset, [e[column] for e in entries], height=0.4, color=colour,
                  label=column.replace("delta_", "Δ").upper().replace("Δ", "Δ"))
    left.set_xscale("symlog", linthresh=10.0)
    left.set(yticks=rows, yticklabels=keys, xlabel="difference from the best", title="criteria")
    left.invert_yaxis()
    left.legend(fontsize=8)
    for offset, axis, colour in ((-0.2, "x", "tab:purple"), (0.2, "y", "tab:orange")):
        right.barh(rows + offset, [e[f"{axis}_rms"] * 1e3 for e in entries], height=0.4,
                   color=colour, label=f"{axis} RMS")
    right.axvline(baselines["no_motion_x_rms"] * 1e3, color="tab:purple", ls="--", lw=1,
                  label="x: no motion")
    right.axvline(baselines["constant_x_rms"] * 1e3, color="tab:purple", ls=":", lw=1,
                  label="x: constant")
    right.axvline(y_limit * 1e3, color="tab:orange", ls="--", lw=1, label="y: issue's limit")
    right.set(xlabel="RMS residual (mm)", title="fit to the recording")
    right.legend(fontsize=8)
    return fig


def profiles_figure(key: str, profiles: list) -> Figure:
    """The profile deviance of each of a candidate's parameters, with the Gaussian parabola."""
    columns = 3
    rows = max(1, math.ceil(len(profiles) / columns))
    fig = Figure(figsize=(12, 3 * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, columns)).ravel()
    for ax, p in zip(axes, profiles):
        ax.plot(p["values"], p["deviance"], "o-", color="black", label="profile")
        ax.plot(p["values"], p["gaussian_deviance"], "--", color="tab:red", label="Gaussian")
        ax.axhline(1.0, color="0.6", lw=0.6)
        ax.set(title=p["name"], ylabel="deviance")
    for ax in axes[len(profiles):]:
        ax.set_visible(False)
    if profiles:
        axes[0].legend(fontsize=8)
    fig.suptitle(f"profile likelihoods of {key}")
    return fig
