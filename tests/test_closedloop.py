"""The closed loop: the spider reels its tension line under the designed PID.

- the SSP file is SSP 1.0 and reads back as written;
- libcosim runs the SSP (CosimExecution.from_ssp_file) to the same numbers as slingctl's own
  fmpy master at the same step (1e-9 m; they agree to rounding);
- the design meets its margins and its linear target, and the linear arrest predicts the open
  loop's overshoot;
- on the nonlinear web the closed loop meets the target (overshoot < 10 %, rise time within
  10 % of the open loop) inside the spider's limits;
- `slingctl closedloop` reports it; bad input is one line, exit 2, nothing written.
"""

from __future__ import annotations

import json
import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slingctl import closedloop as cl
from slingctl import parameters as params
from slingctl.cli import main
from slingctl.errors import SlingctlError
from slingctl.master import run_system
from slingctl.ssp import SSD, SSV, read_ssp, write_ssp

STEP = cl.SAMPLE_PERIOD
STEP_NS = 500_000
RECORD = {"web": ["position.y", "position.x"], "controller": ["output"]}
VR_Y, VR_X, VR_OUTPUT = 302, 300, 200


@pytest.fixture(scope="module")
def web_values(fmu_paths):
    return params.resolve(fmu_paths[2], "sim1")


@pytest.fixture(scope="module")
def designed(web_values):
    return cl.design(web_values)


@pytest.fixture(scope="module")
def ssp_file(tmp_path_factory, designed):
    """Simulation 2 (off-axis: x moves too) with the designed controller, as an SSP."""
    values = params.resolve(cl.web_fmu(), "sim2")
    path = tmp_path_factory.mktemp("ssp") / "loop.ssp"
    return write_ssp(path, cl.system(values, designed.controller_parameters()))


def test_ssp_is_ssp_1_0_and_reads_back(ssp_file, designed, tmp_path):
    with zipfile.ZipFile(ssp_file) as archive:
        names = set(archive.namelist())
        root = ET.fromstring(archive.read("SystemStructure.ssd"))
        ssv = ET.fromstring(archive.read("resources/controller.ssv"))
    assert root.tag == f"{{{SSD}}}SystemStructureDescription" and root.get("version") == "1.0"
    assert {"resources/SlingshotWeb.fmu", "resources/SlingshotController.fmu"} <= names
    sources = {c.get("name"): c.get("source") for c in root.iter(f"{{{SSD}}}Component")}
    assert sources == {"web": "resources/SlingshotWeb.fmu",
                       "controller": "resources/SlingshotController.fmu"}
    assert len(list(root.iter(f"{{{SSD}}}Connection"))) == 3
    stored = {p.get("name"): float(p[0].get("value")) for p in ssv.iter(f"{{{SSV}}}Parameter")}
    assert stored == designed.controller_parameters()
    system = read_ssp(ssp_file, tmp_path)
    assert system.component("web").parameters == {"release.x0": -1.8e-3}
    assert system.component("controller").parameters == designed.controller_parameters()
    assert [(k.start_connector, k.end_connector) for k in system.connections] == [
        ("position.y", "measurement.position"), ("velocity.y", "measurement.velocity"),
        ("output", "input.tensionRestLengthChange")]


def run_libcosim(ssp) -> np.ndarray:
    """The SSP in libcosim at STEP; rows (y, x, output) after each step."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(str(ssp), step_size=STEP_NS)
    assert execution.num_slaves() == 2
    web = execution.slave_index_from_instance_name("web")
    controller = execution.slave_index_from_instance_name("controller")
    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer=observer)
    rows = []
    for _ in range(round(0.2 / STEP)):
        assert execution.step(step_count=1)
        y, x = observer.last_real_values(slave_index=web, variable_references=[VR_Y, VR_X])
        u, = observer.last_real_values(slave_index=controller, variable_references=[VR_OUTPUT])
        rows.append((y, x, u))
    return np.array(rows)


def test_libcosim_runs_the_ssp_as_slingctls_master(ssp_file, tmp_path):
    ours = run_system(read_ssp(ssp_file, tmp_path), STEP, record=RECORD)
    theirs = run_libcosim(ssp_file)
    mine = np.column_stack([ours["web.position.y"], ours["web.position.x"],
                            ours["controller.output"]])[1:]
    difference = np.abs(theirs - mine).max(axis=0)
    print(f"libcosim vs slingctl master: max |dy| {difference[0]:.2e} m, |dx| "
          f"{difference[1]:.2e} m, |du| {difference[2]:.2e} m")
    assert difference[0] <= 1e-9 and difference[1] <= 1e-9 and difference[2] <= 1e-9
    assert np.abs(mine[:, 2]).max() > 1e-3, "the controller never acted: nothing was compared"
    assert np.abs(mine[:, 1]).max() > 1e-4, "x never moved: Simulation 2 was not applied"


def test_design_meets_margins_and_its_linear_target(designed):
    assert designed.gain_margin_db >= cl.MIN_GAIN_MARGIN_DB
    assert designed.phase_margin_deg >= cl.MIN_PHASE_MARGIN_DEG
    assert cl.TARGET_OVERSHOOT - 1e-3 < designed.closed_loop.overshoot < cl.TARGET_OVERSHOOT, \
        "td should be the smallest derivative time that meets the target"
    assert designed.open_loop.overshoot > 0.2
    assert designed.closed_loop.zeta > designed.open_loop.zeta


def run_loop(web_values, controller):
    result = run_system(cl.system(web_values, controller), STEP,
                        record={"web": ["position.y"], "controller": ["output"]})
    band = params.settable(cl.web_fmu())["spider.bodyLength"].start
    return cl.achieved(result.time, result["web.position.y"], result["controller.output"], band)


def test_closed_loop_meets_its_target_on_the_nonlinear_web(web_values, designed):
    controller = designed.controller_parameters()
    closed = run_loop(web_values, controller)
    opened = run_loop(web_values, {**controller, "controller.kp": 0.0, "controller.td": 0.0,
                                   "controller.tf": 0.0})
    print(f"overshoot {opened.overshoot:.3%} -> {closed.overshoot:.3%}, rise "
          f"{opened.rise_time * 1e3:.3f} -> {closed.rise_time * 1e3:.3f} ms, settling (1 BL) "
          f"{opened.settling_time_absolute * 1e3:.2f} -> {closed.settling_time_absolute * 1e3:.2f} ms")
    assert opened.overshoot > 0.25 and opened.max_output == 0.0
    assert closed.overshoot < cl.TARGET_OVERSHOOT
    assert abs(closed.rise_time / opened.rise_time - 1.0) <= cl.RISE_TOLERANCE
    assert closed.settling_time_absolute < opened.settling_time_absolute
    assert closed.max_output <= cl.TRAVEL * (1 + 1e-12)
    assert closed.max_rate <= cl.RATE_LIMIT * (1 + 1e-9)
    # the linear arrest predicts the open loop's overshoot (it is one regime) ...
    assert abs(designed.open_loop.overshoot - opened.overshoot) < 0.02
    # ... and the design asks for more line than the spider has: the limits bite
    assert designed.closed_loop.max_output > cl.TRAVEL


def own_linear_arrest_loop(model, controller, tmp_path, n=400):
    """The linear arrest plant (exact zero-order hold) in closed loop with the controller FMU
    itself (fmpy), Jacobi as the master runs it: at each step the web takes the controller's
    output from before the step, the controller samples the web's outputs at the step's
    start. Entered at the rest point at the arrest model's speed; the controller as it
    starts. Returns y after each step."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from scipy.linalg import expm
    A, B = np.asarray(model.plant.A), np.asarray(model.plant.B)
    M = expm(np.block([[A, B], [np.zeros((1, 3))]]) * STEP)
    phi, gamma = M[:2, :2], M[:2, 2]
    fmu = cl.controller_fmu()
    md = read_model_description(str(fmu))
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), str(tmp_path / "pid")),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="pid")
    slave.instantiate()
    try:
        for name, value in controller.items():
            slave.setReal([vrs[name]], [value])
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        x, ys = np.array([0.0, model.speed]), []
        for k in range(n):
            u = slave.getReal([vrs["output"]])[0]
            slave.setReal([vrs["measurement.position"], vrs["measurement.velocity"]], list(x))
            slave.doStep(k * STEP, STEP)
            x = phi @ x + gamma * u
            ys.append(x[0])
        return np.array(ys)
    finally:
        slave.freeInstance()


def test_the_prediction_starts_where_the_co_simulation_starts(web_values, designed, tmp_path):
    """Issue 25 item 6: predict() started the derivative filter settled on the arrival speed
    (7.05 mm of line already reeled in, beyond the travel); the controller FMU starts at
    zero, and from there the old design (td = 48.1 ms) overshoots 12.9 %, not 10 %. The
    prediction equals the linear arrest closed through the controller FMU itself (limits
    removed), started as the FMU starts, to 1e-9 of the release distance; the design's td is
    the one that meets the target from there, and the output says what the prediction
    assumes."""
    model = cl.arrest(web_values)
    free = cl.unsaturated(designed.controller_parameters())
    ys = own_linear_arrest_loop(model, free, tmp_path)
    assert designed.closed_loop.overshoot == pytest.approx(ys.max() / model.release_distance,
                                                           abs=1e-9)
    old = {**free, "controller.td": 48.14e-3}
    ys_old = own_linear_arrest_loop(model, old, tmp_path)
    assert ys_old.max() / model.release_distance == pytest.approx(0.129, abs=0.001)
    assert cl.predict(model, cl.KP, 48.14e-3, STEP, STEP).overshoot == pytest.approx(
        ys_old.max() / model.release_distance, abs=1e-9)
    assert any("initial state" in a for a in designed.closed_loop.assumptions)


def test_time_at_each_limit_follows_from_the_law(web_values, designed):
    """Issue 25 item 7: the time at the travel and at the rate limit, read again from the
    controller's own filtered derivative output: the unlimited law kp (0 - y) + D of each
    sample, clamped to the travel, is at a travel limit when the rate lets the output get
    there; the rate limit acts when the clamped step exceeds rate Ts."""
    controller = designed.controller_parameters()
    result = run_system(cl.system(web_values, controller), STEP,
                        record={"web": ["position.y"], "controller": ["output", "derivative"]})
    y, u, d = (result[n] for n in ("web.position.y", "controller.output",
                                   "controller.derivative"))
    limits = cl.Limits.of(controller)
    run = cl.achieved(result.time, y, u, 1.75e-3, sample_period=STEP, limits=limits)
    # the output after step k is the sample at t_k of the web's outputs at t_k: y[k]
    unlimited = designed.kp * (0.0 - y[:-1]) + d[1:]
    clamped = np.clip(unlimited, limits.output_min, limits.output_max)
    step = limits.rate * STEP
    rate_bound = np.abs(clamped - u[:-1]) > step * (1 + 1e-9)
    at_travel = (clamped != unlimited) & ~rate_bound
    assert run.time_at_rate_limit == pytest.approx(np.count_nonzero(rate_bound) * STEP,
                                                   abs=1e-12)
    assert run.time_at_travel_limit == pytest.approx(np.count_nonzero(at_travel) * STEP,
                                                     abs=1e-12)
    assert run.time_at_travel_limit > 0.005 and run.time_at_rate_limit > 0.01


def canned_profile_overshoot(values, travel, rate, step=STEP, stop=0.2):
    """The web alone (fmpy co-simulation, an own loop) with the line reeled in at `rate` from
    the release up to `travel`, then held: its overshoot."""
    from slingctl.metrics import step_metrics
    from slingctl.simulator import Simulator
    with Simulator(cl.web_fmu()) as sim:
        sim.initialize(values)
        inst, known = sim.instance, sim.variables
        line, height = known["input.tensionRestLengthChange"].vr, known["position.y"].vr
        ys = [inst.getReal([height])[0]]
        for k in range(round(stop / step)):
            inst.setReal([line], [-min(travel, rate * k * step)])
            inst.doStep(k * step, step)
            ys.append(inst.getReal([height])[0])
    return step_metrics(step * np.arange(len(ys)), np.array(ys), final_value=0.0).overshoot


def test_the_closed_loop_result_is_the_saturated_reeling(web_values, designed):
    """Issue 25 item 7: the achieved overshoot is that of a canned profile, not of the linear
    design: reeling in the whole travel at the full rate from the release and holding it gives
    the closed loop's overshoot within 0.2 points; without the limits the same controller gives
    another answer altogether."""
    closed = run_loop(web_values, designed.controller_parameters())
    canned = canned_profile_overshoot(web_values, cl.TRAVEL, cl.RATE_LIMIT)
    assert canned == pytest.approx(closed.overshoot, abs=0.002)
    free = run_loop(web_values, cl.unsaturated(designed.controller_parameters()))
    assert free.max_output > cl.TRAVEL and free.max_rate > cl.RATE_LIMIT
    assert abs(free.overshoot - closed.overshoot) > 0.05


# ---- the command ---------------------------------------------------------------------------


def test_command_reports_and_writes(fmu_paths, capsys, tmp_path):
    ssp, png = tmp_path / "loop.ssp", tmp_path / "loop.png"
    assert main(["closedloop", "--json", "--ssp", str(ssp), "--figure", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["table"]["closed, achieved"]["overshoot"] < 0.10
    assert out["table"]["open, achieved"]["overshoot"] > 0.25
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["closedloop", "--run", str(ssp), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["table"] == out["table"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["loop.png", "loop.ssp"]


def _rewrite(source, target, drop=None, replace=None):
    with zipfile.ZipFile(source) as src, zipfile.ZipFile(target, "w") as dst:
        for name in src.namelist():
            if name == drop:
                continue
            data = src.read(name)
            if replace and name == "SystemStructure.ssd":
                data = data.replace(*replace)
            dst.writestr(name, data)
    return target


@pytest.mark.parametrize("case", ["sample period", "missing FMU", "unknown web parameter",
                                  "unknown controller parameter", "unknown connector",
                                  "no travel", "negative rate", "controller refuses"])
def test_bad_input_is_one_line_exit_2_nothing_written(fmu_paths, ssp_file, capsys, tmp_path, case):
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    writes = ["--ssp", str(out_dir / "x.ssp"), "--figure", str(out_dir / "x.png")]
    argv, words = {
        "sample period": (["--step", "2e-4", "--sample-period", "5e-4"],
                          "is not a multiple of the communication step"),
        "missing FMU": (["--run", str(_rewrite(ssp_file, tmp_path / "no_fmu.ssp",
                                               drop="resources/SlingshotController.fmu"))],
                        "which the SSP does not contain"),
        "unknown web parameter": (["--set", "radial.stifness=2"],
                                  "unknown parameter 'radial.stifness'"),
        "unknown controller parameter": (["--controller-set", "controller.kq=1"],
                                         "unknown parameter 'controller.kq'"),
        "unknown connector": (["--run", str(_rewrite(ssp_file, tmp_path / "bad_name.ssp", replace=(
            b'endConnector="measurement.velocity"', b'endConnector="measurement.speed"')))],
                              "'measurement.speed' is not a variable of component 'controller'"),
        # in the options' words, not the controller FMU's (outputMin) or FMI status codes
        "no travel": (["--travel", "0"], "--travel must be positive (m of line either way)"),
        "negative rate": (["--rate", "-1"], "--rate must be positive (m/s of line), not -1"),
        "controller refuses": (["--controller-set", "controller.outputMin=0",
                                "--controller-set", "controller.outputMax=0"],
                               "initialising 'controller' failed: invalid parameters: "
                               "controller.outputMin must be smaller than "
                               "controller.outputMax"),
    }[case]
    if "--run" in argv:  # --run writes no SSP (and refuses --ssp)
        writes = writes[2:]
    assert main(["closedloop", *argv, *writes]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("slingctl closedloop: error: "), captured.err
    assert words in lines[0]
    assert "status" not in lines[0] and "fmi2" not in lines[0]
    assert captured.out == "" and list(out_dir.iterdir()) == []


def test_json_is_all_of_stdout_while_the_fmus_log(fmu_paths, capsys):
    """The web FMU logs that inputs wait for the release; fmpy's default logger printed that
    on stdout, before the JSON."""
    assert main(["closedloop", "--json", "--stop-time", "0.02", "--set",
                 "release.time=0.005"]) == 0
    out = capsys.readouterr().out
    assert json.loads(out)["web"]["release.time"] == 0.005


def test_the_master_terminates_only_what_it_initialised(fmu_paths, designed, web_values,
                                                        monkeypatch):
    """FMI 2 allows fmi2Terminate after initialisation and before any error: a component
    that failed (here the controller, refusing its limits) is only freed."""
    from fmpy.fmi2 import FMU2Slave
    terminated, freed = [], []
    terminate, free = FMU2Slave.terminate, FMU2Slave.freeInstance
    monkeypatch.setattr(FMU2Slave, "terminate",
                        lambda self: (terminated.append(self.instanceName), terminate(self))[1])
    monkeypatch.setattr(FMU2Slave, "freeInstance",
                        lambda self: (freed.append(self.instanceName), free(self))[1])
    run_system(cl.system(web_values, designed.controller_parameters()), STEP, 0.01, RECORD)
    assert sorted(terminated) == sorted(freed) == ["controller", "web"]
    terminated.clear(), freed.clear()
    refused = {**designed.controller_parameters(), "controller.outputMax": 0.0,
               "controller.outputMin": 0.0}
    with pytest.raises(SlingctlError, match="initialising 'controller' failed: invalid "
                                            "parameters"):
        run_system(cl.system(web_values, refused), STEP, 0.01, RECORD)
    assert terminated == ["web"] and sorted(freed) == ["controller", "web"]


def test_a_step_too_coarse_for_the_metrics_is_refused(fmu_paths, capsys, tmp_path):
    """--step 0.05 read the metrics off 50 ms samples (the launch rises in 9.5 ms) and said
    the targets were met."""
    figure = tmp_path / "loop.png"
    assert main(["closedloop", "--step", "0.05", "--figure", str(figure)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and not figure.exists()
    line = captured.err.strip()
    assert "the communication step (--step) 50 ms is too coarse" in line
    assert "the launch rises in 9.54 ms, 0.19 steps; give a step of at most 0.6 ms" in line


@settings(max_examples=6, deadline=None)
@given(radial=st.floats(0.3, 30.0), drag=st.floats(0.3, 3.0))
def test_at_the_coarsest_step_allowed_the_metrics_hold(radial, drag):
    """At RISE_STEPS samples per rise, the metrics read off the samples are within the
    tolerances check_step's constant states, against a 10 us grid."""
    import math
    from slingctl.metrics import step_metrics
    from slingctl.simulator import Simulator
    values = params.resolve(cl.web_fmu(), "sim1", {"radial.stiffnessScale": radial,
                                                    "web.dragScale": drag})
    rise = cl.check_step(values, 1e-5, 0.2)
    steps = math.ceil(0.2 / (rise / cl.RISE_STEPS))  # the coarsest grid that check_step allows
    cl.check_step(values, 0.2 / steps, 0.2)
    with Simulator(cl.web_fmu()) as sim:
        fine, coarse = (sim.launch(values, stop_time=0.2, output_interval=h,
                                   outputs=["position.y"]) for h in (1e-5, 0.2 / steps))
    a, b = (step_metrics(tr.time, tr.y, final_value=0.0) for tr in (fine, coarse))
    assert b.rise_time == pytest.approx(a.rise_time, rel=1e-2)
    assert b.peak_time == pytest.approx(a.peak_time, rel=1e-3)
    assert b.overshoot == pytest.approx(a.overshoot, abs=2e-5)
    with pytest.raises(SlingctlError, match="too coarse"):
        cl.check_step(values, 1.01 * rise / cl.RISE_STEPS, 0.2)


@pytest.mark.parametrize("td, verdict", [(None, "stable"), (0.5, "unstable")])
def test_the_predictions_stability_verdict(web_values, designed, td, verdict):
    """The linear closed loop's verdict (issue 25 item 2) from its s-plane poles, against the
    discrete poles of python-control's feedback of the loop transfer: inside the unit circle
    for the design, outside for a derivative time far past its margins."""
    import control
    model = cl.arrest(web_values)
    td = designed.td if td is None else td
    prediction = cl.predict(model, cl.KP, td, STEP, STEP)
    plant = control.c2d(model.plant, STEP, "zoh")
    loop = cl.loop_transfer(plant, cl.KP, td, STEP, STEP)
    z = np.asarray(control.poles(control.feedback(loop, 1, sign=-1)))
    assert prediction.stability == verdict
    assert (np.abs(z).max() < 1.0) == (verdict == "stable")
