"""The FMUs' foreign binaries executed: the Windows DLL under wine and the aarch64 Linux library
under qemu-aarch64, each through tests/fmi_master.c built for that platform. Simulations 1 and 2
in Co-Simulation and a Model Exchange smoke run, FMI 2 and FMI 3, must give the trajectory the
x86_64 Linux binary of the same FMU gives (to 1e-12 m); slingctl's stepping loop for Windows
and aarch64 runs there too, handed the foreign FMU's own functions.
"""

from __future__ import annotations

import numpy as np
import pytest

from platform_tools import (AARCH64_SYSROOT, MasterRun, build_master, require, run_master,
                            unzip, wine_environment, windows_path)
from slingctl import Simulator

TOLERANCE_M = 1e-12
OUTPUTS = ["position.x", "position.y"]
PRESETS = {"sim1": {}, "sim2": {"release.x0": -1.8e-3}}  # MODEL.md section 6
FMUS = {2: "SlingshotWeb.fmu", 3: "SlingshotWeb3.fmu"}
FOLDERS = {  # (FMI version, platform): binaries/ folder
    (2, "x86_64-linux"): "linux64", (3, "x86_64-linux"): "x86_64-linux",
    (2, "x86_64-windows"): "win64", (3, "x86_64-windows"): "x86_64-windows",
    (2, "aarch64-linux"): "aarch64-linux", (3, "aarch64-linux"): "aarch64-linux",
}
SUFFIX = {"x86_64-linux": ".so", "aarch64-linux": ".so", "x86_64-windows": ".dll"}
CASES = [("cs", "sim1"), ("cs", "sim2"), ("me", "sim2"), ("loop", "sim2")]
STOP = {"cs": 0.2, "loop": 0.2, "me": 0.05}       # s
STEP = {"cs": 1e-4, "loop": 1e-4, "me": 1e-3}     # s between output rows
EULER_SUBSTEPS = "100"                            # ME: forward Euler at 10 us


@pytest.fixture(scope="module")
def unzipped(all_platforms_build, tmp_path_factory):
    folder = tmp_path_factory.mktemp("unzipped")
    return {version: unzip(all_platforms_build / name, folder) for version, name in FMUS.items()}


@pytest.fixture(scope="module")
def runners(tmp_path_factory):
    """Command prefixes that run the master on each platform (checking the emulators first)."""
    folder = tmp_path_factory.mktemp("masters")
    require("wine")
    require("qemu-aarch64")
    assert (AARCH64_SYSROOT / "lib" / "ld-linux-aarch64.so.1").exists(), \
        "the aarch64 C library is missing: install the Debian package libc6-arm64-cross"
    return {
        "x86_64-linux": ([str(build_master("host", folder / "host"))], None, str),
        "x86_64-windows": (["wine", str(build_master("x86_64-windows", folder / "win"))],
                           wine_environment(), windows_path),
        "aarch64-linux": (["qemu-aarch64", "-L", str(AARCH64_SYSROOT),
                           str(build_master("aarch64-linux", folder / "a64"))], None, str),
    }


def _run(runners, unzipped, build, platform, version, mode, preset):
    prefix, env, path = runners[platform]
    fmu = unzipped[version]
    library = fmu / "binaries" / FOLDERS[(version, platform)] / f"SlingshotWeb{SUFFIX[platform]}"
    extra = {"cs": "-", "me": EULER_SUBSTEPS,
             "loop": path(build / "native" / platform / f"slingctl_csloop{SUFFIX[platform]}")}[mode]
    run = MasterRun(build / FMUS[version], PRESETS[preset], OUTPUTS)
    return run_master(prefix + run.arguments(mode, path(library), STOP[mode], STEP[mode], extra),
                      env)


@pytest.fixture(scope="module")
def linux_runs(runners, unzipped, all_platforms_build):
    """The x86_64 Linux trajectories every emulated run is compared with."""
    return {(v, mode, preset): _run(runners, unzipped, all_platforms_build, "x86_64-linux", v,
                                    mode, preset)
            for v in FMUS for mode, preset in CASES}


@pytest.mark.parametrize("version", [2, 3])
def test_master_on_linux_reproduces_slingctl(linux_runs, all_platforms_build, version):
    """The C master's co-simulation equals slingctl's run of the same FMU (so the reference the
    emulated runs are held to is the real thing)."""
    for preset, values in PRESETS.items():
        rows = linux_runs[(version, "cs", preset)]
        with Simulator(all_platforms_build / FMUS[version]) as sim:
            trajectory = sim.launch(overrides=values, stop_time=0.2, output_interval=1e-4,
                                    outputs=OUTPUTS)
        assert rows.shape == (2001, 3)
        np.testing.assert_allclose(rows[:, 0], trajectory.time, rtol=0, atol=1e-15)
        for column, name in enumerate(OUTPUTS, start=1):
            assert np.max(np.abs(rows[:, column] - trajectory.values[name])) <= TOLERANCE_M


@pytest.mark.parametrize("mode,preset", CASES)
@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("platform", ["x86_64-windows", "aarch64-linux"])
def test_foreign_binary_matches_linux(runners, unzipped, all_platforms_build, linux_runs,
                                      platform, version, mode, preset):
    """Windows under wine and aarch64 under qemu: every sample of position.x and position.y
    within 1e-12 m of the x86_64 Linux binary's (mode "loop": slingctl's native stepping loop
    of that platform drives the step)."""
    rows = _run(runners, unzipped, all_platforms_build, platform, version, mode, preset)
    reference = linux_runs[(version, mode, preset)]
    assert rows.shape == reference.shape and rows.shape[0] == round(STOP[mode] / STEP[mode]) + 1
    assert np.all(np.isfinite(rows))
    np.testing.assert_array_equal(rows[:, 0], reference[:, 0])
    assert np.max(np.abs(rows[:, 1:] - reference[:, 1:])) <= TOLERANCE_M
    # the launch really happened: the spider went up by more than 10 mm from y0 = -12 mm
    assert rows[:, 2].max() - rows[0, 2] > 10e-3
