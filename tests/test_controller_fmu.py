"""The controller FMU (fmu_src/controller/ on the shared glue): validation, its law against an
independent Python transcription of pid.h, three tools that run it, and bad input.

The law's reference here is written from pid.h's comment, not from pid.c: an independent
cross-check, as tests/reference_model.py is for the web.
"""

from __future__ import annotations

import ctypes
import math
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi3 import FMU3Slave
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from fmpy.validation import validate_fmu

from test_other_tools import _fmi_sim, fmi_sim_exe

ROOT = Path(__file__).resolve().parents[1]
CONTROLLER = {2: ROOT / "build" / "SlingshotController.fmu",
              3: ROOT / "build" / "SlingshotController3.fmu"}
TS = 5e-4
GAINS = {"controller.kp": 0.8, "controller.ti": 4e-3, "controller.td": 6e-3,
         "controller.tf": 1e-3, "controller.outputMin": -1e-3, "controller.outputMax": 2e-3,
         "controller.rateLimit": 1.0, "controller.setpoint": 2e-4}
#: Steps of the constant-error runs: rate limit, then the integral, then the travel limit.
N_CONSTANT = 100
VR = {"position": 100, "velocity": 101, "output": 200, "integral": 202, "derivative": 203}


@pytest.fixture(scope="module")
def controllers(fmu_paths):
    """The controller FMUs (built with the web's by the session fixture)."""
    return CONTROLLER


def measurement_at(t: float) -> tuple[float, float]:
    """A test signal: a decaying oscillation at time t (position m, velocity m/s)."""
    return 3e-3 * math.exp(-30 * t) * math.cos(400 * t), -1.2 * math.exp(-30 * t) * math.sin(400 * t)


def measurement(k: int) -> tuple[float, float]:
    """The test signal at sample k, k Ts."""
    return measurement_at(k * TS)


def reference_law(inputs, p: dict) -> np.ndarray:
    """Outputs after each sample, from pid.h's description of the law: `inputs` is the measured
    (position, velocity) at each sample, or a number n of samples of `measurement`."""
    if isinstance(inputs, int):
        inputs = [measurement(k) for k in range(inputs)]
    a = math.exp(-TS / p["controller.tf"])
    integral = derivative = output = 0.0
    out = []
    for y, v in inputs:
        e = p["controller.setpoint"] - y
        derivative = a * derivative - (1 - a) * p["controller.kp"] * p["controller.td"] * v
        trial = integral + p["controller.kp"] * TS / p["controller.ti"] * e
        unlimited = p["controller.kp"] * e + trial + derivative
        limited = min(max(unlimited, p["controller.outputMin"]), p["controller.outputMax"])
        step = p["controller.rateLimit"] * TS
        limited = min(max(limited, output - step), output + step)
        if limited == unlimited or (unlimited - limited) * e < 0:
            integral = trial
        output = limited
        out.append(output)
    return np.array(out)


def run_fmpy_slave(fmu: Path, n: int, start: dict, tmp_path: Path, step: float = TS):
    """Drive the FMI 2 controller with the test signal; outputs after each step."""
    md = read_model_description(str(fmu))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), str(tmp_path / "x")),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="pid")
    slave.instantiate()
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    try:
        for name, value in start.items():
            slave.setReal([vrs[name]], [value])
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        out = []
        for k in range(n):
            y, v = measurement(k)
            slave.setReal([VR["position"], VR["velocity"]], [y, v])
            slave.doStep(k * step, step)
            out.append(slave.getReal([VR["output"]])[0])
        return np.array(out)
    finally:
        slave.freeInstance()


@pytest.mark.parametrize("version", [2, 3])
def test_controller_validates_with_fmpy(controllers, version):
    fmu = controllers[version]
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu), validate=True)
    assert md.coSimulation is not None and md.modelExchange is None
    names = {v.name: v for v in md.modelVariables}
    assert names["output"].causality == "output"
    assert {"measurement.position", "measurement.velocity"} <= set(names)
    with zipfile.ZipFile(fmu) as z:      # sources: the shared glue beside the controller's own
        sources = {Path(n).name for n in z.namelist() if n.startswith("sources/")}
    assert {"instance.c", f"fmi{version}.c", "pid.c", "pid_instance.c"} <= sources
    assert "model.c" not in sources


@pytest.mark.parametrize("version", [2, 3])
def test_documentation_page_describes_the_law_and_the_sampling(controllers, version):
    """Issue 24 item 11: the controller ships documentation/index.html (every variable is
    checked in test_fmu_conformance.py) that states its law, its limits and how a step of any
    size samples."""
    with zipfile.ZipFile(controllers[version]) as archive:
        page = " ".join(archive.read("documentation/index.html").decode().split())
    for phrase in ("a = exp(&minus;Ts / tf)", "conditional integration", "controller.rateLimit",
                   "controller.enableTime", "every sample instant in [t, t + h)",
                   "they are held over the step", "adds up its step sizes", "at most 1e8 samples",
                   "no Model Exchange interface"):
        assert phrase in page, phrase


def test_law_matches_its_description(controllers, tmp_path):
    """Every output of 200 samples equals the independent transcription (1e-15 m)."""
    out = run_fmpy_slave(controllers[2], 200, GAINS, tmp_path)
    expected = reference_law(200, GAINS)
    assert np.abs(out - expected).max() <= 1e-15
    assert out.min() == pytest.approx(GAINS["controller.outputMin"]), "travel limit never hit"
    assert np.abs(np.diff(out)).max() == pytest.approx(GAINS["controller.rateLimit"] * TS), \
        "rate limit never hit"


def test_step_finer_than_the_sample_period_holds_the_output(controllers, tmp_path):
    """Ts = 4 communication steps: the output changes only every fourth step."""
    out = run_fmpy_slave(controllers[2], 40, {**GAINS, "controller.samplePeriod": 4 * TS},
                         tmp_path, step=TS)
    changes = np.flatnonzero(np.diff(np.r_[0.0, out]) != 0.0)
    assert changes.size > 3 and np.all(changes % 4 == 0), changes


def test_runs_in_libcosim(controllers):
    """libcosim (FMI 2 CS) with initial inputs: a constant error of 1 mm drives the output at
    the rate limit, then the integral and the travel limit; the same numbers as fmpy."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_step_size(step_size=500_000)
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=str(controllers[2]),
                                                      instance_name="pid"))
    assert index >= 0
    start = {1: 0.5, 2: 0.01, 100: 1e-3}           # kp, ti, measurement.position
    for vr, value in start.items():
        assert execution.real_initial_value(slave_index=index, variable_reference=vr, value=value)
    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer=observer)
    out = []
    for _ in range(N_CONSTANT):
        assert execution.step(step_count=1)
        out.append(observer.last_real_values(slave_index=index, variable_references=[200])[0])
    fmpy = simulate_fmu(str(controllers[2]), stop_time=N_CONSTANT * TS, output_interval=TS,
                        start_values={"controller.kp": 0.5, "controller.ti": 0.01,
                                      "measurement.position": 1e-3})
    assert np.array_equal(np.array(out), fmpy["output"][1:])
    assert out[0] == pytest.approx(-0.3 * TS) and out[-1] == pytest.approx(-2e-3)


@pytest.mark.parametrize("version", [2, 3])
def test_runs_in_fmi_sim(controllers, version, tmp_path):
    """fmi-sim co-simulation gives fmpy's outputs exactly."""
    csv = tmp_path / "pid.csv"
    cmd = [fmi_sim_exe(), "--model", str(controllers[version]), "-o", str(csv), "co-simulation",
           "--output-interval", repr(TS), "-s", "0", "-f", repr(N_CONSTANT * TS),
           "--init-values", "controller.kp=0.5", "--init-values", "controller.ti=0.01",
           "--init-values", "measurement.position=0.001"]
    proc = _fmi_sim(cmd)
    assert proc.returncode == 0, proc.stderr[-2000:]
    header = csv.read_text().splitlines()[0].split(",")
    data = np.loadtxt(csv, delimiter=",", skiprows=1, usecols=[header.index("time"),
                                                               header.index("output")])
    fmpy = simulate_fmu(str(controllers[version]), stop_time=N_CONSTANT * TS, output_interval=TS,
                        start_values={"controller.kp": 0.5, "controller.ti": 0.01,
                                      "measurement.position": 1e-3})
    assert data.shape[0] == N_CONSTANT + 1
    assert np.abs(data[:, 1] - fmpy["output"]).max() <= 1e-15
    assert data[-1, 1] == pytest.approx(-2e-3)


# ---- bad input: error status and a log message -------------------------------------------------


class Log:
    def __init__(self):
        self.messages = []

    def __call__(self, env, name, status, category, message):
        self.messages.append((status, message.decode()))


def slave_with_log(fmu: Path, tmp_path: Path, logging_on: bool = False):
    """An instantiated FMI 2 slave whose log messages land in the returned Log (with
    loggingOn=false: warnings and errors only)."""
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    md = read_model_description(str(fmu))
    log = Log()
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), str(tmp_path / "bad")),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="pid")
    callbacks = fmi2CallbackFunctions()           # no allocator given: the FMU uses calloc/free
    callbacks.logger = fmi2CallbackLoggerTYPE(log)
    slave.instantiate(callbacks=callbacks, loggingOn=logging_on)
    log.callbacks = callbacks                  # keep the ctypes callbacks alive with the log
    return slave, log


@pytest.mark.parametrize("vr, value, words", [
    (5, 0.0, "controller.samplePeriod = 0 is invalid"),
    (5, math.nan, "controller.samplePeriod = nan is invalid"),
    (7, 1e-3, "controller.outputMin = 0.001 is invalid"),
    (9, -1.0, "controller.rateLimit = -1 is invalid"),
])
def test_out_of_range_parameter_is_an_error_with_a_message(controllers, tmp_path, vr, value, words):
    slave, log = slave_with_log(controllers[2], tmp_path)
    try:
        with pytest.raises(FMICallException):
            slave.setReal([vr], [value])
        assert any(words in m for _, m in log.messages), log.messages
    finally:
        slave.freeInstance()


def test_inconsistent_parameters_fail_initialisation(controllers, tmp_path):
    slave, log = slave_with_log(controllers[2], tmp_path)
    try:
        slave.setReal([4], [1e-3])               # a derivative filter with the derivative off
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        with pytest.raises(FMICallException):
            slave.exitInitializationMode()
        assert any("controller.td = 0" in m for _, m in log.messages), log.messages
    finally:
        slave.freeInstance()


# ---- steps of any size (issue 24 items 9 and 10) -----------------------------------------------

#: Communication points lie on a grid of Ts/20, so which step holds each sample is known exactly.
UNIT = TS / 20


@pytest.fixture(scope="module")
def unzipped_controllers(controllers, tmp_path_factory):
    """Each controller FMU unzipped once, with its model description."""
    folder = tmp_path_factory.mktemp("controllers")
    return {version: (read_model_description(str(fmu)), extract(str(fmu), str(folder / str(version))))
            for version, fmu in controllers.items()}


class Controller:
    """An initialised Co-Simulation instance of the FMI 2 or 3 controller, by variable name."""

    def __init__(self, unzipped, version: int, start: dict):
        md, folder = unzipped[version]
        self.vrs = {v.name: v.valueReference for v in md.modelVariables}
        kind = FMU2Slave if version == 2 else FMU3Slave
        self.slave = kind(guid=md.guid, unzipDirectory=folder,
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="pid")
        self.slave.instantiate()
        self.set_real = self.slave.setReal if version == 2 else self.slave.setFloat64
        self.get_real = self.slave.getReal if version == 2 else self.slave.getFloat64
        for name, value in start.items():
            self.set_real([self.vrs[name]], [value])
        if version == 2:
            self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()

    def step(self, t: float, h: float, y: float, v: float) -> float:
        """Sets the measurement, steps from t by h; the output at t + h."""
        self.set_real([VR["position"], VR["velocity"]], [y, v])
        self.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        return self.get_real([VR["output"]])[0]

    def free(self):
        self.slave.terminate()
        self.slave.freeInstance()


def reference_for_steps(units: list[int], p: dict, signal=measurement_at) -> np.ndarray:
    """The output at the end of each step of units[j] UNIT from t = 0: sample k (at k Ts =
    20 k UNIT) is taken in the step [t_j, t_j+1) that holds it, with the measurement
    signal(t_j) set at its start, and its output shows from t_j+1 on."""
    points = np.cumsum([0, *units])
    inputs, done = [], []
    for j in range(len(units)):
        while 20 * len(inputs) < points[j + 1]:
            inputs.append(signal(points[j] * UNIT))
        done.append(len(inputs))
    outputs = reference_law(inputs, p)
    return np.array([outputs[n - 1] if n else 0.0 for n in done])


@pytest.mark.parametrize("version", [2, 3])
@settings(max_examples=30, deadline=None, database=None,  # writes nothing into the checkout
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(units=st.lists(st.integers(min_value=1, max_value=70), min_size=1, max_size=40))
def test_steps_of_any_size_sample_every_instant_inside_them(unzipped_controllers, version, units):
    """Random step sizes from Ts/20 to 3.5 Ts, not divisors of Ts, not starting on a sample:
    the output after every step is the law's, with each sample taking the measurement of the
    step it falls in (FMI 2 and 3; before the fix a step holding a sample it did not start on
    was an error)."""
    controller = Controller(unzipped_controllers, version, GAINS)
    try:
        out = []
        for start, size in zip(np.cumsum([0, *units[:-1]]), units):
            t = start * UNIT
            out.append(controller.step(t, size * UNIT, *measurement_at(t)))
    finally:
        controller.free()
    assert np.abs(np.array(out) - reference_for_steps(units, GAINS)).max() <= 1e-15


@pytest.mark.parametrize("version", [2, 3])
def test_the_compliance_checkers_default_run(controllers, version):
    """The FMU Compliance Checker's default Co-Simulation run steps the default experiment
    (0.2 s) in 500 steps of 0.4 ms; the controller (Ts 0.5 ms) refused the second step."""
    fmu = controllers[version]
    md = read_model_description(str(fmu))
    stop = float(md.defaultExperiment.stopTime)
    start = {**GAINS, "measurement.position": 1e-3}
    result = simulate_fmu(str(fmu), stop_time=stop, output_interval=stop / 500, output=["output"],
                          start_values=start)
    units = [16] * 500                                  # 0.4 ms = 16 UNIT
    expected = reference_for_steps(units, start, signal=lambda t: (1e-3, 0.0))
    assert result["time"] == pytest.approx(np.cumsum([0, *units]) * UNIT, abs=1e-12)
    assert np.abs(result["output"][1:] - expected).max() <= 1e-15


def test_a_master_that_adds_up_its_time_keeps_every_sample(unzipped_controllers):
    """120,000 steps of Ts with t += Ts: the time drifts from k Ts by rounding (FMI 2.0.5
    section 4.2.2), yet every step takes exactly its own sample, so the outputs equal the
    law's. Before the fix the sample instant had to match the communication point within an
    absolute 5e-13 s, and the run failed after about 8,000 steps. (FMI 2 only: the rule is in
    the shared glue and pid_instance.c; fmi3DoStep hands the same times on.)"""
    n = 120_000
    inputs = [(2e-3 * math.sin(0.01 * k), 0.5 * math.cos(0.013 * k)) for k in range(n)]
    controller = Controller(unzipped_controllers, 2, GAINS)
    t, out = 0.0, []
    try:
        for y, v in inputs:
            out.append(controller.step(t, TS, y, v))
            t += TS
    finally:
        controller.free()
    assert abs(t - n * TS) > 1e-12, "the master's time did not drift: nothing tested"
    assert np.abs(np.array(out) - reference_law(inputs, GAINS)).max() <= 1e-15


def test_a_step_of_too_many_samples_is_discarded(controllers, tmp_path):
    """One doStep takes at most 1e8 samples (here 2e8): Discard with a message, not a hang;
    the FMU stays at the communication point and a shorter step then works."""
    slave, log = slave_with_log(controllers[2], tmp_path, logging_on=True)
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        with pytest.raises(FMICallException, match="status 2"):
            slave.doStep(0.0, 1e5)
        assert any("holds 2e+08 samples" in m and "use shorter steps" in m
                   for _, m in log.messages), log.messages
        assert slave.getRealStatus(2) == 0.0                   # fmi2LastSuccessfulTime
        slave.doStep(0.0, 1.0)
    finally:
        slave.freeInstance()


def test_model_exchange_is_refused(controllers, tmp_path):
    md = read_model_description(str(controllers[2]))
    model = FMU2Model(guid=md.guid, unzipDirectory=extract(str(controllers[2]), str(tmp_path / "me")),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="pid")
    with pytest.raises(Exception, match="instantiate"):
        model.instantiate()


def test_c_sources_compile_warning_free_from_the_fmu(controllers, tmp_path):
    """The shipped sources/ of the FMI 2 controller recompile alone (-Wall -Wextra -Werror)
    into a binary that gives the same law."""
    import fmpy
    folder = Path(extract(str(controllers[2]), str(tmp_path / "src")))
    sources = sorted((folder / "sources").glob("*.c"))
    library = folder / "binaries" / "linux64" / "SlingshotController.so"
    library.unlink()
    subprocess.run(["cc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-fPIC", "-shared",
                    f"-I{Path(fmpy.__file__).parent / 'c-code'}", *map(str, sources), "-o",
                    str(library), "-lm"], check=True, capture_output=True)
    assert ctypes.CDLL(str(library)).fmi2DoStep
    rebuilt = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(rebuilt, "w") as z:
        for path in folder.rglob("*"):
            if path.is_file():
                z.write(path, path.relative_to(folder))
    out = run_fmpy_slave(rebuilt, 50, GAINS, tmp_path / "r")
    assert np.abs(out - reference_law(50, GAINS)).max() <= 1e-15


# ---- under AddressSanitizer and UBSan ------------------------------------------------------

SANITIZED_DRIVER = r'''
import ctypes, random, struct, sys
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

fmu, folder = sys.argv[1], sys.argv[2]
md = read_model_description(fmu)
rng = random.Random(20261216)
reals = [v.valueReference for v in md.modelVariables if v.type == "Real"]
settable = [v.valueReference for v in md.modelVariables if v.causality in ("parameter", "input")]
slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu, folder),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="pid")
slave.instantiate()
calls = errors = 0
def attempt(function, *args):
    global calls, errors
    calls += 1
    try:
        return function(*args)
    except FMICallException:
        errors += 1
values = [0.0, -1.0, 1e300, float("nan"), float("inf"), 5e-4, 1e-3, -2e-3, 0.3]
for run in range(20):
    for _ in range(5):
        attempt(slave.setReal, [rng.choice(settable)], [rng.choice(values)])
    for vr, value in ((1, 0.8), (3, 0.01), (4, 5e-4), (2, 0.02)):
        attempt(slave.setReal, [vr], [value])
    attempt(slave.setupExperiment, None, 0.0)
    attempt(slave.enterInitializationMode)
    attempt(slave.exitInitializationMode)
    t = 0.0
    for k in range(300):
        attempt(slave.setReal, [100, 101], [rng.uniform(-5e-3, 5e-3), rng.uniform(-2, 2)])
        h = rng.choice([5e-4, 5e-4, 5e-4, 2.5e-4, 3e-4, -1.0, float("nan")])
        if attempt(slave.doStep, t, h) is not None:
            t += h
        attempt(slave.getReal, [rng.choice(reals)])
        if k % 50 == 0:
            state = attempt(slave.getFMUstate)
            if state is not None:
                blob = attempt(slave.serializeFMUstate, state)
                if blob is not None:
                    raw = bytearray(blob)
                    raw[rng.randrange(len(raw))] ^= 0xFF
                    attempt(slave.deSerializeFMUstate, bytes(raw))
                    attempt(slave.deSerializeFMUstate, bytes(blob))
                attempt(slave.setFMUstate, state)
                attempt(slave.freeFMUstate, state)
    attempt(slave.reset)
slave.freeInstance()
print(f"{calls} calls, {errors} refused")
'''


def test_controller_under_address_and_undefined_behaviour_sanitizers(tmp_path):
    """The sanitized controller binary (build_fmu.py --sanitize) through 20 random runs of
    parameters (also NaN, infinite, out of range), inputs, steps (also skipping samples,
    negative, NaN), outputs and FMU states (also corrupted serialised ones): no report."""
    build = tmp_path / "build"
    subprocess.run([sys.executable, str(ROOT / "build_fmu.py"), "--sanitize", "--fmi-version",
                    "2.0", "--build-dir", str(build)], check=True, capture_output=True)
    with zipfile.ZipFile(build / "SlingshotController.fmu") as z:     # canary: instrumented
        (tmp_path / "pid.so").write_bytes(z.read("binaries/linux64/SlingshotController.so"))
    symbols = subprocess.run(["nm", "-D", str(tmp_path / "pid.so")], capture_output=True,
                             text=True, check=True).stdout
    assert "__asan_" in symbols and "__ubsan_" in symbols
    driver = tmp_path / "driver.py"
    driver.write_text(SANITIZED_DRIVER)
    runtime = subprocess.run(["gcc", "-print-file-name=libasan.so"], capture_output=True,
                             text=True, check=True).stdout.strip()
    env = dict(os.environ, LD_PRELOAD=runtime,
               ASAN_OPTIONS="detect_leaks=0:abort_on_error=1",   # the interpreter's own pools
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
    proc = subprocess.run([sys.executable, str(driver), str(build / "SlingshotController.fmu"),
                           str(tmp_path / "x")], capture_output=True, text=True, env=env,
                          timeout=300)
    report = proc.stdout + proc.stderr
    assert proc.returncode == 0, report[-4000:]
    assert "runtime error:" not in report and "AddressSanitizer" not in report, report[-4000:]
    last = proc.stdout.strip().splitlines()[-1].split()     # "N calls, M refused"
    calls, refused = int(last[0]), int(last[2])
    assert calls > 15_000 and 0 < refused < calls, proc.stdout


def test_fmu_state_round_trip_reruns_bit_identically(controllers, tmp_path):
    """A serialised state taken mid-run, restored, gives the same outputs again."""
    md = read_model_description(str(controllers[2]))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(controllers[2]), str(tmp_path / "s")),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="pid")
    slave.instantiate()
    try:
        for name, value in GAINS.items():
            slave.setReal([next(v.valueReference for v in md.modelVariables if v.name == name)],
                          [value])
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()

        def steps(first: int, last: int) -> list:
            out = []
            for k in range(first, last):
                slave.setReal([VR["position"], VR["velocity"]], list(measurement(k)))
                slave.doStep(k * TS, TS)
                out.append(slave.getReal([VR["output"], VR["integral"], VR["derivative"]]))
            return out

        steps(0, 50)
        blob = slave.serializeFMUstate(slave.getFMUstate())
        first = steps(50, 120)
        slave.setFMUstate(slave.deSerializeFMUstate(blob))
        assert steps(50, 120) == first
    finally:
        slave.freeInstance()
