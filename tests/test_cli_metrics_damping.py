"""Tests of `slingctl metrics` and `slingctl damping`: JSON with the expected keys and values,
the text tables, and one-line errors with exit status 2 for bad input."""

import json

import numpy as np
import pytest

from slingctl.cli import main
from slingctl.fielddata import default_field_data_path
from slingctl.simulator import Simulator

STEP_KEYS = {"rise_time", "peak", "peak_time", "overshoot", "overshoot_percent",
             "settling_time_relative", "settling_time_absolute", "settling_time_paper",
             "final_value", "initial_value", "step", "convention", "reasons"}


def run_json(capsys, *argv):
    assert main(list(argv) + ["--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_metrics_json_has_both_conventions_for_model_and_field(fmu_paths, capsys):
    out = run_json(capsys, "metrics", "--fmu", str(fmu_paths[2]),
                   "--field", str(default_field_data_path()))
    for source in ("model", "field"):
        assert set(out[source]) >= {"on-sample", "interpolated"}
        for convention in ("on-sample", "interpolated"):
            assert STEP_KEYS <= set(out[source][convention])
            assert out[source][convention]["convention"] == convention
    model = out["model"]["interpolated"]
    assert model["final_value"] == 0.0 and model["initial_value"] == pytest.approx(-0.012)
    assert model["peak"] == pytest.approx(15.07e-3, abs=0.02e-3)  # MODEL.md section 6
    field = out["field"]["on-sample"]
    assert field["overshoot_percent"] == pytest.approx(17.93, abs=0.01)  # MODEL.md section 5
    assert field["settling_time_paper"] == pytest.approx(37.84e-3, abs=0.01e-3)
    assert out["absolute_band"] == pytest.approx(1.75e-3)


def test_metrics_final_value_option(fmu_paths, capsys):
    last = run_json(capsys, "metrics", "--fmu", str(fmu_paths[2]), "--final-value", "last")
    number = run_json(capsys, "metrics", "--fmu", str(fmu_paths[2]), "--final-value", "0.001")
    with Simulator(fmu_paths[2]) as sim:
        y_end = sim.launch(preset="sim1", outputs=["position.y"]).y[-1]
    assert last["model"]["on-sample"]["final_value"] == y_end
    m = number["model"]["on-sample"]
    assert m["overshoot"] == pytest.approx((m["peak"] - 0.013) / 0.013, rel=1e-12)
    assert number["model"]["on-sample"]["final_value"] == 0.001
    assert "field" not in last


def test_metrics_text_table(fmu_paths, capsys):
    assert main(["metrics", "--fmu", str(fmu_paths[2]), "--set", "release.x0=-1.8mm"]) == 0
    text = capsys.readouterr().out
    assert "model on-sample" in text and "model interpolated" in text
    assert "overshoot [%]" in text and "settling time, paper's rule [ms]" in text
    assert "settling time, 2 % band [ms]" in text and "settling time, ±1 BL [ms]" in text
    assert "times in ms from the release" in text  # the one origin of the table, stated


def test_metrics_states_each_na_reason_once(fmu_paths, capsys):
    assert main(["metrics", "--fmu", str(fmu_paths[2]), "--set", "web.dragScale=0.01"]) == 0
    text = capsys.readouterr().out
    reasons = text.split("n/a:\n")[1].split("\n\n")[0].splitlines()
    assert len(reasons) == 3  # three settling times, each said once for both conventions
    assert all("(model on-sample, model interpolated)" in line for line in reasons)


def test_metrics_json_has_units_and_final_value_takes_a_unit(fmu_paths, capsys):
    out = run_json(capsys, "metrics", "--fmu", str(fmu_paths[2]), "--final-value", "5mm")
    assert out["model"]["interpolated"]["final_value"] == pytest.approx(5e-3, rel=1e-12)
    assert out["units"]["peak"] == "m" and out["units"]["rise_time"] == "s"
    assert out["units"]["overshoot"] == "1" and out["units"]["overshoot_percent"] == "%"


def test_damping_json(fmu_paths, capsys):
    out = run_json(capsys, "damping", "--fmu", str(fmu_paths[2]),
                   "--field", str(default_field_data_path()))
    names = [p["name"] for p in out["operating_points"]]
    assert names[:5] == ["release", "mid-launch", "above rest", "below rest", "equilibrium"]
    release = out["operating_points"][0]
    assert set(release) >= {"regime", "taut", "kind", "state", "derivatives", "time", "A",
                            "poles", "modes", "stability", "fd_max_rel_error", "notes", "io"}
    x_mode, y_mode = release["modes"]
    assert (x_mode["axis"], x_mode["anti_damped"], x_mode["stability"]) == ("x", True,
                                                                            "anti-damped")
    assert y_mode["wn"] == pytest.approx(290.0, rel=0.01)
    assert set(y_mode["poles"][0]) == {"re", "im", "wn", "zeta"}
    assert release["kind"] == "snapshot" and release["stability"].startswith("unstable")
    assert [e["method"] for e in out["equivalent"]] == ["overshoot", "log-decrement",
                                                        "least-squares", "bilinear"]
    assert out["equivalent"][0]["zeta"] == pytest.approx(0.40, abs=0.03)
    assert out["field"]["equivalent"][0]["zeta"] == pytest.approx(0.48, abs=0.01)
    assert out["field"]["equivalent"][3]["zeta"] is None  # no operating points for the field


def test_damping_text(fmu_paths, capsys):
    assert main(["damping", "--fmu", str(fmu_paths[2]), "--preset", "consistent"]) == 0
    text = capsys.readouterr().out
    assert "above rest at" in text and "equivalent second-order system" in text
    assert "anti-damped" not in text


@pytest.mark.parametrize("argv, message", [
    (["metrics", "--set", "radial.nope=1"], "unknown parameter 'radial.nope'"),
    (["damping", "--set", "radial.nope=1"], "unknown parameter 'radial.nope'"),
    (["metrics", "--field", "missing.csv"], "field data file not found"),
    (["damping", "--field", "missing.csv"], "field data file not found"),
    (["metrics", "--final-value", "soon"], "--final-value must be rest, last or"),
])
def test_bad_input_exits_2_with_one_line(fmu_paths, capsys, argv, message):
    assert main(argv + ["--fmu", str(fmu_paths[2])]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0]
    assert lines[0].startswith(f"slingctl {argv[0]}: error: ")


def test_damping_json_has_one_input_matrix_with_its_columns_named(fmu_paths, capsys):
    """Issue 25 item 10: the damping JSON carried B twice, the point's with 2 columns (the
    forces) and io.B with 3 (and the line): one layout now, io.B with io.inputs naming its
    columns. Each column is the derivative of the state derivatives with respect to the input
    it names, as central differences of the FMU's derivatives give it."""
    from slingctl.linearise import _instance
    out = run_json(capsys, "damping", "--fmu", str(fmu_paths[2]))
    me = _instance(fmu_paths[2])
    for point in out["operating_points"]:
        assert "B" not in point
        io = point["io"]
        B = np.array(io["B"])
        assert B.shape == (4, len(io["inputs"])) and io["states"] == ["position.x", "velocity.x",
                                                                        "position.y", "velocity.y"]
        for j, name in enumerate(io["inputs"]):
            h = 1e-8 if name.startswith("input.force") else 1e-9
            columns = []
            for sign in (1.0, -1.0):
                with me.lock:
                    me.prepare({**out["parameters"], name: sign * h})
                    me.set_state(np.array(point["state"]))
                    columns.append(me.derivatives())
            fd = (columns[0] - columns[1]) / (2 * h)
            np.testing.assert_allclose(B[:, j], fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())
