"""FMI conformance found by an expert review and an importing engineer (issue 13).

Each test names the item it checks. The instances come from ``test_fmu_robustness``'s
``Instance`` wrapper, which records every message the FMU logs.
"""

from __future__ import annotations

import math
import re
import struct
import zlib

from ctypes import POINTER, byref, c_bool, c_double

import pytest
from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Real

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


# -- 13.14: a doomed doStep fails fast with a sentence that says what to do --------------------


@pytest.mark.parametrize("version", [2, 3])
def test_a_doomed_step_fails_early_and_says_what_to_do(unzipped, version):
    """13.14: the steps shrink to ~2e-8 s, so a 1 s doStep cannot finish within 2e6 internal
    steps. It used to give up only after taking them all, at t = 0.037 s; the progress check
    gives up within the first few thousand steps (t below 1e-3 s), and the message says which
    communication step would work."""
    inst = Instance(unzipped[version])
    try:
        inst.initialize(DOOMED)
        mark = len(inst.log)
        assert inst.step(0.0, 1.0) == DISCARD
        message = [m for s, _, m in inst.log[mark:] if s >= DISCARD][-1]
        failed_at = float(FAILED_AT.search(message).group(1))
        assert 0.0 < failed_at < 1e-3, message
        assert "Use communication steps of at most" in message, message
        assert message.endswith("."), message
        advised = float(re.search(r"at most ([0-9.eE+-]+) s", message).group(1))
        assert 1e-4 < advised < 1.0, message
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
    """13.9: setReal/setFloat64 checks every value of a call before any takes effect."""
    inst = Instance(unzipped[version])
    try:
        assert inst.enter_init() == OK
        before = inst.get_real(watched)
        assert inst.set_real(names, values) == ERROR
        assert inst.get_real(watched) == before
        assert inst.exit_init() == OK
        assert inst.get_real(watched[:1]) == before[:1]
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
    """13.10: magic, format version 2, FMI version, payload size, payload (time, startTime,
    call-sequence state, kind, then the parameters and inputs in table order), CRC-32."""
    for version in (2, 3):
        inst = Instance(unzipped[version])
        try:
            inst.initialize({"spider.mass": 1.234567e-6})
            data = serialized(inst)
        finally:
            inst.free()
        magic, form, fmi, payload = struct.unpack_from("<8sIII", data)
        assert magic == b"SLWEB02\0" and form == 2 and fmi == version
        assert payload == len(data) - 24
        assert struct.unpack_from("<I", data, len(data) - 4)[0] == zlib.crc32(data[:-4])
        time, start, mode, kind, mass = struct.unpack_from("<ddiid", data, 20)
        assert (time, start, kind, mass) == (0.0, 0.0, 0, 1.234567e-6)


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
