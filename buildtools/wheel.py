"""setuptools commands that put the FMUs and native stepping loops into the wheel.

``build_py`` runs ``build_fmu.py --platforms all`` into ``slingctl/_built/`` of the build tree,
so a wheel (``python -m build``, ``pip install .``) carries both FMUs with the binaries of all
five platforms and slingctl's stepping loop for each. One wheel serves them all, as fmpy's does:
the FMU inside has to hold every platform anyway (it is the file a user exports to another
tool), so per-platform wheels would differ only in a loop library of a few kB. Its tag lists
exactly those five platforms (``py3-none-manylinux2014_x86_64.manylinux2014_aarch64.win_amd64.
macosx_10_13_x86_64.macosx_11_0_arm64``): pip installs it there and nowhere else. Editable
installs skip the build; slingctl then finds ``build/`` of the checkout.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from setuptools.command.bdist_wheel import bdist_wheel
from setuptools.command.build_py import build_py

from .platforms import PLATFORMS

ROOT = Path(__file__).resolve().parent.parent


class BuildPyWithFMUs(build_py):
    """build_py that also builds the FMUs and loops of every platform into the package."""

    def run(self) -> None:
        super().run()
        if self.editable_mode:
            return
        target = Path(self.build_lib) / "slingctl" / "_built"
        command = [sys.executable, str(ROOT / "build_fmu.py"), "--platforms", "all",
                   "--build-dir", str(target)]
        if subprocess.run(command, cwd=ROOT).returncode != 0:
            raise SystemExit("building the FMUs for the wheel failed (see the message above)")


class AllPlatformsWheel(bdist_wheel):
    """A wheel tagged for exactly the five platforms it has native libraries for (loaded with
    ctypes, not Python extension modules: any Python 3, no ABI tag, installed in purelib)."""

    def get_tag(self) -> tuple[str, str, str]:
        return "py3", "none", ".".join(p.wheel_tag for p in PLATFORMS.values())


COMMANDS = {"build_py": BuildPyWithFMUs, "bdist_wheel": AllPlatformsWheel}
