"""The wheel: built from a copy of the checkout, it carries both FMUs with all five platforms and
the stepping loop of each, is tagged for exactly those platforms, and once installed (outside
any checkout) slingctl finds its FMUs and loop in the package: `slingctl.fmu_path()`, `slingctl
fmu export`, `slingctl launch` and `slingctl report` from an empty folder. Without the native
loop a launch still works, after a one-line warning.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from packaging.tags import sys_tags
from packaging.utils import parse_wheel_filename

from platform_tools import ROOT

PLATFORM_TAGS = {"manylinux2014_x86_64", "manylinux2014_aarch64", "win_amd64",
                 "macosx_10_13_x86_64", "macosx_11_0_arm64"}
FMU_PLATFORMS = {"SlingshotWeb.fmu": {"linux64", "aarch64-linux", "win64", "darwin64"},
                 "SlingshotWeb3.fmu": {"x86_64-linux", "aarch64-linux", "x86_64-windows",
                                       "x86_64-darwin", "aarch64-darwin"}}
LOOPS = {"x86_64-linux/slingctl_csloop.so", "aarch64-linux/slingctl_csloop.so",
         "x86_64-windows/slingctl_csloop.dll", "x86_64-darwin/slingctl_csloop.dylib",
         "aarch64-darwin/slingctl_csloop.dylib"}
FIELD = ROOT.parent / "shared" / "data" / "TCR71A_kinematics.csv"
WARNING = (f"slingctl: warning: no usable native stepping loop for {fmpy.platform_tuple} (build "
           "it with `python build_fmu.py`); using the slower Python loop")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """`python -m build` of a copy of the checkout's files (the checkout itself stays untouched):
    the sdist, then the wheel built from the sdist, so a file the sdist lacks fails here."""
    source = tmp_path_factory.mktemp("source")
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=ROOT,
                           capture_output=True, check=True).stdout.decode().split("\0")
    for name in filter(None, files):
        if (ROOT / name).is_file():
            (source / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, source / name)
    dist = tmp_path_factory.mktemp("dist")
    result = subprocess.run([sys.executable, "-m", "build", "--no-isolation", "--outdir",
                             str(dist), str(source)], capture_output=True, text=True)
    assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]
    (built,) = dist.glob("*.whl")
    return built


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> Path:
    """The wheel installed by pip into a target folder (dependencies from this environment)."""
    target = tmp_path_factory.mktemp("site")
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                    "--no-index", "--target", str(target), str(wheel)], check=True)
    return target


def run_installed(site: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    """Run Python with only the installed copy of slingctl importable, from `cwd`."""
    env = {**os.environ, "PYTHONPATH": str(site)}
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=900)


def test_wheel_is_tagged_for_the_five_platforms(wheel):
    _, _, _, tags = parse_wheel_filename(wheel.name)
    assert {t.platform for t in tags} == PLATFORM_TAGS
    assert {(t.interpreter, t.abi) for t in tags} == {("py3", "none")}
    assert tags & set(sys_tags()), "pip on this machine would not install it"
    with zipfile.ZipFile(wheel) as archive:
        metadata = archive.read("slingctl-0.1.0.dist-info/WHEEL").decode()
    assert {line.split("-")[-1] for line in metadata.splitlines()
            if line.startswith("Tag:")} == PLATFORM_TAGS


def test_wheel_holds_both_fmus_with_every_platform_and_the_loops(wheel, tmp_path):
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
        for fmu, folders in FMU_PLATFORMS.items():
            archive.extract(f"slingctl/_built/{fmu}", tmp_path)
            with zipfile.ZipFile(tmp_path / "slingctl" / "_built" / fmu) as inner:
                assert {n.split("/")[1] for n in inner.namelist()
                        if n.startswith("binaries/")} == folders
    native = {n.removeprefix("slingctl/_built/native/") for n in names
              if n.startswith("slingctl/_built/native/")}
    assert LOOPS <= native  # and any other native library, for the same five platforms
    assert {(n.split("/")[0], Path(n).suffix) for n in native} == \
        {(n.split("/")[0], Path(n).suffix) for n in LOOPS}


def test_installed_package_finds_its_own_fmus(installed, tmp_path):
    result = run_installed(installed, tmp_path, "-c", "import slingctl; print(slingctl.__file__); "
                           "print(slingctl.fmu_path()); print(slingctl.fmu_path('3'))")
    assert result.returncode == 0, result.stderr
    module, fmi2, fmi3 = map(Path, result.stdout.split())
    assert module == installed / "slingctl" / "__init__.py"
    assert fmi2 == installed / "slingctl" / "_built" / "SlingshotWeb.fmu" and fmi2.is_file()
    assert fmi3 == installed / "slingctl" / "_built" / "SlingshotWeb3.fmu" and fmi3.is_file()


def test_fmu_export_copies_both_with_their_platforms(installed, tmp_path):
    result = run_installed(installed, tmp_path, "-m", "slingctl", "fmu", "export", "out")
    assert result.returncode == 0, result.stderr
    assert result.stdout.count("\n") == 1
    assert "(FMI 2.0: aarch64-linux, darwin64, linux64, win64)" in result.stdout
    assert ("(FMI 3.0: aarch64-darwin, aarch64-linux, x86_64-darwin, x86_64-linux, "
            "x86_64-windows)") in result.stdout
    for name in FMU_PLATFORMS:
        assert (tmp_path / "out" / name).read_bytes() == \
            (installed / "slingctl" / "_built" / name).read_bytes()
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(FMU_PLATFORMS)


def test_launch_and_report_from_an_empty_folder(installed, tmp_path):
    """The installed slingctl runs from a folder with nothing in it (no build/, no checkout)."""
    launch = run_installed(installed, tmp_path, "-m", "slingctl", "launch", "--preset", "sim2",
                           "-o", "sim2.csv")
    assert launch.returncode == 0, launch.stderr
    assert "warning" not in launch.stderr  # the native loop was found
    data = np.genfromtxt(tmp_path / "sim2.csv", delimiter=",", names=True)
    assert (data["positiony"].max() - data["positiony"][0]) * 1e3 == pytest.approx(14.81, abs=0.01)
    # no checkout, so no shared field recording beside it: the report says so and leaves out
    # the comparison; with --field it has it
    report = run_installed(installed, tmp_path, "-m", "slingctl", "report")
    assert report.returncode == 0, report.stderr
    assert ("note: the field recording TCR71A_kinematics.csv is not shipped with slingctl"
            in report.stderr) and str(installed) not in report.stderr
    for name in ("report.html", "report.md", "report.json"):
        assert (tmp_path / "report" / name).stat().st_size > 1000
    data = json.loads((tmp_path / "report" / "report.json").read_text())
    assert data["field"] is None and data["table2"] is None
    assert data["launch"]["fmu"] == str(installed / "slingctl" / "_built" / "SlingshotWeb.fmu")
    assert data["model"]["metrics"]["interpolated"]["peak"] * 1e3 == pytest.approx(15.07, abs=0.01)
    compared = run_installed(installed, tmp_path, "-m", "slingctl", "report", "--field",
                             str(FIELD), "-o", "compared")
    assert compared.returncode == 0, compared.stderr
    data = json.loads((tmp_path / "compared" / "report.json").read_text())
    assert data["field"]["frames"] > 10 and data["table2"] is not None


@pytest.mark.parametrize("command", [["table2"], ["analysis", "fig45", "--quick"],
                                     ["analysis", "fit", "--quick"]], ids=" ".join)
def test_a_command_needing_the_recording_says_it_is_not_shipped(installed, tmp_path, command):
    """One line naming what is missing and how to pass it, no path inside the installed
    package (tests/test_no_checkout.py checks every such command in a simulated install)."""
    result = run_installed(installed, tmp_path, "-m", "slingctl", *command)
    assert result.returncode == 2
    assert result.stderr == (f"slingctl {command[0]}: error: the field recording "
                             "TCR71A_kinematics.csv is not shipped with slingctl (a project "
                             "checkout reads it from ../shared/data/): pass a recording with "
                             "--field PATH\n")


def test_without_the_native_loop_a_launch_warns_once_and_works(installed, tmp_path):
    site = tmp_path / "site"
    shutil.copytree(installed, site)
    shutil.rmtree(site / "slingctl" / "_built" / "native")
    work = tmp_path / "work"
    work.mkdir()
    result = run_installed(site, work, "-m", "slingctl", "launch", "--preset", "sim2", "-o",
                           "sim2.csv")
    assert result.returncode == 0, result.stderr
    warnings = [line for line in result.stderr.splitlines() if "warning" in line]
    assert warnings == [WARNING]
    data = np.genfromtxt(work / "sim2.csv", delimiter=",", names=True)
    assert (data["positiony"].max() - data["positiony"][0]) * 1e3 == pytest.approx(14.81, abs=0.01)


def test_fmu_command_in_the_checkout_and_its_bad_input(fmu_paths, tmp_path):
    """`slingctl fmu path` names the checkout's build/ FMUs; exporting onto a file is one line
    on stderr, exit status 2, and nothing written."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    paths = subprocess.run([sys.executable, "-m", "slingctl", "fmu", "path"], cwd=tmp_path,
                           env=env, capture_output=True, text=True)
    assert paths.returncode == 0, paths.stderr
    assert paths.stdout.split() == [str(ROOT / "build" / "SlingshotWeb.fmu"),
                                    str(ROOT / "build" / "SlingshotWeb3.fmu")]
    (tmp_path / "taken").write_text("a file")
    export = subprocess.run([sys.executable, "-m", "slingctl", "fmu", "export", "taken"],
                            cwd=tmp_path, env=env, capture_output=True, text=True)
    assert export.returncode == 2
    assert export.stderr == "slingctl fmu: error: cannot export into taken: it is not a folder\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]


@pytest.mark.parametrize("version", ["2", "3"])
def test_python_loop_gives_the_native_loops_trajectory(fmu_paths, monkeypatch, caplog, version):
    """The fallback steps exactly as csloop.c does: the same FMU calls, bit-identical samples
    (Real and Boolean outputs), after one warning record."""
    from slingctl import Simulator, simulator
    with Simulator(fmi_version=version) as sim:
        native = sim.launch(preset="sim2")
    monkeypatch.setattr(simulator, "native_library", lambda name: None)
    simulator._grid_loops.cache_clear()
    try:
        with caplog.at_level("WARNING", logger="slingctl"):
            with Simulator(fmi_version=version) as sim:
                fallback = sim.launch(preset="sim2")
                assert isinstance(next(iter(sim._loops.values())), simulator.PythonLoop)
    finally:
        simulator._grid_loops.cache_clear()
    assert [r.getMessage() for r in caplog.records if r.name == "slingctl"] == [WARNING]
    assert native.names == fallback.names and len(native.names) > 20
    for name in native.names:
        np.testing.assert_array_equal(fallback.values[name], native.values[name])
