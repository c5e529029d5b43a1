"""Shared pytest fixtures."""

import subprocess
import sys
import tempfile
from pathlib import Path

import fmpy
import pytest
from hypothesis import settings
from hypothesis.configuration import set_hypothesis_home_dir

# tests write nothing into the checkout: hypothesis keeps no example database, and its other
# files (constants, patches of failing examples) go to the temporary folder
settings.register_profile("slingctl", database=None)
settings.load_profile("slingctl")
set_hypothesis_home_dir(Path(tempfile.gettempdir()) / "slingctl-hypothesis")

ROOT = Path(__file__).resolve().parents[1]
FMU_PATHS = {2: ROOT / "build" / "SlingshotWeb.fmu", 3: ROOT / "build" / "SlingshotWeb3.fmu"}
HOST_LOOP = f"native/{fmpy.platform_tuple}/slingctl_csloop{fmpy.sharedLibraryExtension}"
BUILD_OUTPUTS = [*FMU_PATHS.values(), ROOT / "build" / HOST_LOOP,
                 ROOT / "build" / HOST_LOOP.replace("slingctl_csloop", "slingctl_batch")]
BUILD_OUTPUTS += [ROOT / "build" / "SlingshotController.fmu", ROOT / "build" / "SlingshotController3.fmu"]
BUILD_INPUTS = [ROOT / "fmu_src", ROOT / "buildtools", ROOT / "slingctl" / "native"]
BUILD_INPUTS.append(ROOT / "fmu_src" / "controller")


def _fmus_are_stale():
    """True if a build output is missing or older than a source of build_fmu.py."""
    if not all(path.exists() for path in BUILD_OUTPUTS):
        return True
    sources = [path for folder in BUILD_INPUTS for path in folder.iterdir() if path.is_file()]
    sources.append(ROOT / "build_fmu.py")
    newest = max(path.stat().st_mtime for path in sources if path.exists())
    return any(path.stat().st_mtime < newest for path in BUILD_OUTPUTS)


@pytest.fixture(scope="session")
def fmu_paths():
    """Paths of the FMI 2.0 and FMI 3.0 FMUs keyed by FMI major version, built if stale
    (with slingctl's stepping loop)."""
    if _fmus_are_stale():
        subprocess.run([sys.executable, "build_fmu.py"], cwd=ROOT, check=True)
    assert not _fmus_are_stale(), "build_fmu.py did not produce up-to-date FMUs"
    return FMU_PATHS


@pytest.fixture(scope="session")
def all_platforms_build(tmp_path_factory):
    """`build_fmu.py --platforms all` into a temporary folder: the FMUs with all five platforms'
    binaries and build/native/<platform>/ stepping loops (for tests/test_platforms_*.py)."""
    folder = tmp_path_factory.mktemp("all-platforms")
    subprocess.run([sys.executable, "build_fmu.py", "--platforms", "all", "--build-dir",
                    str(folder)], cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    return folder
