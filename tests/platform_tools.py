"""Helpers of the cross-platform tests: the foreign tools (wine, qemu, llvm), the FMI master of
tests/fmi_master.c built for each platform, and running it under emulation.

A missing tool fails the test with the Debian package to install (`.ci/install_tools.sh` installs
them all); nothing here skips.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description

ROOT = Path(__file__).resolve().parents[1]
MASTER_SOURCE = ROOT / "tests" / "fmi_master.c"
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"
AARCH64_SYSROOT = Path("/usr/aarch64-linux-gnu")
ZIG_TARGETS = {"x86_64-windows": "x86_64-windows-gnu", "aarch64-linux": "aarch64-linux-gnu.2.17"}
TOOLS = {  # command: Debian package
    "wine": "wine64", "qemu-aarch64": "qemu-user", "llvm-nm": "llvm", "llvm-objdump": "llvm",
    "llvm-readelf": "llvm",
}


def require(command: str) -> str:
    """The path of `command`; fails the test (never skips) naming the package if it is absent."""
    path = shutil.which(command)
    if path is None:
        pytest.fail(f"{command} is not installed: install the Debian package {TOOLS[command]} "
                    "(bash .ci/install_tools.sh does)", pytrace=False)
    return path


def tool_output(*command: str) -> str:
    """stdout of a tool run (its failure fails the test with its stderr)."""
    result = subprocess.run([require(command[0]), *command[1:]], capture_output=True, text=True)
    assert result.returncode == 0, f"{' '.join(command)} failed:\n{result.stderr}"
    return result.stdout


def wine_environment() -> dict[str, str]:
    """Environment for wine: a prefix in the user's cache (created on first use, ~30 s), never
    in the checkout, and no debug chatter."""
    cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    prefix = Path(os.environ.get("SLINGSHOT_WINEPREFIX", cache / "slingshot-web" / "wine"))
    prefix.parent.mkdir(parents=True, exist_ok=True)
    return {**os.environ, "WINEPREFIX": str(prefix), "WINEDEBUG": "-all", "WINEARCH": "win64"}


def windows_path(path: Path) -> str:
    """A Linux path as wine sees it (drive Z: is /)."""
    return "Z:" + str(Path(path).resolve()).replace("/", "\\")


def build_master(platform: str, folder: Path) -> Path:
    """Compile tests/fmi_master.c for "host", "x86_64-windows" or "aarch64-linux"."""
    folder.mkdir(parents=True, exist_ok=True)
    flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{FMI_HEADERS}"]
    if platform == "host":
        output = folder / "fmi_master"
        command = [os.environ.get("CC", "cc"), *flags, str(MASTER_SOURCE), "-o", str(output),
                   "-ldl"]
    else:
        output = folder / ("fmi_master.exe" if "windows" in platform else "fmi_master")
        command = [sys.executable, "-m", "ziglang", "cc", "-target", ZIG_TARGETS[platform],
                   *flags, str(MASTER_SOURCE), "-o", str(output)]
        command += [] if "windows" in platform else ["-ldl"]
    result = subprocess.run(command, capture_output=True, text=True, cwd=folder)
    assert result.returncode == 0, f"building the FMI master failed:\n{result.stderr}"
    return output


def unzip(fmu: Path, folder: Path) -> Path:
    """Extract an FMU into folder/<fmu name>/."""
    target = folder / fmu.stem
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(target)
    return target


class MasterRun:
    """Arguments for one run of the FMI master on one FMU."""

    def __init__(self, fmu: Path, values: dict, outputs: list[str]) -> None:
        md = read_model_description(str(fmu))
        self.version = md.fmiVersion[0]
        self.token = md.guid if self.version == "2" else md.instantiationToken
        self.states = len(md.derivatives)
        by_name = {v.name: v for v in md.modelVariables}
        self.outputs = ",".join(str(by_name[n].valueReference) for n in outputs)
        kinds = {"Real": "r", "Float64": "r", "Integer": "i", "Int32": "i", "Boolean": "b"}
        self.settings = [f"{kinds[by_name[n].type]}:{by_name[n].valueReference}={float(v)!r}"
                         for n, v in values.items()]

    def arguments(self, mode: str, library: str, stop: float, step: float, extra: str) -> list[str]:
        """The master's command line after the executable."""
        if mode == "me":
            extra = f"{self.states}:{extra}"
        return [self.version, mode, library, self.token, repr(stop), repr(step), self.outputs,
                extra, *self.settings]


def run_master(command: list[str], env: dict | None = None) -> np.ndarray:
    """Run the master; returns its rows (time, outputs...) as an array."""
    result = subprocess.run(command, capture_output=True, text=True, env=env, timeout=600)
    assert result.returncode == 0, (f"{' '.join(command[:3])} ... failed ({result.returncode}):\n"
                                    f"{result.stderr[-2000:]}")
    rows = [line.split() for line in result.stdout.splitlines() if line.strip()]
    return np.array(rows, dtype=float)
