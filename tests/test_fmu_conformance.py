"""FMI conformance found by an expert review and an importing engineer (issue 13).

Each test names the item it checks. The instances come from ``test_fmu_robustness``'s
``Instance`` wrapper, which records every message the FMU logs.
"""

from __future__ import annotations

import math
import os
import re
import struct
import subprocess
import sys
import zipfile
import zlib
from datetime import datetime, timezone
from pathlib import Path

from ctypes import POINTER, byref, c_bool, c_double, c_int, c_size_t, c_void_p, sizeof

import hypothesis.strategies as st
import numpy as np
import pytest
from fmpy import read_model_description
from hypothesis import given, settings
from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Real

from slingctl.batch import BatchLauncher
from test_fmu_robustness import DISCARD, ERROR, OK, Instance, bits, unzipped  # noqa: F401

#: Parameters so stiff that the internal steps shrink to about 2e-8 s: a doStep of 1 s would
#: need some 5e7 of them.
DOOMED = {"radial.E": 1e12, "radial.stiffnessScale": 1e4, "spider.mass": 1e-9,
          "tension.E": 1e12, "tension.stiffnessScale": 1e4}
FAILED_AT = re.compile(r"failed at t = ([0-9.eE+-]+) s")


def last_successful_time(inst: Instance) -> float:
    """FMI 2: fmi2GetRealStatus(fmi2LastSuccessfulTime); FMI 3: doStep's lastSuccessfulTime is
    read by the caller, so this is for FMI 2 only."""
    value = fmi2Real()
    status = inst.fmu.fmi2GetRealStatus(inst.fmu.component, fmi2LastSuccessfulTime, byref(value))
    assert status == OK, inst.log[-2:]
    return value.value


# -- 13.4: getters in the Error state, Discard with the last successful time -------------------


@pytest.mark.parametrize("version", [2, 3])
def test_getters_are_allowed_in_the_error_state(unzipped, version):
    """13.4: the FMI state machines allow the getters in Error, for debugging."""
    inst = Instance(unzipped[version])
    try:
        assert inst.enter_init() == OK
        assert inst.set({"release.x0": -0.03395, "release.y0": 0.0}) == OK
        assert inst.exit_init() == ERROR
        mark = len(inst.log)
        values = inst.get_real(["release.x0", "spider.mass", "radial.stiffness"])
        assert values[:2] == [-0.03395, 1.6e-6]
        assert values[2] > 0.0
        assert not [m for m in inst.messages(mark) if "must not be called" in m]
    finally:
        inst.free()


@pytest.mark.parametrize("version", [2, 3])
def test_a_failed_step_is_discarded_and_a_shorter_step_succeeds(unzipped, version):
    """13.4: a solver failure inside doStep returns Discard, leaves the instance at the
    communication point (lastSuccessfulTime) in step mode, so the master retries shorter."""
    inst = Instance(unzipped[version])
    try:
        inst.initialize(DOOMED)
        assert inst.step(0.0, 1e-4) == OK
        before = inst.outputs()
        saved_time = 1e-4
        if version == 2:
            assert inst.step(saved_time, 1.0) == DISCARD
            assert last_successful_time(inst) == saved_time
        else:
            assert fmi3_do_step(inst, saved_time, 1.0) == (DISCARD, saved_time)
        assert bits(inst.outputs()) == bits(before)
        assert inst.step(saved_time, 1e-4) == OK
        assert all(math.isfinite(x) for x in inst.outputs())
    finally:
        inst.free()


def fmi3_do_step(inst: Instance, t: float, h: float) -> tuple[int, float]:
    """fmi3DoStep called directly (fmpy's wrapper raises on Discard): its status and
    lastSuccessfulTime."""
    event, terminate, early, last = c_bool(), c_bool(), c_bool(), c_double(-1.0)
    status = inst.raw("fmi3DoStep", [c_double, c_double, c_bool, POINTER(c_bool),
                                     POINTER(c_bool), POINTER(c_bool), POINTER(c_double)],
                      t, h, False, byref(event), byref(terminate), byref(early), byref(last))
    return status, last.value


# -- 13.14 / 24.6: a doStep gives up on evidence only, and says what to do ----------------------

#: Parameters so stiff that one 0.3 s doStep takes some 1.5e6 internal steps, under the 2e6 one
#: doStep may take; the early give-up extrapolated the small steps of the launch and discarded it
#: as needing "about 5e+06" of them.
EXTREME = {"radial.E": 1e11, "tension.E": 1e11, "spider.mass": 1e-8,
           "radial.stiffnessScale": 1e4, "tension.stiffnessScale": 1e4}


@pytest.mark.parametrize("version", [2, 3])
def test_a_step_that_fits_the_budget_finishes_whatever_its_length(unzipped, version):
    """24.6: one 0.3 s doStep at EXTREME parameters completes, bit-identical to 300 doSteps of
    1 ms (the solver's own steps do not depend on the communication points)."""
    results = []
    for steps in (1, 300):
        inst = Instance(unzipped[version])
        try:
            inst.initialize(EXTREME)
            h = 0.3 / steps
            for k in range(steps):
                assert inst.step(k * h, h) == OK, inst.messages()[-1:]
            results.append(inst.outputs())
        finally:
            inst.free()
    assert bits(results[0]) == bits(results[1])


def test_a_sweep_row_at_extreme_parameters_launches(fmu_paths):
    """24.6: batch launches take the whole horizon in one doStep, so the early give-up failed
    such sweep rows; the launch now ends, within the budget of 2e6 internal steps."""
    names = list(EXTREME)
    numbers, messages = BatchLauncher(fmu_paths[2]).launch(
        names, np.array([[EXTREME[n] for n in names]]), stop_time=0.3)
    assert messages == [""]
    assert 1e6 < BatchLauncher.events(numbers[0])["steps"] < 2e6


@pytest.mark.parametrize("version", [2, 3])
def test_a_doomed_step_gives_up_on_evidence_and_its_advice_works(unzipped, version):
    """13.14 / 24.6: at DOOMED parameters the steps shrink to ~2e-8 s, so a 1 s doStep cannot
    finish within 2e6 internal steps. It is discarded when they are spent (not on an
    extrapolation of the first few thousand), the message says how far they got, and a
    communication step of the size it advises then completes."""
    inst = Instance(unzipped[version])
    try:
        inst.initialize(DOOMED)
        mark = len(inst.log)
        assert inst.step(0.0, 1.0) == DISCARD
        message = [m for s, _, m in inst.log[mark:] if s >= DISCARD][-1]
        failed_at = float(FAILED_AT.search(message).group(1))
        covered = float(re.search(r"covered only ([0-9.eE+-]+) s", message).group(1))
        assert "2e6 internal steps" in message and message.endswith("."), message
        assert covered == pytest.approx(failed_at, rel=1e-2) and 0.01 < covered < 1.0, message
        advised = float(re.search(r"at most ([0-9.eE+-]+) s", message).group(1))
        assert advised == pytest.approx(covered / 2, rel=1e-2), message
        assert inst.step(0.0, advised) == OK, inst.messages(mark)[-1:]
    finally:
        inst.free()


# -- 13.9: a batch set is all or nothing ----------------------------------------------------------


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("names, values, watched", [
    (["input.force.x", "input.force.y"], [1e-3, math.nan], ["input.force.x", "acceleration.x"]),
    (["radial.E", "spider.mass"], [5e9, -1.0], ["radial.E", "radial.stiffness"]),
])
def test_a_refused_value_leaves_the_whole_batch_unapplied(unzipped, version, names, values,
                                                          watched):
    """13.9: setReal/setFloat64 checks every value of a call before any takes effect (the
    refusal leaves the instance in the error state, where the getters still answer)."""
    inst = Instance(unzipped[version])
    try:
        assert inst.enter_init() == OK
        before = inst.get_real(watched)
        assert inst.set_real(names, values) == ERROR
        assert inst.get_real(watched) == before
    finally:
        inst.free()


# -- 13.10: a portable serialized-state format ----------------------------------------------------


def serialized(inst: Instance) -> bytes:
    state = inst.fmu.getFMUState()
    try:
        return bytes(inst.fmu.serializeFMUState(state))
    finally:
        inst.fmu.freeFMUState(state)


def test_serialized_state_has_a_fixed_little_endian_layout(unzipped):
    """13.10: magic, format version 3, FMI version, payload size, payload (time, startTime,
    stopTime, stopTimeDefined, initialized, call-sequence state, kind, then the parameters and
    inputs in table order), CRC-32."""
    for version in (2, 3):
        inst = Instance(unzipped[version])
        try:
            inst.initialize({"spider.mass": 1.234567e-6})
            data = serialized(inst)
        finally:
            inst.free()
        magic, form, fmi, payload = struct.unpack_from("<8sIII", data)
        assert magic == b"SLWEB02\0" and form == 3 and fmi == version
        assert payload == len(data) - 24
        assert struct.unpack_from("<I", data, len(data) - 4)[0] == zlib.crc32(data[:-4])
        time, start, stop, stop_defined, initialized, mode, kind, mass = struct.unpack_from(
            "<ddd??iid", data, 20)
        assert (time, start, stop, stop_defined, initialized) == (0.0, 0.0, 0.0, False, True)
        assert (mode, kind, mass) == (1 << 2, 0, 1.234567e-6)  # step mode, Co-Simulation


@pytest.mark.parametrize("version", [2, 3])
def test_every_flipped_byte_of_a_serialized_state_is_refused(unzipped, version):
    """13.10: one flipped byte used to be accepted and change energy.dissipated silently."""
    inst = Instance(unzipped[version])
    try:
        inst.initialize()
        inst.run(0.0, 20)
        good = serialized(inst)
        accepted = []
        for offset in range(len(good)):
            data = bytearray(good)
            data[offset] ^= 0x10
            mark = len(inst.log)
            if inst.call("deserializeFMUState", bytes(data)) != ERROR:
                accepted.append(offset)
            else:
                assert "deserializeFMUState" in inst.last_error(mark)
        assert not accepted, accepted
    finally:
        inst.free()


@pytest.mark.parametrize("source, target", [(2, 3), (3, 2)])
def test_a_state_of_the_other_fmi_version_is_refused(unzipped, source, target):
    """13.10: the FMI 3 FMU accepted bytes serialized by the FMI 2 FMU."""
    giver, taker = Instance(unzipped[source]), Instance(unzipped[target])
    try:
        giver.initialize()
        taker.initialize()
        mark = len(taker.log)
        assert taker.call("deserializeFMUState", serialized(giver)) == ERROR
        message = taker.last_error(mark)
        assert f"by the FMI {source} FMU" in message and f"the FMI {target} FMU" in message
    finally:
        giver.free()
        taker.free()


# -- 13.3 and issue 8 item 3: directional derivatives of every declared pair ----------------------

STATE_NAMES = ("position.x", "velocity.x", "position.y", "velocity.y", "energy.dissipated")
INPUT_NAMES = ("input.force.x", "input.force.y", "input.tensionRestLengthChange")
#: Size of each known for the finite-difference step and for scaling the Jacobian's columns.
KNOWN_SCALE = {"position.x": 1e-3, "position.y": 1e-2, "velocity.x": 0.3, "velocity.y": 1.5,
               "energy.dissipated": 1e-6, "input.force.x": 1e-5, "input.force.y": 1e-5,
               "input.tensionRestLengthChange": 1e-3}
FD_AGREEMENT = 1e-5  # measured: at most 1.4e-7 of the row's largest scaled entry


def declared(unz, element: str) -> dict[str, set[str]]:
    """{unknown name: names of its declared dependencies} of a ModelStructure list."""
    md = unz.md
    lists = {"outputs": md.outputs, "derivatives": md.derivatives,
             "initial": md.initialUnknowns}[element]
    return {u.variable.name: {k.name for k in u.dependencies} for u in lists}


def launch_states(unz) -> list[np.ndarray]:
    """States (x, vx, y, vy, E) along a Sim 2 launch, every 4 ms, in every regime."""
    inst = Instance(unz)
    try:
        inst.initialize({"release.x0": -1.8e-3, "input.force.x": 2e-6,
                         "input.tensionRestLengthChange": 1e-3})
        rows = []
        for k in range(50):
            assert inst.step(k * 4e-3, 4e-3) == OK
            rows.append(np.array(inst.get_real(list(STATE_NAMES))))
        return rows
    finally:
        inst.free()


class ModelExchange:
    """An FMI 2 Model Exchange instance in continuous-time mode, moved to chosen states."""

    def __init__(self, unz, values):
        self.inst = Instance(unz, kind="me")
        self.inst.initialize(values)
        fmu = self.inst.fmu
        fmu.newDiscreteStates()
        fmu.enterContinuousTimeMode()
        fmu.setTime(1e-3)
        self.unz = unz

    def at(self, state: np.ndarray, inputs: np.ndarray) -> None:
        self.inst.fmu.setContinuousStates((c_double * 5)(*state), 5)
        assert self.inst.set_real(list(INPUT_NAMES), list(inputs)) == OK

    def values(self, names) -> np.ndarray:
        return np.array(self.inst.get_real(list(names)))

    def directional(self, unknowns, known: str) -> np.ndarray:
        fmu = self.inst.fmu
        return np.array(fmu.getDirectionalDerivative(
            [self.unz.vr(n) for n in unknowns], [self.unz.vr(known)], [1.0]))


def _check_along_a_launch(unz, values, dependencies, unknowns, seen) -> float:
    """Compares the directional derivatives with central differences at 50 states of a launch
    with parameter `values`; asserts undeclared partials are zero, records in `seen` the
    declared ones found non-zero, returns the worst scaled disagreement."""
    me = ModelExchange(unz, values)
    worst = 0.0
    inputs = np.array([2e-6, -1e-6, 1e-3])
    try:
        for state in launch_states(unz):
            me.at(state, inputs)
            columns, differences = {}, {}
            for known in (*STATE_NAMES, *INPUT_NAMES):
                columns[known] = me.directional(unknowns, known)
                h = 1e-6 * KNOWN_SCALE[known]
                moved = []
                for sign in (1, -1):
                    s, u = state.copy(), inputs.copy()
                    if known in STATE_NAMES:
                        s[STATE_NAMES.index(known)] += sign * h
                    else:
                        u[INPUT_NAMES.index(known)] += sign * h
                    me.at(s, u)
                    moved.append(me.values(unknowns))
                me.at(state, inputs)
                differences[known] = (moved[0] - moved[1]) / (2 * h)
            for i, name in enumerate(unknowns):
                row = max(abs(differences[k][i]) * KNOWN_SCALE[k] for k in columns) or 1.0
                for known in columns:
                    dd, fd = columns[known][i], differences[known][i]
                    if known not in dependencies[name]:
                        assert dd == 0.0, (name, known, dd)
                    elif dd != 0.0:
                        seen[name].add(known)
                    worst = max(worst, abs(dd - fd) * KNOWN_SCALE[known] / row)
        return worst
    finally:
        me.inst.free()


def test_directional_derivatives_of_every_output_match_finite_differences(unzipped):
    """Every Real output and state derivative of the ModelStructure, with respect to every state
    and input, at 50 states of a launch in the reference and in the consistent formulation: the
    FMU's directional derivative agrees with central differences of its outputs; undeclared
    dependencies are exactly zero; every declared one is non-zero somewhere (no false algebraic
    loops, no hidden ones). It used to refuse stretch.*, force.* and energy.*."""
    from slingctl.parameters import PRESETS
    unz = unzipped[2]
    dependencies = {**declared(unz, "outputs"), **declared(unz, "derivatives")}
    unknowns = [n for n in dependencies if unz.by_name[n].type == "Real"]
    seen = {n: set() for n in unknowns}
    worst = max(_check_along_a_launch(unz, values, dependencies, unknowns, seen)
                for values in ({}, dict(PRESETS["consistent"])))
    missing = {n: dependencies[n] - seen[n] for n in unknowns if dependencies[n] - seen[n]}
    assert not missing, missing
    print(f"worst scaled disagreement {worst:.2e}")
    assert worst < FD_AGREEMENT, worst


@pytest.mark.parametrize("version", [2, 3])
def test_initial_unknowns_have_derivatives_with_respect_to_their_parameters(unzipped, version):
    """In Initialization Mode the knowns are the Real parameters and the inputs: d position.y /
    d release.y0 is 1 (it was refused), every partial agrees with a central difference of the
    FMU's values, and every undeclared one is zero."""
    unz = unzipped[version]
    dependencies = declared(unz, "initial")
    unknowns = [n for n in dependencies if unz.by_name[n].type in ("Real", "Float64")]
    knowns = [v.name for v in unz.md.modelVariables
              if v.type in ("Real", "Float64") and v.causality in ("parameter", "input")
              and v.name != "release.time"]  # release.time = 0 = t: a jump, not a slope
    inst = Instance(unz)
    try:
        assert inst.set({"input.tensionRestLengthChange": 1e-3, "input.force.x": 1e-6}) == OK
        assert inst.enter_init() == OK
        get = inst.fmu.getDirectionalDerivative
        for known in knowns:
            column = np.array(get([unz.vr(n) for n in unknowns], [unz.vr(known)], [1.0]))
            base = inst.get_real([known])[0]
            h = 1e-6 * max(abs(base), 1e-3)
            moved = []
            for sign in (1, -1):
                assert inst.set_real([known], [base + sign * h]) == OK, known
                moved.append(np.array(inst.get_real(unknowns)))
            assert inst.set_real([known], [base]) == OK
            difference = (moved[0] - moved[1]) / (2 * h)
            for i, name in enumerate(unknowns):
                if known not in dependencies[name]:
                    assert column[i] == 0.0, (name, known, column[i])
                scale = max(abs(difference[i]), abs(column[i]), 1e-300)
                assert abs(column[i] - difference[i]) <= 1e-5 * scale, (name, known)
        assert get([unz.vr("position.y")], [unz.vr("release.y0")], [1.0])[0] == pytest.approx(1.0, rel=1e-9)
    finally:
        inst.free()


# -- 13.11: which tolerance wins; DefaultExperiment tolerance; nominal attributes ----------------


def _launch_y(unz, version, values: dict, tolerance, set_after: bool) -> tuple[np.ndarray, list]:
    """position.y of a 200 ms launch, with solver.tolerance set before or after the importer's
    tolerance is given; the messages logged (logging on)."""
    inst = Instance(unz, logging_on=True)
    try:
        if not set_after:
            assert inst.set(values) == OK
        assert inst.enter_init(0.0, tolerance) == OK
        if set_after:
            assert inst.set(values) == OK
        assert inst.exit_init() == OK
        return inst.run(0.0, 200)[:, unz.real_outputs.index(unz.vr("position.y"))], inst.messages()
    finally:
        inst.free()


@pytest.mark.parametrize("version", [2, 3])
def test_the_importers_tolerance_wins_over_solver_tolerance_in_both_orders(unzipped, version):
    """13.11: importer 1e-12 with solver.tolerance 1e-3 used to run at 1e-3. The rule: the
    importer's tolerance, where it defines one, is used; solver.tolerance only where it defines
    none. The choice is logged (logEvents)."""
    unz = unzipped[version]
    loose = {"solver.tolerance": 1e-3}
    tight, _ = _launch_y(unz, version, {"solver.tolerance": 1e-12}, None, False)
    coarse, _ = _launch_y(unz, version, loose, None, False)
    assert np.abs(coarse - tight).max() > 1e-7  # the two tolerances are told apart
    for set_after in (False, True):
        y, messages = _launch_y(unz, version, loose, 1e-12, set_after)
        assert bits(y) == bits(tight), set_after
        assert any("relative tolerance 1e-12 (the importer's" in m for m in messages), messages
    _, messages = _launch_y(unz, version, loose, None, False)
    assert any("relative tolerance 0.001 (solver.tolerance" in m for m in messages), messages


@pytest.mark.parametrize("version", [2, 3])
def test_default_experiment_tolerance_and_state_nominals_agree_with_the_fmu(unzipped, version):
    """13.11 / issue 8 item 3: DefaultExperiment gives the tolerance solver.tolerance defaults
    to, and every state's nominal attribute equals what GetNominalsOfContinuousStates returns,
    before (FMI 2: instantiated; FMI 3: Initialization Mode, the first state that allows it)
    and after initialisation."""
    unz = unzipped[version]
    md = unz.md
    assert float(md.defaultExperiment.tolerance) == float(unz.by_name["solver.tolerance"].start)
    states = [unz.by_name[n] for n in STATE_NAMES]
    # FMI 3 gives the nominal through the state's declared type (as its unit, for fmi-sim)
    declared_nominals = [float(v.nominal if v.nominal is not None else v.declaredType.nominal)
                         for v in states]
    inst = Instance(unz, kind="me")
    try:
        def get():
            nominals = (c_double * 5)()
            function = f"fmi{version}GetNominalsOfContinuousStates"
            assert inst.raw(function, [POINTER(c_double), c_size_t], nominals, 5) == OK
            return list(nominals)

        assert inst.set({"release.x0": -1.8e-3}) == OK
        if version == 3:
            assert inst.enter_init() == OK
        before = get()
        if version == 2:
            assert inst.enter_init() == OK
        assert inst.exit_init() == OK
        after = get()
    finally:
        inst.free()
    assert before == declared_nominals and after == declared_nominals


# -- 13.5: taut.* are discrete: latched at events ------------------------------------------------


@pytest.mark.parametrize("version", [2, 3])
def test_taut_outputs_change_only_at_events_in_model_exchange(unzipped, version):
    """13.5: taut.* are declared discrete (FMI Booleans cannot be continuous), but they followed
    the state in continuous-time mode and flipped during an importer's root search. Now they
    hold the value of the last event until the next event mode."""
    unz = unzipped[version]
    inst = Instance(unz, kind="me")
    slack = (c_double * 5)(0.0, 0.0, -0.012, 0.0, 0.0)  # the tension line is slack here
    taut = (c_double * 5)(0.0, 0.0, 0.005, 0.0, 0.0)    # and taut here
    set_states = f"fmi{version}SetContinuousStates"
    try:
        inst.initialize()
        fmu = inst.fmu
        fmu.newDiscreteStates() if version == 2 else fmu.updateDiscreteStates()
        assert inst.call("enterContinuousTimeMode") == OK
        assert inst.raw(set_states, [POINTER(c_double), c_size_t], slack, 5) == OK
        tension = unz.vr("taut.tension")
        stretch = inst.get_real(["stretch.tension"])[0]
        assert stretch < 0 and fmu.getBoolean([tension]) == [False]
        assert inst.raw(set_states, [POINTER(c_double), c_size_t], taut, 5) == OK
        assert inst.get_real(["stretch.tension"])[0] > 0  # continuous outputs follow the state
        assert fmu.getBoolean([tension]) == [False]       # the discrete one waits for the event
        assert inst.call("enterEventMode") == OK
        assert fmu.getBoolean([tension]) == [True]
        assert inst.call("enterContinuousTimeMode") == OK
        assert inst.raw(set_states, [POINTER(c_double), c_size_t], slack, 5) == OK
        assert fmu.getBoolean([tension]) == [True]
    finally:
        inst.free()


# -- issue 8 item 3: no warnings under -Wall -Wextra -Wpedantic ---------------------------------


@pytest.mark.parametrize("version", [2, 3])
def test_the_shipped_sources_compile_without_a_warning(fmu_paths, tmp_path, version):
    """Each C file of the FMU's sources/ compiles with -std=c99 -Wall -Wextra -Wpedantic and no
    warning, with the host gcc and with zig's clang for Windows and macOS (the FMI headers are
    included as system headers: the standard's own fmi3FunctionTypes.h has old-style
    prototypes that clang warns about). The object/function pointer conversions of the logger
    used to give 4 warnings."""
    import fmpy
    headers = Path(fmpy.__file__).parent / "c-code"
    with zipfile.ZipFile(fmu_paths[version]) as archive:
        names = [n for n in archive.namelist() if n.startswith("sources/")]
        archive.extractall(tmp_path, names)
    sources = tmp_path / "sources"
    compilers = [["gcc"]] + [[sys.executable, "-m", "ziglang", "cc", "-target", target]
                             for target in ("x86_64-windows-gnu", "aarch64-macos")]
    warnings = []
    for compiler in compilers:
        for source in sorted(sources.glob("*.c")):
            result = subprocess.run(
                [*compiler, "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-c",
                 "-isystem", str(headers), f"-I{sources}", str(source),
                 "-o", str(tmp_path / "object.o")], capture_output=True, text=True, timeout=300)
            assert result.returncode == 0, result.stderr
            warnings += [line for line in result.stderr.splitlines() if "warning" in line]
    assert not warnings, "\n".join(warnings)


# -- issue 8 item 3: authorship, license, reproducible generation time ---------------------------


def _model_description(fmu: Path) -> str:
    with zipfile.ZipFile(fmu) as archive:
        return archive.read("modelDescription.xml").decode()


#: Every FMU build_fmu.py writes: the web's and the controller's, FMI 2 and 3.
ALL_FMUS = ["SlingshotWeb.fmu", "SlingshotWeb3.fmu", "SlingshotController.fmu",
            "SlingshotController3.fmu"]


@pytest.mark.parametrize("name", ALL_FMUS)
def test_fmu_names_author_license_copyright_and_ships_its_license(fmu_paths, name):
    """Issue 8 item 3 for the web, issue 24 item 11 for the controller."""
    fmu = fmu_paths[2].with_name(name)
    md = read_model_description(str(fmu))
    assert md.author and md.license == "MIT" and "Copyright" in md.copyright
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", md.generationDateAndTime or "")
    with zipfile.ZipFile(fmu) as archive:
        text = archive.read("documentation/licenses/LICENSE.txt").decode()
    assert text.startswith("MIT License") and md.copyright in text


def _page_rows(page: str) -> dict[str, list[str]]:
    """The documentation page's variable table: the cells of each row, by variable name."""
    from html.parser import HTMLParser

    cells: list[list[str]] = []

    class Rows(HTMLParser):
        def handle_starttag(self, tag, attrs):
            if tag == "tr":
                cells.append([])

        def handle_data(self, data):
            if cells:
                cells[-1].append(data)

    Rows().feed(page)
    return {row[0]: row for row in cells[1:]}


@pytest.mark.parametrize("name", ALL_FMUS)
def test_documentation_page_lists_exactly_the_declared_variables(fmu_paths, name):
    """documentation/index.html names the FMU and documents each variable its model
    description declares (FMI 2: no independent time) with its value reference and its FMI
    version's type name, and refers to nothing outside the FMU."""
    fmu = fmu_paths[2].with_name(name)
    md = read_model_description(str(fmu))
    with zipfile.ZipFile(fmu) as archive:
        page = archive.read("documentation/index.html").decode()
    assert f"<title>{md.modelName} (FMI {md.fmiVersion})</title>" in page
    assert "MODEL.md" not in page and "fmu_src" not in page
    rows = _page_rows(page)
    assert sorted(rows) == sorted(v.name for v in md.modelVariables)
    for v in md.modelVariables:
        assert rows[v.name][1:2] == [str(v.valueReference)], v.name
        assert rows[v.name][3] == v.type, v.name


def test_generation_time_is_reproducible(tmp_path):
    """generationDateAndTime is SOURCE_DATE_EPOCH when set, else the commit time of HEAD: two
    builds of the same sources give byte-identical model descriptions."""
    root = Path(__file__).resolve().parents[1]

    def build(folder: str, epoch: str | None) -> str:
        env = {k: v for k, v in os.environ.items() if k != "SOURCE_DATE_EPOCH"}
        if epoch is not None:
            env["SOURCE_DATE_EPOCH"] = epoch
        subprocess.run([sys.executable, "build_fmu.py", "--fmi-version", "3.0", "--build-dir",
                        str(tmp_path / folder)], cwd=root, env=env, check=True,
                       capture_output=True, timeout=600)
        return _model_description(tmp_path / folder / "SlingshotWeb3.fmu")

    first, second = build("a", "1700000000"), build("b", "1700000000")
    assert first == second
    assert 'generationDateAndTime="2023-11-14T22:13:20Z"' in first
    commit = subprocess.run(["git", "log", "-1", "--format=%cI"], cwd=root, capture_output=True,
                            text=True, check=True).stdout.strip()
    stamp = datetime.fromisoformat(commit).astimezone(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    assert f'generationDateAndTime="{stamp}"' in build("c", None)


# -- 13.12: the FMU's documentation page stands alone ---------------------------------------------


@pytest.mark.parametrize("version", [2, 3])
def test_documentation_page_stands_alone(fmu_paths, version):
    """No reference to files outside the FMU; the anchor geometry, held inputs, step-size
    advice, what happens before release.time, x oscillating in the reference formulation, the
    tolerance rule; type names of the page's own FMI version and Booleans as false/true."""
    with zipfile.ZipFile(fmu_paths[version]) as archive:
        page = archive.read("documentation/index.html").decode()
    assert "MODEL.md" not in page
    for phrase in ("(&minus;Lre, 0) and (+Lre, 0)", "(0, &minus;Lte)",
                   "held constant over each communication step", "0.1 ms resolves the launch",
                   "the inputs are ignored", "x keeps oscillating", "the importer's",
                   "Discard"):
        assert phrase in " ".join(page.split()), phrase

    rows = _page_rows(page)
    real, integer = ("Real", "Integer") if version == 2 else ("Float64", "Int32")
    assert rows["spider.mass"][3] == real and rows["radial.count"][3] == integer
    assert rows["formulation.trueTensionDirection"][3:5] == ["Boolean", "false"]


@pytest.mark.parametrize("version", [2, 3])
def test_inputs_before_the_release_are_ignored_and_said_once(unzipped, version):
    """13.12: before release.time the spider holds still whatever the inputs; one warning says
    so (not one per step)."""
    inst = Instance(unzipped[version])
    try:
        inst.initialize({"release.time": 0.01})
        start = inst.get_real(["position.x", "position.y"])
        assert inst.set_real(["input.force.x"], [1e-5]) == OK
        mark = len(inst.log)
        for k in range(5):
            assert inst.step(k * 1e-3, 1e-3) == OK
        assert inst.get_real(["position.x", "position.y"]) == start
        said = [m for m in inst.messages(mark) if "inputs are ignored until release.time" in m]
        assert len(said) == 1, inst.messages(mark)
    finally:
        inst.free()


# -- 24.2: no computing past a defined stopTime -----------------------------------------------------


def with_stop_time(inst: Instance, stop: float, start: float = 0.0) -> int:
    """setupExperiment / enterInitializationMode with a defined stop time."""
    if inst.version == 2:
        status = inst.call("setupExperiment", None, start, stop)
        return status if status > OK else inst.call("enterInitializationMode")
    return inst.call("enterInitializationMode", None, start, stop)


@settings(max_examples=15, deadline=None, database=None)  # writes nothing into the checkout
@given(stop=st.floats(1e-3, 0.05), n=st.integers(1, 20), beyond=st.floats(1e-6, 1e-2))
@pytest.mark.parametrize("version", [2, 3])
def test_a_step_past_the_stop_time_is_an_error(unzipped, version, stop, n, beyond):
    """FMI 2.0.5 section 2.1.6, FMI 3.0.2 section 2.3.2: "if the environment tries to compute
    past stopTime the FMU has to return Error". n steps of stop/n, their time added up by the
    master, end on the stop time (to rounding) and are accepted; the next one, of any size, is
    an error that names the stop time; without a stop time the same step is taken."""
    inst = Instance(unzipped[version])
    free = Instance(unzipped[version])
    try:
        assert with_stop_time(inst, stop) == OK and inst.exit_init() == OK
        free.initialize()
        t, h = 0.0, stop / n
        for _ in range(n):
            assert inst.step(t, h) == OK and free.step(t, h) == OK, inst.messages()[-1:]
            t += h
        mark = len(inst.log)
        assert inst.step(t, beyond) == ERROR
        message = inst.last_error(mark)
        assert float(re.search(r"stopTime = ([0-9.eE+-]+) s", message).group(1)) == stop, message
        assert free.step(t, beyond) == OK
    finally:
        inst.free()
        free.free()


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_answers_past_the_stop_time(unzipped, version):
    """In Model Exchange the importer integrates, and its integrator evaluates the model past
    the stop time it defined: CVODE steps beyond its output point and interpolates back, and
    fmi-sim's Euler method completes its last step there. The FMU computes nothing on its own,
    so it answers (setTime, the derivatives, completedIntegratorStep, an event)."""
    p = f"fmi{version}"
    flag = c_int if version == 2 else c_bool
    events, derivatives = (flag * 2)(), (c_double * 5)()
    inst = Instance(unzipped[version], kind="me")
    try:
        assert with_stop_time(inst, 0.01) == OK and inst.exit_init() == OK
        assert inst.call("enterContinuousTimeMode") == OK
        assert inst.call("setTime", 0.0125) == OK
        name = "GetDerivatives" if version == 2 else "GetContinuousStateDerivatives"
        assert inst.raw(p + name, [c_void_p, c_size_t], derivatives, 5) == OK
        assert inst.raw(f"{p}CompletedIntegratorStep", [flag, c_void_p, c_void_p], 1,
                        byref(events, 0), byref(events, sizeof(flag))) == OK
        assert inst.raw(f"{p}EnterEventMode", []) == OK
    finally:
        inst.free()


@pytest.mark.parametrize("stop", [-1.0, math.nan, math.inf])
@pytest.mark.parametrize("version", [2, 3])
def test_a_stop_time_before_the_start_is_refused(unzipped, version, stop):
    inst = Instance(unzipped[version])
    try:
        mark = len(inst.log)
        assert with_stop_time(inst, stop) == ERROR
        assert "stopTime" in inst.last_error(mark)
    finally:
        inst.free()


# -- 24.7: the documentation page and what Model Exchange logs ------------------------------------


def _documentation(fmu: Path) -> str:
    with zipfile.ZipFile(fmu) as archive:
        return " ".join(archive.read("documentation/index.html").decode().split())


@pytest.mark.parametrize("version", [2, 3])
def test_documentation_says_what_each_input_acts_on(fmu_paths, version):
    """24.7: for each input the page lists exactly the outputs and state derivatives whose
    ModelStructure dependencies name it (read back from modelDescription.xml), says that the
    rest-length change rescales the line's stiffness, and gives the default experiment."""
    md = read_model_description(str(fmu_paths[version]))
    page = _documentation(fmu_paths[version])
    unknowns = [*md.outputs, *md.derivatives]
    for v in md.modelVariables:
        if v.causality != "input":
            continue
        expected = {u.variable.name for u in unknowns if v in (u.dependencies or [])}
        item = re.search(rf"<li><code>{re.escape(v.name)}</code>: (.*?)</li>", page)
        assert item, v.name
        assert set(re.findall(r"<code>(.*?)</code>", item.group(1))) == expected, v.name
    assert "Kt(u) = Et At / (Lte + u) = Kt Lte / (Lte + u)" in page
    e = md.defaultExperiment
    shown = re.search(r"From (\S+) s to (\S+) s .*?relative tolerance (\S+), communication step "
                      r"(\S+) s", page)
    assert [float(x) for x in shown.groups()] == [float(e.startTime), float(e.stopTime),
                                                  float(e.tolerance), float(e.stepSize)]


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_logs_no_tolerance_it_does_not_use(unzipped, version):
    """24.7: an ME instance (the importer integrates) logged "relative tolerance 1e-08" at
    exitInitializationMode and warned that an importer's tolerance of 1 was ignored for
    solver.tolerance: it uses neither. Co-Simulation still says both."""
    said = {}
    for kind in ("cs", "me"):
        inst = Instance(unzipped[version], kind=kind)
        try:
            assert inst.enter_init(tolerance=1.0) <= 1 and inst.exit_init() == OK
            said[kind] = [m for m in inst.messages() if "tolerance" in m]
        finally:
            inst.free()
    assert said["me"] == []
    assert len(said["cs"]) == 2, said["cs"]
