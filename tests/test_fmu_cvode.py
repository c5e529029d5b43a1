"""Model Exchange under CVODE's root finding (issue 24.1), both FMI versions.

tests/cvode_me_master.c drives the ME interface with SUNDIALS CVODE (Debian's libsundials-dev,
installed by .ci/install_tools.sh): BDF, the event indicators as root functions, and no
reinitialisation after a state event (as fmusim does). fmpy's CVode solver reinitialises CVODE
after every event, which hides an indicator that is exactly 0 at two nearby states: CVODE then
stops with "Root found at and very near t". The stretch l - L of a line cancelled to exactly 0
over whole stretches of states near the rest length (steps of ~7e-18 m); the FMU now computes it
as (l^2 - L^2)/(l + L).

Every (tolerance, output interval) pair of the grid must reach the stop time, see as many state
events as the co-simulation solver finds switches, and end where the co-simulation FMU ends.
"""

from __future__ import annotations

import os
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from slingctl.batch import BatchLauncher

ROOT = Path(__file__).resolve().parents[1]
MASTER = ROOT / "tests" / "cvode_me_master.c"
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"
TOLERANCES = (1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10)
INTERVALS = (1e-4, 2e-4, 5e-4, 1e-3)
STOP = 0.2
Y0 = -0.012
SUNDIALS = ["-lsundials_cvode", "-lsundials_nvecserial", "-lsundials_sunmatrixdense",
            "-lsundials_sunlinsoldense"]


@pytest.fixture(scope="module")
def master(tmp_path_factory) -> Path:
    """tests/cvode_me_master.c compiled against the system's SUNDIALS."""
    if not Path("/usr/include/cvode/cvode.h").exists():
        pytest.fail("SUNDIALS CVODE is not installed: install the Debian package "
                    "libsundials-dev (bash .ci/install_tools.sh does)", pytrace=False)
    output = tmp_path_factory.mktemp("cvode") / "cvode_me_master"
    command = [os.environ.get("CC", "cc"), "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror",
               "-D_POSIX_C_SOURCE=200809L", f"-I{FMI_HEADERS}", str(MASTER), "-o", str(output),
               *SUNDIALS, "-ldl", "-lm"]
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, f"building the CVODE master failed:\n{result.stderr}"
    return output


def binary(fmu: Path, folder: Path) -> tuple[Path, object]:
    """The FMU's host binary, extracted into folder, and its model description."""
    md = read_model_description(str(fmu))
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    platform = "linux64" if md.fmiVersion == "2.0" else "x86_64-linux"
    return folder / "binaries" / platform / f"{md.modelExchange.modelIdentifier}.so", md


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_under_cvode_root_finding_reaches_the_stop_time(master, fmu_paths,
                                                                       tmp_path, version):
    library, md = binary(fmu_paths[version], tmp_path)
    token = md.guid if version == 2 else md.instantiationToken
    result = subprocess.run(
        [str(master), str(version), str(library), token, str(md.numberOfContinuousStates),
         str(md.numberOfEventIndicators), repr(STOP), ",".join(map(repr, TOLERANCES)),
         ",".join(map(repr, INTERVALS))], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    runs = [line.split(maxsplit=6) for line in result.stdout.splitlines()]
    assert len(runs) == len(TOLERANCES) * len(INTERVALS), result.stdout
    failed = [" ".join(r) for r in runs if r[2] != "ok"]
    assert not failed, f"{len(failed)} of {len(runs)} runs stopped early:\n" + "\n".join(failed)

    # the independent references: the co-simulation FMU's end point and its solver's switches
    reference = simulate_fmu(str(fmu_paths[version]), stop_time=STOP, output_interval=STOP,
                             start_values={"solver.tolerance": 1e-12},
                             output=["position.y"])["position.y"][-1]
    numbers, messages = BatchLauncher(fmu_paths[2]).launch(
        ["solver.tolerance"], np.array([[1e-12]]), stop_time=STOP)
    assert messages == [""]
    switches = BatchLauncher.events(numbers[0])["switches"]
    for tolerance, interval, _, reached, y, events, *_ in runs:
        assert float(reached) == pytest.approx(STOP, abs=1e-12)
        assert int(events) == switches, (tolerance, interval)
        # BDF's global error, with room: 100 times the tolerance of the launch height
        assert abs(float(y) - reference) <= 100 * float(tolerance) * abs(Y0), (tolerance,
                                                                                 interval, y)
