"""slingctl.validity on real launches of both formulations: which are inside what the
formulation represents, and the reasons and advice of those that are not."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from slingctl.errors import SlingctlError
from slingctl.simulator import Simulator
from slingctl.trajectory import Trajectory
from slingctl.validity import (ENERGY_GAIN_LIMIT, check_failure, check_launch,
                               sweep_columns)

LRE = 0.03395  # MODEL.md section 3


@pytest.fixture(scope="module")
def sim(fmu_paths):
    return Simulator(fmu_paths[2])


def verdict(sim, preset, **overrides):
    trajectory = sim.launch(sim.resolve(preset, overrides), stop_time=0.2,
                            output_interval=2.5e-4)
    return check_launch(trajectory, sim.variables, preset)


@pytest.mark.parametrize("preset, overrides", [
    ("sim1", {}), ("sim2", {}), ("consistent", {}), ("1d", {}),
    ("sim1", {"web.dragScale": 2.5, "radial.stiffnessScale": 2.0}),
    ("consistent", {"web.dragScale": 20.0}),  # drag against the velocity only brakes
    ("consistent", {"web.dragScale": 1000.0})])
def test_ordinary_launches_are_valid(sim, preset, overrides):
    v = verdict(sim, preset, **overrides)
    assert v.valid, v.reason
    assert v.reason == "" and v.advice == ""
    assert v.x_max < LRE
    assert v.energy_gain < ENERGY_GAIN_LIMIT


def test_consistent_formulation_balances_its_energy(sim):
    assert abs(verdict(sim, "consistent").energy_gain) < 1e-6


def test_reference_drag_x20_leaves_the_web_and_creates_energy(sim):
    # MODEL.md section 4: the projected x-drag anti-damps x while y < 0
    v = verdict(sim, "sim1", **{"web.dragScale": 20.0})
    assert not v.valid and not v.failed
    assert [p.key for p in v.problems] == ["anchor", "energy", "dissipation"]
    assert v.x_max > 1.0  # metres, on a 34 mm web
    assert v.energy_gain > 1e5
    assert "past a radial anchor" in v.reason and "Lre = 33.95 mm" in v.reason
    assert "drag opposes the velocity" in v.advice
    assert v.advice.count("MODEL.md") == 1  # one advice, not one per problem
    assert "you changed web.dragScale = 20 (sim1: 1)" in v.advice


def test_reference_drag_x5_gains_energy_without_leaving_the_web(sim):
    v = verdict(sim, "sim1", **{"web.dragScale": 5.0})
    assert [p.key for p in v.problems] == ["energy"]
    assert v.energy_gain == pytest.approx(1.0, abs=0.05)  # the energy doubles
    assert "times the elastic energy released" in v.reason


@pytest.mark.parametrize("preset", ["consistent", "sim1"])
def test_a_release_beyond_the_anchor_is_not_valid_and_the_advice_names_it(sim, preset):
    v = verdict(sim, preset, **{"release.x0": -0.036})
    assert [p.key for p in v.problems] == ["anchor"]
    assert v.x_max == pytest.approx(0.036)
    assert "released past a radial anchor: |release.x0| = 36 mm" in v.reason
    # the release is the cause, whatever the formulation: no advice about the drag
    assert "drag" not in v.advice and "MODEL.md" not in v.advice
    assert v.advice.startswith("release it on the web, |release.x0| < 33.95 mm")
    assert f"you changed release.x0 = -0.036 m ({preset}: -0.00045 m)" in v.advice
    assert "formulation." not in v.advice  # the preset's own switches are not changes


@settings(max_examples=12, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(fx=st.floats(-2e-3, 2e-3), fy=st.floats(-2e-3, 2e-3))
def test_the_work_of_input_forces_counts_in_the_energy_balance(sim, fx, fy):
    """The consistent formulation conserves energy with inputs: kinetic + elastic + dissipated
    equals the elastic energy released plus the work F . (r - r0) of the constant input forces,
    checked here against the work integrated from the velocities (trapezoid rule)."""
    values = sim.resolve("consistent", {"input.force.x": fx, "input.force.y": fy})
    tr = sim.launch(values, stop_time=0.2, output_interval=1e-5)
    power = fx * tr["velocity.x"] + fy * tr["velocity.y"]
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(tr.time))])
    total = tr["energy.kinetic"] + tr["energy.elastic"] + tr["energy.dissipated"]
    stored = tr["energy.elastic"][0]
    assert np.max(np.abs(total - work - stored)) < 1e-4 * stored + 1e-3 * np.max(np.abs(work))
    v = check_launch(tr, sim.variables, "consistent")
    assert abs(v.energy_gain) < 1e-5 + 1e-3 * np.max(np.abs(work)) / stored
    assert all(p.key != "energy" for p in v.problems), v.reason


def test_a_force_input_is_named_in_the_reason_and_the_advice(sim):
    # pushed down, the reference formulation's spider stretches its lines far and creates
    # energy: 2.6 times the energy the launch holds (its release and the force's work); the
    # consistent formulation balances the same push
    v = verdict(sim, "sim1", **{"input.force.y": -2e-3})
    assert [p.key for p in v.problems] == ["energy"]
    assert "less the work of input.force.y" in v.reason
    assert "times the energy the launch holds" in v.reason
    assert "formulation.dragOpposesVelocity" in v.advice
    assert "you changed input.force.y = -0.002 N (sim1: 0 N)" in v.advice
    assert verdict(sim, "consistent", **{"input.force.y": -2e-3}).valid


def test_the_batch_path_counts_the_input_work_as_the_launch_path_does(sim, fmu_paths):
    from slingctl.batch import BatchLauncher
    from slingctl.sweep.evaluate import LaunchSettings, evaluate, evaluate_batch
    launcher = BatchLauncher(fmu_paths[2])
    sets = [{"input.force.y": 1e-3}, {"input.force.y": -1e-3}, {"input.force.x": 3e-4},
            {"input.force.x": -2e-4, "input.force.y": 5e-4}]
    for preset in ("consistent", "sim1"):
        settings = LaunchSettings(preset)
        batch = evaluate_batch(launcher, settings, sets)
        for values, row in zip(sets, batch):
            alone = evaluate(sim, settings, values)
            assert (row["valid"], row["invalid_reason"] is None) == (
                alone["valid"], alone["invalid_reason"] is None), (preset, values)
            if preset == "consistent":
                assert row["valid"] is True, row["invalid_reason"]


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(preset=st.sampled_from(["consistent", "1d"]), x0=st.floats(0.0, 1e-6),
       fy=st.floats(1e-6, 1e-4) | st.floats(-1e-4, -1e-6))
def test_a_web_released_at_rest_and_pushed_creates_no_energy(sim, fmu_paths, preset, x0, fy):
    """Released at the rest height, a web stores almost nothing (1e-17 J from x0 = 10 nm); a
    force's work (1e-10 J) is then what the balance holds, and the solver's error in it is no
    energy the model created: both paths find the launch valid (the grid and batch paths once
    flagged it with a 'gain' of 2.9 times the stored energy, on one path and not the other)."""
    from slingctl.batch import BatchLauncher
    from slingctl.sweep.evaluate import LaunchSettings, evaluate, evaluate_batch
    values = {"release.y0": 0.0, "release.x0": x0, "input.force.y": fy}
    settings = LaunchSettings(preset)
    alone = evaluate(sim, settings, values)
    row, = evaluate_batch(BatchLauncher(fmu_paths[2]), settings, [values])
    assert alone["valid"] is True, alone["invalid_reason"]
    assert row["valid"] is True, row["invalid_reason"]


def test_a_release_at_or_after_the_stop_time_is_refused(sim, fmu_paths, capsys):
    from slingctl.cli import main
    for release in (0.2, 1.0):
        with pytest.raises(SlingctlError, match=r"release.time = .* is not before the stop "
                                                r"time 0.2 s"):
            sim.launch(sim.resolve("sim1", {"release.time": release}), stop_time=0.2)
    assert main(["metrics", "--fmu", str(fmu_paths[2]), "--set", "release.time=1s"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("slingctl metrics: error: release.time = 1 s is not before the stop "
                          "time 0.2 s") and err.count("\n") == 1


def test_a_swept_release_after_the_horizon_fails_only_its_row(fmu_paths):
    from slingctl.batch import BatchLauncher
    from slingctl.sweep.evaluate import LaunchSettings, evaluate_batch
    rows = evaluate_batch(BatchLauncher(fmu_paths[2]), LaunchSettings("sim1"),
                          [{"release.time": 0.0}, {"release.time": 1.0}, {"release.time": 0.01}])
    assert [r["status"] for r in rows] == ["ok", "failed", "ok"]
    assert "is not before the stop time" in rows[1]["error"]


def test_a_release_before_the_start_lets_go_at_the_start(sim):
    """A negative release.time releases at t = 0: the times count from there, not from the
    negative time (peak time 1.02 s for release.time = -1 s before)."""
    from slingctl.metrics import step_metrics
    peaks = []
    for release in (0.0, -1.0):
        tr = sim.launch(sim.resolve("sim1", {"release.time": release}), stop_time=0.2)
        assert tr.release_time == 0.0
        peaks.append(step_metrics(tr.time, tr.y, final_value=0.0, t0=tr.release_time).peak_time)
    assert peaks[1] == pytest.approx(peaks[0], abs=1e-12)
    assert 0.02 < peaks[0] < 0.023  # MODEL.md section 6: about 21.7 ms


def test_a_failed_launch(sim):
    with pytest.raises(SlingctlError) as error:
        sim.launch(sim.resolve("sim1", {"web.dragScale": 1000.0,
                                        "radial.stiffnessScale": 0.01}), stop_time=0.2)
    v = check_failure(str(error.value))
    assert v.failed and not v.valid
    assert str(error.value).rstrip(".") in v.reason
    assert sweep_columns(v) == {"valid": False, "invalid_reason": v.reason}


def test_positions_only_skip_the_energy_checks(sim):
    values = sim.resolve("sim1", {"web.dragScale": 5.0})
    tr = sim.launch(values, stop_time=0.2, outputs=["position.x", "position.y"])
    v = check_launch(tr, sim.variables)
    assert v.valid and np.isnan(v.energy_gain)
    assert sweep_columns(v) == {"valid": True, "invalid_reason": None}


def test_negative_dissipation_alone(sim):
    time = np.linspace(0.0, 1.0, 5)
    values = {"position.x": np.zeros(5), "position.y": np.zeros(5),
              "energy.kinetic": np.zeros(5), "energy.elastic": np.ones(5),
              "energy.dissipated": np.array([0.0, -1e-3, 0.0, 0.0, 0.0])}
    v = check_launch(Trajectory(time, values), {"radial.restLength": LRE,
                                                 "formulation.dragOpposesVelocity": 1.0})
    assert [p.key for p in v.problems] == ["dissipation"]
    assert v.to_dict()["problems"][0]["key"] == "dissipation"


def test_sweep_rows_carry_the_flag(sim):
    from slingctl.sweep.evaluate import LaunchSettings, evaluate
    wild = evaluate(sim, LaunchSettings("sim1"), {"web.dragScale": 20.0})
    assert wild["status"] == "ok" and wild["valid"] is False
    assert "past a radial anchor" in wild["invalid_reason"]
    tame = evaluate(sim, LaunchSettings("consistent"), {"web.dragScale": 20.0})
    assert tame["valid"] is True and tame["invalid_reason"] is None
    failed = evaluate(sim, LaunchSettings("sim1"), {"web.dragScale": 1000.0,
                                                     "radial.stiffnessScale": 0.01})
    assert failed["status"] == "failed" and failed["valid"] is False
    assert failed["invalid_reason"].startswith("the launch failed")


def test_metrics_command_reports_validity(fmu_paths, capsys):
    import json
    from slingctl.cli import main
    assert main(["metrics", "--fmu", str(fmu_paths[2]), "--set", "web.dragScale=20",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["validity"]["valid"] is False
    assert "past a radial anchor" in out["validity"]["reason"]
    assert main(["metrics", "--fmu", str(fmu_paths[2])]) == 0
    assert "validity: inside what the formulation represents" in capsys.readouterr().out


# --- issue 26 item 6: a design no silk can build is flagged, with the bound's source ---------

@settings(max_examples=40, deadline=None)
@given(radial=st.floats(0.01, 100.0), tension=st.floats(0.01, 100.0),
       modulus=st.sampled_from([3.5e9, 4.5e9, 1.2e9]))
def test_outside_silk_flags_exactly_the_stiffness_no_silk_has(radial, tension, modulus):
    from slingctl.validity import SILK_MODULUS, outside_silk
    flags = outside_silk({"radial.stiffnessScale": radial, "tension.stiffnessScale": tension,
                          "radial.E": modulus, "tension.E": modulus}, {})
    low, high = SILK_MODULUS
    expected = [what for what, scale in (("radial", radial), ("tension", tension))
                if not low <= scale * modulus <= high]
    assert [f.split()[1] for f in flags] == expected
    assert all("MODEL.md section 3" in f and "1-10 GPa" in f for f in flags)


def test_the_issue_designs_are_flagged_and_the_reference_is_not(fmu_paths):
    from slingctl.parameters import settable
    from slingctl.validity import outside_silk
    variables = settable(fmu_paths[2])
    assert outside_silk({}, variables) == []
    for change, line, gpa in (({"radial.stiffnessScale": 100}, "radial", "450"),
                              ({"tension.stiffnessScale": 0.01}, "tension", "0.035"),
                              ({"tension.stiffnessScale": 100}, "tension", "350")):
        (flag,) = outside_silk(change, variables)
        assert flag.startswith(f"the {line}") and f"{gpa} GPa" in flag
