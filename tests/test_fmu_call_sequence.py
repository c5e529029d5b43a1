"""Every FMI entry point in every call-sequence state, against the standard's tables (issue 24.5).

The tables below are written from the standards, not from the FMU: FMI 2.0.5 section 3.2.3
(Model Exchange) and 4.2.4 (Co-Simulation), one column per state; FMI 3.0.2, the "Allowed
Function Calls" of each state in sections 2.3 (FMU State Settable, Instantiated, Initialization
Mode, Initialized, Event Mode, Terminated), 3.2 (Continuous-Time Mode) and 4.2 (Step Mode). The
FMU has no stepInProgress, stepFailed or stepCanceled (doStep never returns Pending and a Discard
leaves it step complete), so those columns are left out.

For each (state, entry point) a fresh instance is brought into the state and the entry point is
called with valid arguments: where the table allows it the call must not be refused (OK, Warning
or, for a status the FMU cannot give, Discard), elsewhere it must return Error with a message that
names the function and the state. Then: every Error leaves an FMI 2 instance in its Error state
and an FMI 3 instance in Terminated (FMI 3.0.2 section 2.3.1), whatever the error was; values
read there are current, not stale; and getDirectionalDerivative answers in Terminated for inputs
too.
"""

from __future__ import annotations

import math
from ctypes import POINTER, byref, c_bool, c_char, c_double, c_int, c_size_t, c_uint, c_void_p

import pytest

from test_fmu_robustness import DISCARD, ERROR, OK, WARNING, Instance, unzipped  # noqa: F401

INST, INIT, STEP, EVENT, CONT, TERM, ERR = ("Instantiated", "InitializationMode", "StepMode",
                                            "EventMode", "ContinuousTimeMode", "Terminated",
                                            "Error")
STATES = {(2, "cs"): (INST, INIT, STEP, TERM, ERR), (2, "me"): (INST, INIT, EVENT, CONT, TERM, ERR),
          (3, "cs"): (INST, INIT, STEP, TERM, ERR), (3, "me"): (INST, INIT, EVENT, CONT, TERM, ERR)}
#: For FMI 3, ERR is the Terminated an Error leads to: it allows what Terminated allows.

ANY2 = {INST, INIT, STEP, EVENT, CONT, TERM, ERR}
QUERY2 = {INIT, STEP, EVENT, CONT, TERM, ERR}
#: FMI 2.0.5 tables 3.2.3 and 4.2.4 ("7": in the error state for debugging only)
FMI2 = {
    "SetDebugLogging": ANY2, "SetupExperiment": {INST}, "EnterInitializationMode": {INST},
    "ExitInitializationMode": {INIT}, "Terminate": {STEP, EVENT, CONT}, "Reset": ANY2,
    "GetReal": QUERY2, "GetInteger": QUERY2, "GetBoolean": QUERY2, "GetString": QUERY2,
    "SetReal": {INST, INIT, STEP, EVENT, CONT}, "SetInteger": {INST, INIT, STEP, EVENT},
    "SetBoolean": {INST, INIT, STEP, EVENT}, "SetString": {INST, INIT, STEP, EVENT},
    "GetFMUstate": ANY2, "SetFMUstate": ANY2, "FreeFMUstate": ANY2,
    "SerializedFMUstateSize": ANY2, "SerializeFMUstate": ANY2, "DeSerializeFMUstate": ANY2,
    "GetDirectionalDerivative": QUERY2,
}
FMI2_CS = {
    "SetRealInputDerivatives": {INST, INIT, STEP},
    "GetRealOutputDerivatives": {STEP, TERM, ERR}, "DoStep": {STEP}, "CancelStep": set(),
    "GetStatus": {STEP, TERM}, "GetRealStatus": {STEP, TERM}, "GetIntegerStatus": {STEP, TERM},
    "GetBooleanStatus": {STEP, TERM}, "GetStringStatus": {STEP, TERM},
}
FMI2_ME = {
    "EnterEventMode": {EVENT, CONT}, "NewDiscreteStates": {EVENT},
    "EnterContinuousTimeMode": {EVENT}, "CompletedIntegratorStep": {CONT},
    "SetTime": {CONT},  # "8": in Event Mode only for a pure discrete-time FMU
    "SetContinuousStates": {CONT}, "GetEventIndicators": {INIT, EVENT, CONT, TERM, ERR},
    "GetContinuousStates": {INIT, EVENT, CONT, TERM, ERR},
    "GetDerivatives": {INIT, EVENT, CONT, TERM, ERR},
    "GetNominalsOfContinuousStates": {INST, INIT, EVENT, CONT, TERM, ERR},
}

SETTABLE3 = {INST, INIT, STEP, EVENT, CONT, TERM, ERR}  # super state FMU State Settable
TERMINATED3 = {TERM, ERR}
#: FMI 3.0.2 sections 2.3, 3.2, 4.2
FMI3 = {
    "SetDebugLogging": SETTABLE3, "Reset": SETTABLE3, "GetFMUState": SETTABLE3,
    "SetFMUState": SETTABLE3, "FreeFMUState": SETTABLE3, "SerializedFMUStateSize": SETTABLE3,
    "SerializeFMUState": SETTABLE3, "DeserializeFMUState": SETTABLE3,
    "EnterInitializationMode": {INST}, "ExitInitializationMode": {INIT},
    "Terminate": {STEP, EVENT, CONT},  # super state Initialized
    # Get{VariableType}: Instantiated (start values), Initialization, Event, Continuous-Time,
    # Step Mode, Terminated; Set{VariableType}: all but Terminated
    **{f"Get{t}": SETTABLE3 for t in ("Float64", "Int32", "Boolean", "Float32", "Int8", "UInt8",
                                      "Int16", "UInt16", "UInt32", "Int64", "UInt64", "String")},
    **{f"Set{t}": SETTABLE3 - TERMINATED3
       for t in ("Float64", "Int32", "Boolean", "Float32", "Int8", "UInt8", "Int16", "UInt16",
                 "UInt32", "Int64", "UInt64", "String")},
    "GetDirectionalDerivative": {INIT, STEP, EVENT, CONT} | TERMINATED3,
}
FMI3_CS = {"DoStep": {STEP}, "GetOutputDerivatives": {STEP} | TERMINATED3}
FMI3_ME = {
    "EnterEventMode": {CONT}, "UpdateDiscreteStates": {EVENT}, "EnterContinuousTimeMode": {EVENT},
    "CompletedIntegratorStep": {CONT}, "SetTime": {CONT}, "SetContinuousStates": {CONT},
    "GetContinuousStateDerivatives": {INIT, EVENT, CONT} | TERMINATED3,
    "GetEventIndicators": {INIT, EVENT, CONT} | TERMINATED3,
    "GetContinuousStates": {INIT, EVENT, CONT} | TERMINATED3,
    "GetNominalsOfContinuousStates": {INIT, EVENT, CONT} | TERMINATED3,
    "GetNumberOfContinuousStates": {INST, EVENT}, "GetNumberOfEventIndicators": {INST, EVENT},
}
TABLES = {(2, "cs"): {**FMI2, **FMI2_CS}, (2, "me"): {**FMI2, **FMI2_ME},
          (3, "cs"): {**FMI3, **FMI3_CS}, (3, "me"): {**FMI3, **FMI3_ME}}


def into(inst: Instance, state: str) -> None:
    """Brings a fresh instance into `state` (ERR: through a refused doStep or setTime)."""
    if state == INST:
        return
    assert inst.enter_init() == OK
    if state == INIT:
        return
    assert inst.exit_init() == OK
    if state == CONT or (state == ERR and inst.kind == "me"):
        assert inst.call("enterContinuousTimeMode") == OK
    if state == TERM:
        assert inst.call("terminate") == OK
    if state == ERR:
        status = inst.step(0.0, -1.0) if inst.kind == "cs" else inst.call("setTime", math.nan)
        assert status == ERROR


def _state_and_buffer(inst: Instance) -> tuple[c_void_p, bytes]:
    """An FMU state of the instance and its serialized bytes (allowed in every state)."""
    p = "fmi2" if inst.version == 2 else "fmi3"
    state = c_void_p()
    assert inst.raw(f"{p}Get{'FMUstate' if inst.version == 2 else 'FMUState'}",
                    [POINTER(c_void_p)], byref(state)) == OK
    size = c_size_t()
    kind = "FMUstate" if inst.version == 2 else "FMUState"
    assert inst.raw(f"{p}Serialized{kind}Size", [c_void_p, POINTER(c_size_t)], state,
                    byref(size)) == OK
    buffer = (c_char * size.value)()
    assert inst.raw(f"{p}Serialize{kind}", [c_void_p, POINTER(c_char), c_size_t], state, buffer,
                    size) == OK
    return state, bytes(buffer)


def call(inst: Instance, name: str) -> int:
    """Entry point `name` (without its fmi2/fmi3 prefix) called with valid arguments."""
    v, u = inst.version, inst.unz
    p = f"fmi{v}"
    out = (c_double * 8)()
    flags = [c_bool() for _ in range(6)]
    one_vr = lambda n: (c_uint * 1)(u.vr(n))  # noqa: E731
    if name in ("SetDebugLogging",):
        return inst.raw(p + name, [c_int, c_size_t, c_void_p], 1, 0, None)
    if name == "SetupExperiment":
        return inst.raw(p + name, [c_int, c_double, c_double, c_int, c_double], 0, 0.0, 0.0, 0,
                        0.0)
    if name == "EnterInitializationMode" and v == 3:
        return inst.raw(p + name, [c_bool, c_double, c_double, c_bool, c_double], False, 0.0,
                        0.0, False, 0.0)
    if name in ("EnterInitializationMode", "ExitInitializationMode", "Terminate", "Reset",
                "EnterEventMode", "EnterContinuousTimeMode", "CancelStep"):
        return inst.raw(p + name, [])
    if name in ("GetReal", "GetFloat64"):
        return inst.raw(p + name, [c_void_p, c_size_t, c_void_p] + ([c_size_t] if v == 3 else []),
                        one_vr("position.y"), 1, out, *([1] if v == 3 else []))
    if name in ("GetInteger", "GetInt32"):
        values = (c_int * 1)()
        return inst.raw(p + name, [c_void_p, c_size_t, c_void_p] + ([c_size_t] if v == 3 else []),
                        one_vr("radial.count"), 1, values, *([1] if v == 3 else []))
    if name == "GetBoolean":
        values = (c_int * 1)() if v == 2 else (c_bool * 1)()
        return inst.raw(p + name, [c_void_p, c_size_t, c_void_p] + ([c_size_t] if v == 3 else []),
                        one_vr("taut.tension"), 1, values, *([1] if v == 3 else []))
    if name in ("SetReal", "SetFloat64"):
        value = (c_double * 1)(0.0)
        return inst.raw(p + name, [c_void_p, c_size_t, c_void_p] + ([c_size_t] if v == 3 else []),
                        one_vr("input.force.x"), 1, value, *([1] if v == 3 else []))
    if name.startswith(("Get", "Set")) and name[3:] in (
            "String", "Integer", "Boolean", "Int32", "Float32", "Int8", "UInt8", "Int16",
            "UInt16", "UInt32", "Int64", "UInt64"):  # the sequence rule alone: no values
        return inst.raw(p + name, [c_void_p, c_size_t, c_void_p] + ([c_size_t] if v == 3 else []),
                        None, 0, None, *([0] if v == 3 else []))
    kind = "FMUstate" if v == 2 else "FMUState"
    if name == f"Get{kind}":
        state = c_void_p()
        status = inst.raw(p + name, [POINTER(c_void_p)], byref(state))
        inst.raw(f"{p}Free{kind}", [POINTER(c_void_p)], byref(state))
        return status
    if name in (f"Set{kind}", f"Free{kind}", f"Serialized{kind}Size", f"Serialize{kind}",
                f"DeSerialize{kind}", f"Deserialize{kind}"):
        state, data = _state_and_buffer(inst)
        if name == f"Set{kind}":
            status = inst.raw(p + name, [c_void_p], state)
        elif name == f"Serialized{kind}Size":
            size = c_size_t()
            status = inst.raw(p + name, [c_void_p, POINTER(c_size_t)], state, byref(size))
        elif name == f"Serialize{kind}":
            buffer = (c_char * len(data))()
            status = inst.raw(p + name, [c_void_p, POINTER(c_char), c_size_t], state, buffer,
                              len(data))
        elif name.lower() == f"deserialize{kind}".lower():
            other = c_void_p()
            status = inst.raw(p + name, [POINTER(c_char), c_size_t, POINTER(c_void_p)],
                              (c_char * len(data)).from_buffer_copy(data), len(data),
                              byref(other))
            inst.raw(f"{p}Free{kind}", [POINTER(c_void_p)], byref(other))
        else:
            return inst.raw(p + name, [POINTER(c_void_p)], byref(state))
        inst.raw(f"{p}Free{kind}", [POINTER(c_void_p)], byref(state))
        return status
    if name == "GetDirectionalDerivative":
        unknown, known, seed = one_vr("acceleration.y"), one_vr("input.force.y"), (c_double * 1)(1.0)
        if v == 2:
            return inst.raw(p + name, [c_void_p, c_size_t, c_void_p, c_size_t, c_void_p, c_void_p],
                            unknown, 1, known, 1, seed, out)
        return inst.raw(p + name, [c_void_p, c_size_t, c_void_p, c_size_t, c_void_p, c_size_t,
                                   c_void_p, c_size_t], unknown, 1, known, 1, seed, 1, out, 1)
    if name in ("SetRealInputDerivatives", "GetRealOutputDerivatives"):
        return inst.raw(p + name, [c_void_p, c_size_t, c_void_p, c_void_p], None, 0, None, None)
    if name == "GetOutputDerivatives":
        return inst.raw(p + name, [c_void_p, c_size_t, c_void_p, c_void_p, c_size_t], None, 0,
                        None, None, 0)
    if name == "DoStep":
        if v == 2:
            return inst.raw(p + name, [c_double, c_double, c_int], 0.0, 1e-3, 1)
        last = c_double()
        return inst.raw(p + name, [c_double, c_double, c_bool] + [POINTER(c_bool)] * 3 +
                        [POINTER(c_double)], 0.0, 1e-3, True, *map(byref, flags[:3]),
                        byref(last))
    if name in ("GetStatus", "GetRealStatus", "GetIntegerStatus", "GetBooleanStatus",
                "GetStringStatus"):
        kinds = {"GetRealStatus": 2, "GetBooleanStatus": 3}  # lastSuccessfulTime, terminated
        return inst.raw(p + name, [c_int, c_void_p], kinds.get(name, 0), out)
    if name == "NewDiscreteStates":
        info = (c_char * 64)()
        return inst.raw(p + name, [c_void_p], info)
    if name == "UpdateDiscreteStates":
        return inst.raw(p + name, [POINTER(c_bool)] * 5 + [POINTER(c_double)],
                        *map(byref, flags[:5]), byref(c_double()))
    if name == "CompletedIntegratorStep":
        if v == 2:
            a, b = c_int(), c_int()
            return inst.raw(p + name, [c_int, POINTER(c_int), POINTER(c_int)], 1, byref(a),
                            byref(b))
        return inst.raw(p + name, [c_bool, POINTER(c_bool), POINTER(c_bool)], True,
                        byref(flags[0]), byref(flags[1]))
    if name == "SetTime":
        return inst.raw(p + name, [c_double], 0.0)
    if name == "SetContinuousStates":
        states = (c_double * 5)(-4.5e-4, 0.0, -0.012, 0.0, 0.0)
        return inst.raw(p + name, [c_void_p, c_size_t], states, 5)
    if name in ("GetEventIndicators",):
        return inst.raw(p + name, [c_void_p, c_size_t], out, 3)
    if name in ("GetContinuousStates", "GetDerivatives", "GetContinuousStateDerivatives",
                "GetNominalsOfContinuousStates"):
        return inst.raw(p + name, [c_void_p, c_size_t], out, 5)
    if name in ("GetNumberOfContinuousStates", "GetNumberOfEventIndicators"):
        n = c_size_t()
        return inst.raw(p + name, [POINTER(c_size_t)], byref(n))
    raise AssertionError(f"no call for {name}")


CASES = [(version, kind, state, name) for (version, kind), table in TABLES.items()
         for state in STATES[(version, kind)] for name in table]


@pytest.mark.parametrize("version, kind", list(TABLES))
def test_every_entry_point_in_every_state_follows_the_table(unzipped, version, kind):
    table, wrong = TABLES[(version, kind)], []
    for state in STATES[(version, kind)]:
        for name in table:
            inst = Instance(unzipped[version], kind=kind)
            try:
                into(inst, state)
                mark = len(inst.log)
                status = call(inst, name)
                messages = inst.messages(mark)
                refusal = [m for m in messages if f"fmi{version}{name} must not be called" in m]
                if state in table[name]:
                    if status not in (OK, WARNING, DISCARD) or refusal:
                        wrong.append(f"{state}: fmi{version}{name} refused ({status}): "
                                     f"{messages[-1:]}")
                elif status != ERROR or not any(
                        (TERM if version == 3 and state == ERR else state) in m for m in refusal):
                    wrong.append(f"{state}: fmi{version}{name} allowed ({status}): "
                                 f"{messages[-1:]}")
            finally:
                inst.free()
    assert not wrong, f"{len(wrong)} calls disagree with the standard's table:\n" + "\n".join(wrong)


ERRORS = {  # a refused call of each kind, in step mode
    "call sequence": lambda inst: inst.exit_init(),
    "bad argument": lambda inst: inst.step(0.0, -1.0),
    "bad value": lambda inst: inst.set_real(["input.force.x"], [math.nan]),
    "unknown value reference": lambda inst: inst.get_real_status([9999]),
    "fixed parameter": lambda inst: inst.set_real(["spider.mass"], [2e-6]),
}


@pytest.mark.parametrize("error", list(ERRORS))
@pytest.mark.parametrize("version", [2, 3])
def test_every_error_leaves_the_error_state(unzipped, version, error):
    """FMI 2.0.5 section 2.1.3 / FMI 3.0.2 section 2.3.1: after any call that returned Error the
    FMU is in the Error state (FMI 2) or Terminated (FMI 3): doStep is refused, naming it."""
    inst = Instance(unzipped[version])
    try:
        inst.initialize()
        assert ERRORS[error](inst) == ERROR
        mark = len(inst.log)
        assert inst.step(0.0, 1e-3) == ERROR
        expected = "Error" if version == 2 else "Terminated"
        assert any(f"must not be called in state {expected}" in m for m in inst.messages(mark))
    finally:
        inst.free()


@pytest.mark.parametrize("version", [2, 3])
def test_values_read_after_a_failed_initialization_are_current(unzipped, version):
    """24.5: an exitInitializationMode that fails (the release point lies on a radial anchor)
    left the states as they were before release.x0/y0 were set; the states and the event
    indicators read in the error state are now those of the release point that was set."""
    inst = Instance(unzipped[version], kind="me")
    x0, y0, lre = -0.03395, 0.0, 0.03395
    try:
        assert inst.enter_init() == OK
        assert inst.set({"release.x0": x0, "release.y0": y0}) == OK
        assert inst.exit_init() == ERROR
        states, indicators = (c_double * 5)(), (c_double * 3)()
        p = f"fmi{version}"
        assert inst.raw(f"{p}GetContinuousStates", [c_void_p, c_size_t], states, 5) == OK
        assert inst.raw(f"{p}GetEventIndicators", [c_void_p, c_size_t], indicators, 3) == OK
        assert list(states) == [x0, 0.0, y0, 0.0, 0.0]
        # radial 1 has length 0 there (stretch -Lre), radial 2 twice its rest length
        assert indicators[0] == pytest.approx(-lre, rel=1e-15)
        assert indicators[1] == pytest.approx(lre, rel=1e-15)
    finally:
        inst.free()


def _directional(inst: Instance, unknown: str, known: str) -> tuple[int, float]:
    out = (c_double * 1)()
    u, k = (c_uint * 1)(inst.unz.vr(unknown)), (c_uint * 1)(inst.unz.vr(known))
    seed = (c_double * 1)(1.0)
    if inst.version == 2:
        status = inst.raw("fmi2GetDirectionalDerivative",
                          [c_void_p, c_size_t, c_void_p, c_size_t, c_void_p, c_void_p],
                          u, 1, k, 1, seed, out)
    else:
        status = inst.raw("fmi3GetDirectionalDerivative",
                          [c_void_p, c_size_t, c_void_p, c_size_t, c_void_p, c_size_t, c_void_p,
                           c_size_t], u, 1, k, 1, seed, 1, out, 1)
    return status, out[0]


@pytest.mark.parametrize("ending", ["terminate", "error"])
@pytest.mark.parametrize("version", [2, 3])
def test_directional_derivatives_with_respect_to_inputs_in_terminated(unzipped, version, ending):
    """24.5: in Terminated (and FMI 2's Error state) getDirectionalDerivative is allowed; for an
    output that is differentiated numerically with respect to an input (the tension force by the
    rest-length change) its trial values went through the input setter, which refused them
    there ("the outputs are undefined next to the current value of known 202"). The value equals
    the one in step mode just before."""
    inst = Instance(unzipped[version])
    pairs = [("force.tension.y", "input.tensionRestLengthChange"),
             ("energy.elastic", "input.tensionRestLengthChange"),
             ("acceleration.y", "input.force.y")]
    try:
        inst.initialize()
        inst.run(0.0, 30)  # 30 ms: the tension line is taut
        before = [_directional(inst, u, k) for u, k in pairs]
        assert all(status == OK and value != 0.0 for status, value in before), before
        assert (inst.call("terminate") if ending == "terminate"
                else inst.set_real(["input.force.x"], [math.nan])) == (OK if ending ==
                                                                         "terminate" else ERROR)
        mark = len(inst.log)
        after = [_directional(inst, u, k) for u, k in pairs]
        assert after == before, inst.messages(mark)
    finally:
        inst.free()
