"""Tests of `slingctl report`, slingctl.report and slingctl.figures.

The report's numbers are checked against direct calls (step_metrics, the FMU) to 1e-12 relative
(the same deterministic computation) and against MODEL.md to its printed digits.
"""

import base64
import contextlib
import io
import json
import math
import re

import numpy as np
import pytest

from slingctl import Simulator, cli, step_metrics
from slingctl.errors import SlingctlError
from slingctl.fielddata import default_field_data_path, load_field_data
from slingctl.figures import poles_figure, response_figure
from slingctl.linearise import linearise
from slingctl.metrics import CONVENTIONS, zeta_from_overshoot
from slingctl.outputs import Outputs
from slingctl.report import (FIGURES, Heading, Paragraph, Report, claim_folder,
                             write_report)

FIELD = default_field_data_path()
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
METRIC_FIELDS = ("rise_time", "peak", "peak_time", "overshoot", "undershoot",
                 "settling_time_relative", "settling_time_absolute", "settling_time_paper",
                 "final_value", "initial_value", "step")


def run_cli(argv, capsys):
    """Exit status, stdout and stderr lines of one `slingctl` call."""
    status = cli.main(argv)
    captured = capsys.readouterr()
    return status, captured.out, captured.err.strip().splitlines()


@pytest.fixture(scope="module")
def sim2_report(fmu_paths, tmp_path_factory):
    """`slingctl report --preset sim2 --field <shared csv> -o <tmp>/out`, run once:
    (exit status, folder, what it wrote on stderr)."""
    folder = tmp_path_factory.mktemp("sim2") / "out"
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        status = cli.main(["report", "--preset", "sim2", "--field", str(FIELD),
                           "-o", str(folder)])
    return status, folder, stderr.getvalue()


@pytest.fixture(scope="module")
def sim2_data(sim2_report):
    return json.loads((sim2_report[1] / "report.json").read_text())


@pytest.fixture(scope="module")
def sim2_launch(fmu_paths):
    with Simulator(fmu_paths[2]) as sim:
        return sim.launch(preset="sim2")


def test_report_writes_html_markdown_json_and_figures(sim2_report):
    status, folder, stderr = sim2_report
    assert status == 0
    expected = {"report.html", "report.md", "report.json"} | {f"{n}.png" for n in FIGURES}
    assert {p.name for p in folder.iterdir()} == expected
    assert not list(folder.parent.glob(".out.*"))  # no staging folder left
    progress = stderr.strip().splitlines()
    assert len(progress) >= 4 and all(line.startswith("slingctl report: ") for line in progress)


def test_json_peak_and_metrics_match_a_direct_step_metrics_call(sim2_data, sim2_launch):
    model = sim2_data["model"]
    assert model["metrics"]["interpolated"]["peak"] == pytest.approx(14.81e-3, abs=5e-6)
    assert model["final_value"] == 0.0
    for convention in CONVENTIONS:
        direct = step_metrics(sim2_launch.time, sim2_launch.y, final_value=0.0,
                              absolute_band=1.75e-3, convention=convention)
        written = model["metrics"][convention]
        for name in METRIC_FIELDS:
            assert written[name] == pytest.approx(getattr(direct, name), rel=1e-12, abs=1e-15)


def test_json_field_metrics_and_comparison(sim2_data):
    field = load_field_data(FIELD)
    for convention in CONVENTIONS:
        direct = step_metrics(field.t, field.y, convention=convention)
        written = sim2_data["field"]["metrics"][convention]
        for name in METRIC_FIELDS:
            assert written[name] == pytest.approx(getattr(direct, name), rel=1e-12, abs=1e-15)
    assert sim2_data["field"]["metrics"]["on-sample"]["peak"] == pytest.approx(14.58e-3,
                                                                              abs=5e-6)
    convention = sim2_data["comparison"]["convention"]
    for row in sim2_data["comparison"]["metrics"]:
        model = sim2_data["model"]["metrics"][convention][row["metric"]]
        measured = sim2_data["field"]["metrics"][convention][row["metric"]]
        assert (row["model"], row["field"]) == (model, measured)
        if measured:
            assert row["relative_difference"] == pytest.approx((model - measured) / measured,
                                                               rel=1e-12)
    errors = sim2_data["comparison"]["trajectory"]
    assert errors["frames"] == len(field.t)
    assert 0.0 < errors["rms_y_error"] <= errors["max_abs_y_error"] < 5e-3


def test_json_parameters_and_derived_coefficients(sim2_data):
    assert sim2_data["parameters_set"] == {"release.x0": -1.8e-3}
    assert sim2_data["parameters"]["release.x0"] == -1.8e-3
    assert sim2_data["parameters"]["radial.E"] == 4.5e9
    assert sim2_data["parameters"]["formulation.dragOpposesVelocity"] is False
    derived = {k: v["value"] for k, v in sim2_data["derived"].items()}
    # MODEL.md section 3, to its printed digits
    assert derived["radial.stiffness"] == pytest.approx(0.833, abs=5e-4)
    assert derived["tension.stiffness"] == pytest.approx(0.0458, abs=5e-5)
    assert derived["web.dragCoefficient"] == pytest.approx(2.41e-4, abs=5e-7)
    assert derived["spider.quadraticDragCoefficient"] == pytest.approx(8.30e-7, abs=5e-10)


def test_json_poles_estimates_and_table2(sim2_data):
    points = {p["name"]: p for p in sim2_data["operating_points"]}
    assert {"release", "above rest", "below rest"} <= set(points)
    for point in points.values():
        assert point["regime"] and len(point["poles"]) == 4
        for mode in point["modes"]:
            assert mode["label"] in ("x-like", "y-like", "real")
            assert {"wn", "zeta", "time_constant", "anti_damped"} <= set(mode)
    above = next(m for m in points["above rest"]["modes"] if m["axis"] == "y")
    assert above["wn"] == pytest.approx(169.0, abs=1.0)  # MODEL.md section 7
    overshoot = next(e for e in sim2_data["equivalent_second_order"]["model"]
                     if e["method"] == "overshoot")
    assert overshoot["zeta"] == pytest.approx(
        zeta_from_overshoot(sim2_data["model"]["metrics"]["interpolated"]["overshoot"]),
        rel=1e-12)
    assert overshoot["zeta"] == pytest.approx(0.4, abs=0.05)  # MODEL.md section 7
    field = next(e for e in sim2_data["equivalent_second_order"]["field"]
                 if e["method"] == "overshoot")
    assert field["zeta"] == pytest.approx(0.48, abs=0.005)
    peak = next(r for r in sim2_data["table2"]["rows"] if r["key"] == "peak")
    assert abs(peak["cells"]["sim2"]["relative_error"]) < 0.02


def test_html_embeds_every_figure_and_nothing_external(sim2_report):
    page = (sim2_report[1] / "report.html").read_text()
    images = re.findall(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    assert len(images) == len(FIGURES)
    assert all(base64.b64decode(data).startswith(PNG_MAGIC) for data in images)
    references = re.findall(r"""(?:src|href)\s*=\s*["']?([^"'\s>]+)""", page, re.IGNORECASE)
    assert len(references) == len(FIGURES)
    assert all(r.startswith("data:image/png;base64,") for r in references)
    assert "url(" not in page and "@import" not in page and "<link" not in page.lower()


def test_markdown_refers_to_the_png_files_beside_it(sim2_report):
    folder = sim2_report[1]
    text = (folder / "report.md").read_text()
    linked = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert sorted(linked) == sorted(f"{n}.png" for n in FIGURES)
    assert all((folder / name).read_bytes().startswith(PNG_MAGIC) for name in linked)
    assert "| Peak (mm) | 14.58 | 14.58 |" in text  # Table 2's field column


def test_default_report_is_sim1_into_report_folder(fmu_paths, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    status, out, _ = run_cli(["report"], capsys)
    assert status == 0 and "report.html" in out
    data = json.loads((tmp_path / "report" / "report.json").read_text())
    assert data["launch"]["preset"] == "sim1"
    assert data["model"]["metrics"]["interpolated"]["peak"] == pytest.approx(15.07e-3, abs=5e-6)
    release = next(p for p in data["operating_points"] if p["name"] == "release")
    y_mode = next(m for m in release["modes"] if m["label"] == "y-like")
    assert float(f"{y_mode['zeta']:.2g}") == 0.12  # MODEL.md section 7
    assert float(f"{y_mode['wn']:.2g}") == 290.0


def test_missing_field_file_exits_2_and_writes_nothing(tmp_path, capsys):
    status, out, err = run_cli(["report", "--field", str(tmp_path / "none.csv"),
                                "-o", str(tmp_path / "out")], capsys)
    assert status == 2 and out == ""
    assert len(err) == 1 and "field data file not found" in err[0]
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("target", ["a-file", "a-file/report"])
def test_unwritable_output_exits_2_and_writes_nothing(tmp_path, capsys, target):
    (tmp_path / "a-file").write_text("keep me")
    status, out, err = run_cli(["report", "-o", str(tmp_path / target)], capsys)
    assert status == 2 and out == ""
    assert len(err) == 1 and "cannot write the report" in err[0]
    assert [p.name for p in tmp_path.iterdir()] == ["a-file"]
    assert (tmp_path / "a-file").read_text() == "keep me"


def small_report():
    return Report(data={"answer": 42}, figures={name: PNG_MAGIC for name in FIGURES},
                  blocks=(Heading("A report", 1), Paragraph("text")))


#: A report.json as slingctl writes it (its mark: slingctl_version, see slingctl.ownership).
OLD_REPORT = '{"slingctl_version": "0.0.1", "answer": 41}'


def test_write_report_replaces_a_previous_report(tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "report.json").write_text(OLD_REPORT)
    write_report(small_report(), folder)
    assert json.loads((folder / "report.json").read_text()) == {"answer": 42}
    assert "<h1>A report</h1>" in (folder / "report.html").read_text()
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_write_report_replaces_a_report_slingctl_did_not_write_only_with_overwrite(tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "report.json").write_text('{"answer": "mine"}')
    with pytest.raises(SlingctlError, match="not written by slingctl: replace it with "
                                            "--overwrite"):
        write_report(small_report(), folder)
    assert (folder / "report.json").read_text() == '{"answer": "mine"}'
    with Outputs("slingctl report", overwrite=True) as out:
        write_report(small_report(), claim_folder(out, folder), out)
    assert json.loads((folder / "report.json").read_text()) == {"answer": 42}


def test_write_report_keeps_a_folder_with_other_files(tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "notes.txt").write_text("mine")
    with pytest.raises(SlingctlError, match="notes.txt"):
        write_report(small_report(), folder)
    assert [p.name for p in folder.iterdir()] == ["notes.txt"]


def test_failure_while_writing_leaves_nothing_behind(tmp_path, monkeypatch):
    def broken(report):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr("slingctl.report.render_markdown", broken)
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "report.json").write_text(OLD_REPORT)
    with pytest.raises(SlingctlError, match="No space left"):
        write_report(small_report(), folder)
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
    assert (folder / "report.json").read_text() == OLD_REPORT


def test_response_figure_marks_the_metrics(sim2_launch):
    field = load_field_data(FIELD)
    m = step_metrics(sim2_launch.time, sim2_launch.y, final_value=0.0)
    ax = response_figure(sim2_launch, m, field).axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    np.testing.assert_allclose(lines["model"].get_ydata(), (sim2_launch.y + 0.012) * 1e3,
                               atol=1e-12)
    np.testing.assert_array_equal(lines["field data"].get_xdata(), field.t * 1e3)
    peak = next(line for label, line in lines.items() if label.startswith("peak"))
    np.testing.assert_allclose(np.ravel(peak.get_xydata()),
                               [m.peak_time * 1e3, m.peak * 1e3], rtol=1e-12)
    rise = next(line for label, line in lines.items() if label.startswith("rise"))
    np.testing.assert_allclose(rise.get_ydata(), [1.2, 10.8], rtol=1e-12)  # 10 %, 90 % of 12 mm


def test_poles_figure_plots_every_pole(fmu_paths, sim2_launch):
    points = linearise(trajectory=sim2_launch, fmu=fmu_paths[2])
    ax = poles_figure(points).axes[0]
    plotted = {complex(x, y) for line in ax.get_lines() if line.get_linestyle() == "None"
               for x, y in line.get_xydata()}
    wanted = {complex(p) for op in points for m in op.modes for p in m.poles}
    assert wanted == plotted
    assert math.isclose(ax.get_ylim()[1], 1.15 * max(abs(p) for p in wanted), rel_tol=1e-12)


def test_the_poles_table_gives_damp_per_pole_kind_and_stability(sim2_report, sim2_data):
    """Issue 25 items 2, 3, 5 in the report: each mode's row has ζ and ωn per pole as
    python-control's damp gives them for the report's own poles (a real pair: ζ = 1, 1),
    the point's kind and the mode's stability."""
    import control
    text = (sim2_report[1] / "report.md").read_text()
    rows = [line for line in text.splitlines() if line.startswith("| below rest ")]
    assert rows, "no row for the point below the rest point"
    points = {p["name"]: p for p in sim2_data["operating_points"]}
    for line in rows:
        cells = [c.strip() for c in line.strip("|").split("|")]
        name, kind, _, _, label, _, wn, zeta, _, stability, _ = cells
        assert kind == points[name]["kind"] == "snapshot"
        mode = next(m for m in points[name]["modes"] if m["label"] == label)
        poles = [complex(p["re"], p["im"]) for p in mode["poles"]]
        shown = poles if label == "real" else poles[:1]
        their_wn, their_zeta, their_poles = control.damp(control.tf([1.0], np.poly(poles)),
                                                         doprint=False)
        nearest = [int(np.argmin(np.abs(their_poles - p))) for p in shown]
        assert [float(v) for v in zeta.split(", ")] == pytest.approx(
            [their_zeta[k] for k in nearest], abs=5e-4)
        assert [float(v) for v in wn.split(", ")] == pytest.approx(
            [their_wn[k] for k in nearest], abs=0.05 + 1e-9)
        assert stability == mode["stability"]
    real = next(c for c in (r.split("|") for r in rows) if c[5].strip() == "real")
    assert real[8].strip() == "1.000, 1.000"
