"""The dashboard without a browser: its figures, tables, controls, teaching verdicts and exports
hold slingctl's own numbers (a fresh launch, step_metrics, linearise), and its callbacks keep no
state between calls."""

import base64
import io
import json
import math
import zipfile

import numpy as np
import pytest
from dash import no_update

from slingctl.dashboard import controls, export, figures, tables, teaching
from slingctl.dashboard.app import GRAPHS, Dashboard, create_app
from slingctl.dashboard.run import OUTPUT_INTERVAL, STOP_TIME, preset_parameters
from slingctl.fielddata import default_field_data_path, load_field_data
from slingctl.linearise import linearise
from slingctl.metrics import step_metrics
from slingctl.parameters import settable
from slingctl.simulator import Simulator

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
    np.testing.assert_allclose(y["x"], fresh.time * 1e3, rtol=0, atol=1e-12)
    np.testing.assert_allclose(y["y"], (fresh.y - fresh.y[0]) * 1e3, rtol=0, atol=1e-12)
    assert y["y"][0] == 0.0 and y["y"][-1] == pytest.approx(12.0, abs=0.1)  # y0 = -12 mm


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
    expected = np.concatenate([p.poles for p in points])
    found = traces(figures.splane_figure(sim1), "poles")
    shown = np.concatenate([np.asarray(t["x"]) + 1j * np.asarray(t["y"]) for t in found])
    np.testing.assert_allclose(np.sort_complex(shown), np.sort_complex(expected), rtol=1e-12)
    by_name = {p.name: p for p in points}
    for trace in found:  # one trace per regime, coloured by it
        regimes = {by_name[name].regime for name in trace["meta"]["points"]}
        assert len(regimes) == 1 and trace["meta"]["regimes"] == sorted(regimes)
        assert trace["name"] == figures.legend_regime(*regimes)
        assert set(trace["marker"]["color"]) == {figures.regime_colour(*regimes)}
    assert len({figures.regime_colour(r) for t in found for r in t["meta"]["regimes"]}) == \
        len(found)
    # MODEL.md section 7: the release y-mode near 290 rad/s with zeta 0.12
    release = by_name["release"].mode("y")
    assert release.wn == pytest.approx(290, rel=0.02)
    assert release.zeta == pytest.approx(0.12, abs=0.01)


def test_stiffer_radials_overshoot_more_and_their_poles_move_out(sim1, stiff):
    assert stiff.metrics.overshoot > sim1.metrics.overshoot + 0.2

    def release_poles(run):
        trace = next(t for t in traces(figures.splane_figure(run), "poles")
                     if "release" in t["meta"]["points"])
        k = trace["meta"]["points"].index("release")
        return np.abs(np.asarray(trace["y"])[4 * k:4 * k + 4])

    assert np.all(release_poles(stiff) > release_poles(sim1))


def test_compare_mode_overlays_the_pinned_run(sim1, stiff):
    fig = figures.response_figure(stiff, pinned=sim1)
    np.testing.assert_allclose(only(fig, "y", "pinned")["y"], figures.displacement_mm(sim1, "y"))
    np.testing.assert_allclose(only(fig, "y")["y"], figures.displacement_mm(stiff, "y"))
    pinned_poles = only(figures.splane_figure(stiff, pinned=sim1), "poles", "pinned")
    assert len(pinned_poles["x"]) == sum(len(p.poles) for p in sim1.operating_points)
    path = figures.path_figure(stiff, pinned=sim1)
    assert len(traces(path, "x", "pinned")) == len(traces(path, "path", "pinned")) == 1
    assert not traces(figures.path_figure(stiff), "x", "pinned")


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
    from plotly.io.json import to_json_plotly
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


def test_equivalents_table_holds_each_method(sim1):
    table = tables.view_tables(sim1)["equivalents"]
    assert [key for key, _ in table.rows] == [e.method for e in sim1.equivalents]
    overshoot = dict(table.rows)["overshoot"][1].text
    first = sim1.equivalents[0]
    assert overshoot == f"ζ = {first.zeta:.3f}, ωn = {first.wn:.0f} rad/s"
    assert sim1.equivalents[0].zeta == pytest.approx(0.4, abs=0.01)  # MODEL.md section 7


def test_html_and_dash_tables_show_the_same_cells(sim1):
    table = tables.view_tables(sim1)["metrics"]
    text = tables.html_table(table)
    for _, cells in table.rows:
        for cell in cells:
            assert f">{cell.text}</td>" in text.replace("&#x27;", "'")
    rendered = tables.dash_table(table).to_plotly_json()
    assert tables.cell_id(table, "overshoot", "current") in json.dumps(
        rendered, default=lambda c: c.to_plotly_json())


# --- controls ----------------------------------------------------------------------------------

def test_out_of_range_values_are_refused_with_the_declared_range(dashboard):
    ids = [controls.number_id(c.name) for c in controls.CONTROLS]
    shown = controls.display_values(dashboard.reference)["numbers"]
    numbers = [shown[i["name"]] for i in ids]
    numbers[ids.index(controls.number_id("radial.E"))] = 5000.0  # GPa; the FMU stops at 1000
    numbers[ids.index(controls.number_id("spider.mass"))] = None  # an empty box
    design, message, classes = dashboard.read_design(numbers, ids, [])
    assert design is no_update  # nothing reaches the store, so nothing reaches the FMU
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
    assert design == controls.controlled(preset_parameters(dashboard.simulator, "consistent"))
    boxes, _ = dashboard.preset_inputs("1d", ids)
    assert boxes[ids.index(controls.number_id("release.x0"))] == 0.0


def test_slider_positions():
    assert controls.slider_position(3.0) == pytest.approx(math.log10(3.0), abs=1e-4)
    assert controls.slider_position(1e6) == controls.SLIDER_DECADES[1]
    assert controls.slider_position(1e-6) == controls.SLIDER_DECADES[0]
    assert controls.slider_position(0.0) is None  # Kt = 0: no tension line, slider stays


# --- callbacks keep no state -------------------------------------------------------------------

def test_redraw_depends_on_its_inputs_only(dashboard):
    design = dashboard.initial_design()
    other = {**design, **TUNED}
    first = dashboard.redraw(design, None)
    dashboard.redraw(other, design)  # another session, in compare mode
    again = dashboard.redraw(design, None)
    for a, b in zip(first[:len(GRAPHS)], again[:len(GRAPHS)]):
        assert json.dumps(a, default=np.ndarray.tolist) == json.dumps(b, default=np.ndarray.tolist)
    assert str(first[len(GRAPHS)]) == str(again[len(GRAPHS)])
    assert Dashboard.pin("pin", design) == design and Dashboard.pin("unpin", design) is None


def test_a_failed_analysis_leaves_the_views_and_says_why(dashboard):
    above = {**dashboard.initial_design(), "release.y0": 0.005}  # released above the rest point
    out = dashboard.redraw(above, None)
    assert all(view is no_update for view in out[:-1])
    assert out[-1].startswith("launch failed:") and "release.y0 < 0" in out[-1]


def test_app_builds_and_serves_its_scripts_locally(dashboard):
    app = create_app(dashboard)
    assert app.config.serve_locally
    client = app.server.test_client()
    page = client.get("/").get_data(as_text=True)
    assert "http://" not in page.replace("http://www.w3.org", "") and "https://" not in page
    scripts = [s for s in page.split('src="')[1:]]
    assert scripts and all(s.startswith("/") for s in scripts)


# --- teaching ----------------------------------------------------------------------------------

def test_teaching_targets(dashboard, sim1):
    verdicts = {v.key: v for v in teaching.assess(sim1, dashboard.reference_mass)}
    assert not verdicts["overshoot"].met and verdicts["overshoot"].value == "25.6 %"
    assert not verdicts["settling"].met and verdicts["rise"].met and verdicts["mass"].met
    tuned = dashboard.analyse({**dashboard.initial_design(), **TUNED})
    assert all(v.met for v in teaching.assess(tuned, dashboard.reference_mass))
    heavier = dashboard.analyse({**dashboard.initial_design(), **TUNED, "spider.mass": 3.2e-6})
    assert not {v.key: v for v in teaching.assess(heavier, dashboard.reference_mass)}["mass"].met
    caption = teaching.targets_table(teaching.assess(tuned, dashboard.reference_mass)).caption
    assert caption == "Design targets: 4 of 4 met"
    for _, text in teaching.EXPLANATIONS:  # two sentences each
        assert text.count(". ") + 1 == 2 and text.endswith(".")


# --- export ------------------------------------------------------------------------------------

def test_snapshot_is_self_contained(tmp_path, dashboard, sim1, stiff):
    path = export.write_snapshot(tmp_path / "snap.html", stiff, field=dashboard.field,
                                 pinned=sim1, reference_mass=dashboard.reference_mass)
    page = path.read_text(encoding="utf-8")
    assert page.count("<script src=") == 0
    assert "plotly.js v" in page  # inlined, once
    assert page.count('class="plotly-graph-div"') == len(figures.view_figures(stiff))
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
    download = dashboard.pngs(design, design)
    assert download["filename"].endswith(".zip") and download["base64"]
    with zipfile.ZipFile(io.BytesIO(base64.b64decode(download["content"]))) as archive:
        assert sorted(archive.namelist()) == sorted(f"{name}.png" for name in GRAPHS)
        assert all(archive.read(name)[:4] == b"\x89PNG" for name in archive.namelist())
