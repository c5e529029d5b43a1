"""The five platforms the FMUs are built for, their FMI folder names and compiler targets.

FMI 3.0 names every platform folder by a tuple ``<arch>-<os>``. FMI 2.0.4 names only
``win64``, ``linux64`` and ``darwin64`` (and the 32-bit ones); for a platform it does not name
(aarch64 Linux) the folder is the FMI 3 tuple, as the Reference-FMUs do, and ``darwin64`` holds
a universal Mach-O with both macOS architectures, because FMI 2 importers on Apple silicon (fmpy
among them) look for ``binaries/darwin64``.

The host's platform comes from fmpy's platform detection (``fmpy.platform_tuple``,
``fmpy.sharedLibraryExtension``), the same detection that decides where fmpy loads a binary from.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Platform:
    """One target platform.

    Attributes
    ----------
    name : str
        The FMI 3.0 platform tuple, e.g. ``"x86_64-windows"``; also the folder name of the
        stepping-loop library in slingctl's package data.
    fmi2_folder : str
        The FMI 2.0 ``binaries/`` folder.
    zig_target : str
        The ``zig cc -target`` triple, with the oldest C library / OS version supported.
    suffix : str
        The shared-library file suffix.
    wheel_tag : str
        The wheel platform tag a binary for this platform runs on.
    """

    name: str
    fmi2_folder: str
    zig_target: str
    suffix: str
    wheel_tag: str

    @property
    def is_darwin(self) -> bool:
        """True for the macOS platforms (combined into one universal binary for FMI 2)."""
        return self.name.endswith("-darwin")


PLATFORMS = {p.name: p for p in [
    # glibc 2.17 is the manylinux2014 baseline (RHEL 7); both Linux builds link against it
    Platform("x86_64-linux", "linux64", "x86_64-linux-gnu.2.17", ".so", "manylinux2014_x86_64"),
    Platform("aarch64-linux", "aarch64-linux", "aarch64-linux-gnu.2.17", ".so",
             "manylinux2014_aarch64"),
    Platform("x86_64-windows", "win64", "x86_64-windows-gnu", ".dll", "win_amd64"),
    Platform("x86_64-darwin", "darwin64", "x86_64-macos.10.13", ".dylib", "macosx_10_13_x86_64"),
    Platform("aarch64-darwin", "darwin64", "aarch64-macos.11.0", ".dylib", "macosx_11_0_arm64"),
]}

#: FMI major version of each version string build_fmu.py uses
FMI_MAJOR = {"2.0": 2, "3.0": 3}


def host_platform() -> Platform:
    """The platform this Python runs on, by fmpy's detection.

    Raises
    ------
    KeyError
        If fmpy detects a platform that is not one of the five (e.g. 32-bit Windows).
    """
    import fmpy
    return PLATFORMS[fmpy.platform_tuple]


def binary_folder(platform: Platform, fmi_version: str) -> str:
    """The folder under ``binaries/`` for `platform` in an FMU of `fmi_version` ("2.0"/"3.0")."""
    return platform.fmi2_folder if FMI_MAJOR[fmi_version] == 2 else platform.name


def select(spec: str) -> list[Platform]:
    """Platforms named by a ``--platforms`` value.

    Parameters
    ----------
    spec : str
        ``"all"``, or a comma-separated list of FMI 3 platform tuples.

    Raises
    ------
    ValueError
        For a name that is not a platform, with the valid names in the message.
    """
    if spec == "all":
        return list(PLATFORMS.values())
    names = [n.strip() for n in spec.split(",") if n.strip()]
    unknown = [n for n in names if n not in PLATFORMS]
    if unknown or not names:
        raise ValueError(f"unknown platform {', '.join(unknown) or repr(spec)}: choose 'host', "
                         f"'all' or a comma-separated list of {', '.join(PLATFORMS)}")
    return [PLATFORMS[n] for n in dict.fromkeys(names)]
