"""The dashboard without a browser: its figures, tables, controls, teaching verdicts and exports
hold slingctl's own numbers (a fresh launch, step_metrics, linearise), and its callbacks keep no
state between calls."""

import base64
import html
import io
import json
import math
import re
import zipfile

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from dash import Patch, no_update
from plotly.io.json import to_json_plotly

from slingctl.dashboard import controls, export, figures, tables, teaching, teachview
from slingctl.dashboard.app import (EXPLORE_VIEWS, MOTION_VIEWS, TEACHING_VIEWS, VIEWS, Dashboard,
                                    create_app)
from slingctl.dashboard.decimate import COLUMNS, decimate, minmax_indices
from slingctl.dashboard.run import OUTPUT_INTERVAL, STOP_TIME, preset_parameters
from slingctl.fielddata import default_field_data_path, load_field_data
from slingctl.linearise import linearise
from slingctl import metrics as metrics_module
from slingctl.metrics import step_metrics
from slingctl.parameters import settable
from slingctl.simulator import Simulator

#: The figures of the page's PNG download.
GRAPHS = ("response", "splane", "path", "forces", "teach-response", "teach-splane")
# Kr x2, Kt x3, Cw x2.5: meets every teaching target (overshoot 5.5 %, settled 10.5 ms,
# rise 9.45 ms for the reference web)
TUNED = {"radial.stiffnessScale": 2.0, "tension.stiffnessScale": 3.0, "web.dragScale": 2.5}


@pytest.fixture(scope="module")
def dashboard(fmu_paths):
    return Dashboard(Simulator(fmu_paths[2]), field=load_field_data(default_field_data_path()))


@pytest.fixture(scope="module")
def sim1(dashboard):
    return dashboard.analyse(dashboard.initial_design())


@pytest.fixture(scope="module")
def stiff(dashboard):
    return dashboard.analyse({**dashboard.initial_design(), "radial.stiffnessScale": 3.0})


def traces(fig, kind, run="current"):
    return [t for t in fig["data"] if t["meta"] == {**t["meta"], "kind": kind, "run": run}]


def only(fig, kind, run="current"):
    found = traces(fig, kind, run)
    assert len(found) == 1, (kind, run, [t["meta"] for t in fig["data"]])
    return found[0]


# --- figures against slingctl's numbers --------------------------------------------------------

def test_y_trace_is_a_fresh_launch_in_mm_from_the_release(fmu_paths, sim1):
    fresh = Simulator(fmu_paths[2]).launch(Simulator(fmu_paths[2]).resolve("sim1"),
                                           stop_time=STOP_TIME, output_interval=OUTPUT_INTERVAL)
    y = only(figures.response_figure(sim1), "y")
    t, shown = decimate(fresh.time * 1e3, (fresh.y - fresh.y[0]) * 1e3)
    np.testing.assert_allclose(y["x"], t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(y["y"], shown, rtol=0, atol=1e-12)
    assert y["y"][0] == 0.0 and y["y"][-1] == pytest.approx(12.0, abs=0.1)  # y0 = -12 mm


def test_long_runs_are_drawn_at_screen_resolution_with_their_extrema(dashboard):
    long = dashboard.analyse({**dashboard.initial_design(), "stop_time": 2.0})
    t, y = figures.time_ms(long), figures.displacement_mm(long, "y")
    assert len(t) == 8001  # 2 s at 0.25 ms
    trace = only(figures.response_figure(long), "y")
    assert len(trace["y"]) <= 2 * COLUMNS + 2
    keep = minmax_indices(t, y)
    np.testing.assert_array_equal(trace["x"], t[keep])
    np.testing.assert_array_equal(trace["y"], y[keep])
    assert max(trace["y"]) == y.max() and min(trace["y"]) == y.min()
    columns = np.minimum((t / t[-1] * COLUMNS).astype(int), COLUMNS - 1)
    for c in (3, 117, 999):  # each pixel column keeps its lowest and highest sample
        inside = y[columns == c]
        assert inside.min() in trace["y"] and inside.max() in trace["y"]


def test_metric_markers_sit_on_step_metrics(sim1):
    tr = sim1.trajectory
    m = step_metrics(tr.time, tr.y, final_value=0.0, absolute_band=1.75e-3)
    fig = figures.response_figure(sim1)
    peak = only(fig, "peak")
    assert peak["x"][0] == pytest.approx(m.peak_time * 1e3, rel=1e-12)
    assert peak["y"][0] == pytest.approx(m.peak * 1e3, rel=1e-12)
    assert m.peak == pytest.approx(15.07e-3, abs=0.02e-3)  # MODEL.md section 6, Sim 1
    rise = only(fig, "rise")
    np.testing.assert_allclose(rise["x"], [m.rise_start_time * 1e3, m.rise_end_time * 1e3])
    np.testing.assert_allclose(rise["y"], [1.2, 10.8])  # 10 % and 90 % of the 12 mm step
    settling = only(fig, "settling")
    np.testing.assert_allclose(settling["x"], [m.settling_time_absolute * 1e3] * 2)
    band = [s for s in fig["layout"]["shapes"] if s["type"] == "rect"][0]
    assert (band["y0"], band["y1"]) == pytest.approx((12.0 - 1.75, 12.0 + 1.75))
    paper = only(fig, "settling_paper")
    assert paper["x"][0] == pytest.approx(m.settling_time_paper * 1e3)
    # the right axis reads the same range in body lengths
    layout = fig["layout"]
    np.testing.assert_allclose(np.array(layout["yaxis2"]["range"]) * 1.75,
                               layout["yaxis"]["range"])


def test_splane_poles_are_linearise_poles(fmu_paths, sim1):
    points = linearise(sim1.trajectory.parameters, sim1.trajectory, fmu=fmu_paths[2])
    by_name = {p.name: p for p in points}
    every = figures.splane_figure(sim1, groups=list(figures.POINT_GROUPS))
    found = traces(every, "poles")
    shown = np.concatenate([np.asarray(t["x"]) + 1j * np.asarray(t["y"]) for t in found])
    expected = np.concatenate([p.poles for p in points])
    np.testing.assert_allclose(np.sort_complex(shown), np.sort_complex(expected), rtol=1e-12)
    for trace in found:  # one trace (legend entry) per point, coloured by its regime
        (name,) = trace["meta"]["points"]
        assert trace["marker"]["color"] == figures.regime_colour(by_name[name].regime)
        assert trace["marker"]["symbol"] == figures.POINT_SYMBOLS[figures.point_group(name)]
    default = traces(figures.splane_figure(sim1), "poles")
    assert [t["meta"]["points"][0] for t in default] == ["release", "above rest",
                                                         "equilibrium"]
    # MODEL.md section 7: the release y-mode near 290 rad/s with zeta 0.12
    release = by_name["release"].mode("y")
    assert release.wn == pytest.approx(290, rel=0.02)
    assert release.zeta == pytest.approx(0.12, abs=0.01)


def test_splane_is_true_to_scale_and_labels_its_grid(sim1):
    fig = figures.splane_figure(sim1)
    layout = fig["layout"]
    assert layout["yaxis"]["scaleanchor"] == "x" and layout["yaxis"]["scaleratio"] == 1
    (x0, x1), (y0, y1) = layout["xaxis"]["range"], layout["yaxis"]["range"]
    assert x1 - x0 == pytest.approx(y1 - y0)  # a square window: rays at their true angle
    poles = np.concatenate([np.asarray(t["x"]) + 1j * np.asarray(t["y"])
                            for t in traces(fig, "poles")])
    assert np.all((poles.real > x0) & (poles.real < x1) & (np.abs(poles.imag) < y1))
    rays = only(fig, "zeta-grid")
    for k, zeta in enumerate(figures.ZETA_GRID):  # each ray at angle acos(zeta) from -Re
        x, y = rays["x"][6 * k + 1], rays["y"][6 * k + 1]
        assert -x / math.hypot(x, y) == pytest.approx(zeta)
    labels = [a["text"] for a in layout["annotations"]]
    assert [f"{z:g}" for z in figures.ZETA_GRID] == labels[:len(figures.ZETA_GRID)]
    assert only(fig, "zeta-grid")["name"].startswith("ζ rays")
    # each ray (3 entries) and circle (92) ends in a break: NaN, sent as plotly's JSON null
    circles = only(fig, "wn-grid")
    for grid, period in ((rays, 3), (circles, 92)):
        x = grid["x"]
        assert x.dtype == float and np.flatnonzero(np.isnan(x)).tolist() == list(
            range(period - 1, x.size, period))
        assert json.loads(to_json_plotly(grid))["x"][period - 1] is None


def test_stiffer_radials_overshoot_more_and_their_poles_move_out(sim1, stiff):
    assert stiff.metrics.overshoot > sim1.metrics.overshoot + 0.2

    def release_poles(run):
        trace = next(t for t in traces(figures.splane_figure(run), "poles")
                     if t["meta"]["points"] == ["release"])
        return np.abs(np.asarray(trace["y"]))

    assert np.all(release_poles(stiff) > release_poles(sim1))


def test_compare_mode_overlays_up_to_three_pinned_runs(dashboard, sim1, stiff):
    fig = figures.response_figure(stiff, pinned=sim1)
    t, y = decimate(figures.time_ms(sim1), figures.displacement_mm(sim1, "y"))
    np.testing.assert_allclose(only(fig, "y", "pinned")["y"], y)
    pinned_poles = only(figures.splane_figure(stiff, pinned=sim1), "poles", "pinned")
    shown = figures.shown_points(sim1, figures.DEFAULT_POINTS)
    assert len(pinned_poles["x"]) == sum(len(p.poles) for p in shown)
    path = figures.path_figure(stiff, pinned=sim1)
    assert len(traces(path, "x", "pinned")) == len(traces(path, "path", "pinned")) == 1
    assert not traces(figures.path_figure(stiff), "x", "pinned")
    three = figures.response_figure(stiff, pinned=[sim1, stiff, sim1])
    lines = traces(three, "y", "pinned")
    assert [t["meta"]["pin"] for t in lines] == [0, 1, 2]
    assert len({t["line"]["dash"] for t in lines}) == 3
    design = dashboard.initial_design()
    pins = []
    for k in range(4):
        pins = Dashboard.pin("pin", {**design, "web.dragScale": 1.0 + k}, pins)
    assert [p["web.dragScale"] for p in pins] == [2.0, 3.0, 4.0]  # the oldest dropped
    assert Dashboard.pin("unpin", design, pins) == []
    table = tables.pins_table(design, pins, controls.controlled(dashboard.reference))
    assert dict(table.rows)["web.dragScale"][1:] == tuple(
        tables.Cell(f"{v:g} x") for v in (1.0, 2.0, 3.0, 4.0))


def test_field_overlay_and_column(dashboard, sim1):
    record = dashboard.field.record
    fig = figures.response_figure(sim1, field=dashboard.field)
    np.testing.assert_allclose(only(fig, "y", "field")["y"], record.y * 1e3)
    np.testing.assert_allclose(only(figures.path_figure(sim1, field=dashboard.field), "path",
                                    "field")["x"], record.x * 1e3)
    table = tables.view_tables(sim1, field=dashboard.field)["metrics"]
    rows = dict(table.rows)
    keys = [key for key, _ in table.columns]
    assert rows["overshoot"][keys.index("field")].text == "17.9 %"  # MODEL.md section 5
    assert rows["settling_time_paper"][keys.index("field")].text == "37.84 ms"
    assert rows["overshoot"][keys.index("current")].text == tables.format_value(
        sim1.metrics.overshoot, 100, "%")


def test_forces_and_energies_are_the_fmu_outputs(sim1):
    fig = figures.forces_figure(sim1)
    tr = sim1.trajectory
    radial = next(t for t in traces(fig, "force.y") if t["name"] == "radial lines")
    np.testing.assert_allclose(radial["y"], (tr["force.radial1.y"] + tr["force.radial2.y"]) * 1e3)
    tension_x = next(t for t in traces(fig, "force.x") if t["name"] == "tension line")
    np.testing.assert_allclose(tension_x["y"], tr["force.tension.x"] * 1e3)
    total = only(fig, "energy.total")
    parts = tr["energy.kinetic"] + tr["energy.elastic"] + tr["energy.dissipated"]
    np.testing.assert_allclose(total["y"], parts * 1e6)
    assert len(traces(fig, "force.y")) == len(traces(fig, "force.x")) == len(figures.FORCES)


def test_figures_serialise_to_plotly_json(sim1, stiff, dashboard):
    import plotly.graph_objects as go
    for name, fig in figures.view_figures(stiff, field=dashboard.field, pinned=sim1).items():
        assert json.loads(to_json_plotly(fig))["layout"]["title"]["text"]
        go.Figure(fig)  # valid for plotly.py as well (a notebook's .show())


# --- tables ------------------------------------------------------------------------------------

def test_metrics_table_reads_step_metrics_and_says_not_settled(dashboard):
    overdamped = dashboard.analyse({**dashboard.initial_design(), "web.dragScale": 10.0})
    assert math.isnan(overdamped.metrics.settling_time_absolute)
    table = tables.metrics_table({"current": overdamped.metrics})
    rows = dict(table.rows)
    assert rows["settling_time_absolute"][1].text == "not settled"
    assert "never settles" in rows["settling_time_absolute"][1].title
    assert rows["rise_time"][1].text == f"{overdamped.metrics.rise_time * 1e3:.2f} ms"


def test_equivalents_table_says_where_a_method_does_not_apply(dashboard, sim1):
    table = tables.view_tables(sim1)["equivalents"]
    assert [key for key, _ in table.rows] == [e.method for e in sim1.equivalents]
    rows = dict(table.rows)
    first = sim1.equivalents[0]
    assert rows["overshoot"][1].text == f"ζ = {first.zeta:.3f}, ωn = {first.wn:.0f} rad/s"
    assert first.zeta == pytest.approx(0.4, abs=0.01)  # MODEL.md section 7
    # the least-squares fit leaves 7.5 % of the step unexplained for Simulation 1
    assert rows["least-squares"][1].text.startswith("does not apply: rms residual 7.")
    assert rows["least-squares"][1].kind == "na"
    creeping = dashboard.analyse({**dashboard.challenge, "stop_time": 0.2,
                                  "web.dragScale": 4.0})
    assert math.isnan(creeping.equivalents[2].zeta)  # a first-order lag: no zeta to give
    assert dict(tables.view_tables(creeping)["equivalents"].rows)["least-squares"][1] \
        .text.startswith("does not apply: the record creeps like a first-order lag")
    critical = dashboard.analyse({**dashboard.challenge, "stop_time": 0.2,
                                  "web.dragScale": 2.0})
    assert dict(tables.view_tables(critical)["equivalents"].rows)["least-squares"][1] \
        .text.startswith("ζ = 1.0")
    wild = dashboard.analyse({**dashboard.initial_design(), "web.dragScale": 20.0})
    assert all(cells[1].text.startswith("does not apply: the run is outside")
               for _, cells in tables.view_tables(wild)["equivalents"].rows)


def test_html_and_page_tables_show_the_same_cells(sim1):
    table = tables.view_tables(sim1)["metrics"]
    text = tables.html_table(table)
    for _, cells in table.rows:
        for cell in cells:
            assert f">{cell.text}</td>" in text.replace("&#x27;", "'")
    page = tables.page_html(table)
    assert tables.cell_id(table, "overshoot", "current") in page


# --- controls ----------------------------------------------------------------------------------

def test_out_of_range_values_are_refused_with_the_declared_range(dashboard):
    ids = [controls.number_id(c.name) for c in controls.CONTROLS]
    shown = controls.display_values(dashboard.reference)["numbers"]
    numbers = [shown[i["name"]] for i in ids]
    numbers[ids.index(controls.number_id("radial.E"))] = 5000.0  # GPa; the FMU stops at 1000
    numbers[ids.index(controls.number_id("spider.mass"))] = None  # an empty box
    design, message, classes = dashboard.read_design(numbers, ids, [])
    assert design is None  # nothing reaches the store, so nothing reaches the FMU
    high = settable(dashboard.simulator.fmu)["radial.E"].max / 1e9
    assert "= 5000 GPa refused: the FMU accepts" in message and f"{high:g} GPa" in message
    assert "spider mass m: enter a number" in message
    refused = {i["name"] for i, c in zip(ids, classes) if "refused" in c}
    assert refused == {"radial.E", "spider.mass"}
    numbers[ids.index(controls.number_id("radial.E"))] = 4.5
    numbers[ids.index(controls.number_id("spider.mass"))] = 1.6
    design, message, classes = dashboard.read_design(numbers, ids, [])
    assert message == "" and design == dashboard.initial_design()  # exactly


def test_presets_fill_the_boxes_and_switches(dashboard):
    ids = [controls.number_id(c.name) for c in controls.CONTROLS]
    boxes, switches = dashboard.preset_inputs("sim2", ids)
    assert boxes[ids.index(controls.number_id("release.x0"))] == -1.8  # mm
    assert switches == []
    boxes, switches = dashboard.preset_inputs("consistent", ids)
    assert boxes[ids.index(controls.number_id("radial.xFactor"))] == 1.0
    assert sorted(switches) == sorted(name for name, _ in controls.SWITCHES)
    design, message, _ = dashboard.read_design(boxes, ids, switches)
    assert message == ""
    assert design == {**controls.controlled(preset_parameters(dashboard.simulator,
                                                              "consistent")),
                      "stop_time": STOP_TIME}
    boxes, _ = dashboard.preset_inputs("1d", ids)
    assert boxes[ids.index(controls.number_id("release.x0"))] == 0.0


def test_slider_positions():
    assert controls.slider_position(3.0) == pytest.approx(math.log10(3.0), abs=1e-4)
    assert controls.slider_position(1e6) == controls.SLIDER_DECADES[1]
    assert controls.slider_position(1e-6) == controls.SLIDER_DECADES[0]
    assert controls.slider_position(0.0) is None  # Kt = 0: no tension line, slider stays


# --- callbacks keep no state -------------------------------------------------------------------

def figure_json(view):
    return json.dumps(view, default=lambda v: v.tolist() if isinstance(v, np.ndarray)
                      else v.to_plotly_json())


def test_redraw_depends_on_its_inputs_only(dashboard):
    design = dashboard.initial_design()
    other = {**design, **TUNED}
    first = dashboard.redraw(design, [])
    dashboard.redraw(other, [design])  # another session, in compare mode
    again = dashboard.redraw(design, [])
    status = 3  # the status line holds the timings
    assert figure_json(first[:status] + first[status + 1:]) == \
        figure_json(again[:status] + again[status + 1:])
    assert first[:3] == ("", "message", "views")


def test_redraw_draws_the_visible_tab_only_and_patches_after_the_first_draw(dashboard):
    design = dashboard.initial_design()
    out = dict(zip(VIEWS, dashboard.redraw(design, [], "explore")[4:]))
    assert all(out[name] is not no_update for name in EXPLORE_VIEWS)
    assert all(out[name] is no_update for name in MOTION_VIEWS + TEACHING_VIEWS)
    patched = dict(zip(VIEWS, dashboard.redraw(design, [], "explore", patch=True)[4:]))
    assert isinstance(patched["response"], Patch)
    operations = patched["response"].to_plotly_json()["operations"]
    assigned = {tuple(o["location"]) for o in operations if o["operation"] == "Assign"}
    assert ("data",) in assigned and ("layout", "yaxis") in assigned
    assert ("layout", "title") not in assigned  # the static layout is never resent
    full = out["response"]
    sent = json.loads(figure_json(patched["response"]))["operations"]
    data = next(o["params"]["value"] for o in sent if o["location"] == ["data"])
    assert data == json.loads(figure_json(full))["data"]
    motion = dict(zip(VIEWS, dashboard.redraw(design, [], "motion")[4:]))
    assert motion["response"] is no_update and motion["forces"]["data"]


def test_a_not_valid_launch_shows_the_banner(dashboard):
    message, kind, views, *_ = dashboard.redraw(
        {**dashboard.initial_design(), "web.dragScale": 20.0}, [])
    assert kind == "message invalid" and views == "views"
    text = figure_json(message)
    assert "past a radial anchor" in text and "drag opposes the velocity vector" in text


def test_a_failed_launch_greys_the_views_and_says_why(dashboard):
    failing = {**dashboard.initial_design(), "web.dragScale": 1000.0,
               "radial.stiffnessScale": 0.01}
    message, kind, views, status, *rest = dashboard.redraw(failing, [])
    assert (kind, views, status) == ("message failed", "views stale", "launch failed")
    assert all(view is no_update for view in rest)
    text = figure_json(message)
    assert "the launch failed" in text and "undo the last change" in text


def test_stop_time_box(dashboard):
    ids = [controls.number_id(c.name) for c in controls.CONTROLS]
    shown = dashboard.preset_inputs("sim1", ids)[0]
    design, message, _ = dashboard.read_design(shown, ids, [], 500)
    assert design["stop_time"] == 0.5 and message == ""
    for bad in (10, 33.3, None):
        design, message, _ = dashboard.read_design(shown, ids, [], bad)
        assert design is None and "stop time" in message and "20 to 2000 ms" in message


def test_app_builds_and_serves_its_scripts_locally(dashboard):
    app = create_app(dashboard)
    assert app.config.serve_locally
    client = app.server.test_client()
    page = client.get("/").get_data(as_text=True)
    assert "http://" not in page.replace("http://www.w3.org", "") and "https://" not in page
    scripts = [s for s in page.split('src="')[1:]]
    assert scripts and all(s.startswith("/") for s in scripts)


# --- teaching ----------------------------------------------------------------------------------

def test_teaching_targets_limits_margins_and_the_mass_rule(dashboard, sim1):
    verdicts = {v.target.key: v for v in teaching.assess(sim1)}
    assert not verdicts["overshoot"].met and verdicts["overshoot"].kind == "fail"
    assert verdicts["overshoot"].margin == "-15.55 pp"  # percentage points (issue 26 item 10)
    assert not verdicts["settling"].met and verdicts["rise"].met
    tuned = dashboard.analyse({**dashboard.initial_design(), **TUNED})
    assert all(v.met for v in teaching.assess(tuned))
    assert teaching.targets_table(teaching.assess(tuned)).caption == "Design targets: 3 of 3 met"
    assert teaching.mass_kept(tuned, dashboard.reference_mass)
    heavier = dashboard.analyse({**dashboard.initial_design(), **TUNED, "spider.mass": 3.2e-6})
    assert not teaching.mass_kept(heavier, dashboard.reference_mass)
    assert "broken" in teachview.mass_rule(heavier, dashboard.reference_mass)


@settings(max_examples=15, deadline=None)
@given(zeta=st.floats(0.02, 1.98))
def test_rise_factor_is_the_exact_rise_of_a_second_order_step(zeta):
    """Issue 26 item 4: the rise requirement used the fit 1 - 0.4167 zeta + 2.917 zeta^2; it is
    the exact 10-90 % rise, here against python-control's step_info of the same system."""
    import control
    t = np.linspace(0.0, 40.0, 40_001)  # omega_n t, steps of 1e-3 (step_info reads samples)
    info = control.step_info(control.tf([1.0], [1.0, 2.0 * zeta, 1.0]), T=t)
    assert teaching.rise_factor(zeta) == pytest.approx(info["RiseTime"], abs=1.5e-3)


def test_second_order_requirements(sim1):
    need = teaching.requirements(sim1)
    assert need.zeta_min == pytest.approx(0.5912, abs=1e-4)  # 10 % overshoot
    # the +-1 BL band is 1.75/12 of the step: exp(-sigma * 40 ms) = 1.75/12
    assert need.sigma_min == pytest.approx(math.log(12 / 1.75) / 0.040, rel=1e-9)
    # the exact 10-90 % rise (issue 26 item 4: the fit asked 130 rad/s at 0.4, 177 at 0.59)
    assert [round(need.wn_min(z)) for z in (0.40, 0.59, 1.0)] == [146, 183, 336]
    zeta, wn, method = teaching.equivalent(sim1)
    assert method == "overshoot" and zeta == pytest.approx(0.398, abs=0.002)
    assert not need.allows(zeta, wn) and need.allows(0.7, 250)
    rows = dict(teaching.requirements_table(sim1, teaching.assess(sim1)).rows)
    assert rows["overshoot"][1].text == "ζ ≥ 0.59" and rows["overshoot"][2].text == "ζ = 0.40"
    region = only(teachview.splane(sim1, [], False), "region")
    s = np.asarray(region["x"]) + 1j * np.asarray(region["y"])
    angles = np.degrees(np.arccos(np.clip(-s.real / np.abs(s), -1, 1)))
    assert angles.max() == pytest.approx(np.degrees(np.arccos(need.zeta_min)), abs=0.01)
    assert np.abs(s).min() >= need.sigma_min / 1.0 - 1e-9


def test_the_hint_converges_and_says_what_it_trades(dashboard):
    """Issue 26 item 5: applying the old hints cycled (drag x1.5 <-> x2.25) and none changed
    Kt. The hint is `slingctl design`'s answer: applied, every target is met and nothing is
    left to hint; its before/after numbers are the two launches' metrics."""
    design = {**teaching.lesson_design("start", dashboard.challenge), "stop_time": 0.2}
    run = dashboard.analyse(design)
    hint = dashboard.hint(design)
    assert hint.result.answer is not None and hint.launches > 100
    changed = {name for name, value in hint.values.items() if value != design[name]}
    assert "tension.stiffnessScale" in changed
    applied = dashboard.analyse({**design, **hint.values})
    assert all(v.met for v in teaching.assess(applied))   # converged: nothing left to hint
    block = teachview.hint_block(None, applied.metrics, 0, False)
    assert block[0].children == "Every target is met."
    text = hint.text(run.metrics)
    for target, before, after in hint.effects(run.metrics):
        assert after == pytest.approx(getattr(applied.metrics, target.metric), rel=2e-3)
        assert f"{target.key} {target.shown(before, 2)} → {target.shown(after, 2)}" in text
    assert "at the cost of rise" in text          # what it trades: a slower rise
    assert "✘" not in text
    assert dashboard.hint(design) is hint          # remembered: a second ask costs nothing
    # one challenge, one answer: the Teaching tab's "A solution" is this design
    solution = next(m for key, _, _, m in teaching.LESSONS if key == "solution")
    assert hint.values == solution


def test_a_closest_miss_marks_the_targets_it_misses(dashboard):
    """With the radial lines at a tenth the rise target is out of reach of every knob within
    x0.1-x10 of this design: the hint is the closest miss, and marks what it misses."""
    design = {**teaching.lesson_design("start", dashboard.challenge), "stop_time": 0.2,
              "radial.stiffnessScale": 0.02}
    run = dashboard.analyse(design)
    hint = dashboard.hint(design)
    assert hint.result.answer is None
    text = hint.text(run.metrics)
    assert text.startswith("No design within") and "✘" in text
    missed = [t.key for t, _, after in hint.effects(run.metrics) if not teaching.meets(t, after)]
    assert missed
    for key in missed:
        assert re.search(rf"\b{key} [^,;]* → [^,;]*✘", text), key


def test_lessons_start_from_the_consistent_formulation(dashboard):
    for key, _, _, _ in teaching.LESSONS:
        design = teaching.lesson_design(key, dashboard.challenge)
        assert design["formulation.dragOpposesVelocity"] and design["radial.xFactor"] == 1.0
    runs = {key: dashboard.analyse({**teaching.lesson_design(key, dashboard.challenge),
                                    "stop_time": 0.2})
            for key in ("start", "under", "critical", "over", "solution")}
    assert all(r.validity.valid for r in runs.values())
    overshoot = {k: r.metrics.overshoot for k, r in runs.items()}
    assert overshoot["under"] > overshoot["start"] > 0.2
    assert overshoot["critical"] < 0.005 and overshoot["over"] < 0.005
    # the buttons' texts: "ζ ≈ 0.26, overshoot about 44 %", "overshoot 25 %, rings for 90 ms",
    # "no overshoot, ζ ≈ 1"
    assert teaching.equivalent(runs["under"])[0] == pytest.approx(0.26, abs=0.005)
    assert overshoot["under"] == pytest.approx(0.44, abs=0.01)
    assert overshoot["start"] == pytest.approx(0.25, abs=0.005)
    assert runs["start"].metrics.settling_time_absolute == pytest.approx(0.090, abs=0.001)
    assert teaching.equivalent(runs["critical"])[0] == pytest.approx(1.0, abs=0.01)
    assert all(v.met for v in teaching.assess(runs["solution"]))
    assert not all(v.met for v in teaching.assess(runs["start"]))


def test_prediction_text(sim1):
    text = teachview.prediction_text(sim1, 20, 50)
    assert "overshoot: predicted 20 %, actual 25.6 %, error -5.6 pp" in text
    assert "settling: predicted 50 ms, actual 66.9 ms, error -16.9 ms" in text


# --- export ------------------------------------------------------------------------------------

def test_snapshot_is_self_contained(tmp_path, dashboard, sim1, stiff):
    path = export.write_snapshot(tmp_path / "snap.html", stiff, field=dashboard.field,
                                 pinned=[sim1], reference_mass=dashboard.reference_mass)
    page = path.read_text(encoding="utf-8")
    assert page.count("<script src=") == 0
    assert "plotly.js v" in page  # inlined, once
    assert page.count('class="plotly-graph-div"') == len(figures.view_figures(stiff)) + 2
    assert tables.format_value(stiff.metrics.overshoot, 100, "%") in page
    assert "Design targets" in page and "Design</h4>" in page


def test_png_of_each_figure(tmp_path, sim1):
    figs = figures.view_figures(sim1)
    paths = export.write_pngs(tmp_path, figs)
    assert sorted(p.name for p in paths) == sorted(f"{name}.png" for name in figs)
    for path in paths:
        data = path.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_page_png_download_is_a_zip_of_every_figure(dashboard):
    design = dashboard.initial_design()
    download = dashboard.pngs(design, [design])
    assert download["filename"].endswith(".zip") and download["base64"]
    with zipfile.ZipFile(io.BytesIO(base64.b64decode(download["content"]))) as archive:
        assert sorted(archive.namelist()) == sorted(f"{name}.png" for name in GRAPHS)
        assert all(archive.read(name)[:4] == b"\x89PNG" for name in archive.namelist())


def test_teaching_splane_shows_the_root_locus_of_the_control_being_changed(dashboard, sim1):
    traces_ = dashboard.locus(dashboard.initial_design(), "web.dragScale")
    release = next(t for t in traces_ if "release" in t["name"])
    k = teachview.LOCUS_MULTIPLES.index(1.0)
    pole = np.asarray(next(p for p in sim1.operating_points
                           if p.name == "release").mode("y").poles)
    upper = pole[np.argmax(pole.imag)]
    assert release["x"][k] == pytest.approx(upper.real, rel=1e-9)
    assert release["y"][k] == pytest.approx(upper.imag, rel=1e-9)
    assert np.all(np.diff(release["x"]) < 0)  # more drag: the release poles move left
    fig = teachview.splane(sim1, [], False, traces_)
    assert len(traces(fig, "locus")) == 2


def test_no_target_is_met_by_a_run_that_is_not_physical(dashboard):
    wild = dashboard.analyse({**dashboard.initial_design(), "web.dragScale": 20.0})
    verdicts = teaching.assess(wild)
    assert math.isfinite(verdicts[0].value)  # the overshoot has a number ...
    assert not any(v.met for v in verdicts)  # ... but it describes no web
    rows = dict(teaching.targets_table(verdicts).rows)
    assert rows["overshoot"][4].text == "✘ not physical"
    assert teaching.equivalent(wild) is None
    block = teachview.hint_block(None, wild.metrics, 3, False, wild.validity.valid)
    assert "not a physical launch" in block[0].children


def test_poles_table_gives_damp_per_pole_and_what_each_point_is(sim1, fmu_paths):
    """Issue 25 items 2, 3, 5 on the dashboard: ζ and ωn per pole as python-control's damp
    gives them on the finite-difference Jacobian (a real pair lists both, ζ = 1 each, not the
    pair's 46.1 below the rest point), each point's kind (the launch's are snapshots, the rest
    point a switching point) and the mode's stability with the stated tolerance."""
    import control

    from slingctl.linearise import finite_difference_jacobian
    table = tables.poles_table(sim1, tuple(figures.POINT_GROUPS))
    header = [key for key, _ in table.columns]
    rows = {key: dict(zip(header, cells)) for key, cells in table.rows}
    by_name = {p.name: p for p in sim1.operating_points}
    for key, row in rows.items():
        name, label = key.rsplit("--", 1)
        point = by_name[name]
        mode = next(m for m in point.modes if m.label == label)
        wn, zeta, poles = control.damp(control.ss(
            finite_difference_jacobian(fmu_paths[2], sim1.parameters, point.state),
            np.zeros((4, 1)), np.eye(4)[:1], 0), doprint=False)
        shown = mode.poles[:1] if label != "real" else mode.poles
        nearest = [int(np.argmin(np.abs(poles - p))) for p in shown]
        cells = [float(v) for v in row["zeta"].text.split(", ")]
        assert cells == pytest.approx([zeta[k] for k in nearest], abs=5e-4 + 1e-6), key
        cells = [float(v) for v in row["wn"].text.split(", ")]
        assert cells == pytest.approx([wn[k] for k in nearest], abs=0.5 + 1e-6), key
        assert row["kind"].text == point.kind and row["stability"].text == mode.stability
    assert rows["below rest--real"]["zeta"].text == "1.000, 1.000"
    assert rows["below rest--real"]["kind"].text == "snapshot"
    assert rows["equilibrium--x-like"]["kind"].text == "switching point"
    assert rows["equilibrium--x-like"]["stability"].text == "marginal"
    assert "Snapshot: the web moves" in table.note and "within 0.0001 of" in table.note


# --- issue 26 item 6: advice and flags --------------------------------------------------------

def test_a_slow_launch_is_not_a_solver_failure(dashboard):
    """Kr x0.01 in the challenge web was "the launch failed ... the solver gave up": it is a
    slow launch (it does not rise halfway by 200 ms); the page says so and asks for a longer
    stop time, and at 2 s the same web rises and has its operating points."""
    design = {**dashboard.challenge, "stop_time": 0.2, "radial.stiffnessScale": 0.01}
    message, kind, views, *_ = dashboard.redraw(design, [])
    assert kind == "message flagged" and views == "views"
    text = " ".join(str(getattr(part, "children", "")) for part in message)
    assert "Slow launch" in text and "larger stop time" in text and "solver" not in text
    longer = dashboard.analyse({**design, "stop_time": 2.0})
    assert not longer.slow and longer.operating_points


def test_a_design_no_silk_can_build_is_flagged_and_its_numbers_marked(dashboard):
    message, kind, *_ = dashboard.redraw({**dashboard.initial_design(),
                                          "tension.stiffnessScale": 100.0}, [])
    assert kind == "message flagged"
    assert "350 GPa" in " ".join(str(getattr(p, "children", "")) for p in message)
    run = dashboard.analyse({**dashboard.initial_design(), "web.dragScale": 20.0})
    table = tables.view_tables(run)["metrics"]
    titles = dict(table.columns)
    assert titles["current"].startswith("this run ✘")
    assert all(cells[1].kind == "fail" and "not a physical launch" in cells[1].title
               for _, cells in table.rows)
    clean = tables.view_tables(dashboard.analyse(dashboard.initial_design()))["metrics"]
    assert all(cells[1].kind == "" for _, cells in clean.rows)


def test_the_explanations_state_only_relations_the_model_keeps(dashboard, sim1):
    """"ωn ≈ √(Kr/m)" gave 721 rad/s against the release's 290; the Kt relation holds."""
    text = " ".join(body for _, body in teachview.EXPLANATIONS)
    assert "ωn ≈ √(Kr/m)" not in text and "ωn ∝ √(Kr/m)" in text
    si = dashboard.simulator.calculated_parameters(
        {k: v for k, v in dashboard.initial_design().items() if k != "stop_time"},
        ["radial.stiffness", "tension.stiffness"])
    mass = dashboard.reference_mass
    release = next(p for p in sim1.operating_points if p.name == "release").mode("y")
    arrest = next(p for p in sim1.operating_points if p.name == "above rest").mode("y")
    assert math.sqrt(si["radial.stiffness"] / mass) == pytest.approx(721, abs=1)
    assert release.wn == pytest.approx(290, abs=3)          # ∝, not ≈
    assert "arrest's ωn ≈ √(Kt/m)" in text
    assert arrest.wn == pytest.approx(math.sqrt(si["tension.stiffness"] / mass), rel=0.02)


def test_exports_carry_the_teaching_tab_and_its_hint(dashboard):
    """Issue 26 item 9: the HTML and PNG exports skipped the Teaching tab's figures and hints."""
    design = {**teaching.lesson_design("start", dashboard.challenge), "stop_time": 0.2}
    hint = dashboard.hint(design)
    run = dashboard.analyse(design)
    page = dashboard.snapshot(design, [], "web.dragScale")["content"]
    assert 'id="snapshot-teach-response"' in page and 'id="snapshot-teach-splane"' in page
    assert "What the targets ask of a second-order system" in page
    assert html.escape(hint.text(run.metrics)) in page
    download = dashboard.pngs(design, [], "web.dragScale")
    with zipfile.ZipFile(io.BytesIO(base64.b64decode(download["content"]))) as archive:
        assert sorted(archive.namelist()) == sorted([f"{n}.png" for n in GRAPHS] + ["hint.txt"])
        assert archive.read("hint.txt").decode().strip() == hint.text(run.metrics)


def test_the_arrest_reading_links_the_regime_zeta_to_the_overshoot(dashboard, sim1):
    """Issue 26 item 7: the arrest mode's zeta = 0.224 gives 48.6 % by the step formula
    against the launch's 25.6 %: the arrest is entered at the crossing speed, and a linear
    arrest entered at 0.732 m/s peaks at 26.5 % of the step. The peak is checked against
    python-control's initial response of the point's own 4x4 Jacobian."""
    import control
    reading = teaching.arrest_reading(sim1)
    assert (round(reading.zeta, 3), round(reading.speed, 3)) == (0.224, 0.732)
    assert (round(reading.step_formula * 100, 1), round(reading.launch * 100, 1),
            round(reading.entered * 100, 1)) == (48.6, 25.6, 26.5)
    point = next(p for p in sim1.operating_points if p.name == "above rest")
    system = control.ss(point.A, np.zeros((4, 1)), np.eye(4), np.zeros((4, 1)))
    t = np.linspace(0.0, 0.03, 30001)
    response = control.initial_response(system, T=t, X0=[0.0, 0.0, 0.0, reading.speed])
    peak = float(np.max(response.outputs[2]))
    assert reading.entered == pytest.approx(peak / 0.012, rel=2e-3)
    assert metrics_module.zeta_from_overshoot(reading.step_formula) == pytest.approx(
        reading.zeta, rel=1e-9)
    text = dict(zip(VIEWS, dashboard.redraw(dashboard.initial_design(), [], "teaching")[4:]))[
        "arrest"]
    assert "48.6 %" in text and "25.6 %" in text and "26.5 %" in text and "0.732 m/s" in text


def test_the_page_writes_no_negative_zero_and_no_api_call(dashboard, sim1):
    """Issue 26 item 10: the poles table showed ζ "-0.000" (a pole 1e-5 right of the axis) and
    the field's bilinear cell said "pass operating_points=linearise(...)"."""
    assert figures.number(-4e-5, ".3f") == "0.000" and figures.number(-0.02, ".3f") == "-0.020"
    out = dict(zip(VIEWS, dashboard.redraw(dashboard.initial_design(), [], "explore",
                                           points=list(figures.POINT_GROUPS))[4:]))
    page = out["poles"] + out["equivalents"] + json.dumps(
        [t.get("hovertext") for t in out["splane"]["data"]], ensure_ascii=False)
    assert "-0.000" not in page and "−0.000" not in page
    assert "operating_points=" not in page and "linearise(" not in page


def test_pinned_poles_keep_their_points_symbols(sim1, stiff):
    """Issue 26 item 10: every pinned pole was the same open circle."""
    fig = figures.splane_figure(stiff, pinned=[sim1])
    (pinned,) = [t for t in fig["data"] if t["meta"]["kind"] == "poles"
                 and t["meta"]["run"] == "pinned"]
    current = {t["meta"]["points"][0]: t["marker"]["symbol"] for t in fig["data"]
               if t["meta"]["kind"] == "poles" and t["meta"]["run"] == "current"}
    symbols = pinned["marker"]["symbol"]
    assert len(set(symbols)) == len(current) > 1
    assert set(symbols) == {f"{s}-open" for s in current.values()}


def test_the_readme_quotes_the_hint_the_page_gives(dashboard):
    """The README's quoted hint from "Challenge start" is the page's, number for number."""
    from pathlib import Path
    design = {**teaching.lesson_design("start", dashboard.challenge), "stop_time": 0.2}
    text = dashboard.hint(design).text(dashboard.analyse(design).metrics)
    readme = " ".join((Path(__file__).resolve().parents[1] / "README.md").read_text().split())
    quoted = re.search(r'"(radial stiffness ×1 → [^"]*)"', readme).group(1)
    assert quoted in text
