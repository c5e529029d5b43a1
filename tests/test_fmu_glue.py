"""The shared FMI glue (fmu_src/fmi2.c, fmi3.c, instance.c) knows no model (issue 24 item 12).

Two ways it could know one: numbers of the web's table repeated in C (renumbering variables.h
would then silently break the web's directional derivatives), and behaviour that only the web's
variables exercise (a getter of a type the web has no outputs of). So: the web built from a
table whose value references are shuffled gives the same numbers by name, and a third model
(tests/glue_model/: a step counter with Integer, Boolean and Real outputs, Co-Simulation only)
runs on the same glue.
"""

from __future__ import annotations

import random
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi3 import FMU3Slave

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
import build_fmu  # noqa: E402  (the build's own staging and compiler)
from buildtools.toolchain import compile_library, host_compiler  # noqa: E402

GLUE_MODEL = Path(__file__).with_name("glue_model")
STATES = ["position.x", "velocity.x", "position.y", "velocity.y", "energy.dissipated"]
INPUTS = ["input.force.x", "input.force.y", "input.tensionRestLengthChange"]


def shuffled_table(text: str, seed: int) -> str:
    """variables.h with its value references permuted among its rows."""
    pattern = re.compile(r"^VAR\((\d+),", re.MULTILINE)
    numbers = [int(n) for n in pattern.findall(text)]
    shuffled = numbers[:]
    random.Random(seed).shuffle(shuffled)
    assert shuffled != numbers
    replacement = iter(shuffled)
    return pattern.sub(lambda _: f"VAR({next(replacement)},", text)


@pytest.fixture(scope="module")
def renumbered_build(tmp_path_factory):
    """build_fmu.py run on a copy of the checkout whose fmu_src/variables.h has shuffled value
    references (both FMI versions)."""
    tree = tmp_path_factory.mktemp("renumbered")
    shutil.copy2(ROOT / "build_fmu.py", tree)
    for folder in ("buildtools", "fmu_src", "slingctl/native"):
        shutil.copytree(ROOT / folder, tree / folder)
    table = tree / "fmu_src" / "variables.h"
    table.write_text(shuffled_table(table.read_text(), seed=24))
    subprocess.run([sys.executable, "build_fmu.py", "--build-dir", str(tree / "build")],
                   cwd=tree, check=True, capture_output=True, timeout=600)
    return tree / "build"


def jacobian_after_steps(fmu: Path, version: int, folder: Path) -> np.ndarray:
    """d(every output and state derivative) / d(every state and input), by name, after 30
    Co-Simulation steps of 1 ms with forces applied (the spider in motion)."""
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unknowns = sorted(v.name for v in md.modelVariables
                      if v.causality == "output" and v.type in ("Real", "Float64")
                      or v.name.startswith("der("))
    kind = FMU2Slave if version == 2 else FMU3Slave
    slave = kind(guid=md.guid, unzipDirectory=extract(str(fmu), str(folder)),
                 modelIdentifier=md.coSimulation.modelIdentifier, instanceName="web")
    slave.instantiate()
    set_real = slave.setReal if version == 2 else slave.setFloat64
    try:
        if version == 2:
            slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        set_real([vr["input.force.x"], vr["input.force.y"], vr["input.tensionRestLengthChange"]],
                 [2e-6, -1e-6, 1e-3])
        for k in range(30):
            slave.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
        columns = []
        for known in STATES + INPUTS:
            columns.append(slave.getDirectionalDerivative([vr[u] for u in unknowns], [vr[known]],
                                                          [1.0]))
        return np.array(columns).T
    finally:
        slave.terminate()
        slave.freeInstance()


@pytest.mark.parametrize("version", [2, 3])
def test_a_renumbered_table_gives_the_same_derivatives_and_outputs(fmu_paths, renumbered_build,
                                                                   version, tmp_path):
    """Shuffled value references: the Jacobian of every Real output and state derivative with
    respect to the states and inputs, and the outputs of a launch, are those of the shipped
    FMU, by name and bit for bit (before, the analytic Jacobian took the states as 300..304 and
    the inputs as 200..202)."""
    name = fmu_paths[version].name
    renumbered = renumbered_build / name
    moved = {v.name: v.valueReference for v in read_model_description(str(renumbered)).modelVariables}
    shipped = {v.name: v.valueReference for v in read_model_description(str(fmu_paths[version])).modelVariables}
    assert sum(moved[n] != shipped[n] for n in STATES + INPUTS) >= 6, "the shuffle kept the states"
    expected = jacobian_after_steps(fmu_paths[version], version, tmp_path / "shipped")
    got = jacobian_after_steps(renumbered, version, tmp_path / "renumbered")
    assert np.count_nonzero(expected) > 20
    assert np.array_equal(got, expected), np.abs(got - expected).max()
    outputs = ["position.y", "velocity.x", "acceleration.y", "force.tension.y", "taut.tension"]
    runs = [simulate_fmu(str(f), stop_time=0.05, output_interval=1e-3, output=outputs)
            for f in (fmu_paths[version], renumbered)]
    for column in outputs:
        assert np.array_equal(runs[0][column], runs[1][column]), column


# ---- a third model on the glue ---------------------------------------------------------------


@pytest.fixture(scope="module")
def counter_fmus(tmp_path_factory):
    """The glue with tests/glue_model/ compiled into an FMU folder per FMI version (binaries
    only: fmpy's slaves need no model description), keyed by version: (folder, guid)."""
    built = {}
    for version, platform in ((2, "linux64"), (3, "x86_64-linux")):
        folder = tmp_path_factory.mktemp(f"counter{version}")
        sources = folder / "sources"
        glue = ["instance.c", "instance.h", "fmu_prefix.h", f"fmi{version}.c"]
        build_fmu.stage_files(sources, [build_fmu.SOURCE_DIR / n for n in glue]
                              + sorted(GLUE_MODEL.glob("*.[ch]")), GLUE_MODEL)
        names = sorted(p.name for p in sources.glob("*.c"))
        library = folder / "binaries" / platform / "GlueCounter.so"
        compile_library(host_compiler(), sources, names, [build_fmu.fmi_headers()], library)
        built[version] = folder, build_fmu.model_guid(GLUE_MODEL)
    return built


class Counter:
    """An initialised Co-Simulation instance of the counter, FMI 2 or 3."""

    VR = {"increment": 7, "count": 3, "odd": 5, "elapsed": 9}

    def __init__(self, built, version: int, increment: int):
        folder, guid = built[version]
        kind = FMU2Slave if version == 2 else FMU3Slave
        self.version = version
        self.slave = kind(guid=guid, unzipDirectory=str(folder), modelIdentifier="GlueCounter",
                          instanceName="counter")
        self.slave.instantiate()
        (self.slave.setInteger if version == 2 else self.slave.setInt32)([self.VR["increment"]],
                                                                         [increment])
        if version == 2:
            self.slave.setupExperiment(startTime=0.5)
            self.slave.enterInitializationMode()
        else:
            self.slave.enterInitializationMode(startTime=0.5)
        self.slave.exitInitializationMode()

    def outputs(self) -> tuple[int, bool, float]:
        s = self.slave
        count = (s.getInteger if self.version == 2 else s.getInt32)([self.VR["count"]])[0]
        real = s.getReal if self.version == 2 else s.getFloat64
        return count, bool(s.getBoolean([self.VR["odd"]])[0]), real([self.VR["elapsed"]])[0]


@pytest.mark.parametrize("version", [2, 3])
def test_every_getter_brings_its_outputs_up_to_date(counter_fmus, version):
    """After each doStep every output of every type shows the new step; an Integer read
    first, alone, as well (before, GetInteger never refreshed the cached outputs: the count
    stayed at its first value)."""
    counter = Counter(counter_fmus, version, increment=3)
    try:
        assert counter.outputs() == (0, False, 0.0)
        seen = []
        for k in range(4):
            counter.slave.doStep(currentCommunicationPoint=0.5 + k * 0.25,
                                 communicationStepSize=0.25)
            seen.append(counter.outputs())
        assert seen == [(3, True, 0.25), (6, False, 0.5), (9, True, 0.75), (12, False, 1.0)]
    finally:
        counter.slave.freeInstance()


def test_a_co_simulation_only_model_refuses_what_it_lacks(counter_fmus):
    """The glue refuses Model Exchange and directional derivatives for a model that declares
    it has neither (MODEL_HAS_MODEL_EXCHANGE, MODEL_HAS_DIRECTIONAL_DERIVATIVES = 0)."""
    folder, guid = counter_fmus[2]
    model = FMU2Model(guid=guid, unzipDirectory=str(folder), modelIdentifier="GlueCounter",
                      instanceName="me")
    with pytest.raises(Exception, match="instantiate"):
        model.instantiate()
    counter = Counter(counter_fmus, 2, increment=1)
    try:
        with pytest.raises(FMICallException):
            counter.slave.getDirectionalDerivative([3], [7], [1.0])
    finally:
        counter.slave.freeInstance()
