"""C compilers for the host and for the five cross targets, and compiling one shared library.

The host build uses the system compiler (``$CC`` or ``cc``): quick, and what a developer has.
Every named platform is built with ``zig cc`` from the ``ziglang`` package (PyPI): one compiler
for Linux (against glibc 2.17), Windows (MinGW-w64 with the UCRT) and macOS (no SDK needed), so
the cross builds need nothing outside the Python requirements.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from .platforms import Platform, host_platform

CFLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-fPIC", "-fvisibility=hidden"]
SANITIZE_FLAGS = ["-O1", "-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
                  "-fno-sanitize-recover=undefined"]
CROSS_FLAGS = ["-s"]  # strip: the FMU carries the sources for anyone who wants to debug


class BuildError(Exception):
    """A problem the user can fix (missing compiler, missing fmpy, compile error)."""


@dataclass(frozen=True)
class Compiler:
    """A C compiler command that builds shared libraries for one platform."""

    command: tuple[str, ...]
    platform: Platform
    cross: bool

    @property
    def name(self) -> str:
        """What to call the compiler in messages."""
        return f"zig cc -target {self.platform.zig_target}" if self.cross else self.command[0]


def host_compiler() -> Compiler:
    """The system C compiler (``$CC`` or ``cc``) for the host platform."""
    cc = os.environ.get("CC", "cc")
    if shutil.which(cc) is None:
        raise BuildError(f"no C compiler found ('{cc}'): install one (e.g. `apt-get install gcc`) "
                         "or set CC")
    return Compiler((cc,), host_platform(), cross=False)


def zig_compiler(platform: Platform) -> Compiler:
    """``zig cc`` from the ziglang package, targeting `platform`."""
    if importlib.util.find_spec("ziglang") is None:
        raise BuildError(f"building for {platform.name} needs the ziglang package: "
                         "`pip install ziglang`")
    return Compiler((sys.executable, "-m", "ziglang", "cc", "-target", platform.zig_target),
                    platform, cross=True)


def compile_library(compiler: Compiler, sources: Path, names: list[str],
                    include_dirs: list[Path], output: Path, sanitize: bool = False) -> Path:
    """Compile C sources into one shared library.

    The compiler writes into a scratch folder (zig leaves an import library and a PDB beside a
    DLL); only the library itself is copied to `output`.

    Parameters
    ----------
    compiler : Compiler
        From `host_compiler` or `zig_compiler`.
    sources : Path
        Folder of the C files `names` (also on the include path).
    include_dirs : list of Path
        Further include folders (the FMI headers).
    output : Path
        The library to write.
    sanitize : bool
        Compile with AddressSanitizer and UBSan (host compiler only).
    """
    if sanitize and compiler.cross:
        raise BuildError("--sanitize works only for the host build")
    flags = CFLAGS + (SANITIZE_FLAGS if sanitize else []) + (CROSS_FLAGS if compiler.cross else [])
    if compiler.platform.is_darwin:  # not the scratch folder's path as the library's own name
        flags = flags + [f"-Wl,-install_name,@rpath/{output.name}"]
    output.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="slingshot-cc-") as scratch:
        library = Path(scratch) / output.name
        command = [*compiler.command, *flags, "-shared", *[f"-I{d}" for d in include_dirs],
                   f"-I{sources}", *[str(sources / n) for n in names], "-o", str(library), "-lm"]
        result = subprocess.run(command, capture_output=True, text=True, cwd=scratch)
        if result.returncode != 0:
            raise BuildError(f"compiling {output.name} for {compiler.platform.name} with "
                             f"{compiler.name} failed:\n{' '.join(command)}\n{result.stderr}")
        shutil.copyfile(library, output)
    return output
