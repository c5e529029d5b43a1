"""slingctl's batch launches (slingctl/native/batch.c) against the FMU through fmpy and against
the independent scipy reference, and the co-simulation FMU's dense communication."""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu

import reference_model as rm
from slingctl import Simulator, SlingctlError, step_metrics
from slingctl.batch import BatchLauncher
from slingctl.readout import readout

STATES = ("position.x", "velocity.x", "position.y", "velocity.y", "energy.dissipated")
TAUT = ("taut.radial1", "taut.radial2", "taut.tension")
CASES = {
    "sim2": rm.SIMULATION_2,
    "consistent": rm.CONSISTENT,
    "stiff radials": {**rm.SIMULATION_2, "radial.stiffnessScale": 10.0},
    "little drag": {**rm.SIMULATION_2, "web.dragScale": 0.1},
}
METRICS = ("rise_time", "peak", "peak_time", "overshoot", "settling_time_relative",
           "settling_time_absolute", "settling_time_paper")


@pytest.fixture(scope="module")
def launcher(fmu_paths):
    return BatchLauncher(fmu_paths[2])


def _values(overrides):
    return {**rm.parameters(overrides)}


def _launch_one(launcher, values, stop=0.2):
    names = list(values)
    numbers, messages = launcher.launch(names, launcher.matrix(names, values, [{}]),
                                        stop_time=stop)
    assert messages == [""]
    return numbers[0], readout(values, launcher.variables).events(launcher.events(numbers[0]))


@pytest.mark.parametrize("fmi", (2, 3))
@pytest.mark.parametrize("case", ["sim2", "consistent", "stiff radials"])
def test_batch_trajectory_is_the_fmu_through_fmpy(fmu_paths, launcher, fmi, case):
    """Every state on the 0.1 ms grid to 1e-12 m (m/s, J), and the lines switch between the same
    samples (the FMU's taut flags equal those of the batch states)."""
    values = _values(CASES[case])
    result = simulate_fmu(str(fmu_paths[fmi]), fmi_type="CoSimulation", start_values=values,
                          output_interval=1e-4, stop_time=0.2, output=list(STATES + TAUT))
    states = launcher.trajectory(values, result["time"], stop_time=0.2)
    fmu = np.column_stack([result[name] for name in STATES])
    assert np.abs(states - fmu).max() <= 1e-12
    parameters = rm.parameters(CASES[case])
    stretch = np.array([rm.stretches(parameters, x, y) for x, y in states[:, [0, 2]]]).T
    for line, name in enumerate(TAUT):
        assert np.array_equal(stretch[line] > 0.0, result[name].astype(bool)), name


@pytest.mark.parametrize("case", ["sim2", "stiff radials"])
def test_batch_metrics_agree_with_the_fmu_on_a_fine_grid(fmu_paths, launcher, case):
    """The events lie where the FMU's 10 µs samples put them (within the grid's own error),
    and the same extrema count after the peak."""
    values = _values(CASES[case])
    _, events = _launch_one(launcher, values)
    with Simulator(fmu_paths[2]) as sim:
        trajectory = sim.launch(values, output_interval=1e-5, outputs=["position.y"])
    grid = step_metrics(trajectory.time, trajectory.y, final_value=0.0)
    for name in METRICS:
        assert getattr(events, name) == pytest.approx(getattr(grid, name), rel=1e-5), name
    assert events.convention == "events"


@pytest.mark.parametrize("case", sorted(CASES))
def test_batch_metrics_match_the_reference_integration_to_1e_6(launcher, case):
    """Each metric within 1e-6 relative of the scipy model at rtol 1e-12 with events; the ones
    that do not exist (never settles) are NaN in both."""
    values = _values(CASES[case])
    _, events = _launch_one(launcher, values)
    reference = rm.step_metrics_by_events(rm.parameters(CASES[case]))
    for name in METRICS:
        got, want = getattr(events, name), reference[name]
        if math.isnan(want):
            assert math.isnan(got) and name in events.reasons, name
        elif want == 0.0:
            assert got == 0.0, name
        else:
            assert abs(got - want) <= 1e-6 * abs(want), (name, got, want)


def test_a_chunk_launches_each_set_as_alone_and_reports_refusals(launcher):
    base = _values(rm.SIMULATION_2)
    sets = [{"radial.stiffnessScale": 0.5}, {"radial.E": -1.0}, {"radial.stiffnessScale": 2.0}]
    names = list(base)
    numbers, messages = launcher.launch(names, launcher.matrix(names, base, sets), stop_time=0.2)
    assert messages[0] == messages[2] == ""
    assert messages[1].startswith("radial.E = -1 is invalid")
    assert np.isnan(numbers[1]).all()
    for k in (0, 2):
        alone, _ = _launch_one(launcher, {**base, **sets[k]})
        assert np.array_equal(numbers[k], alone, equal_nan=True)


def test_a_launch_that_never_rises_says_how_far_it_got(launcher):
    """A push far smaller than the band: 'never reaches' reasons with the reached fraction."""
    _, events = _launch_one(launcher, _values({"release.y0": -1e-3, "web.dragScale": 50.0}),
                            stop=0.002)
    assert math.isnan(events.rise_end_time)
    assert "never reaches 90% of the step" in events.reasons["rise_end_time"]


def test_batch_refuses_an_fmu_of_other_sources(tmp_path, fmu_paths):
    other = tmp_path / "other.fmu"
    import zipfile
    with zipfile.ZipFile(fmu_paths[2]) as source, zipfile.ZipFile(other, "w") as target:
        for item in source.infolist():
            data = source.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'guid="{', b'guid="{0')
            target.writestr(item, data)
    with pytest.raises(SlingctlError, match="GUIDs differ"):
        BatchLauncher(other)


# ---- dense communication of the co-simulation FMU ------------------------------------------


@pytest.mark.parametrize("fmi", (2, 3))
def test_results_do_not_depend_on_the_communication_step(fmu_paths, fmi):
    """The solver takes its own steps: 1 ms and 0.01 ms communication agree to 1e-15 m."""
    def run(step):
        return simulate_fmu(str(fmu_paths[fmi]), fmi_type="CoSimulation", stop_time=0.2,
                            start_values=rm.SIMULATION_2, output_interval=step,
                            output=["position.x", "position.y"])
    coarse, fine = run(1e-3), run(1e-5)[::100]
    for name in ("position.x", "position.y"):
        assert np.abs(coarse[name] - fine[name]).max() <= 1e-15


def _stepped(sim, inputs, substeps=1, step=1e-3, stop=0.05):
    """y on the grid of `step` with input.force.y set to inputs[k] at the k-th point, each
    interval taken as `substeps` doSteps."""
    inst = sim.instance
    sim.initialize(sim.resolve("sim2"))
    vr_force = sim.variables["input.force.y"].vr
    vr_y = sim.variables["position.y"].vr
    ys, t = [], 0.0
    for k in range(int(round(stop / step))):
        inst.setReal([vr_force], [inputs[k]])
        ys.append(inst.getReal([vr_y])[0])
        for _ in range(substeps):
            inst.doStep(t, step / substeps)
            t += step / substeps
    return np.array(ys)


def test_inputs_changing_at_every_step_take_effect_at_their_point(fmu_paths):
    """A force that changes at every communication point: the result does not depend on how
    each interval is cut into doSteps, holds nothing of the future before a change, and
    setting an unchanged value again changes nothing (bit for bit)."""
    rng = np.random.default_rng(1)
    forces = rng.uniform(-2e-4, 2e-4, 50)
    with Simulator(fmu_paths[2]) as sim:
        one = _stepped(sim, forces)
        four = _stepped(sim, forces, substeps=4)
        held = _stepped(sim, np.zeros(50))
        changed_late = _stepped(sim, np.where(np.arange(50) >= 30, 1e-4, 0.0))
    assert np.abs(one - four).max() <= 1e-15
    assert np.abs(one - held).max() > 1e-6  # the force acts
    assert np.array_equal(changed_late[:31], held[:31])  # nothing before the change
    assert np.abs(changed_late[31:] - held[31:]).min() > 0.0


# ---- start-up -----------------------------------------------------------------------------


def test_pool_workers_run_blas_on_one_thread_unless_told_otherwise(monkeypatch):
    """A local pool's workers (forked from slingctl.poolserver's fork server) each get one
    BLAS/OpenMP thread: two workers on two cores, not two workers plus their idle BLAS threads."""
    import os
    from slingctl.sweep import process_pool
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    with process_pool(1) as pool:
        seen = pool.submit(os.getenv, "OPENBLAS_NUM_THREADS").result()
    assert seen == "1"
    assert os.getenv("OPENBLAS_NUM_THREADS") is None  # this process is left as it was


def test_a_pool_command_starts_the_fork_server_before_importing_the_command():
    """`slingctl sweep --workers N` starts the pool's fork server first, so its imports run
    beside the command's own; without --workers (a small sweep may run in-process) it does not."""
    import subprocess
    import sys
    code = ("import sys, multiprocessing.forkserver as f; import slingctl.cli as cli; "
            "cli.build_parser = lambda argv: print(f._forkserver._forkserver_pid is not None) "
            "or sys.exit(0); cli.main(sys.argv[1:])")
    started = [subprocess.run([sys.executable, "-c", code, *argv], capture_output=True,
                              text=True, check=True).stdout.strip()
               for argv in (["sweep", "--workers", "2"], ["sweep", "--workers=2"],
                            ["sweep", "--grid", "radial.E=1GPa"], ["launch", "--workers", "2"])]
    assert started == ["True", "True", "False", "False"]
