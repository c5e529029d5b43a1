"""Dense communication through the FMU's getters (issue 10 item 3).

``Simulator.launch`` records every output at every communication point with one getReal and
one getBoolean call of the whole list; the FMU reads such a list with one refresh of its outputs
and a table lookup per value reference. These tests hold that path to the plain one: the same
bits as a master that reads each output alone, in reverse order, at the same points, and the
same refusal of a value reference the FMU does not have, wherever it stands in the list.
"""

from __future__ import annotations

import numpy as np
import pytest

from slingctl import Simulator
from test_fmu_robustness import ERROR, OK, SIM2, Instance, bits, unzipped  # noqa: F401


@pytest.mark.parametrize("version", [2, 3])
def test_every_output_of_a_dense_launch_equals_the_outputs_read_one_at_a_time(
        fmu_paths, unzipped, version):
    with Simulator(fmu_paths[version]) as sim:
        launch = sim.launch(SIM2, stop_time=0.03, output_interval=1e-4)
        reals, booleans = sim.real_outputs, sim.bool_outputs
    unz = unzipped[version]
    inst = Instance(unz)
    try:
        inst.initialize(SIM2)
        rows, flags = [], []
        for k, t in enumerate(launch.time):
            if k > 0:
                assert inst.step(launch.time[k - 1], t - launch.time[k - 1]) == OK, inst.log
            row = {n: inst.get_real([n])[0] for n in reversed(reals)}
            rows.append([row[n] for n in reals])
            flag = {n: inst.fmu.getBoolean([unz.vr(n)])[0] for n in reversed(booleans)}
            flags.append([bool(flag[n]) for n in booleans])
    finally:
        inst.free()
    assert len(launch.time) == 301 and len(reals) == 23 and len(booleans) == 3
    alone = np.array(rows)
    for i, name in enumerate(reals):
        assert bits(launch[name]) == bits(alone[:, i]), name
    assert np.array_equal(np.column_stack([launch[n] for n in booleans]), np.array(flags))


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("kind, getter, known, unknown, type_name", [
    ("Real", None, ["position.x", "position.y", "force.tension.y"], 999, "Real/Float64"),
    ("Real", None, ["position.y"], 4000000000, "Real/Float64"),
    ("Boolean", "getBoolean", ["taut.tension"], 998, "Boolean"),
    ("Integer", None, ["radial.count"], 997, "Integer/Int32"),
])
def test_an_unknown_value_reference_in_a_list_is_refused_with_its_message(
        unzipped, version, kind, getter, known, unknown, type_name):
    unz = unzipped[version]
    inst = Instance(unz)
    try:
        inst.initialize(SIM2)
        assert inst.step(0.0, 0.01) == OK
        if getter is None:
            getter = {("Real", 2): "getReal", ("Real", 3): "getFloat64",
                      ("Integer", 2): "getInteger", ("Integer", 3): "getInt32"}[(kind, version)]
        mark = len(inst.log)
        vrs = [unz.vr(n) for n in known]
        # before the known ones, between them and after them
        for position in (0, 1, len(vrs)):
            assert inst.call(getter, vrs[:position] + [unknown] + vrs[position:]) == ERROR
            assert inst.last_error(mark) == (
                f"value reference {unknown} is not a variable of type {type_name} of this FMU "
                "(see modelDescription.xml)")
        # a refused list leaves the instance as it was: the known ones read as before
        assert inst.call(getter, vrs) == OK
        expected = inst.outputs()
        assert inst.call(getter, [unknown]) == ERROR
        assert bits(inst.outputs()) == bits(expected)
    finally:
        inst.free()
