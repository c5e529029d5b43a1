"""The FMU files as artefacts: fmpy validation, a sensible simulation in CS and ME, the archive's
contents (sources, build description, documentation, binaries), the exported symbols and the
model description's units and descriptions."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

ROOT = Path(__file__).resolve().parents[1]
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"
PLATFORM = {2: "linux64", 3: "x86_64-linux"}
PEAK_MM = 15.07     # MODEL.md section 6, Sim 1 defaults
PEAK_TIME_MS = 21.7
VERSIONS = [2, 3]


def _variable_table():
    """fmu_src/variables.h parsed by the build's own reader (buildtools/variable_table.py)."""
    name = "_slingshot_variable_table"
    module = sys.modules.get(name)
    if module is None:
        spec = importlib.util.spec_from_file_location(name,
                                                      ROOT / "buildtools" / "variable_table.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module  # dataclasses look their module up there
        spec.loader.exec_module(module)
    return module.read_variables(ROOT / "fmu_src" / "variables.h")


def _xml(path: Path, member: str) -> ET.Element:
    with zipfile.ZipFile(path) as archive:
        return ET.fromstring(archive.read(member))


def _names(path: Path) -> set[str]:
    with zipfile.ZipFile(path) as archive:
        return set(archive.namelist())


# ---------------------------------------------------------------------------------------------
# fmpy's validation and simulation


@pytest.mark.parametrize("version", VERSIONS)
def test_fmpy_validation_reports_no_problem(fmu_paths, version):
    assert validate_fmu(str(fmu_paths[version])) == []


@pytest.fixture(scope="module")
def simulations(fmu_paths):
    """fmpy.simulate_fmu of each FMU, CS and ME, at the defaults (Sim 1), 0.1 ms output."""
    runs = {}
    for version, path in fmu_paths.items():
        for fmi_type in ("CoSimulation", "ModelExchange"):
            runs[(version, fmi_type)] = simulate_fmu(
                str(path), fmi_type=fmi_type, stop_time=0.2, output_interval=1e-4,
                output=["position.x", "position.y", "velocity.y", "energy.dissipated"])
    return runs


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("version", VERSIONS)
def test_simulation_in_fmpy_is_sensible(simulations, version, fmi_type):
    """Peak of position.y - y0 ~ 15.07 mm at ~21.7 ms (MODEL.md section 6), finite values over
    the whole 200 ms, energy dissipated non-negative, and the web nearly back at rest."""
    result = simulations[(version, fmi_type)]
    t, y = result["time"], result["position.y"]
    assert t[0] == 0.0 and t[-1] == pytest.approx(0.2)
    for name in ("position.x", "position.y", "velocity.y", "energy.dissipated"):
        assert np.all(np.isfinite(result[name])), name
    y0 = y[0]
    assert y0 == pytest.approx(-0.012)
    k = int(np.argmax(y))
    assert (y[k] - y0) * 1e3 == pytest.approx(PEAK_MM, abs=0.01)
    assert t[k] * 1e3 == pytest.approx(PEAK_TIME_MS, abs=0.2)
    assert np.all(result["energy.dissipated"] >= 0.0)
    assert abs(y[-1]) < 0.1e-3  # the last sample reads 11.94 mm above y0 (MODEL.md section 5)


def test_cs_and_me_agree(simulations):
    """The FMU's own solver (CS) and fmpy's CVode (ME) give the same launch within 5 um."""
    for version in VERSIONS:
        cs = simulations[(version, "CoSimulation")]
        me = simulations[(version, "ModelExchange")]
        grid = cs["time"]
        me_y = np.interp(grid, me["time"], me["position.y"])
        assert np.max(np.abs(cs["position.y"] - me_y)) < 5e-6, version


# ---------------------------------------------------------------------------------------------
# the archive


def test_fmi2_sources_are_listed_in_the_model_description(fmu_paths):
    path = fmu_paths[2]
    names = _names(path)
    md = _xml(path, "modelDescription.xml")
    for interface in ("ModelExchange", "CoSimulation"):
        element = md.find(interface)
        assert element is not None, interface
        listed = [f.get("name") for f in element.findall("SourceFiles/File")]
        assert listed, f"{interface} lists no SourceFiles"
        for name in listed:
            assert f"sources/{name}" in names, name
    c_files = {n[len("sources/"):] for n in names if n.startswith("sources/") and n.endswith(".c")}
    assert c_files == set(listed), "every C file in sources/ is listed, and only those"


def test_fmi3_has_a_build_description(fmu_paths):
    path = fmu_paths[3]
    names = _names(path)
    assert "sources/buildDescription.xml" in names
    build = _xml(path, "sources/buildDescription.xml")
    assert build.get("fmiVersion") == "3.0"
    configuration = build.find("BuildConfiguration")
    assert configuration.get("modelIdentifier") == \
        read_model_description(str(path)).coSimulation.modelIdentifier
    listed = [f.get("name") for f in configuration.findall("SourceFileSet/SourceFile")]
    assert listed
    for name in listed:
        assert f"sources/{name}" in names, name


@pytest.mark.parametrize("version", VERSIONS)
def test_archive_has_documentation_and_binary(fmu_paths, version):
    path = fmu_paths[version]
    names = _names(path)
    assert "documentation/index.html" in names
    with zipfile.ZipFile(path) as archive:
        page = archive.read("documentation/index.html").decode("utf-8")
    assert "<html" in page.lower() and "</html>" in page.lower()
    for name in ("spider.mass", "radial.E", "position.y"):  # it documents the variables
        assert name in page, name
    identifier = read_model_description(str(path)).coSimulation.modelIdentifier
    assert f"binaries/{PLATFORM[version]}/{identifier}.so" in names
    assert not any("\\" in n for n in names)


def _fmi_api(version: int) -> set[str]:
    """Every function of the FMI API of that version, from fmpy's function-type header."""
    header = (FMI_HEADERS / f"fmi{version}FunctionTypes.h").read_text()
    return set(re.findall(rf"\b(fmi{version}\w+?)TYPE\b", header))


def _exported(library: Path) -> dict[str, str]:
    out = subprocess.run(["nm", "-D", "--defined-only", str(library)], capture_output=True,
                         text=True, check=True).stdout
    symbols = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3:
            symbols[parts[2]] = parts[1]
    return symbols


@pytest.mark.parametrize("version", VERSIONS)
def test_binary_exports_exactly_the_fmi_api(fmu_paths, tmp_path, version):
    """nm -D --defined-only: only FMI functions are exported (the model's internals are
    hidden), and all of them (both interfaces are supported)."""
    with zipfile.ZipFile(fmu_paths[version]) as archive:
        member = next(n for n in archive.namelist() if n.startswith("binaries/") and
                      n.endswith(".so"))
        archive.extract(member, tmp_path)
    symbols = _exported(tmp_path / member)
    api = _fmi_api(version)
    assert len(api) > 40
    assert set(symbols) - api == set(), "exported beyond the FMI API"
    assert api - set(symbols) == set(), "FMI functions missing"
    assert set(symbols.values()) == {"T"}, "every export is a function"


@pytest.mark.parametrize("version", VERSIONS)
def test_sources_in_the_archive_compile_to_the_same_api(fmu_paths, tmp_path, version):
    """The source FMU is usable: its sources/ compile (C99, warnings as errors) into a library
    with the same exports as the shipped binary."""
    with zipfile.ZipFile(fmu_paths[version]) as archive:
        archive.extractall(tmp_path)
    sources = tmp_path / "sources"
    c_files = sorted(str(p) for p in sources.glob("*.c"))
    library = tmp_path / "rebuilt.so"
    command = ["gcc", "-std=c99", "-O0", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC",
               "-fvisibility=hidden", f"-I{FMI_HEADERS}", f"-I{sources}", *c_files, "-o",
               str(library), "-lm"]
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    shipped = next((tmp_path / "binaries").glob("*/*.so"))
    assert set(_exported(library)) == set(_exported(shipped))


# ---------------------------------------------------------------------------------------------
# units and descriptions


def _effective_units(md: ET.Element, version: int) -> dict[str, str | None]:
    """Each variable's unit: its own unit attribute, else its declared type's."""
    types = {}
    for t in md.find("TypeDefinitions") if md.find("TypeDefinitions") is not None else []:
        if version == 2:
            inner = next(iter(t), None)
            types[t.get("name")] = inner.get("unit") if inner is not None else None
        else:
            types[t.get("name")] = t.get("unit")
    units = {}
    for v in md.find("ModelVariables"):
        element = next(iter(v)) if version == 2 else v
        unit = element.get("unit")
        if unit is None and element.get("declaredType"):
            assert element.get("declaredType") in types, element.get("declaredType")
            unit = types[element.get("declaredType")]
        units[v.get("name")] = unit
    return units


@pytest.mark.parametrize("version", VERSIONS)
def test_every_unit_is_defined_and_matches_the_variable_table(fmu_paths, version):
    md = _xml(fmu_paths[version], "modelDescription.xml")
    defined = {u.get("name") for u in md.findall("UnitDefinitions/Unit")}
    for unit in md.findall("UnitDefinitions/Unit"):
        assert unit.find("BaseUnit") is not None, unit.get("name")
    units = _effective_units(md, version)
    undefined = {n: u for n, u in units.items() if u is not None and u not in defined}
    assert not undefined, f"units not in UnitDefinitions: {undefined}"
    # the FMI 2 FMU leaves out the optional independent variable (see fmi2_model_description)
    table = {v.name: v.unit for v in _variable_table()
             if version == 3 or v.causality != "INDEPENDENT"}
    assert set(table) == set(units)
    for name, unit in table.items():
        assert units[name] == (unit or None), (name, unit, units[name])


@pytest.mark.parametrize("version", VERSIONS)
def test_every_variable_has_a_description(fmu_paths, version):
    md = read_model_description(str(fmu_paths[version]))
    missing = [v.name for v in md.modelVariables if not (v.description or "").strip()]
    assert not missing, missing
    independent = sum(v.causality == "INDEPENDENT" for v in _variable_table())
    assert len(md.modelVariables) == len(_variable_table()) - (independent if version == 2 else 0)
