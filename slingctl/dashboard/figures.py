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

from ..linearise import pole_damping, regime_label
from .decimate import decimate
from .run import RISE_LIMITS, FieldRun, Run

MM = 1e3  # m to mm
MS = 1e3  # s to ms
MN = 1e3  # N to mN
UJ = 1e6  # J to µJ
CURRENT, PINNED, FIELD = "current", "pinned", "field"
LINE = {CURRENT: {"color": "#1f77b4", "width": 2.5},
        PINNED: {"color": "#7f7f7f", "width": 2, "dash": "dash"}}
#: Dash patterns of the up to three pinned runs.
PIN_DASHES = ("dash", "dot", "dashdot")
FIELD_MARKER = {"color": "#d62728", "size": 5}
HEIGHT = 420
#: The s-plane's height: its plot area is square (one scale on both axes), above its legend.
SPLANE_HEIGHT = 560
GRID_COLOUR = "#e6e6e6"
#: Tick labels never overflow (automargin makes room for them), so plotly.js need not measure
#: each one to hide those past the figure's edge, its default: ~5 ms of a dashboard redraw.
_AXIS = {"gridcolor": GRID_COLOUR, "zeroline": False, "showline": True, "linecolor": "#888888",
         "ticks": "outside", "automargin": True, "ticklabeloverflow": "allow"}
#: A small explicit template: plotly.js and plotly.py draw the figure alike.
TEMPLATE = {"layout": {"paper_bgcolor": "white", "plot_bgcolor": "white",
                       "font": {"family": "Arial, sans-serif", "size": 12},
                       "xaxis": _AXIS, "yaxis": _AXIS, "hovermode": "closest"}}
#: Damping-ratio rays and the number of natural-frequency circles of the s-plane grid.
ZETA_GRID = (0.2, 0.4, 0.6, 0.8)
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
#: The s-plane's choice of operating points: key (a linearise point name, or "regimes" for
#: the further regime points), the page's label, the marker symbol.
POINT_GROUPS = {"release": ("release", "x"), "mid-launch": ("mid-launch", "diamond"),
                "above rest": ("arrest (just above the rest point)", "cross"),
                "below rest": ("just below the rest point", "triangle-down"),
                "equilibrium": ("rest point", "star"),
                "regimes": ("other regimes of the launch", "square")}
POINT_LABELS = {"above rest": "arrest", "equilibrium": "rest point"}
POINT_SYMBOLS = {key: symbol for key, (_, symbol) in POINT_GROUPS.items()}
#: The operating points the s-plane shows first.
DEFAULT_POINTS = ("release", "above rest", "equilibrium")


def time_ms(run: Run) -> np.ndarray:
    """Sample times from the release, ms."""
    return (run.trajectory.time - run.trajectory.release_time) * MS


def displacement_mm(run: Run, axis: str) -> np.ndarray:
    """Displacement along ``"x"`` or ``"y"`` from the release point, mm."""
    position = run.trajectory[f"position.{axis}"]
    return (position - position[0]) * MM


def pins(pinned) -> list:
    """The pinned runs as a list: None, one Run, or a sequence of Runs."""
    if pinned is None:
        return []
    return [pinned] if isinstance(pinned, Run) else list(pinned)


def _figure(data: list, title: str, height: int = HEIGHT, legend_columns: int = 2,
            **layout) -> dict:
    # the legend goes below the x-axis title, about 75 px under the plot area
    legend = {"orientation": "h", "yanchor": "top", "y": -75 / (height - 90), "x": 0,
              "entrywidth": 1.0 / legend_columns, "entrywidthmode": "fraction",
              "font": {"size": 11}}
    base = {"title": {"text": title, "x": 0.02}, "height": height, "template": TEMPLATE,
            "margin": {"l": 60, "r": 60, "t": 50, "b": 40}, "uirevision": "keep",
            "legend": legend, "shapes": [], "annotations": []}
    return {"data": data, "layout": {**base, **layout}}


def _scatter(x, y, name: str, kind: str, which: str, **style) -> dict:
    return {"type": "scatter", "x": np.asarray(x), "y": np.asarray(y), "name": name,
            "meta": {"kind": kind, "run": which}, **style}


#: Trace kinds that frame a figure rather than show a run's result (kept in predict mode).
FRAME_KINDS = ("axis", "zeta-grid", "wn-grid", "region")


def hide_current(fig: dict, note: str, value_range=None) -> dict:
    """Predict mode: the current run's results in `fig` made invisible (the frame, the
    pinned runs and the field record stay) and a note across the plot that says why (an
    annotation: a redraw's patch carries it, unlike the title). `value_range` replaces the
    y-axis range, which was fitted to the hidden values. Changes and returns `fig`."""
    pairs = set()
    for trace in fig["data"]:
        if trace["meta"]["run"] == CURRENT and trace["meta"]["kind"] not in FRAME_KINDS:
            trace["visible"] = False
            pairs.add((trace.get("xaxis", "x"), trace.get("yaxis", "y")))
    # one transparent point per subplot, so that an axis left without a visible trace still
    # ranges itself (plotly.js draws NaN paths otherwise)
    fig["data"] = fig["data"] + [
        _scatter([0.0], [0.0], "", "axis", CURRENT, xaxis=x, yaxis=y, mode="markers",
                 showlegend=False, hoverinfo="skip", marker={"opacity": 0})
        for x, y in sorted(pairs)]
    fig["layout"]["annotations"] = [*fig["layout"].get("annotations", []), {
        "xref": "paper", "yref": "paper", "x": 0.5, "y": 0.5, "text": note,
        "showarrow": False, "font": {"size": 15, "color": "#555555"},
        "bgcolor": "rgba(255,255,255,0.85)"}]
    if value_range is not None:
        fig["layout"]["yaxis"] = {**fig["layout"]["yaxis"], "range": list(value_range)}
    return fig


def hidden_step_range(run: Run) -> tuple[float, float]:
    """A y(t) axis range that tells nothing of the hidden run: -10 % to 200 % of the step
    (known from the release point), mm."""
    step = run.metrics.step * MM
    return -0.1 * step, 2.0 * step


def pin_line(k: int) -> dict:
    """Line style of the k-th pinned run (grey, dashed or dotted)."""
    return {**LINE[PINNED], "dash": PIN_DASHES[k % len(PIN_DASHES)]}


def pin_name(k: int) -> str:
    """Legend name of the k-th pinned run."""
    return f"pinned {k + 1}"


def _run_lines(run: Run, which: str, name: str, kind: str, axes: dict | None = None,
               line: dict | None = None) -> dict:
    """x(t), y(t) (``kind`` "x" or "y") or the path ("path") of a run as a line trace, at
    screen resolution (:func:`slingctl.dashboard.decimate.decimate`)."""
    x = displacement_mm(run, "x") if kind == "path" else time_ms(run)
    y = displacement_mm(run, "y" if kind == "path" else kind)
    if kind != "path":
        x, y = decimate(x, y)
    return _scatter(x, y, name, kind, which, mode="lines", line=line or LINE[which],
                    **(axes or {}))


def _pinned_lines(pinned, kind: str, axes: dict | None = None, **style) -> list[dict]:
    traces = []
    for k, pin in enumerate(pins(pinned)):
        trace = _run_lines(pin, PINNED, pin_name(k), kind, {**(axes or {}), **style},
                           pin_line(k))
        trace["meta"]["pin"] = k
        traces.append(trace)
    return traces


def _time_axis(time_range) -> dict:
    axis = {"title": {"text": "time from release (ms)"}}
    return {**axis, "range": list(time_range)} if time_range else {**axis, "autorange": True}


def _field_name(field: FieldRun) -> str:
    return f"field ({field.record.source.stem})"


def response_figure(run: Run, *, field: FieldRun | None = None, pinned=None,
                    time_range=None, title: str = "Launch as a step response: y(t)") -> dict:
    """y(t) from the release in mm (left axis) and body lengths (right), with the metrics.

    Parameters
    ----------
    run : Run
        The launch; its step metrics are drawn: the 10 % and 90 % rise points, the peak, the
        final value, the settling band of +-1 body length, the classical settling time (+-1 BL)
        and the paper's settling extremum.
    field : FieldRun, optional
        A measured launch to overlay (markers).
    pinned : Run or sequence of Run, optional
        Pinned launches to overlay (grey, dashed and dotted).
    time_range : (float, float), optional
        The time axis's range in ms (default: the whole launch).
    title : str
        The figure's title.

    Returns
    -------
    dict
        A plotly figure.
    """
    data = _pinned_lines(pinned, "y")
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
        data, title, shapes=[band, final], xaxis=_time_axis(time_range),
        yaxis={"title": {"text": "y − y0 (mm)"}, "range": [low, high]},
        yaxis2={"title": {"text": f"body lengths (BL = {bl:g} mm)"}, "overlaying": "y",
                "side": "right", "range": [low / bl, high / bl], "showgrid": False,
                "tickmode": "linear", "tick0": 0, "dtick": _nice_step((high - low) / bl / 8)})


def _padded(values: np.ndarray, fraction: float = 0.05) -> tuple[float, float]:
    """The values' range padded by `fraction`, then widened to whole steps of a tenth of it
    (1, 2 or 5 times a power of ten): a small change of the run keeps the axis, its tick
    labels and shapes as they were, and plotly.js redraws only the traces."""
    low, high = float(np.min(values)), float(np.max(values))
    pad = fraction * (high - low or 1.0)
    step = _nice_step(1.2 * (high - low + 2 * pad) / 10)
    return math.floor((low - pad) / step) * step, math.ceil((high + pad) / step) * step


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


def path_figure(run: Run, *, field: FieldRun | None = None, pinned=None,
                time_range=None) -> dict:
    """x(t) and the path in the x–y plane, from the release point, mm.

    Parameters
    ----------
    run : Run
        The launch.
    field : FieldRun, optional
        A measured launch to overlay.
    pinned : Run or sequence of Run, optional
        Pinned launches to overlay.
    time_range : (float, float), optional
        Range of the x(t) panel's time axis in ms.

    Returns
    -------
    dict
        A plotly figure of two panels: x(t) on the left, y against x on the right with the
        rest point marked.
    """
    right = {"xaxis": "x2", "yaxis": "y2"}
    data = (_pinned_lines(pinned, "x")
            + _pinned_lines(pinned, "path", right, showlegend=False)
            + [_run_lines(run, CURRENT, "this run", "x"),
               _run_lines(run, CURRENT, "this run", "path", {**right, "showlegend": False})])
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
        xaxis={"domain": [0, 0.44], **_time_axis(time_range)},
        yaxis={"title": {"text": "x − x0 (mm)"}},
        xaxis2={"domain": [0.56, 1], "anchor": "y2", "title": {"text": "x − x0 (mm)"}},
        yaxis2={"anchor": "x2", "title": {"text": "y − y0 (mm)"}})


def forces_figure(run: Run, *, time_range=None) -> dict:
    """The forces on the spider along y and x (mN) and the energies (µJ) over time.

    Parameters
    ----------
    run : Run
        The launch.
    time_range : (float, float), optional
        The time axis's range in ms.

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
            data.append(_scatter(*decimate(t, force), label, f"force.{axis}", CURRENT,
                                 yaxis=y_axis,
                                 mode="lines", legendgroup=label, showlegend=axis == "y",
                                 line={"color": colour}))
    energies = [(label, tr[name] * UJ) for label, name in ENERGIES]
    energies.append(("total", sum(e for _, e in energies)))
    for (label, energy), colour in zip(energies, PALETTE[4:]):
        data.append(_scatter(*decimate(t, energy), f"{label} energy", f"energy.{label}", CURRENT,
                             yaxis="y3", mode="lines",
                             line={"color": colour, "dash": "dot" if label == "total"
                                   else "solid"}))
    panels = (("y", [0.7, 1.0], "force along y (mN)"), ("y2", [0.37, 0.63], "along x (mN)"),
              ("y3", [0.0, 0.3], "energy (µJ)"))
    axes = {f"yaxis{name[1:]}": {"domain": domain, "anchor": "x", "title": {"text": text}}
            for name, domain, text in panels}
    return _figure(data, "Forces on the spider and energies", height=int(HEIGHT * 1.5),
                   legend_columns=3,
                   xaxis={"anchor": "y3", **_time_axis(time_range)}, **axes)


def regime_colour(regime: str) -> str:
    """The colour of a regime (a :func:`slingctl.linearise.regime_label`) in the s-plane."""
    return REGIME_COLOURS.get(regime, OTHER_REGIME_COLOUR)


def point_group(name: str) -> str:
    """Which of :data:`POINT_GROUPS` an operating point (by its name) belongs to."""
    return name if name in POINT_GROUPS else "regimes"


def shown_points(run: Run, groups) -> list:
    """The run's operating points of the chosen :data:`POINT_GROUPS` keys, in run order."""
    return [p for p in run.operating_points if point_group(p.name) in groups]


def splane_figure(run: Run, *, pinned=None, groups=DEFAULT_POINTS) -> dict:
    """The poles of chosen operating points in the s-plane, true to scale.

    Parameters
    ----------
    run : Run
        The launch: one trace (and legend entry) per shown operating point, its marker
        symbol the point's, its colour the point's regime.
    pinned : Run or sequence of Run, optional
        Pinned launches: the same points' poles as open circles.
    groups : sequence of str
        Which operating points: keys of :data:`POINT_GROUPS` (default release, arrest and
        rest point).

    Returns
    -------
    dict
        A plotly figure with equal scales on both axes (the ζ rays are at their true angle,
        the ωn circles round), zoomed on the shown poles; the right half-plane (anti-damped)
        is shaded.
    """
    points = shown_points(run, groups) or list(run.operating_points[:1])
    pinned_points = [(k, shown_points(pin, groups)) for k, pin in enumerate(pins(pinned))]
    poles = np.concatenate([np.zeros(0, complex)] + [p.poles for p in points]
                           + [p.poles for _, pts in pinned_points for p in pts])
    x_range, y_range = splane_window(poles)
    data, annotations = splane_grid(x_range, y_range)
    data += [_pole_trace(point, CURRENT) for point in points]
    data += [_pinned_poles(pts, k) for k, pts in pinned_points if pts]
    shapes = [{"type": "rect", "xref": "x", "yref": "paper", "x0": 0, "x1": x_range[1],
               "y0": 0, "y1": 1, "fillcolor": "#d62728", "opacity": 0.07, "line": {"width": 0},
               "layer": "below"}]
    annotations.append({"x": x_range[1], "y": y_range[0], "xanchor": "right",
                        "yanchor": "bottom", "text": "anti-<br>damped", "showarrow": False,
                        "font": {"size": 10, "color": "#d62728"}})
    return _figure(data, "Poles at the operating points (linearised)", shapes=shapes,
                   annotations=annotations, legend_columns=1, height=SPLANE_HEIGHT,
                   **splane_axes(x_range, y_range))


def splane_axes(x_range, y_range) -> dict:
    """Axes of an s-plane figure: the given ranges at one scale (ζ rays true)."""
    return {"xaxis": {"title": {"text": "Re s (1/s)"}, "range": list(x_range),
                      "zeroline": True, "zerolinecolor": "#999999", "constrain": "domain"},
            "yaxis": {"title": {"text": "Im s (rad/s)"}, "range": list(y_range),
                      "zeroline": True, "zerolinecolor": "#999999", "scaleanchor": "x",
                      "scaleratio": 1, "constrain": "domain"}}


def splane_window(poles: np.ndarray, minimum: float = 20.0) -> tuple[tuple, tuple]:
    """Axis ranges that show every pole with a margin (a square window: one scale)."""
    poles = np.asarray(poles, dtype=complex)
    poles = poles[np.isfinite(poles)]
    im = float(np.max(np.abs(poles.imag))) if poles.size else minimum
    re_low = min(0.0, float(np.min(poles.real))) if poles.size else -minimum
    re_high = max(0.0, float(np.max(poles.real))) if poles.size else 0.0
    half = max(im, 0.5 * (re_high - re_low), minimum) * 1.15
    # widened to whole steps of about a tenth: a small change keeps the window and grid
    step = _nice_step(half / 10)
    half = math.ceil(half / step) * step
    right = re_high + 0.15 * half  # the stable half-plane, where the rays are, fills the rest
    return (right - 2 * half, right), (-half, half)


def _nice_step(value: float) -> float:
    """The smallest of 1, 2, 5 times a power of ten that is at least `value`."""
    power = 10.0 ** math.floor(math.log10(value))
    return next(m * power for m in (1, 2, 5, 10) if m * power >= value)


def splane_grid(x_range, y_range) -> tuple[list[dict], list[dict]]:
    """ζ rays and ωn circles over a window, and their labels.

    ζ labels (the bare number) sit where each ray leaves the window (top or left edge), ωn
    labels under the negative real axis where each circle crosses it: the two sets never share
    a place, and the legend names them. NaN separates the rays and the circles (float arrays,
    sent as JSON nulls, plotly's line breaks, without a per-element conversion).
    """
    grid = {"color": "#cccccc", "width": 1}
    label = {"showarrow": False, "font": {"size": 10, "color": "#777777"}}
    top, left = y_range[1], x_range[0]
    radius = math.hypot(left, top) * 1.5
    rays_x, rays_y, annotations = [], [], []
    for zeta in ZETA_GRID:
        wd = math.sqrt(1.0 - zeta**2)
        rays_x += [0.0, -zeta * radius, math.nan, 0.0, -zeta * radius, math.nan]
        rays_y += [0.0, wd * radius, math.nan, 0.0, -wd * radius, math.nan]
        reach = min(top / wd, -left / zeta)  # where the ray leaves the window
        at_top = top / wd <= -left / zeta
        annotations.append({"x": -zeta * reach, "y": wd * reach, "text": f"{zeta:g}",
                            "xanchor": "center" if at_top else "left",
                            "yanchor": "top" if at_top else "middle", **label})
    step = _nice_step(max(-left, top) / WN_CIRCLES)
    angles = np.linspace(0.5 * math.pi, 1.5 * math.pi, 91)
    circles_x, circles_y = [], []
    for wn in np.arange(1, 2 * WN_CIRCLES + 1) * step:
        circles_x += [*wn * np.cos(angles), math.nan]
        circles_y += [*wn * np.sin(angles), math.nan]
        if -wn > left:
            annotations.append({"x": -wn, "y": 0.0, "yanchor": "top", "yshift": -2,
                                "text": f"{wn:g}", **label})
    data = [_scatter(rays_x, rays_y, "ζ rays (ζ at the edge)", "zeta-grid", CURRENT,
                     mode="lines", line=grid, hoverinfo="skip"),
            _scatter(circles_x, circles_y, "ωn circles (rad/s, on the real axis)", "wn-grid",
                     CURRENT, mode="lines", line={**grid, "dash": "dot"}, hoverinfo="skip")]
    return data, annotations


def number(value: float, style: str) -> str:
    """`value` formatted by `style`, a value that rounds to zero without a sign ("0.000",
    never "-0.000")."""
    text = format(value, style)
    return format(0.0, style) if float(text) == 0.0 else text


def _hover(point, mode, p, which: str) -> str:
    wn, zeta = pole_damping(p)   # this pole's, as control.damp
    return (f"<b>{point.name}</b> ({which} run, {point.kind})<br>{point.regime}<br>{mode.label} "
            f"mode, {mode.stability}: ωn = {wn:.1f} rad/s, ζ = {number(zeta, '.3f')}<br>"
            f"s = {p.real:.2f} "
            f"{'+' if p.imag >= 0 else '−'} {abs(p.imag):.2f}j")


def _pole_trace(point, which: str) -> dict:
    """The poles of one operating point: its own marker symbol, its regime's colour."""
    poles = np.array([p for mode in point.modes for p in mode.poles])
    texts = [_hover(point, mode, p, which) for mode in point.modes for p in mode.poles]
    symbol = POINT_SYMBOLS.get(point_group(point.name), "circle")
    trace = _scatter(poles.real, poles.imag, f"{POINT_LABELS.get(point.name, point.name)} "
                     f"({legend_regime(point.regime)})", "poles", which, mode="markers",
                     marker={"symbol": symbol, "size": 11, "color": regime_colour(point.regime),
                             "line": {"width": 1, "color": "#333333"}},
                     hovertext=texts, hoverinfo="text")
    trace["meta"]["points"] = [point.name]
    trace["meta"]["regimes"] = [point.regime]
    return trace


def _pinned_poles(points: list, k: int) -> dict:
    """A pinned run's poles: each point's own symbol, open, grey (the current run's are
    filled and coloured by regime), so a pinned release pole reads as a release pole."""
    poles = np.array([p for point in points for mode in point.modes for p in mode.poles])
    texts = [_hover(point, mode, p, pin_name(k)) for point in points for mode in point.modes
             for p in mode.poles]
    symbols = [POINT_SYMBOLS.get(point_group(point.name), "circle") + "-open"
               for point in points for mode in point.modes for _ in mode.poles]
    trace = _scatter(poles.real, poles.imag, f"{pin_name(k)} (open, grey)", "poles", PINNED,
                     mode="markers", marker={"symbol": symbols, "size": 12 + 3 * k,
                                             "color": "#7f7f7f", "line": {"width": 2}},
                     hovertext=texts, hoverinfo="text")
    trace["meta"].update(pin=k, points=[p.name for p in points])
    return trace


def legend_regime(regime: str) -> str:
    """A regime's label without the tension line's state, which its phase already says."""
    return regime.split(", tension ")[0]


def view_figures(run: Run, *, field: FieldRun | None = None, pinned=None, time_range=None,
                 groups=DEFAULT_POINTS) -> dict[str, dict]:
    """Every figure of the Explore and Motion tabs for one launch.

    Parameters
    ----------
    run : Run
        The launch.
    field : FieldRun, optional
        A measured launch to overlay.
    pinned : Run or sequence of Run, optional
        Pinned launches to overlay (compare mode).
    time_range : (float, float), optional
        Range of the time axes in ms (default the whole launch).
    groups : sequence of str
        The s-plane's operating points (:data:`POINT_GROUPS` keys).

    Returns
    -------
    dict of str to dict
        Plotly figures ``"response"``, ``"splane"``, ``"path"`` and ``"forces"``.
    """
    return {"response": response_figure(run, field=field, pinned=pinned,
                                        time_range=time_range),
            "splane": splane_figure(run, pinned=pinned, groups=groups),
            "path": path_figure(run, field=field, pinned=pinned, time_range=time_range),
            "forces": forces_figure(run, time_range=time_range)}
