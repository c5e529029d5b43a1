"""Fig. 4/5 numbers against the field launch, and the formulation comparison."""

import numpy as np
import pytest

from slingctl.analysis import fig45, formulations
from slingctl.analysis.field import load_field
from slingctl.analysis.runs import Launcher, response_row


@pytest.fixture(scope="module")
def launches(fmu_paths):
    runs = {}
    for label, preset in fig45.SIMULATIONS.items():
        with Launcher(preset, output_interval=2e-4) as launcher:
            runs[label] = launcher.launch(outputs=None)
    return runs


def test_simulation2_follows_the_field_launch_closer_than_simulation1(launches):
    field = load_field()
    rms = {label: fig45.rms_against_field(t, field, "y") for label, t in launches.items()}
    assert rms["Simulation 2"] < rms["Simulation 1"]
    assert rms["Simulation 2"] < 1.5e-3  # within a body length on average


@pytest.mark.parametrize("label", list(fig45.SIMULATIONS))
def test_force_features_quoted_for_fig4b(launches, label):
    forces = fig45.force_features(launches[label])
    assert 12e-3 < forces["tension_taut_time"] < 16e-3  # the paper: ~14-15 ms
    assert forces["spider_to_web_drag"] < 0.01  # "drag from spider is negligible"
    assert 4e-4 < forces["initial_radial_force_y"] < 8e-4  # the paper: ~7.5e-4 N


def test_field_metrics_are_the_papers_table2_column():
    on_sample = fig45.field_metrics(load_field())["on-sample"]
    assert on_sample["rise_time"] == pytest.approx(9.46e-3, abs=1e-5)
    assert on_sample["peak"] == pytest.approx(14.58e-3, abs=1e-5)
    assert on_sample["overshoot"] == pytest.approx(0.1793, abs=1e-4)


@pytest.fixture(scope="module")
def compared(fmu_paths):
    frame, _ = formulations.compare(output_interval=1e-3)
    return frame.set_index(["base", "variant"])


def test_every_artefact_alone_and_all_together(compared):
    names = list(formulations.variants())
    assert names[0] == "reference" and names[-1] == "all (consistent)"
    assert len(names) == 2 + len(formulations.LABELS)
    assert len(compared) == len(formulations.BASES) * len(names)
    for base in formulations.BASES:
        assert compared.loc[(base, "reference"), "delta_overshoot"] == 0.0


def test_all_switches_together_are_the_consistent_preset(compared, fmu_paths):
    with Launcher("consistent", output_interval=1e-3) as launcher:
        row, _ = launcher.row()
    combined = compared.loc[("Simulation 1", "all (consistent)")]
    for name in ("rise_time", "peak", "overshoot"):
        assert combined[name] == row[name]


@pytest.mark.parametrize("base", list(formulations.BASES))
def test_signed_quadratic_drag_alone_barely_matters(compared, base):
    # The spider's own (quadratic) drag is about 0.4 % of the web's: its sign hardly counts.
    row = compared.loc[(base, "signed quadratic drag")]
    assert abs(row.delta_peak) < 1e-6 and abs(row.delta_overshoot) < 1e-4


@pytest.mark.parametrize("base", list(formulations.BASES))
def test_drag_opposing_velocity_removes_the_x_anti_damping(compared, base):
    row = compared.loc[(base, "drag opposes velocity")]
    assert row.delta_x_max < 0  # the x-motion no longer grows from the anti-damped drag


def test_response_row_flags_a_spider_that_passes_an_anchor(fmu_paths):
    with Launcher("sim2", output_interval=1e-3) as launcher:
        wild = launcher.launch({"web.dragScale": 30.0})
        row = response_row(wild, 0.03395)
    assert row["left_web"] and row["x_max"] > 0.03395
    assert np.isfinite(row["overshoot"])
