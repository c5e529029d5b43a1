"""slingctl.validity on real launches of both formulations: which are inside what the
formulation represents, and the reasons and advice of those that are not."""

import numpy as np
import pytest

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
    return check_launch(trajectory, sim.variables)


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


def test_reference_drag_x5_gains_energy_without_leaving_the_web(sim):
    v = verdict(sim, "sim1", **{"web.dragScale": 5.0})
    assert [p.key for p in v.problems] == ["energy"]
    assert v.energy_gain == pytest.approx(1.0, abs=0.05)  # the energy doubles
    assert "times the elastic energy released" in v.reason


def test_consistent_release_beyond_the_anchor_is_not_valid(sim):
    v = verdict(sim, "consistent", **{"release.x0": -0.036})
    assert [p.key for p in v.problems] == ["anchor"]
    assert v.x_max == pytest.approx(0.036)
    assert "already opposes the velocity" in v.advice  # not the reference's advice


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
