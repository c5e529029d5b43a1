"""An FMU's ``binaries/`` folder for every requested platform, compiled in parallel."""

from __future__ import annotations

import os
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from .platforms import binary_folder
from .toolchain import Compiler, compile_library
from .universal import universal_binary


def compile_all(compilers: list[Compiler], sources: Path, names: list[str],
                include_dirs: list[Path], outputs: list[Path], sanitize: bool) -> list[Path]:
    """Compile the same sources with each compiler into the matching path of `outputs`."""
    workers = max(1, min(len(compilers), os.cpu_count() or 1))
    with ThreadPoolExecutor(workers) as pool:
        jobs = [pool.submit(compile_library, compiler, sources, names, include_dirs, output,
                            sanitize) for compiler, output in zip(compilers, outputs)]
        return [job.result() for job in jobs]


def build_binaries(compilers: list[Compiler], sources: Path, names: list[str],
                   include_dirs: list[Path], fmu_folder: Path, identifier: str,
                   fmi_version: str, sanitize: bool = False) -> list[str]:
    """Compile the FMU library for each compiler's platform into ``fmu_folder/binaries/``.

    Parameters
    ----------
    compilers : list of Compiler
        One per platform.
    sources, names, include_dirs
        The staged C sources and the FMI headers' folder.
    fmu_folder : Path
        The unzipped FMU being assembled.
    identifier : str
        The model identifier (the library's file name without suffix).
    fmi_version : {"2.0", "3.0"}
        Selects the platform folder names; for FMI 2 the macOS libraries of both architectures
        become one universal binary in ``darwin64``.

    Returns
    -------
    list of str
        The ``binaries/`` folder names written.
    """
    with tempfile.TemporaryDirectory(prefix="slingshot-bin-") as scratch:
        thin = [Path(scratch) / c.platform.name / f"{identifier}{c.platform.suffix}"
                for c in compilers]
        compile_all(compilers, sources, names, include_dirs, thin, sanitize)
        grouped: dict[str, list[Path]] = {}
        for compiler, library in zip(compilers, thin):
            grouped.setdefault(binary_folder(compiler.platform, fmi_version), []).append(library)
        for folder, libraries in grouped.items():
            target = fmu_folder / "binaries" / folder / libraries[0].name
            target.parent.mkdir(parents=True, exist_ok=True)
            images = [path.read_bytes() for path in libraries]
            target.write_bytes(images[0] if len(images) == 1 else universal_binary(images))
    return sorted(grouped)
