"""Where slingctl's FMUs and native libraries are: the installed package first, then build/.

A wheel carries them in ``slingctl/_built/`` (laid out as build_fmu.py lays out ``build/``); in
a development checkout they are in ``build/`` beside ``build_fmu.py``. Native libraries sit in
``native/<platform>/`` with the platform tuple and library suffix of fmpy's platform detection,
so the same lookup finds the Windows DLL on Windows and the dylib on macOS.
"""

from __future__ import annotations

from pathlib import Path

import fmpy

from .errors import SlingctlError

PACKAGE_DATA = Path(__file__).resolve().parent / "_built"
CHECKOUT = Path(__file__).resolve().parent.parent
FMU_FILES = {"2": "SlingshotWeb.fmu", "3": "SlingshotWeb3.fmu"}
#: How an --fmu option names its default: the FMU :func:`fmu_path` finds, wherever that is.
FMU_HELP = ("FMU to run (default: slingctl's own, FMI 2 unless --fmi-version 3; `slingctl fmu "
            "path` prints where it is)")
FMI_VERSION_HELP = "which of slingctl's FMUs to run when --fmu is not given (default: 2)"


def search_folders() -> list[Path]:
    """The folders searched, in order: package data, then build/ if this is a checkout."""
    folders = [PACKAGE_DATA]
    if (CHECKOUT / "build_fmu.py").exists():
        folders.append(CHECKOUT / "build")
    return folders


def fmu_path(fmi_version: str = "2") -> Path:
    """The slingshot-web FMU for FMI version "2" or "3", to run here or open in another tool.

    Parameters
    ----------
    fmi_version : {"2", "3"}
        The FMI version of the FMU.

    Returns
    -------
    pathlib.Path
        The FMU file, from the installed package or a checkout's ``build/``.

    Raises
    ------
    SlingctlError
        For another version, or when neither the package nor a checkout's build/ has the FMU.

    Examples
    --------
    >>> import slingctl
    >>> slingctl.fmu_path("3").name                               # doctest: +SKIP
    'SlingshotWeb3.fmu'
    """
    fmi_version = str(fmi_version)
    if fmi_version not in FMU_FILES:
        raise SlingctlError(f"FMI version must be 2 or 3, not {fmi_version!r}")
    for folder in search_folders():
        if (folder / FMU_FILES[fmi_version]).is_file():
            return folder / FMU_FILES[fmi_version]
    raise SlingctlError(f"FMU not found: no {FMU_FILES[fmi_version]} in "
                        f"{' or '.join(map(str, search_folders()))}. In a checkout build it with "
                        "`python build_fmu.py` (or pass the path of an existing FMU)")


def native_library(name: str) -> Path | None:
    """The native library `name` (no suffix) for this platform, or None if none was built.

    Parameters
    ----------
    name : str
        E.g. ``"slingctl_csloop"``.

    Returns
    -------
    pathlib.Path or None
        The shared library (``.so``, ``.dylib`` or ``.dll``) in the package or ``build/``.
    """
    for folder in search_folders():
        path = folder / "native" / fmpy.platform_tuple / f"{name}{fmpy.sharedLibraryExtension}"
        if path.is_file():
            return path
    return None
