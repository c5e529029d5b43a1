"""The Python API's checks (misspelt names, values with units, a closed Simulator), units as
written anywhere (µPa·s, TPa, ms), and the `params` table."""

import pytest

from slingctl import Simulator, SlingctlError
from slingctl.cli import main
from slingctl.units import parse_quantity, to_declared_unit


@pytest.fixture(scope="module")
def sim(fmu_paths):
    with Simulator(fmu_paths[2]) as simulator:
        yield simulator


def test_a_misspelt_name_in_the_values_dict_gets_did_you_mean(sim):
    with pytest.raises(SlingctlError, match=r"unknown parameter 'radial.stifnessScale' "
                                            r"\(did you mean radial.stiffnessScale"):
        sim.launch({"radial.stifnessScale": 2.0}, stop_time=0.01)
    with pytest.raises(SlingctlError, match="did you mean radial.stiffnessScale"):
        sim.launch(overrides={"radial.stifnessScale": 2.0}, stop_time=0.01)


def test_values_may_carry_units_as_strings(sim):
    with_units = sim.launch({"radial.E": "3.5GPa", "release.x0": "-1.8 mm",
                             "formulation.trueTensionDirection": "false"}, stop_time=0.02)
    plain = sim.launch({"radial.E": 3.5e9, "release.x0": -1.8e-3}, stop_time=0.02)
    assert (with_units.y == plain.y).all()
    assert with_units.parameters["radial.E"] == 3.5e9
    with pytest.raises(SlingctlError, match="radial.E is in Pa: unit 'mm' does not convert"):
        sim.launch({"radial.E": "3mm"}, stop_time=0.01)


def test_a_closed_simulator_says_it_is_closed(fmu_paths):
    sim = Simulator(fmu_paths[2])
    sim.close()
    with pytest.raises(SlingctlError, match="this Simulator is closed"):
        sim.launch(stop_time=0.01)
    with pytest.raises(SlingctlError, match="this Simulator is closed"):
        sim.calculated_parameters({}, ["radial.stiffness"])


def test_out_of_range_messages_have_no_numpy_reprs(sim):
    import numpy as np
    with pytest.raises(SlingctlError) as caught:
        sim.launch({"spider.mass": np.float64(10.0)}, stop_time=0.01)
    assert str(caught.value).startswith("spider.mass = 10.0 kg is outside")
    with pytest.raises(SlingctlError, match=r"positive number of seconds, not -1\.0$"):
        sim.launch(stop_time=np.float64(-1.0))


@pytest.mark.parametrize("text, declared, value", [
    ("18µPa·s", "Pa.s", 18e-6), ("18 μPa.s", "Pa.s", 18e-6), ("18uPa*s", "Pa.s", 18e-6),
    ("1.5mPa·s", "Pa.s", 1.5e-3), ("1TPa", "Pa", 1e12), ("4.5 GPa", "Pa", 4.5e9),
    ("200ms", "s", 0.2), ("50 µs", "s", 5e-5), ("5mm", "m", 5e-3), ("-1.8 mm", "m", -1.8e-3),
    ("1.6mg", "kg", 1.6e-6), ("1 g/cm³", "kg/m3", 1e3), ("0.2", "s", 0.2)])
def test_units_are_accepted_as_written(text, declared, value):
    assert parse_quantity(text, declared, "x") == pytest.approx(value, rel=1e-12)


def test_a_unit_of_another_quantity_is_refused_with_the_choices():
    with pytest.raises(SlingctlError, match=r"x is in s: unit 'mm' does not convert to it "
                                            r"\(use one of: s, ms, µs, ns\)"):
        to_declared_unit(1.0, "mm", "s", "x")


def test_launch_options_take_units(fmu_paths, tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert main(["launch", "--fmu", str(fmu_paths[2]), "--stop-time", "20ms",
                 "--output-interval", "0.5ms", "--set", "air.viscosity=18µPa·s",
                 "-o", str(a)]) == 0
    assert main(["launch", "--fmu", str(fmu_paths[2]), "--stop-time", "0.02",
                 "--output-interval", "5e-4", "--set", "air.viscosity=1.8e-5", "-o", str(b)]) == 0
    assert a.read_bytes() == b.read_bytes()


def test_params_is_a_table_with_integers_switches_and_calculated_parameters(fmu_paths, capsys):
    assert main(["params", "--fmu", str(fmu_paths[2])]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].split() == ["name", "default", "unit", "valid", "kind", "description"]
    rows = {line.split()[0]: line.split() for line in lines if line.startswith("  ")}
    assert rows["radial.count"][1:5] == ["8", "1", "to", "1000"]  # an integer, as one
    assert rows["radial.count"][5] == "integer"
    assert rows["formulation.trueTensionDirection"][1:6] == ["false", "true", "or", "false",
                                                              "switch"]
    assert rows["radial.E"][1:4] == ["4.5e+09", "Pa", "[1e+06,"]
    calculated = lines.index(next(l for l in lines if l.startswith("calculated parameters")))
    derived = {line.split()[0]: line.split() for line in lines[calculated + 1:calculated + 5]}
    assert set(derived) == {"radial.stiffness", "tension.stiffness", "web.dragCoefficient",
                            "spider.quadraticDragCoefficient"}
    assert derived["radial.stiffness"][2] == "N/m"
    assert float(derived["radial.stiffness"][1]) == pytest.approx(0.8328, rel=1e-3)


@pytest.mark.parametrize("version", [2, 3])
def test_an_error_of_the_fmu_is_quoted_and_the_next_launch_runs(fmu_paths, version):
    """The FMU's own refusal (the release point on a radial anchor: each value is in range) is
    quoted in FMI 3 too, whose FMU calls no logger under loggingOn = false unless the Simulator
    enables the status categories; the Simulator's next launch starts afresh."""
    with Simulator(fmu_paths[version]) as simulator:
        with pytest.raises(SlingctlError, match="the release point .* lies on a radial anchor"):
            simulator.launch({"release.x0": -0.03395, "release.y0": 0.0}, stop_time=0.01)
        launch = simulator.launch(stop_time=0.01)
        assert launch.y[-1] > launch.y[0]  # under way
