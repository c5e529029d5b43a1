"""Plotly figures of a launch: plain functions, a :class:`~slingctl.dashboard.run.Run` in, a
figure out.

A figure is a plotly figure dict, ``{"data": [...], "layout": {...}}``: what plotly.js draws,
and what Dash, ``plotly.io.write_image`` and ``plotly.io.to_html`` take as is. It is built
without plotly's object validation, which would cost a quarter of a second per redraw;
``plotly.graph_objects.Figure(fig)`` makes an object of it, e.g. in a notebook::

    import plotly.graph_objects as go
    from slingctl import Simulator
    from slingctl.dashboard import analyse, view_figures
    sim = Simulator()
    run = analyse(sim, sim.resolve("sim2"))
    go.Figure(view_figures(run)["response"]).show()

Every trace carries ``meta = {"kind": ..., "run": ...}`` (``run`` is ``"current"``,
``"pinned"`` or ``"field"``) so that tests and scripts find it without relying on its name.
Times are from the release in ms; displacements are from the release point in mm.
"""

from __future__ import annotations

import math

import numpy as np

from ..linearise import regime_label
from .run import RISE_LIMITS, FieldRun, Run

MM = 1e3  # m to mm
MS = 1e3  # s to ms
MN = 1e3  # N to mN
UJ = 1e6  # J to µJ
CURRENT, PINNED, FIELD = "current", "pinned", "field"
LINE = {CURRENT: {"color": "#1f77b4", "width": 2.5},
        PINNED: {"color": "#7f7f7f", "width": 2, "dash": "dash"}}
FIELD_MARKER = {"color": "#d62728", "size": 5}
HEIGHT = 420
GRID_COLOUR = "#e6e6e6"
_AXIS = {"gridcolor": GRID_COLOUR, "zeroline": False, "showline": True, "linecolor": "#888888",
         "ticks": "outside", "automargin": True}
#: A small explicit template: plotly.js and plotly.py draw the figure alike.
TEMPLATE = {"layout": {"paper_bgcolor": "white", "plot_bgcolor": "white",
                       "font": {"family": "Arial, sans-serif", "size": 12},
                       "xaxis": _AXIS, "yaxis": _AXIS, "hovermode": "closest"}}
#: Damping-ratio rays and the number of natural-frequency circles of the s-plane grid.
ZETA_GRID = (0.1, 0.2, 0.3, 0.5, 0.7, 0.9)
WN_CIRCLES = 4
#: The forces on the spider, each the sum of these FMU outputs (``<name>.x`` and ``<name>.y``).
FORCES = (("radial lines", ("force.radial1", "force.radial2")),
          ("tension line", ("force.tension",)),
          ("web drag", ("force.webDrag",)),
          ("spider drag", ("force.spiderDrag",)))
ENERGIES = (("kinetic", "energy.kinetic"), ("elastic", "energy.elastic"),
            ("dissipated", "energy.dissipated"))
PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
           "#bcbd22", "#17becf")
#: One colour per regime: every set of taut (+1) and slack (-1) lines, and the rest point (0).
REGIME_COLOURS = {regime_label(signs): colour for signs, colour in zip(
    [(r1, r2, t) for t in (-1, 1) for r1 in (1, -1) for r2 in (1, -1)] + [(0, 0, 0)], PALETTE)}
OTHER_REGIME_COLOUR = "#444444"
POLE_SYMBOLS = ("x", "cross", "diamond", "star", "triangle-up", "square", "hexagon",
                "triangle-down", "pentagon", "bowtie")


def time_ms(run: Run) -> np.ndarray:
    """Sample times from the release, ms."""
    return (run.trajectory.time - run.trajectory.release_time) * MS


def displacement_mm(run: Run, axis: str) -> np.ndarray:
    """Displacement along ``"x"`` or ``"y"`` from the release point, mm."""
    position = run.trajectory[f"position.{axis}"]
    return (position - position[0]) * MM


def _figure(data: list, title: str, height: int = HEIGHT, legend_columns: int = 2,
            **layout) -> dict:
    # the legend goes below the x-axis title, about 75 px under the plot area
    legend = {"orientation": "h", "yanchor": "top", "y": -75 / (height - 90), "x": 0,
              "entrywidth": 1.0 / legend_columns, "entrywidthmode": "fraction",
              "font": {"size": 11}}
    base = {"title": {"text": title, "x": 0.02}, "height": height, "template": TEMPLATE,
            "margin": {"l": 60, "r": 60, "t": 50, "b": 40}, "uirevision": "keep",
            "legend": legend}
    return {"data": data, "layout": {**base, **layout}}


def _scatter(x, y, name: str, kind: str, which: str, **style) -> dict:
    return {"type": "scatter", "x": np.asarray(x), "y": np.asarray(y), "name": name,
            "meta": {"kind": kind, "run": which}, **style}


def _run_lines(run: Run, which: str, name: str, kind: str, axes: dict | None = None) -> dict:
    """x(t), y(t) (``kind`` "x" or "y") or the path ("path") of a run as a line trace."""
    x = displacement_mm(run, "x") if kind == "path" else time_ms(run)
    y = displacement_mm(run, "y" if kind == "path" else kind)
    return _scatter(x, y, name, kind, which, mode="lines", line=LINE[which], **(axes or {}))


def _field_name(field: FieldRun) -> str:
    return f"field ({field.record.source.stem})"


def response_figure(run: Run, *, field: FieldRun | None = None,
                    pinned: Run | None = None) -> dict:
    """y(t) from the release in mm (left axis) and body lengths (right), with the metrics.

    Parameters
    ----------
    run : Run
        The launch; its step metrics are drawn: the 10 % and 90 % rise points, the peak, the
        final value, the settling band of +-1 body length, the classical settling time (+-1 BL)
        and the paper's settling extremum.
    field : FieldRun, optional
        A measured launch to overlay (markers).
    pinned : Run, optional
        A pinned launch to overlay (dashed grey).

    Returns
    -------
    dict
        A plotly figure.
    """
    data = []
    if pinned is not None:
        data.append(_run_lines(pinned, PINNED, "pinned run", "y"))
    if field is not None:
        record = field.record
        data.append(_scatter(record.t * MS, record.y * MM, _field_name(field), "y", FIELD,
                             mode="markers", marker=FIELD_MARKER))
    data.append(_run_lines(run, CURRENT, "this run", "y"))
    data += _metric_markers(run)
    bl = run.body_length * MM
    step = run.metrics.step * MM
    low, high = _padded(np.concatenate([np.asarray(t["y"], float) for t in data]
                                       + [[step - bl, step + bl]]))
    # an invisible point on the right axis, so that plotly.js draws that axis
    data.append(_scatter([0.0], [0.0], "", "axis", CURRENT, yaxis="y2", mode="markers",
                         showlegend=False, hoverinfo="skip", marker={"opacity": 0}))
    band = {"type": "rect", "xref": "paper", "x0": 0, "x1": 1, "yref": "y", "y0": step - bl,
            "y1": step + bl, "fillcolor": "#2ca02c", "opacity": 0.12, "line": {"width": 0},
            "layer": "below", "name": "band ±1 BL", "showlegend": True}
    final = {"type": "line", "xref": "paper", "x0": 0, "x1": 1, "yref": "y", "y0": step,
             "y1": step, "line": {"color": "#2ca02c", "dash": "dot", "width": 1},
             "name": "final value", "showlegend": True}
    return _figure(
        data, "Launch as a step response: y(t)", shapes=[band, final],
        xaxis={"title": {"text": "time from release (ms)"}},
        yaxis={"title": {"text": "y − y0 (mm)"}, "range": [low, high]},
        yaxis2={"title": {"text": f"body lengths (BL = {bl:g} mm)"}, "overlaying": "y",
                "side": "right", "range": [low / bl, high / bl], "showgrid": False,
                "tickmode": "linear", "tick0": 0, "dtick": _nice_step((high - low) / bl / 8)})


def _padded(values: np.ndarray, fraction: float = 0.05) -> tuple[float, float]:
    low, high = float(np.min(values)), float(np.max(values))
    pad = fraction * (high - low or 1.0)
    return low - pad, high + pad


def _metric_markers(run: Run) -> list[dict]:
    m, step, bl = run.metrics, run.metrics.step * MM, run.body_length * MM
    markers = []
    if math.isfinite(m.rise_time):
        low, high = RISE_LIMITS
        markers.append(_scatter(
            [m.rise_start_time * MS, m.rise_end_time * MS], [low * step, high * step],
            f"rise {low:.0%}–{high:.0%} {m.rise_time * MS:.2f} ms", "rise", CURRENT,
            mode="markers+lines", line={"color": "#9467bd", "width": 1},
            marker={"size": 9, "symbol": "diamond", "color": "#9467bd"}))
    markers.append(_scatter(
        [m.peak_time * MS], [m.peak * MM],
        f"peak {m.peak * MM:.2f} mm, overshoot {m.overshoot:.1%}",
        "peak", CURRENT, mode="markers",
        marker={"size": 12, "symbol": "triangle-down", "color": "#ff7f0e"}))
    if math.isfinite(m.settling_time_absolute):
        t = m.settling_time_absolute * MS
        markers.append(_scatter([t, t], [step - bl, step + bl],
                                f"settled (±1 BL) {t:.1f} ms", "settling", CURRENT,
                                mode="lines", line={"color": "#2ca02c", "width": 3}))
    if math.isfinite(m.settling_time_paper):
        t = m.settling_time_paper * MS
        markers.append(_scatter(
            [t], [np.interp(t, time_ms(run), displacement_mm(run, "y"))],
            f"paper's settling {t:.1f} ms", "settling_paper", CURRENT,
            mode="markers", marker={"size": 11, "symbol": "circle-open", "color": "#2ca02c",
                                    "line": {"width": 2}}))
    return markers


def path_figure(run: Run, *, field: FieldRun | None = None,
                pinned: Run | None = None) -> dict:
    """x(t) and the path in the x–y plane, from the release point, mm.

    Parameters
    ----------
    run : Run
        The launch.
    field : FieldRun, optional
        A measured launch to overlay.
    pinned : Run, optional
        A pinned launch to overlay.

    Returns
    -------
    dict
        A plotly figure of two panels: x(t) on the left, y against x on the right with the
        rest point marked.
    """
    right = {"xaxis": "x2", "yaxis": "y2"}
    data = []
    for which, r, name in ((PINNED, pinned, "pinned run"), (CURRENT, run, "this run")):
        if r is not None:
            data += [_run_lines(r, which, name, "x"),
                     _run_lines(r, which, name, "path", {**right, "showlegend": False})]
    if field is not None:
        record = field.record
        data += [_scatter(record.t * MS, record.x * MM, _field_name(field), "x", FIELD,
                          mode="markers", marker=FIELD_MARKER),
                 _scatter(record.x * MM, record.y * MM, _field_name(field), "path", FIELD,
                          mode="markers", marker=FIELD_MARKER, showlegend=False, **right)]
    rest = (-run.trajectory.x[0] * MM, -run.trajectory.y[0] * MM)
    data.append(_scatter([rest[0]], [rest[1]], "rest point", "rest", CURRENT, mode="markers",
                         marker={"symbol": "star", "size": 13, "color": "black"}, **right))
    return _figure(
        data, "Sideways motion x(t) and the path",
        xaxis={"domain": [0, 0.44], "title": {"text": "time from release (ms)"}},
        yaxis={"title": {"text": "x − x0 (mm)"}},
        xaxis2={"domain": [0.56, 1], "anchor": "y2", "title": {"text": "x − x0 (mm)"}},
        yaxis2={"anchor": "x2", "title": {"text": "y − y0 (mm)"}})


def forces_figure(run: Run) -> dict:
    """The forces on the spider along y and x (mN) and the energies (µJ) over time.

    Parameters
    ----------
    run : Run
        The launch.

    Returns
    -------
    dict
        A plotly figure of three panels over one time axis.
    """
    t, tr = time_ms(run), run.trajectory
    data = []
    for (label, outputs), colour in zip(FORCES, PALETTE):
        for axis, y_axis in (("y", "y"), ("x", "y2")):
            force = sum(tr[f"{name}.{axis}"] for name in outputs) * MN
            data.append(_scatter(t, force, label, f"force.{axis}", CURRENT, yaxis=y_axis,
                                 mode="lines", legendgroup=label, showlegend=axis == "y",
                                 line={"color": colour}))
    energies = [(label, tr[name] * UJ) for label, name in ENERGIES]
    energies.append(("total", sum(e for _, e in energies)))
    for (label, energy), colour in zip(energies, PALETTE[4:]):
        data.append(_scatter(t, energy, f"{label} energy", f"energy.{label}", CURRENT,
                             yaxis="y3", mode="lines",
                             line={"color": colour, "dash": "dot" if label == "total"
                                   else "solid"}))
    panels = (("y", [0.7, 1.0], "force along y (mN)"), ("y2", [0.37, 0.63], "along x (mN)"),
              ("y3", [0.0, 0.3], "energy (µJ)"))
    axes = {f"yaxis{name[1:]}": {"domain": domain, "anchor": "x", "title": {"text": text}}
            for name, domain, text in panels}
    return _figure(data, "Forces on the spider and energies", height=int(HEIGHT * 1.5),
                   legend_columns=3,
                   xaxis={"anchor": "y3", "title": {"text": "time from release (ms)"}}, **axes)


def regime_colour(regime: str) -> str:
    """The colour of a regime (a :func:`slingctl.linearise.regime_label`) in the s-plane."""
    return REGIME_COLOURS.get(regime, OTHER_REGIME_COLOUR)


def legend_regime(regime: str) -> str:
    """A regime's label without the tension line's state, which its phase already says."""
    return regime.split(", tension ")[0]


def splane_figure(run: Run, *, pinned: Run | None = None) -> dict:
    """The poles of every operating point in the s-plane, on a grid of ζ rays and ωn circles.

    Parameters
    ----------
    run : Run
        The launch; one trace per regime, coloured by it, each operating point of the regime
        with its own marker symbol (the hover text names it).
    pinned : Run, optional
        A pinned launch; its poles are open circles in the regimes' colours.

    Returns
    -------
    dict
        A plotly figure; the right half-plane (anti-damped) is shaded.
    """
    runs = [(CURRENT, run)] + ([(PINNED, pinned)] if pinned is not None else [])
    poles = np.concatenate([p.poles for _, r in runs for p in r.operating_points])
    x_range, y_range, radius = _splane_window(poles)
    data, annotations = _splane_grid(x_range, y_range, radius)
    regimes = dict.fromkeys(p.regime for p in run.operating_points)
    data += [_pole_trace([p for p in run.operating_points if p.regime == regime], CURRENT)
             for regime in regimes]
    if pinned is not None:
        data.append(_pole_trace(list(pinned.operating_points), PINNED))
    shapes = [{"type": "rect", "xref": "x", "yref": "paper", "x0": 0, "x1": x_range[1],
               "y0": 0, "y1": 1, "fillcolor": "#d62728", "opacity": 0.07, "line": {"width": 0},
               "layer": "below"}]
    annotations.append({"x": x_range[1], "y": y_range[1], "xanchor": "right", "yanchor": "top",
                        "text": "anti-damped", "showarrow": False,
                        "font": {"size": 10, "color": "#d62728"}})
    return _figure(
        data, "Poles of each regime (linearised)", shapes=shapes, annotations=annotations,
        xaxis={"title": {"text": "Re s (1/s)"}, "range": list(x_range), "zeroline": True,
               "zerolinecolor": "#999999"},
        yaxis={"title": {"text": "Im s (rad/s)"}, "range": list(y_range), "zeroline": True,
               "zerolinecolor": "#999999"})


def _splane_window(poles: np.ndarray) -> tuple[tuple, tuple, float]:
    """Axis ranges that show every pole with a margin, and the grid's radius."""
    im = float(np.max(np.abs(poles.imag)))
    re_low, re_high = min(0.0, float(np.min(poles.real))), max(0.0, float(np.max(poles.real)))
    span = max(abs(re_low), re_high, 0.1 * im, 1.0)
    height = max(im, span) * 1.15
    x_range = (re_low - 0.25 * span, re_high + 0.25 * span)
    return x_range, (-height, height), math.hypot(max(-x_range[0], x_range[1]), height)


def _nice_step(value: float) -> float:
    """The smallest of 1, 2, 5 times a power of ten that is at least `value`."""
    power = 10.0 ** math.floor(math.log10(value))
    return next(m * power for m in (1, 2, 5, 10) if m * power >= value)


def _splane_grid(x_range, y_range, radius: float) -> tuple[list[dict], list[dict]]:
    grid = {"color": "#cccccc", "width": 1}
    label = {"showarrow": False, "font": {"size": 10, "color": "#888888"}}
    rays_x, rays_y, annotations = [], [], []
    for zeta in ZETA_GRID:
        wd = math.sqrt(1.0 - zeta**2)
        rays_x += [0.0, -zeta * radius, None, 0.0, -zeta * radius, None]
        rays_y += [0.0, wd * radius, None, 0.0, -wd * radius, None]
        reach = 0.9 * min(y_range[1] / wd, -x_range[0] / zeta)
        annotations.append({"x": -zeta * reach, "y": wd * reach, "text": f"ζ={zeta:g}", **label})
    step = _nice_step(y_range[1] / WN_CIRCLES)
    angles = np.linspace(0.5 * math.pi, 1.5 * math.pi, 91)
    circles_x, circles_y = [], []
    for wn in np.arange(1, WN_CIRCLES + 1) * step:
        circles_x += list(wn * np.cos(angles)) + [None]
        circles_y += list(wn * np.sin(angles)) + [None]
        if wn < y_range[1]:
            x = max(0.5 * x_range[0], -wn)
            annotations.append({"x": x, "y": math.sqrt(wn**2 - x**2), "yshift": 8,
                                "text": f"ωn={wn:g}", **label})
    data = [_scatter(rays_x, rays_y, "ζ grid", "zeta-grid", CURRENT, mode="lines", line=grid,
                     hoverinfo="skip", showlegend=False),
            _scatter(circles_x, circles_y, "ωn grid", "wn-grid", CURRENT, mode="lines",
                     line=grid, hoverinfo="skip", showlegend=False)]
    return data, annotations


def _pole_trace(points: list, which: str) -> dict:
    """One marker per pole of `points`: crosses and symbols (current run) or open circles."""
    poles = np.concatenate([p.poles for p in points])
    texts, symbols, colours = [], [], []
    for k, point in enumerate(points):
        for mode in point.modes:
            for p in mode.poles:
                texts.append(f"<b>{point.name}</b> ({which} run)<br>{point.regime}<br>"
                             f"{mode.label} mode: ωn = {mode.wn:.1f} rad/s, ζ = {mode.zeta:.3f}"
                             f"<br>s = {p.real:.2f} {'+' if p.imag >= 0 else '−'} "
                             f"{abs(p.imag):.2f}j")
                symbols.append(POLE_SYMBOLS[k % len(POLE_SYMBOLS)])
                colours.append(regime_colour(point.regime))
    if which == CURRENT:
        marker = {"symbol": symbols, "size": 11, "color": colours, "line": {"width": 1}}
        name = legend_regime(points[0].regime)
    else:
        marker = {"symbol": "circle-open", "size": 12, "color": colours, "line": {"width": 2}}
        name = "pinned run (open circles)"
    trace = _scatter(poles.real, poles.imag, name, "poles", which, mode="markers",
                     marker=marker, hovertext=texts, hoverinfo="text")
    trace["meta"]["points"] = [p.name for p in points]
    trace["meta"]["regimes"] = sorted({p.regime for p in points})
    return trace


def view_figures(run: Run, *, field: FieldRun | None = None,
                 pinned: Run | None = None) -> dict[str, dict]:
    """Every figure of the page for one launch.

    Parameters
    ----------
    run : Run
        The launch.
    field : FieldRun, optional
        A measured launch to overlay.
    pinned : Run, optional
        A pinned launch to overlay (compare mode).

    Returns
    -------
    dict of str to dict
        Plotly figures ``"response"``, ``"splane"``, ``"path"`` and ``"forces"``.
    """
    return {"response": response_figure(run, field=field, pinned=pinned),
            "splane": splane_figure(run, pinned=pinned),
            "path": path_figure(run, field=field, pinned=pinned),
            "forces": forces_figure(run)}
