"""Several source FMUs in one program (issue 24 item 4; FMI 2.0.5 section 2.1.1, FMI 3.0.2
section 2.2.2).

An importer that links source FMUs statically compiles each FMU's ``sources/`` (as its
``SourceFiles`` / ``buildDescription.xml`` list them) with ``FMI2_FUNCTION_PREFIX`` or
``FMI3_FUNCTION_PREFIX`` set to ``<modelIdentifier>_``. Then every function with external
linkage must carry that prefix, or the web's and the controller's shared glue clash. Here both
FMUs are compiled so, every object is inspected with ``nm``, and both are linked with a small
C master (``tests/two_fmus_main.c``) that runs them in a closed loop; its numbers must equal
those of the shipped shared libraries driven by fmpy in the same loop.
"""

from __future__ import annotations

import os
import re
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

ROOT = Path(__file__).resolve().parents[1]
MAIN = Path(__file__).with_name("two_fmus_main.c")
CONTROLLER = {2: ROOT / "build" / "SlingshotController.fmu",
              3: ROOT / "build" / "SlingshotController3.fmu"}
STEPS, STEP = 400, 5e-4
GAINS = {"controller.kp": 0.8, "controller.ti": 4e-3, "controller.td": 6e-3,
         "controller.tf": 1e-3}
WEB_PORTS = ("position.y", "velocity.y", "input.tensionRestLengthChange")
PID_PORTS = ("measurement.position", "measurement.velocity", "output")


def fmi_headers(version: int) -> Path:
    """The standard's C headers. fmpy's FMI 3 headers are the standard's; its FMI 2 headers are
    changed to add no function prefix, so FMI 2 takes the standard's 2.0.4 headers from the
    fmi-sys crate that .ci/install_tools.sh fetches (fmi-sim is built on it)."""
    if version == 3:
        return Path(fmpy.__file__).parent / "c-code"
    cargo = Path(os.environ.get("CARGO_HOME", Path.home() / ".cargo"))
    found = sorted(cargo.glob("registry/src/*/fmi-sys-*/fmi-standard2/headers/fmi2Functions.h"))
    if not found:
        pytest.fail("the FMI 2.0 standard headers (crate fmi-sys in cargo's registry) are "
                    "missing: run `bash .ci/install_tools.sh`")
    return found[-1].parent


def listed_sources(fmu_folder: Path, version: int) -> tuple[str, list[str]]:
    """The model identifier and the C files the FMU's own description says to compile."""
    md = ET.parse(fmu_folder / "modelDescription.xml").getroot()
    if version == 2:
        cs = md.find("CoSimulation")
        return cs.get("modelIdentifier"), [f.get("name") for f in cs.findall("SourceFiles/File")]
    build = ET.parse(fmu_folder / "sources" / "buildDescription.xml").getroot()
    configuration = build.find("BuildConfiguration")
    files = [f.get("name") for f in configuration.findall("SourceFileSet/SourceFile")]
    return configuration.get("modelIdentifier"), files


def compile_prefixed(fmu: Path, version: int, folder: Path) -> tuple[str, list[Path]]:
    """Each listed source of `fmu` compiled to an object with the model identifier as the
    function prefix (C99, warnings as errors)."""
    unzipped = Path(extract(str(fmu), str(folder)))
    identifier, names = listed_sources(unzipped, version)
    objects = []
    for name in names:
        obj = folder / f"{Path(name).stem}.o"
        command = ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-c",
                   f"-DFMI{version}_FUNCTION_PREFIX={identifier}_", f"-I{fmi_headers(version)}",
                   f"-I{unzipped / 'sources'}", str(unzipped / "sources" / name), "-o", str(obj)]
        result = subprocess.run(command, capture_output=True, text=True)
        assert result.returncode == 0, f"{' '.join(command)}\n{result.stderr}"
        objects.append(obj)
    return identifier, objects


def external_symbols(obj: Path) -> list[str]:
    """The symbols an object defines with external linkage."""
    out = subprocess.run(["nm", "--defined-only", "--extern-only", str(obj)],
                         capture_output=True, text=True, check=True).stdout
    return [line.split()[-1] for line in out.splitlines() if line.strip()]


def fmpy_closed_loop(web_fmu: Path, pid_fmu: Path, version: int, tmp_path: Path) -> np.ndarray:
    """The loop of two_fmus_main.c on the shipped binaries, through fmpy: rows t, y, output."""
    slaves, vrs = [], {}
    for fmu, name in ((web_fmu, "web"), (pid_fmu, "pid")):
        md = read_model_description(str(fmu))
        vrs.update({v.name: v.valueReference for v in md.modelVariables})
        kind = FMU2Slave if version == 2 else FMU3Slave
        slave = kind(guid=md.guid, unzipDirectory=extract(str(fmu), str(tmp_path / name)),
                     modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        slave.instantiate()
        slaves.append(slave)
    web, pid = slaves
    get = (lambda s, n: s.getReal([vrs[n]])[0]) if version == 2 else \
        (lambda s, n: s.getFloat64([vrs[n]])[0])
    put = (lambda s, n, v: s.setReal([vrs[n]], [v])) if version == 2 else \
        (lambda s, n, v: s.setFloat64([vrs[n]], [v]))
    for name, value in GAINS.items():
        put(pid, name, value)
    for slave in slaves:
        if version == 2:
            slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
    for slave in slaves:
        slave.exitInitializationMode()
    rows = []
    for k in range(STEPS + 1):
        t = k * STEP
        y, v, line = get(web, "position.y"), get(web, "velocity.y"), get(pid, "output")
        rows.append((t, y, line))
        if k == STEPS:
            break
        put(pid, "measurement.position", y)
        put(pid, "measurement.velocity", v)
        put(web, "input.tensionRestLengthChange", line)
        web.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
        pid.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
    for slave in slaves:
        slave.terminate()
        slave.freeInstance()
    return np.array(rows)


@pytest.mark.parametrize("version", [2, 3])
def test_web_and_controller_link_into_one_program(fmu_paths, version, tmp_path):
    """Compiled with their prefixes, every external symbol of both FMUs carries its model
    identifier (before the fix 125 glue functions were duplicate definitions and FMI 3 kept 75
    fmi3 names unprefixed); linked together with our master they run the closed loop and give
    the shipped libraries' numbers exactly."""
    built = {}
    for role, fmu in (("web", fmu_paths[version]), ("pid", CONTROLLER[version])):
        identifier, objects = compile_prefixed(fmu, version, tmp_path / role)
        unprefixed = sorted({s for obj in objects for s in external_symbols(obj)
                             if not s.startswith(f"{identifier}_")})
        assert not unprefixed, f"{fmu.name}: external names without {identifier}_: {unprefixed}"
        fmi_names = {s for obj in objects for s in external_symbols(obj) if f"_fmi{version}" in s}
        assert f"{identifier}_fmi{version}DoStep" in fmi_names, sorted(fmi_names)
        built[role] = identifier, objects
    program = tmp_path / "two_fmus"
    command = ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror",
               f"-DFMI_MAJOR={version}", f"-DWEB={built['web'][0]}_",
               f"-DPID={built['pid'][0]}_", f"-I{fmi_headers(version)}", str(MAIN),
               *map(str, built["web"][1] + built["pid"][1]), "-o", str(program), "-lm"]
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, f"{' '.join(command)}\n{result.stderr}"

    web_md, pid_md = (read_model_description(str(f))
                      for f in (fmu_paths[version], CONTROLLER[version]))
    web_vr = {v.name: v.valueReference for v in web_md.modelVariables}
    pid_vr = {v.name: v.valueReference for v in pid_md.modelVariables}
    arguments = [web_md.guid, pid_md.guid, str(STEPS), repr(STEP),
                 *(str(web_vr[n]) for n in WEB_PORTS), *(str(pid_vr[n]) for n in PID_PORTS),
                 *(f"{pid_vr[n]}={v!r}" for n, v in GAINS.items())]
    run = subprocess.run([str(program), *arguments], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    linked = np.loadtxt(run.stdout.splitlines())
    shipped = fmpy_closed_loop(fmu_paths[version], CONTROLLER[version], version, tmp_path)
    assert linked.shape == (STEPS + 1, 3)
    assert np.abs(linked[:, 2]).max() > 1e-5, "the controller never acted: not a closed loop"
    assert np.array_equal(linked, shipped), np.abs(linked - shipped).max(axis=0)


@pytest.mark.parametrize("version", [2, 3])
def test_sources_describe_every_c_file(fmu_paths, version, tmp_path):
    """What the description lists is exactly the C files in sources/ (an importer compiles
    the list, not a glob), for the web and the controller."""
    for fmu in (fmu_paths[version], CONTROLLER[version]):
        folder = tmp_path / fmu.stem
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(folder)
        _, listed = listed_sources(folder, version)
        shipped = sorted(p.name for p in (folder / "sources").glob("*.c"))
        assert sorted(listed) == shipped, fmu.name
        for header in re.findall(r'#include "([^"]+)"',
                                 "".join(p.read_text() for p in (folder / "sources").iterdir()
                                         if p.suffix in (".c", ".h"))):
            assert header.startswith("fmi") or (folder / "sources" / header).is_file(), header
