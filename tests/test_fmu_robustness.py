"""Robustness of the SlingshotWeb FMUs, driven through fmpy's low-level classes.

Every instance here gets its own logger callback that records (status, category, message), so
the tests can check what the FMU says, not only what it returns. The FMI 2.0 FMU is exercised in
full; the FMI 3.0 FMU on a representative subset (same checks, version-specific calls).

What is checked:

* several instances in one process, stepped alternately or in threads, give bit-identical
  results to separate runs (no shared state in the shared library);
* 10,000 instantiate/free cycles do not grow the resident memory (psutil RSS, tolerance below);
* FMU state: get/set, serialize/deserialize and reset reproduce trajectories bit for bit, and
  corrupt serialized bytes are refused with an error status and a message;
* every bad input gives an error status (never a crash) and a message that names the variable
  and its valid range; after an error no output is NaN.
"""

from __future__ import annotations

import gc
import math
import multiprocessing
import re
import struct
import subprocess
import sys
import threading
import time
import zlib
from ctypes import POINTER, byref, c_bool, c_double, c_int, c_size_t, c_uint, c_void_p
from dataclasses import dataclass

import numpy as np
import psutil
import pytest
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE,
                       fmi2CoSimulation)
from fmpy.fmi3 import FMU3Model, FMU3Slave, fmi3LogMessageCallback

OK, WARNING, DISCARD, ERROR, FATAL = range(5)
CLASSES = {(2, "cs"): FMU2Slave, (2, "me"): FMU2Model, (3, "cs"): FMU3Slave, (3, "me"): FMU3Model}
STEP = 1e-3            # communication step of the launches (s)
LAUNCH_STEPS = 200     # 200 ms, the horizon of a launch
SIM2 = {"release.x0": -1.8e-3}
VARIANT = {"radial.E": 3.5e9, "web.dragScale": 2.0, "formulation.dragOpposesVelocity": True}
NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


# ---------------------------------------------------------------------------------------------
# an FMU instance with its own log


@dataclass
class Unzipped:
    version: int
    directory: str
    md: object

    @property
    def by_name(self):
        return {v.name: v for v in self.md.modelVariables}

    def vr(self, name: str) -> int:
        if name == "time" and name not in self.by_name:
            return 0  # the FMI 2 description leaves the optional independent variable out;
            #           the binary answers its value reference, as the FMI 3 one declares it
        return self.by_name[name].valueReference

    @property
    def real_outputs(self) -> list[int]:
        return [v.valueReference for v in self.md.modelVariables
                if v.causality == "output" and v.type in ("Real", "Float64")]


@pytest.fixture(scope="module")
def unzipped(fmu_paths, tmp_path_factory):
    """Each FMU extracted once for the module, with its model description."""
    result = {}
    for version, path in fmu_paths.items():
        directory = str(extract(str(path), unzipdir=str(tmp_path_factory.mktemp(f"fmi{version}"))))
        result[version] = Unzipped(version, directory, read_model_description(str(path)))
    return result


class Instance:
    """One instance of one FMU (FMI 2 or 3, CS or ME) with a logger that records messages.

    Logging is on unless `logging_on` is False: an FMI 3 FMU instantiated with loggingOn =
    false calls no logger at all (an FMI 2 one still reports warnings and errors)."""

    def __init__(self, unz: Unzipped, kind: str = "cs", name: str = "robust",
                 guid: str | None = None, null_logger: bool = False, logging_on: bool = True):
        self.unz, self.version, self.kind = unz, unz.version, kind
        self.log: list[tuple[int, str, str]] = []
        unit = unz.md.coSimulation if kind == "cs" else unz.md.modelExchange
        self.fmu = CLASSES[(self.version, kind)](
            guid=guid or unz.md.guid, unzipDirectory=unz.directory,
            modelIdentifier=unit.modelIdentifier, instanceName=name)
        if self.version == 2:
            self._callbacks = fmi2CallbackFunctions()
            self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log2)
            self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            self.fmu.instantiate(callbacks=self._callbacks, loggingOn=logging_on)
        elif null_logger:
            self._instantiate3_without_logger(name, guid or unz.md.guid)
        else:
            self.fmu.instantiate(logMessage=self._log3, loggingOn=logging_on)

    def _instantiate3_without_logger(self, name: str, token: str) -> None:
        null = fmi3LogMessageCallback()  # a NULL function pointer: allowed by FMI 3.0
        resources = (self.unz.directory + "/resources/").encode()
        if self.kind == "cs":
            self.fmu.component = self.fmu.fmi3InstantiateCoSimulation(
                name.encode(), token.encode(), resources, False, False, False, False,
                (c_uint * 0)(), 0, None, null, _null_intermediate_update())
        else:
            self.fmu.component = self.fmu.fmi3InstantiateModelExchange(
                name.encode(), token.encode(), resources, False, False, None, null)
        if not self.fmu.component:
            raise RuntimeError("instantiation without a logger failed")

    def _log2(self, env, name, status, category, message):
        self.log.append((status, (category or b"").decode(), (message or b"").decode()))

    def _log3(self, env, status, category, message):
        self.log.append((status, (category or b"").decode(), (message or b"").decode()))

    # -- calls, returning the status instead of raising ----------------------------------------

    def call(self, function: str, *args) -> int:
        """Status of fmpy's wrapper `function`: 0 when it returned, else the failing status."""
        try:
            getattr(self.fmu, function)(*args)
            return OK
        except FMICallException as exc:
            return exc.status

    def raw(self, function: str, argtypes: list, *args) -> int:
        """Status of a C function of the binary called directly (e.g. ME calls on a CS instance)."""
        f = self.fmu.dll[function]
        f.argtypes, f.restype = [c_void_p] + argtypes, c_int
        return f(self.fmu.component, *args)

    def messages(self, since: int = 0) -> list[str]:
        return [m for _, _, m in self.log[since:]]

    def last_error(self, since: int) -> str:
        """The last error message logged after position `since` (fails if there is none)."""
        errors = [m for s, _, m in self.log[since:] if s >= ERROR]
        assert errors, f"no error message was logged; log: {self.log[since:]}"
        return errors[-1]

    # -- version-independent accessors -----------------------------------------------------------

    def _vrs(self, names):
        return [n if isinstance(n, int) else self.unz.vr(n) for n in names]

    def set(self, values: dict) -> int:
        """Set variables by name (type from the model description); first failing status."""
        for name, value in values.items():
            kind = self.unz.by_name[name].type
            setter = {"Real": "setReal", "Float64": "setFloat64" if self.version == 3 else "setReal",
                      "Integer": "setInteger", "Int32": "setInt32", "Boolean": "setBoolean"}[kind]
            status = self.call(setter, [self.unz.vr(name)], [value])
            if status != OK:
                return status
        return OK

    def set_real(self, names, values) -> int:
        return self.call("setReal" if self.version == 2 else "setFloat64", self._vrs(names),
                         list(values))

    def set_integer(self, names, values) -> int:
        return self.call("setInteger" if self.version == 2 else "setInt32", self._vrs(names),
                         list(values))

    def get_real(self, names) -> list[float]:
        getter = self.fmu.getReal if self.version == 2 else self.fmu.getFloat64
        return getter(self._vrs(names))

    def get_real_status(self, names) -> int:
        return self.call("getReal" if self.version == 2 else "getFloat64", self._vrs(names))

    def outputs(self) -> np.ndarray:
        return np.array(self.get_real(self.unz.real_outputs))

    def enter_init(self, start: float = 0.0, tolerance=None) -> int:
        if self.version == 2:
            status = self.call("setupExperiment", tolerance, start)
            return status if status > WARNING else self.call("enterInitializationMode")
        return self.call("enterInitializationMode", tolerance, start)

    def exit_init(self) -> int:
        return self.call("exitInitializationMode")

    def initialize(self, values: dict | None = None, start: float = 0.0, tolerance=None) -> None:
        assert self.set(values or {}) == OK, self.log
        assert self.enter_init(start, tolerance) <= WARNING, self.log
        assert self.exit_init() == OK, self.log

    def step(self, t: float, h: float) -> int:
        return self.call("doStep", t, h)

    def run(self, t0: float, n: int, h: float = STEP) -> np.ndarray:
        """n communication steps of h from t0; the outputs at each of the n + 1 points."""
        rows = [self.outputs()]
        for k in range(n):
            assert self.step(t0 + k * h, h) == OK, self.log[-3:]
            rows.append(self.outputs())
        return np.array(rows)

    def free(self) -> None:
        if self.fmu is not None:
            self.fmu.freeInstance()
            self.fmu = None


def _null_intermediate_update():
    from fmpy.fmi3 import fmi3IntermediateUpdateCallback
    return fmi3IntermediateUpdateCallback()


def _restore(inst: "Instance", saved) -> None:
    """Back to the FMU state `saved` (and free it): after an error, the standard's way on."""
    try:
        assert inst.call("setFMUState", saved) == OK, inst.log[-2:]
    finally:
        inst.fmu.freeFMUState(saved)


def bits(array: np.ndarray) -> bytes:
    """The exact bytes of a float array: equal bits, not merely equal values."""
    return np.ascontiguousarray(array, dtype=np.float64).tobytes()


def launch(unz: Unzipped, values: dict, n: int = LAUNCH_STEPS, h: float = STEP) -> np.ndarray:
    """One launch in a fresh instance, freed afterwards."""
    inst = Instance(unz, name="separate")
    try:
        inst.initialize(values)
        return inst.run(0.0, n, h)
    finally:
        inst.free()


def assert_names_variable_and_range(message: str, name: str, lo: float, hi: float) -> None:
    """The message names the variable and states both bounds of its valid range."""
    assert name in message, f"{name!r} not named in {message!r}"
    numbers = [float(x) for x in NUMBER.findall(message.replace(name, ""))]
    for bound in (lo, hi):
        assert any(math.isclose(x, bound, rel_tol=1e-6, abs_tol=0.0) or x == bound
                   for x in numbers), f"bound {bound} not stated in {message!r}"


def _assert_states_value(text: str, value: float) -> None:
    """`text` shows `value` (as a number, or as nan/inf)."""
    if math.isnan(value):
        assert "nan" in text.lower(), text
    elif math.isinf(value):
        assert ("-inf" if value < 0 else "inf") in text.lower(), text
    else:
        numbers = [float(x) for x in NUMBER.findall(text)]
        assert any(math.isclose(x, value, rel_tol=1e-9, abs_tol=1e-300) for x in numbers), text


def assert_outputs_finite(inst: Instance) -> None:
    """Every Real output reads as a finite number."""
    values = inst.outputs()
    bad = [f"{name} = {x}" for name, x in zip(_output_names(inst.unz), values)
           if not math.isfinite(x)]
    assert not bad, "non-finite outputs: " + ", ".join(bad)


def _output_names(unz: Unzipped) -> list[str]:
    return [v.name for v in unz.md.modelVariables
            if v.causality == "output" and v.type in ("Real", "Float64")]


# ---------------------------------------------------------------------------------------------
# several instances in one process


@pytest.mark.parametrize("version", [2, 3])
def test_interleaved_instances_match_separate_runs(unzipped, version):
    """Three instances with different parameters, stepped alternately, give bit for bit the
    trajectories of three separate runs."""
    unz = unzipped[version]
    configurations = [{}, SIM2, VARIANT]
    separate = [launch(unz, values) for values in configurations]
    instances = [Instance(unz, name=f"interleaved{i}") for i in range(3)]
    try:
        for inst, values in zip(instances, configurations):
            inst.initialize(values)
        rows = [[inst.outputs()] for inst in instances]
        for k in range(LAUNCH_STEPS):
            for inst, record in zip(instances, rows):
                assert inst.step(k * STEP, STEP) == OK, inst.log[-3:]
                record.append(inst.outputs())
        for i, record in enumerate(rows):
            assert bits(np.array(record)) == bits(separate[i]), f"configuration {i} differs"
        # the three configurations really are different launches
        assert len({bits(run) for run in separate}) == 3  # every pair differs
    finally:
        for inst in instances:
            inst.free()


def test_instances_in_threads_match_separate_runs(unzipped):
    """FMI 2 and FMI 3 instances stepped concurrently in four threads (fmpy releases the GIL in
    each C call) give the trajectories of separate runs, bit for bit."""
    jobs = [(2, {}), (2, SIM2), (3, VARIANT), (3, SIM2)]
    steps, h = 2000, 1e-4
    separate = [launch(unzipped[v], values, steps, h) for v, values in jobs]
    instances = [Instance(unzipped[v], name=f"thread{i}") for i, (v, _) in enumerate(jobs)]
    results: list[np.ndarray | None] = [None] * len(jobs)
    failures: list[str] = []
    barrier = threading.Barrier(len(jobs))

    def work(i: int) -> None:
        try:
            instances[i].initialize(jobs[i][1])
            barrier.wait()
            results[i] = instances[i].run(0.0, steps, h)
        except BaseException as exc:  # reported below, in the main thread
            failures.append(f"thread {i}: {exc!r}")

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(jobs))]
    try:
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert not failures, failures
        for i in range(len(jobs)):
            assert bits(results[i]) == bits(separate[i]), f"thread {i} differs"
    finally:
        for inst in instances:
            inst.free()


# ---------------------------------------------------------------------------------------------
# memory

CYCLES = 10_000
WARM_UP = 1_000
RSS_TOLERANCE = 1 << 20  # 1 MiB: see test_instantiate_free_cycles_do_not_grow_memory


class _RawCycler:
    """Instantiate/initialize/step/state/free cycles through the C functions of one loaded FMU."""

    def __init__(self, unz: Unzipped):
        self.holder = Instance(unz, name="memory")  # keeps the library loaded
        self.fmu, self.version = self.holder.fmu, unz.version
        self.guid = unz.md.guid.encode()
        self.resources = (unz.directory + "/resources/").encode()
        self.mass = (c_uint * 1)(unz.vr("spider.mass"))
        self.value = (c_double * 1)(1.7e-6)
        self.state = c_void_p()
        self.size = c_size_t()
        self.free_raw(self.fmu.component)  # only the loaded library is needed
        self.fmu.component = None
        self.dll = self.fmu.dll
        self.state_size = 0

    def instantiate(self):
        if self.version == 2:
            return self.fmu.fmi2Instantiate(b"cycle", fmi2CoSimulation, self.guid, b"",
                                            byref(self.holder._callbacks), False, False)
        return self.fmu.fmi3InstantiateCoSimulation(
            b"cycle", self.guid, self.resources, False, False, False, False, (c_uint * 0)(), 0,
            None, self.holder.fmu.logMessage, _null_intermediate_update())

    def cycle(self) -> None:
        f, c = self.fmu, self.instantiate()
        assert c, self.holder.log[-3:]
        if self.version == 2:
            f.fmi2SetReal(c, self.mass, 1, self.value)
            f.fmi2SetupExperiment(c, False, 0.0, 0.0, False, 0.0)
            f.fmi2EnterInitializationMode(c)
            f.fmi2ExitInitializationMode(c)
            f.fmi2DoStep(c, 0.0, 1e-4, True)
            self.state.value = None
            f.fmi2GetFMUstate(c, byref(self.state))
            f.fmi2SerializedFMUstateSize(c, self.state, byref(self.size))
            f.fmi2FreeFMUstate(c, byref(self.state))
            f.fmi2FreeInstance(c)
        else:
            f.fmi3SetFloat64(c, self.mass, 1, self.value, 1)
            f.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0)
            f.fmi3ExitInitializationMode(c)
            flags = c_bool()
            last = c_double()
            f.fmi3DoStep(c, 0.0, 1e-4, True, byref(flags), byref(flags), byref(flags),
                         byref(last))
            self.state.value = None
            f.fmi3GetFMUState(c, byref(self.state))
            f.fmi3SerializedFMUStateSize(c, self.state, byref(self.size))
            f.fmi3FreeFMUState(c, byref(self.state))
            f.fmi3FreeInstance(c)
        self.state_size = self.size.value

    def free_raw(self, c) -> None:
        (self.fmu.fmi2FreeInstance if self.version == 2 else self.fmu.fmi3FreeInstance)(c)

    def close(self) -> None:
        self.holder.fmu.freeLibrary()


def _rss() -> int:
    gc.collect()
    return psutil.Process().memory_info().rss


def _measure_cycles(unzipped_fmu: Unzipped) -> dict:
    """RSS around 10,000 instantiate/free cycles after a warm-up, and around 10,000 instances
    held (the calibration). Runs in a fresh interpreter (see the test) so that memory freed by
    earlier tests cannot absorb the calibration's allocations."""
    cycler = _RawCycler(unzipped_fmu)
    try:
        for _ in range(WARM_UP):
            cycler.cycle()
        before = _rss()
        for _ in range(CYCLES):
            cycler.cycle()
        after = _rss()
        held = [cycler.instantiate() for _ in range(CYCLES)]
        held_after = _rss()
        for c in held:
            cycler.free_raw(c)
        return {"before": before, "after": after, "held_after": held_after,
                "state_size": cycler.state_size}
    finally:
        cycler.close()


@pytest.mark.parametrize("version", [2, 3])
def test_instantiate_free_cycles_do_not_grow_memory(unzipped, version):
    """10,000 cycles of instantiate, set a parameter, initialize, doStep, get/free an FMU state,
    free the instance: RSS after them is within 1 MiB of RSS after a 1,000-cycle warm-up.

    Tolerance: every cycle allocates an instance and an FMU state of more than the serialized
    state size (about 380 bytes: it holds a subset of the state's fields); leaking either would
    add at least 10,000 x that (about 3.8 MB), more than three times the tolerance. The calibration shows that this measurement does see
    such a leak: holding 10,000 instances raises RSS by more than the tolerance. The cycles run
    in a fresh interpreter (spawn), whose heap has no free space left by earlier tests."""
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        m = pool.apply(_measure_cycles, (unzipped[version],))
    assert CYCLES * m["state_size"] > 3 * RSS_TOLERANCE
    print(f"FMI {version}: RSS before {m['before'] / 2**20:.2f} MiB, after "
          f"{m['after'] / 2**20:.2f} MiB, growth {(m['after'] - m['before']) / 1024:.1f} KiB over "
          f"{CYCLES} cycles; {CYCLES} instances held: "
          f"+{(m['held_after'] - m['after']) / 2**20:.2f} MiB")
    assert m["after"] - m["before"] < RSS_TOLERANCE, m
    assert m["held_after"] - m["after"] > RSS_TOLERANCE, (
        "calibration: RSS did not see 10,000 held instances", m)


# ---------------------------------------------------------------------------------------------
# FMU state


@pytest.mark.parametrize("version", [2, 3])
def test_state_get_set_and_serialization_reproduce_the_continuation(unzipped, version):
    """A state taken 50 ms into a launch, set back, serialized and deserialized (into the same
    and into a second, freshly initialized instance) continues bit-identically."""
    unz = unzipped[version]
    inst, other = Instance(unz, name="original"), Instance(unz, name="restored")
    try:
        inst.initialize(SIM2)
        inst.run(0.0, 50)
        state = inst.fmu.getFMUState()
        serialized = inst.fmu.serializeFMUState(state)
        reference = inst.run(0.05, 150)

        inst.fmu.setFMUState(state)
        assert bits(inst.run(0.05, 150)) == bits(reference), "after setFMUState"

        copy = inst.fmu.deserializeFMUState(serialized)
        inst.fmu.setFMUState(copy)
        assert bits(inst.run(0.05, 150)) == bits(reference), "after deserialize + set"

        other.initialize()  # defaults: the state brings SIM2's parameters along
        foreign = other.fmu.deserializeFMUState(serialized)
        other.fmu.setFMUState(foreign)
        assert bits(other.run(0.05, 150)) == bits(reference), "in a second instance"

        # the state is a copy: it survives further steps, and freeing it is clean
        for s in (state, copy):
            inst.fmu.freeFMUState(s)
        other.fmu.freeFMUState(foreign)
    finally:
        inst.free()
        other.free()


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_state_round_trip(unzipped, version):
    """ME: a state taken after setTime/setContinuousStates restores time, states and
    derivatives exactly after they were changed."""
    unz = unzipped[version]
    inst = Instance(unz, kind="me")
    try:
        inst.initialize()
        inst.call("enterContinuousTimeMode")
        x = (c_double * 5)(-4e-4, 0.01, -0.009, 0.8, 1e-9)
        assert inst.call("setTime", 0.003) == OK
        assert inst.call("setContinuousStates", x, 5) == OK
        get_der = "getDerivatives" if version == 2 else "getContinuousStateDerivatives"
        before = (c_double * 5)()
        inst.call(get_der, before, 5)
        state = inst.fmu.getFMUState()
        serialized = inst.fmu.serializeFMUState(state)
        assert inst.call("setTime", 0.01) == OK
        assert inst.call("setContinuousStates", (c_double * 5)(0.0, 0.0, 0.001, 0.0, 0.0), 5) == OK
        for restore in (state, inst.fmu.deserializeFMUState(serialized)):
            inst.fmu.setFMUState(restore)
            after, states = (c_double * 5)(), (c_double * 5)()
            inst.call(get_der, after, 5)
            inst.call("getContinuousStates", states, 5)
            assert bytes(after) == bytes(before)
            assert bytes(states) == bytes(x)
            assert inst.get_real(["time"]) == [0.003]
    finally:
        inst.free()


@pytest.mark.parametrize("version", [2, 3])
def test_reset_then_rerun_is_bit_identical(unzipped, version):
    """reset in the middle of a launch, then the same launch again: the same bits. A reset also
    restores the default parameters (the second launch with defaults equals a fresh one)."""
    unz = unzipped[version]
    fresh_default = launch(unz, {})
    inst = Instance(unz)
    try:
        inst.initialize(VARIANT)
        first = inst.run(0.0, LAUNCH_STEPS)
        assert inst.call("reset") == OK
        inst.initialize(VARIANT)
        inst.run(0.0, 37)  # abandoned mid-launch
        assert inst.call("reset") == OK
        inst.initialize(VARIANT)
        assert bits(inst.run(0.0, LAUNCH_STEPS)) == bits(first)
        assert inst.call("reset") == OK
        inst.initialize({})
        assert bits(inst.run(0.0, LAUNCH_STEPS)) == bits(fresh_default)
    finally:
        inst.free()


def _serialized_before_init(unz: Unzipped, values: dict) -> bytes:
    inst = Instance(unz, name="bytes")
    try:
        assert inst.set(values) == OK
        state = inst.fmu.getFMUState()
        data = inst.fmu.serializeFMUState(state)
        inst.fmu.freeFMUState(state)
        return data
    finally:
        inst.free()


def _unique_offset(data: bytes, pattern: bytes) -> int:
    offset = data.find(pattern)
    assert offset >= 0 and data.find(pattern, offset + 1) < 0, "pattern not unique in the state"
    return offset


def _corruptions(unz: Unzipped) -> dict:
    """Serialized states with one defect each, and what the refusal message must mention."""
    mass = 1.234567e-6  # a value that occurs once in the bytes
    good = _serialized_before_init(unz, {"spider.mass": mass, "radial.count": 777})
    flipped = _serialized_before_init(unz, {"spider.mass": mass, "radial.count": 777,
                                            "formulation.trueTensionDirection": True})
    body = len(good) - 4  # the last four bytes are the CRC-32 of the others
    diff = [i for i, (a, b) in enumerate(zip(good[:body], flipped[:body])) if a != b]
    assert len(diff) == 1, "a boolean parameter should change exactly one byte of the state"
    boolean = diff[0]
    mass_at = _unique_offset(good, struct.pack("<d", mass))
    count_at = _unique_offset(good, struct.pack("<i", 777))

    def patched(offset, new, checksum=True):
        """`good` with `new` at `offset` and (unless told) a CRC-32 that matches again, so that
        the check of the content itself is reached."""
        data = bytearray(good)
        data[offset:offset + len(new)] = new
        if checksum:
            data[body:] = struct.pack("<I", zlib.crc32(bytes(data[:body])))
        return bytes(data)

    size = str(len(good))
    return {
        "truncated": (good[:-1], [size]),
        "extended": (good + b"\0", [size]),
        "empty": (good[:0], [size]),
        "flipped magic": (patched(0, bytes([good[0] ^ 0xFF])), ["not a serialized state"]),
        "other version": (patched(8, struct.pack("<I", 99)), ["format version"]),
        "flipped mass bit, old checksum": (
            patched(mass_at, bytes([good[mass_at] ^ 1]), checksum=False), ["CRC-32"]),
        "mass negative": (patched(mass_at, struct.pack("<d", -1.0)), ["spider.mass"]),
        "mass NaN": (patched(mass_at, struct.pack("<d", math.nan)), ["spider.mass"]),
        "mass infinite": (patched(mass_at, struct.pack("<d", math.inf)), ["spider.mass"]),
        "radial.count 0": (patched(count_at, struct.pack("<i", 0)), ["radial.count"]),
        "boolean byte 2": (patched(boolean, b"\x02"), ["boolean"]),
        "boolean byte 255": (patched(boolean, b"\xff"), ["boolean"]),
    }, good


@pytest.mark.parametrize("version", [2, 3])
def test_corrupt_serialized_states_are_refused(unzipped, version):
    """Wrong size, flipped magic, a foreign version, out-of-range parameter bytes and a bad
    boolean byte: deserialize returns an error with a message, and the good bytes give back a
    state that runs."""
    unz = unzipped[version]
    corruptions, good = _corruptions(unz)
    inst = Instance(unz)
    try:
        inst.initialize()
        for label, (data, words) in corruptions.items():
            mark = len(inst.log)
            assert inst.call("deserializeFMUState", data) == ERROR, label
            message = inst.last_error(mark)
            assert "deserializeFMUState" in message, (label, message)
            for word in words:
                assert word in message, (label, message)
            assert_outputs_finite(inst)
        # the good bytes are accepted, and the state they give runs
        state = inst.fmu.deserializeFMUState(good)
        _restore(inst, state)
        assert inst.enter_init() == OK and inst.exit_init() == OK
        assert inst.step(0.0, STEP) == OK
        assert_outputs_finite(inst)
    finally:
        inst.free()


@pytest.mark.parametrize("field", ["radial.stiffness", "acceleration.y"])
@pytest.mark.parametrize("version", [2, 3])
def test_serialized_state_holds_no_coefficient_or_output(unzipped, version, field):
    """A serialized state holds parameters, inputs, states and the solver's memory only: the
    calculated coefficients (Kr) and the outputs (acceleration.y) are recomputed from them after
    deserializing, so corrupt bytes cannot bring a NaN coefficient or output in."""
    unz = unzipped[version]
    inst = Instance(unz)
    try:
        inst.initialize()
        inst.run(0.0, 5)
        value = inst.get_real([field])[0]
        expected = inst.outputs()
        state = inst.fmu.getFMUState()
        good = inst.fmu.serializeFMUState(state)
        inst.fmu.freeFMUState(state)
        assert struct.pack("<d", value) not in good
        restored = inst.fmu.deserializeFMUState(good)
        inst.fmu.setFMUState(restored)
        inst.fmu.freeFMUState(restored)
        assert bits(inst.outputs()) == bits(expected)
    finally:
        inst.free()


@pytest.mark.parametrize("version", [2, 3])
def test_set_state_is_allowed_after_an_error(unzipped, version):
    """FMI 2.0 section 2.1.3 / FMI 3.0 section 2.2.3: "If a function returns fmi2Error
    [fmi3Error], it is possible to restore a previously retrieved FMU state by calling
    fmi2SetFMUstate [fmi3SetFMUState]". An exitInitializationMode that fails (the release point
    lies on a radial anchor) puts the instance in the Error state; setFMUState must stay usable."""
    unz = unzipped[version]
    inst = Instance(unz)
    try:
        assert inst.enter_init() == OK
        saved = inst.fmu.getFMUState()
        expected = inst.outputs()
        assert inst.set({"release.x0": -0.03395, "release.y0": 0.0}) == OK
        mark = len(inst.log)
        assert inst.exit_init() == ERROR
        assert "release point" in inst.last_error(mark)
        mark = len(inst.log)
        status = inst.call("setFMUState", saved)
        assert status == OK, f"setFMUState after an error refused: {inst.messages(mark)}"
        assert bits(inst.outputs()) == bits(expected)
    finally:
        inst.free()


@pytest.mark.parametrize("version", [2, 3])
def test_reset_after_an_error_gives_a_working_instance(unzipped, version):
    """After a discarded doStep and after an exitInitializationMode error (the instance is in
    the Error state), reset brings back an instance whose launch is bit-identical to a fresh
    one's."""
    unz = unzipped[version]
    fresh = launch(unz, {})
    inst = Instance(unz)
    try:
        inst.initialize({"solver.tolerance": 1e-14}, start=1e12)
        assert inst.step(1e12, 1e-3) == DISCARD
        assert inst.call("reset") == OK
        inst.initialize()
        assert bits(inst.run(0.0, LAUNCH_STEPS)) == bits(fresh)
        assert inst.call("reset") == OK
        assert inst.enter_init() == OK
        assert inst.set({"release.x0": -0.03395, "release.y0": 0.0}) == OK
        assert inst.exit_init() == ERROR
        assert inst.call("reset") == OK
        inst.initialize()
        assert bits(inst.run(0.0, LAUNCH_STEPS)) == bits(fresh)
    finally:
        inst.free()


_EARLY_STATE_SCRIPT = r"""
import math, sys
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
path, version, folder = sys.argv[1], int(sys.argv[2]), sys.argv[3]
md = read_model_description(path)
fmu = (FMU2Slave if version == 2 else FMU3Slave)(
    guid=md.guid, unzipDirectory=extract(path, unzipdir=folder),
    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="early")
fmu.instantiate()
early = fmu.getFMUState()          # taken in Instantiated: before exitInitializationMode
if version == 2:
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
else:
    fmu.enterInitializationMode(startTime=0.0)
fmu.exitInitializationMode()
fmu.setFMUState(early)
print("stepping", flush=True)
try:
    fmu.doStep(0.0, 1e-3)
    status = 0
except FMICallException as exc:
    status = exc.status
get = fmu.getReal if version == 2 else fmu.getFloat64
values = get([302, 303, 311]) if status <= 1 else []
print("returned", status, all(math.isfinite(v) for v in values), flush=True)
"""


def test_do_step_after_setting_a_state_from_before_initialization_returns(fmu_paths, tmp_path):
    """getFMUState in Instantiated, initialize, setFMUState(that state), doStep(0, 1 ms): the
    step must return (OK with finite outputs, or an error) - it normally takes milliseconds.

    (Exposes an FMU bug: the state carries the absolute tolerances, which are 0 until
    exitInitializationMode; with them the solver's initial step is 0 (rate = |ds|/0 = inf in
    initial_step), an accepted step of size 0 grows to 0 again, and solver_advance loops for
    ever. Each FMU version runs in its own process, killed after the deadline.)"""
    deadline = 8.0  # s, shared by both processes; generous (a healthy run: < 1 s); a hang exceeds it
    end = time.monotonic() + deadline
    processes = {v: subprocess.Popen([sys.executable, "-c", _EARLY_STATE_SCRIPT, str(path),
                                      str(v), str(tmp_path / f"fmi{v}")],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for v, path in fmu_paths.items()}
    outcomes = {}
    for version, process in processes.items():
        try:
            out, err = process.communicate(timeout=max(0.1, end - time.monotonic()))
            outcomes[version] = (process.returncode, out.strip(), err.strip()[-500:])
        except subprocess.TimeoutExpired:
            process.kill()
            process.communicate()
            outcomes[version] = "hang"
    hung = [v for v, o in outcomes.items() if o == "hang"]
    assert not hung, (f"FMI {hung}: doStep did not return within {deadline} s after "
                      "setFMUState with a state taken before initialization")
    for version, (code, out, err) in outcomes.items():
        assert code == 0, (version, out, err)
        last = out.splitlines()[-1].split()
        assert last[0] == "returned" and (int(last[1]) >= ERROR or last[2] == "True"), out


# ---------------------------------------------------------------------------------------------
# bad inputs: parameters

BAD_PARAMETERS = [
    ("spider.mass", math.nan), ("spider.mass", math.inf), ("spider.mass", -math.inf),
    ("spider.mass", 0.0), ("spider.mass", -1.6e-6),
    ("spider.diameter", 0.0), ("spider.dragCoefficient", -1.0),
    ("radial.E", math.nan), ("radial.E", math.inf), ("radial.E", 0.0), ("radial.E", -4.5e9),
    ("radial.diameter", 0.0), ("radial.restLength", 0.0), ("radial.restLength", -0.034),
    ("radial.restLength", math.nan), ("radial.length", -0.045), ("radial.stiffnessScale", -1.0),
    ("tension.E", 0.0), ("tension.diameter", -1e-6), ("tension.restLength", 0.0),
    ("tension.stiffnessScale", math.inf), ("air.viscosity", -1e-5), ("air.density", math.nan),
    ("web.dragScale", -1.0), ("release.x0", math.nan), ("release.y0", math.inf),
    ("release.time", math.nan), ("solver.tolerance", math.nan), ("solver.tolerance", 0.0),
    ("solver.tolerance", -1e-8), ("solver.tolerance", math.inf), ("solver.tolerance", 1.0),
    ("input.force.x", math.nan), ("input.force.y", math.inf), ("input.force.y", 1e3),
    ("input.tensionRestLengthChange", math.nan), ("input.tensionRestLengthChange", 2.0),
]
BAD_INTEGERS = [("radial.count", 0), ("radial.count", -8), ("radial.count", 1001),
                ("capture.segmentsPerRadial", -1), ("capture.segmentsPerRadial", 2**31 - 1)]


def _range(unz: Unzipped, name: str) -> tuple[float, float]:
    v = unz.by_name[name]
    return float(v.min), float(v.max)


def _check_refused_set(inst: Instance, name: str, value, setter) -> None:
    """Setting `name` = `value` is refused with a message naming it and its range; the old
    value stays (read in the error state the refusal leaves), and the FMU state taken before it
    gives back an instance that initializes and steps with finite outputs."""
    lo, hi = _range(inst.unz, name)
    saved = inst.fmu.getFMUState()
    mark = len(inst.log)
    assert setter([name], [value]) == ERROR, f"{name} = {value} accepted"
    assert_names_variable_and_range(inst.last_error(mark), name, lo, hi)
    assert_outputs_finite(inst)
    start = inst.unz.by_name[name].start
    current = inst.get_real([name])[0] if inst.unz.by_name[name].type in ("Real", "Float64") \
        else (inst.fmu.getInteger if inst.version == 2 else inst.fmu.getInt32)(
            [inst.unz.vr(name)])[0]
    assert current == float(start), f"{name} changed to {current} by a refused set"
    _restore(inst, saved)
    assert inst.enter_init() == OK
    assert inst.exit_init() == OK
    assert inst.step(0.0, STEP) == OK
    assert_outputs_finite(inst)


@pytest.mark.parametrize("name, value", BAD_PARAMETERS, ids=lambda x: str(x))
def test_bad_real_parameter_is_refused_fmi2(unzipped, name, value):
    inst = Instance(unzipped[2])
    try:
        _check_refused_set(inst, name, value, inst.set_real)
    finally:
        inst.free()


@pytest.mark.parametrize("name, value", BAD_INTEGERS, ids=lambda x: str(x))
def test_bad_integer_parameter_is_refused_fmi2(unzipped, name, value):
    inst = Instance(unzipped[2])
    try:
        _check_refused_set(inst, name, value, inst.set_integer)
    finally:
        inst.free()


@pytest.mark.parametrize("name, value", [
    ("spider.mass", math.nan), ("spider.mass", 0.0), ("radial.E", -1.0),
    ("radial.restLength", 0.0), ("solver.tolerance", math.inf), ("input.force.x", math.nan)])
def test_bad_real_parameter_is_refused_fmi3(unzipped, name, value):
    inst = Instance(unzipped[3])
    try:
        _check_refused_set(inst, name, value, inst.set_real)
    finally:
        inst.free()


def test_bad_integer_parameter_is_refused_fmi3(unzipped):
    inst = Instance(unzipped[3])
    try:
        _check_refused_set(inst, "radial.count", 0, inst.set_integer)
    finally:
        inst.free()


@pytest.mark.parametrize("version", [2, 3])
def test_bad_input_in_step_mode_is_refused_and_outputs_stay_finite(unzipped, version):
    """Inputs may be set during stepping; a bad one is refused there too, mid-launch."""
    inst = Instance(unzipped[version])
    try:
        inst.initialize()
        inst.run(0.0, 10)
        for name, value in [("input.force.x", math.nan), ("input.force.y", -math.inf),
                            ("input.tensionRestLengthChange", 5.0)]:
            lo, hi = _range(inst.unz, name)
            saved = inst.fmu.getFMUState()
            mark = len(inst.log)
            assert inst.set_real([name], [value]) == ERROR
            assert_names_variable_and_range(inst.last_error(mark), name, lo, hi)
            assert_outputs_finite(inst)
            _restore(inst, saved)
        inst.run(0.01, 5)
    finally:
        inst.free()


@pytest.mark.parametrize("version, kind, change", [(2, "cs", -0.06), (2, "cs", -0.5),
                                                   (2, "me", -0.06), (3, "cs", -0.06)])
def test_tension_rest_length_change_cannot_make_the_line_vanish(unzipped, version, kind, change):
    """exitInitializationMode refuses tension.restLength + input.tensionRestLengthChange below
    1e-6 m; the same input set after initialization (its range [-1, 1] m allows it) must be
    refused too, or at least never give non-finite outputs.

    (Exposes an FMU bug: in step/event mode input.tensionRestLengthChange = -0.06 (exactly
    -tension.restLength) is accepted with fmi2OK and acceleration, tension force, elastic
    energy and power become +-inf; -0.5 gives a negative rest length and negative elastic
    energy. model_check_consistency runs only in exitInitializationMode.)"""
    unz = unzipped[version]
    inst = Instance(unz, kind=kind)
    try:
        inst.initialize()
        if kind == "cs":
            inst.run(0.0, 3)
        mark = len(inst.log)
        status = inst.set_real(["input.tensionRestLengthChange"], [change])
        assert_outputs_finite(inst)
        assert status == ERROR, (
            f"input.tensionRestLengthChange = {change} accepted after initialization; "
            f"outputs: energy.elastic = {inst.get_real(['energy.elastic'])[0]}")
        assert "input.tensionRestLengthChange" in inst.last_error(mark)
    finally:
        inst.free()


@pytest.mark.parametrize("version", [2, 3])
def test_release_point_on_an_anchor_gives_no_nan_outputs(unzipped, version):
    """Release point exactly on radial anchor 1 (x0 = -Lre, y0 = 0): each value alone is in
    range, exitInitializationMode refuses the combination (naming release.x0, release.y0);
    reading the outputs in initialization mode before that must not return NaN.

    (Exposes an FMU bug: getReal in initialization mode returns NaN accelerations, radial-1
    forces and power with status OK.)"""
    inst = Instance(unzipped[version])
    try:
        assert inst.enter_init() == OK
        assert inst.set({"release.x0": -0.03395, "release.y0": 0.0}) == OK
        mark = len(inst.log)
        assert inst.exit_init() == ERROR
        message = inst.last_error(mark)
        assert "release.x0" in message and "release.y0" in message
        assert inst.call("reset") == OK
        assert inst.enter_init() == OK
        assert inst.set({"release.x0": -0.03395, "release.y0": 0.0}) == OK
        status = inst.get_real_status(inst.unz.real_outputs)
        if status == OK:
            assert_outputs_finite(inst)
    finally:
        inst.free()


# ---------------------------------------------------------------------------------------------
# bad inputs: doStep

@pytest.mark.parametrize("version", [2, 3])
def test_bad_do_step_arguments_are_refused(unzipped, version):
    """Negative, zero, NaN and infinite steps, and a currentCommunicationPoint that does not
    match the FMU time (ahead, behind, NaN): error, a message naming the argument and the
    value, the FMU time unchanged, finite outputs; after the FMU state from before the call is
    set again, the next proper step works."""
    inst = Instance(unzipped[version])
    try:
        inst.initialize()
        inst.run(0.0, 10)
        before = inst.outputs()
        t = inst.get_real(["time"])[0]
        assert t == pytest.approx(0.01, abs=1e-15)
        cases = [(t, -1e-3, "communicationStepSize"), (t, 0.0, "communicationStepSize"),
                 (t, -0.0, "communicationStepSize"), (t, math.nan, "communicationStepSize"),
                 (t, math.inf, "communicationStepSize"), (t, -math.inf, "communicationStepSize"),
                 (t + 1e-3, 1e-3, "currentCommunicationPoint"),
                 (t - 1e-3, 1e-3, "currentCommunicationPoint"),
                 (0.0, 1e-3, "currentCommunicationPoint"),
                 (math.nan, 1e-3, "currentCommunicationPoint")]
        for current, size, argument in cases:
            saved = inst.fmu.getFMUState()
            mark = len(inst.log)
            assert inst.step(current, size) == ERROR, (current, size)
            message = inst.last_error(mark)
            assert argument in message, message
            shown = current if argument == "currentCommunicationPoint" else size
            _assert_states_value(message.split("=", 1)[1], shown)
            if argument == "currentCommunicationPoint":
                _assert_states_value(message.split("FMU time", 1)[1], t)
            assert inst.get_real(["time"]) == [t]
            assert bits(inst.outputs()) == bits(before)
            _restore(inst, saved)
        assert inst.step(t, STEP) == OK
        assert_outputs_finite(inst)
    finally:
        inst.free()


# ---------------------------------------------------------------------------------------------
# bad inputs: call sequence

def _expect_sequence_error(inst: Instance, status: int, function: str, mark: int,
                           state: str | None = None) -> None:
    assert status == ERROR, f"{function} accepted out of sequence"
    message = inst.last_error(mark)
    assert function in message, message
    if state:
        assert state in message, message


def _refused(inst: Instance, call, function: str, state: str | None = None) -> None:
    """`call()` is refused out of sequence (Error, a message naming `function` and the state);
    the refusal leaves the error state, and the FMU state from before the call is set again."""
    saved = inst.fmu.getFMUState()
    mark = len(inst.log)
    _expect_sequence_error(inst, call(), function, mark, state)
    _restore(inst, saved)


@pytest.mark.parametrize("version", [2, 3])
def test_calls_out_of_sequence_are_refused(unzipped, version):
    p = "fmi2" if version == 2 else "fmi3"
    inst = Instance(unzipped[version])
    try:
        _refused(inst, lambda: inst.step(0.0, STEP), f"{p}DoStep", "Instantiated")
        if version == 2:  # FMI 3 allows getters in Instantiated (the start values)
            _refused(inst, lambda: inst.get_real_status(["position.y"]), "fmi2GetReal",
                     "Instantiated")
        _refused(inst, inst.exit_init, f"{p}ExitInitializationMode", "Instantiated")
        _refused(inst, lambda: inst.call("terminate"), f"{p}Terminate")
        assert inst.enter_init() == OK
        _refused(inst, lambda: inst.step(0.0, STEP), f"{p}DoStep", "InitializationMode")
        _refused(inst, inst.enter_init, p)
        assert inst.exit_init() == OK
        _refused(inst, inst.exit_init, f"{p}ExitInitializationMode", "StepMode")
        # a fixed parameter after initialization: names the variable and the reason
        saved = inst.fmu.getFMUState()
        mark = len(inst.log)
        assert inst.set_real(["spider.mass"], [2e-6]) == ERROR
        message = inst.last_error(mark)
        assert "spider.mass" in message and "StepMode" in message, message
        assert inst.get_real(["spider.mass"]) == [1.6e-6]
        assert_outputs_finite(inst)
        _restore(inst, saved)
        # the restored instance steps on
        inst.run(0.0, 3)
        assert inst.call("terminate") == OK
        mark = len(inst.log)
        _expect_sequence_error(inst, inst.step(0.003, STEP), f"{p}DoStep", mark, "Terminated")
        assert_outputs_finite(inst)  # getters stay allowed after terminate
    finally:
        inst.free()


ME_CALLS_2 = [("fmi2EnterEventMode", []), ("fmi2EnterContinuousTimeMode", []),
              ("fmi2SetTime", [c_double]),
              ("fmi2SetContinuousStates", [POINTER(c_double), c_size_t]),
              ("fmi2GetDerivatives", [POINTER(c_double), c_size_t]),
              ("fmi2GetEventIndicators", [POINTER(c_double), c_size_t]),
              ("fmi2GetContinuousStates", [POINTER(c_double), c_size_t]),
              ("fmi2GetNominalsOfContinuousStates", [POINTER(c_double), c_size_t])]
ME_CALLS_3 = [("fmi3EnterEventMode", []), ("fmi3EnterContinuousTimeMode", []),
              ("fmi3SetTime", [c_double]),
              ("fmi3SetContinuousStates", [POINTER(c_double), c_size_t]),
              ("fmi3GetContinuousStateDerivatives", [POINTER(c_double), c_size_t]),
              ("fmi3GetEventIndicators", [POINTER(c_double), c_size_t]),
              ("fmi3GetContinuousStates", [POINTER(c_double), c_size_t]),
              ("fmi3GetNominalsOfContinuousStates", [POINTER(c_double), c_size_t])]


@pytest.mark.parametrize("phase", ["initialization", "step"])
@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_calls_on_a_cosimulation_instance_are_refused(unzipped, version, phase):
    inst = Instance(unzipped[version])
    try:
        assert inst.enter_init() == OK
        if phase == "step":
            assert inst.exit_init() == OK
        before = inst.outputs()
        buffer = (c_double * 5)(0.0, 0.0, 0.0, 0.0, 0.0)
        for function, argtypes in (ME_CALLS_2 if version == 2 else ME_CALLS_3):
            args = {0: [], 1: [0.5], 2: [buffer, 5]}[len(argtypes)]
            if argtypes and argtypes[0] is c_double:
                args = [0.5]
            saved = inst.fmu.getFMUState()
            mark = len(inst.log)
            _expect_sequence_error(inst, inst.raw(function, argtypes, *args), function, mark)
            assert bits(inst.outputs()) == bits(before), function
            _restore(inst, saved)
        if phase == "step":
            inst.run(0.0, 3)
    finally:
        inst.free()


@pytest.mark.parametrize("version", [2, 3])
def test_do_step_on_a_model_exchange_instance_is_refused(unzipped, version):
    inst = Instance(unzipped[version], kind="me")
    try:
        inst.initialize()
        if version == 2:
            status = inst.raw("fmi2DoStep", [c_double, c_double, c_int], 0.0, STEP, 1)
        else:
            flag, last = c_bool(), c_double()
            status = inst.raw("fmi3DoStep", [c_double, c_double, c_bool, c_void_p, c_void_p,
                                             c_void_p, c_void_p],
                              0.0, STEP, True, byref(flag), byref(flag), byref(flag), byref(last))
        assert status == ERROR
        assert inst.log and "DoStep" in inst.log[-1][2], inst.log
        assert_outputs_finite(inst)
    finally:
        inst.free()


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_bad_arguments_are_refused(unzipped, version):
    """ME: NaN states, a wrong number of states and a NaN time are refused with a message."""
    inst = Instance(unzipped[version], kind="me")
    get_der = "getDerivatives" if version == 2 else "getContinuousStateDerivatives"
    try:
        inst.initialize()
        assert inst.call("enterContinuousTimeMode") == OK
        cases = [("setContinuousStates", ((c_double * 5)(0, math.nan, 0, 0, 0), 5), "not finite"),
                 ("setContinuousStates", ((c_double * 5)(0, 0, math.inf, 0, 0), 5), "not finite"),
                 ("setContinuousStates", ((c_double * 5)(), 4), "5"),
                 (get_der, ((c_double * 5)(), 6), "5"),
                 ("getEventIndicators", ((c_double * 5)(), 2), "3"),
                 ("setTime", (math.nan,), "finite")]
        for function, args, word in cases:
            saved = inst.fmu.getFMUState()
            mark = len(inst.log)
            assert inst.call(function, *args) == ERROR, function
            assert word in inst.last_error(mark), (function, inst.messages(mark))
            assert_outputs_finite(inst)
            _restore(inst, saved)
        derivatives = (c_double * 5)()
        assert inst.call(get_der, derivatives, 5) == OK
        assert all(math.isfinite(v) for v in derivatives)
    finally:
        inst.free()


def _refused_naming(inst: Instance, call, *words: str) -> None:
    """`call()` returns Error with a message holding every one of `words`; the FMU state from
    before the call is set again afterwards (the error leaves the instance in the error state)."""
    saved = inst.fmu.getFMUState()
    mark = len(inst.log)
    assert call() == ERROR, words
    message = inst.last_error(mark)
    assert all(word in message for word in words), message
    _restore(inst, saved)


@pytest.mark.parametrize("version", [2, 3])
def test_setting_calculated_outputs_and_unknown_references_is_refused(unzipped, version):
    unz = unzipped[version]
    inst = Instance(unz)
    try:
        for stage in ("instantiated", "step"):
            if stage == "step":
                inst.initialize()
            for name in ("radial.stiffness", "web.dragCoefficient", "position.y",
                         "energy.kinetic", "der(position.y)", "time"):
                _refused_naming(inst, lambda: inst.set_real([name], [1.0]), name,
                                "cannot be set")
            _refused_naming(inst, lambda: inst.call("setBoolean", [unz.vr("taut.tension")],
                                                    [True]), "taut.tension")
            for vr in (9999, 2**32 - 1, 5, 105):
                _refused_naming(inst, lambda: inst.set_real([vr], [1.0]), str(vr))
            # a Real value reference through the Integer setter is not a variable of that type
            _refused_naming(inst, lambda: inst.set_integer([unz.vr("spider.mass")], [1]),
                            str(unz.vr("spider.mass")))
        for vr in (9999, 5):
            _refused_naming(inst, lambda: inst.get_real_status([vr]), str(vr))
        assert_outputs_finite(inst)
        assert inst.get_real(["radial.stiffness"])[0] == pytest.approx(0.833, rel=1e-3)
    finally:
        inst.free()


@pytest.mark.parametrize("logging_on", [True, False])
@pytest.mark.parametrize("version, kind", [(2, "cs"), (2, "me"), (3, "cs"), (3, "me")])
def test_wrong_guid_or_instantiation_token_is_refused_with_a_message(unzipped, version, kind,
                                                                     logging_on):
    """A wrong or NULL GUID / instantiation token gives no instance and a message naming it,
    with loggingOn = false too in FMI 2 (errors are always reported there); in FMI 3 with
    loggingOn = false the FMU calls no logger at all (24.3)."""
    unz = unzipped[version]
    holder = Instance(unz, kind=kind)
    try:
        fmu = holder.fmu
        mark = len(holder.log)
        wrong = b"{00000000-0000-0000-0000-000000000000}"
        if version == 2:
            component = fmu.fmi2Instantiate(b"wrong", 1 if kind == "cs" else 0, wrong, b"",
                                            byref(holder._callbacks), False, logging_on)
        elif kind == "cs":
            component = fmu.fmi3InstantiateCoSimulation(
                b"wrong", wrong, b"", False, logging_on, False, False, (c_uint * 0)(), 0, None,
                fmu.logMessage, _null_intermediate_update())
        else:
            component = fmu.fmi3InstantiateModelExchange(b"wrong", wrong, b"", False, logging_on,
                                                         None, fmu.logMessage)
        assert not component
        log = [m for s, _, m in holder.log[mark:] if s >= ERROR]
        if version == 3 and not logging_on:
            assert holder.log[mark:] == []
        else:
            word = "GUID" if version == 2 else "instantiationToken"
            assert log and word in log[-1] and unz.md.guid in log[-1], log
        # a NULL GUID/token is refused the same way, not dereferenced
        if version == 2:
            assert not fmu.fmi2Instantiate(b"null", 1, None, b"", byref(holder._callbacks),
                                           False, logging_on)
        else:
            assert not fmu.fmi3InstantiateModelExchange(b"null", None, b"", False, logging_on,
                                                        None, fmu.logMessage)
    finally:
        holder.free()


@pytest.mark.parametrize("kind", ["cs", "me"])
def test_fmi3_null_log_message_is_allowed(unzipped, kind):
    """FMI 3.0 allows logMessage = NULL: the instance works, and errors (which cannot be
    logged) still return an error status without crashing (each leaves it Terminated; the FMU
    state from before brings it back)."""
    unz = unzipped[3]
    inst = Instance(unz, kind=kind, null_logger=True)

    def refused(call) -> None:
        saved = inst.fmu.getFMUState()
        assert call() == ERROR
        _restore(inst, saved)

    try:
        refused(lambda: inst.set_real(["spider.mass"], [math.nan]))
        refused(lambda: inst.set_integer(["radial.count"], [0]))
        refused(lambda: inst.set_real([9999], [1.0]))
        refused(inst.exit_init)  # before initialization
        refused(lambda: inst.call("deserializeFMUState", b"garbage"))
        inst.initialize(SIM2)
        if kind == "cs":
            refused(lambda: inst.step(0.0, -1.0))
            run = inst.run(0.0, LAUNCH_STEPS)
            assert bits(run) == bits(launch(unz, SIM2))
        else:
            assert inst.call("enterContinuousTimeMode") == OK
            refused(lambda: inst.call("setTime", math.nan))
            derivatives = (c_double * 5)()
            assert inst.call("getContinuousStateDerivatives", derivatives, 5) == OK
            assert all(math.isfinite(v) for v in derivatives)
        assert_outputs_finite(inst)
    finally:
        inst.free()


@pytest.mark.parametrize("version", [2, 3])
def test_debug_logging_and_unknown_categories(unzipped, version):
    """setDebugLogging with an unknown category is an error naming the known ones; with
    logging on, an OK call logs nothing that is an error."""
    inst = Instance(unzipped[version], logging_on=True)
    try:
        mark = len(inst.log)
        assert inst.call("setDebugLogging", True, ["noSuchCategory"]) == ERROR
        assert "logStatusError" in inst.last_error(mark)
        assert inst.call("reset") == OK  # the error left the instance in the error state
        mark = len(inst.log)
        assert inst.call("setDebugLogging", True, ["logEvents", "logStatusError"]) == OK
        inst.initialize()
        inst.run(0.0, 3)
        assert all(status < ERROR for status, _, _ in inst.log[mark + 1:])
    finally:
        inst.free()
