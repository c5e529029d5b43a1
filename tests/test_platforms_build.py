"""`build_fmu.py --platforms all` as artefacts: every FMU holds the five platforms' binaries in the
folders FMI 2.0.4 / 3.0 name, fmpy validates them, the Linux libraries need glibc 2.17 at most,
and the libraries that cannot run here (macOS) are inspected: Mach-O architecture and minimum
macOS version, exports exactly the FMI functions, nothing undefined beyond libSystem. The same
for slingctl's stepping loops. Bad input: a missing cross toolchain and a failing compile leave
no FMU behind.
"""

from __future__ import annotations

import re
import sys
import zipfile
from pathlib import Path

import fmpy
import pytest
from fmpy.validation import validate_fmu

from platform_tools import FMI_HEADERS, ROOT, tool_output

sys.path.insert(0, str(ROOT))
import build_fmu  # noqa: E402  (the build script, run in-process for the bad-input tests)
from buildtools import toolchain  # noqa: E402

FMUS = {2: ["SlingshotWeb", "SlingshotController"], 3: ["SlingshotWeb3", "SlingshotController3"]}
FOLDERS = {2: {"linux64": ".so", "aarch64-linux": ".so", "win64": ".dll", "darwin64": ".dylib"},
           3: {"x86_64-linux": ".so", "aarch64-linux": ".so", "x86_64-windows": ".dll",
               "x86_64-darwin": ".dylib", "aarch64-darwin": ".dylib"}}
GLIBC_BASELINE = (2, 17)
MACHO = {"x86_64": ("X86_64", "10.13"), "arm64": ("ARM64", "11.0")}  # arch: cputype, min macOS
DARWIN = {"x86_64-darwin": "x86_64", "aarch64-darwin": "arm64"}
# symbols the Mach-O linker defines in every image it writes (not from our objects)
LINKER_IMAGE_SYMBOLS = {"__mh_dylib_header", "___dso_handle"}
LOOP_FUNCTIONS = {"slingctl_fmi2_grid", "slingctl_fmi3_grid"}
LOOPS = {"x86_64-linux": ".so", "aarch64-linux": ".so", "x86_64-windows": ".dll",
         "x86_64-darwin": ".dylib", "aarch64-darwin": ".dylib"}


def fmi_api(version: int) -> set[str]:
    """The FMI functions of a version, from the name macros of fmpy's fmiNFunctions.h."""
    header = (FMI_HEADERS / f"fmi{version}Functions.h").read_text()
    return set(re.findall(rf"#define\s+(fmi{version}\w+)\s+fmi{version}FullName\(", header))


@pytest.fixture(scope="module")
def libraries(all_platforms_build, tmp_path_factory):
    """Every FMU binary, extracted: {(fmu name, folder): path}."""
    folder = tmp_path_factory.mktemp("binaries")
    found = {}
    for names in FMUS.values():
        for name in names:
            with zipfile.ZipFile(all_platforms_build / f"{name}.fmu") as archive:
                for member in archive.namelist():
                    if member.startswith("binaries/"):
                        archive.extract(member, folder / name)
                        found[(name, member.split("/")[1])] = folder / name / member
    return found


def elf_exports(path: Path) -> set[str]:
    return set(tool_output("llvm-nm", "-D", "--defined-only", "--format=just-symbols",
                           str(path)).split())


def dll_exports(path: Path) -> set[str]:
    table = tool_output("llvm-objdump", "-p", str(path)).split("Export Table:")[1]
    return set(re.findall(r"^\s+\d+\s+0x[0-9a-f]+\s+(\w+)$", table, re.M))


def dll_imports(path: Path) -> set[str]:
    return set(re.findall(r"DLL Name: (\S+)", tool_output("llvm-objdump", "-p", str(path))))


def macho_exports(path: Path, arch: str) -> set[str]:
    trie = tool_output("llvm-objdump", "--macho", "--exports-trie", f"--arch={arch}", str(path))
    return set(re.findall(r"^0x[0-9A-Fa-f]+\s+(\w+)", trie, re.M)) - LINKER_IMAGE_SYMBOLS


def check_macho(path: Path, arch: str, exports: set[str]) -> None:
    """Architecture, minimum macOS, exports (with Mach-O's leading underscore) and imports."""
    cputype, minimum = MACHO[arch]
    header = tool_output("llvm-objdump", "--macho", "--private-header", f"--arch={arch}",
                         str(path))
    assert re.search(rf"MH_MAGIC_64\s+{cputype}\s.*DYLIB", header), header
    commands = tool_output("llvm-objdump", "--macho", "--private-headers", f"--arch={arch}",
                           str(path))
    assert re.search(rf"(minos|version) {re.escape(minimum)}\n", commands)
    assert macho_exports(path, arch) == {"_" + name for name in exports}
    undefined = tool_output("llvm-nm", "-m", "--undefined-only", f"--arch={arch}",
                            str(path)).splitlines()
    assert undefined and all(line.endswith("(from libSystem)") for line in undefined), undefined
    dylibs = tool_output("llvm-objdump", "--macho", "--dylibs-used", f"--arch={arch}", str(path))
    assert [line.split()[0] for line in dylibs.splitlines()[1:]] == [
        f"@rpath/{path.name}", "/usr/lib/libSystem.B.dylib"]  # its own name, then libSystem


def glibc_versions(path: Path) -> list[tuple[int, ...]]:
    symbols = tool_output("llvm-readelf", "--dyn-syms", "--wide", str(path))
    return [tuple(map(int, v.split("."))) for v in re.findall(r"@GLIBC_([0-9.]+)", symbols)]


def test_the_default_build_is_the_host_only():
    """No --platforms: one compiler, the system's, for the platform fmpy detects."""
    compilers = build_fmu.compilers_for("host")
    assert [(c.cross, c.platform.name) for c in compilers] == [(False, fmpy.platform_tuple)]


@pytest.mark.parametrize("version", [2, 3])
def test_each_fmu_holds_the_five_platforms(all_platforms_build, version):
    for name in FMUS[version]:
        with zipfile.ZipFile(all_platforms_build / f"{name}.fmu") as archive:
            binaries = {n for n in archive.namelist() if n.startswith("binaries/")}
        identifier = name.rstrip("3")
        assert binaries == {f"binaries/{folder}/{identifier}{suffix}"
                            for folder, suffix in FOLDERS[version].items()}


@pytest.mark.parametrize("name", [n for names in FMUS.values() for n in names])
def test_fmpy_validates_the_all_platform_fmu(all_platforms_build, name):
    assert validate_fmu(str(all_platforms_build / f"{name}.fmu")) == []


def test_linux_libraries_need_glibc_2_17_at_most(libraries, all_platforms_build):
    """Highest GLIBC_x.y symbol version in each Linux library's dynamic symbol table (FMUs and
    slingctl's native libraries, both architectures) <= 2.17, and only libc and libm are needed.
    (The stepping loop calls no C library function at all; each FMU binary does.)"""
    fmus = [p for (_, folder), p in libraries.items() if folder in ("linux64", "x86_64-linux",
                                                                      "aarch64-linux")]
    loops = sorted(all_platforms_build.glob("native/*-linux/*.so"))  # and any other native one
    assert len(fmus) == 8 and all(glibc_versions(path) for path in fmus) and len(loops) >= 2
    for path in fmus + loops:
        highest = max(glibc_versions(path), default=(0,))
        assert highest <= GLIBC_BASELINE, (path, highest)
        needed = set(re.findall(r"Shared library: \[(\S+)\]",
                                tool_output("llvm-readelf", "-d", str(path))))
        assert needed <= {"libc.so.6", "libm.so.6"}, needed
    header = tool_output("llvm-readelf", "-h", str(libraries[("SlingshotWeb", "aarch64-linux")]))
    assert "AArch64" in header


@pytest.mark.parametrize("version", [2, 3])
def test_linux_and_windows_libraries_export_exactly_the_fmi_functions(libraries, version):
    api = fmi_api(version)
    assert len(api) > 40
    for name in FMUS[version]:
        for folder, suffix in FOLDERS[version].items():
            path = libraries[(name, folder)]
            if suffix == ".so":
                assert elf_exports(path) == api, (name, folder)
            elif suffix == ".dll":
                assert dll_exports(path) == api, (name, folder)
                imports = dll_imports(path)
                assert imports and all(d == "KERNEL32.dll" or d.startswith("api-ms-win-crt-")
                                       for d in imports), imports


@pytest.mark.parametrize("version", [2, 3])
def test_macos_libraries(libraries, version):
    """FMI 3: one thin library per folder; FMI 2: darwin64 is universal (x86_64 + arm64)."""
    api = fmi_api(version)
    for name in FMUS[version]:
        if version == 2:
            path = libraries[(name, "darwin64")]
            fat = tool_output("llvm-objdump", "--macho", "--universal-headers", str(path))
            assert re.findall(r"^architecture (\w+)", fat, re.M) == ["x86_64", "arm64"]
            for arch in MACHO:
                check_macho(path, arch, api)
        else:
            for folder, arch in DARWIN.items():
                check_macho(libraries[(name, folder)], arch, api)


def test_stepping_loops_for_the_five_platforms(all_platforms_build):
    """slingctl's native loop exists for each platform and exports its two functions only."""
    for platform, suffix in LOOPS.items():
        path = all_platforms_build / "native" / platform / f"slingctl_csloop{suffix}"
        if suffix == ".so":
            assert elf_exports(path) == LOOP_FUNCTIONS
        elif suffix == ".dll":
            assert dll_exports(path) == LOOP_FUNCTIONS
        else:
            check_macho(path, DARWIN[platform], LOOP_FUNCTIONS)


def test_missing_cross_toolchain_names_the_package(monkeypatch, tmp_path, capsys):
    """Without ziglang: one line naming it, exit status 2, nothing written."""
    real = toolchain.importlib.util.find_spec
    monkeypatch.setattr(toolchain.importlib.util, "find_spec",
                        lambda name, *a: None if name == "ziglang" else real(name, *a))
    status = build_fmu.main(["--platforms", "all", "--build-dir", str(tmp_path / "out")])
    error = capsys.readouterr().err
    assert status == 2
    assert error.count("\n") == 1 and "pip install ziglang" in error
    assert error.startswith("build_fmu.py: error: building for x86_64-linux needs the ziglang")
    assert not (tmp_path / "out").exists()


def test_unknown_platform_is_refused(tmp_path, capsys):
    assert build_fmu.main(["--platforms", "x86_64-beos", "--build-dir", str(tmp_path)]) == 2
    assert "unknown platform x86_64-beos" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_failed_compile_leaves_the_previous_fmu(monkeypatch, tmp_path, capsys):
    """A compiler that fails: exit 2, the FMU already there is untouched, no partial file."""
    previous = tmp_path / "SlingshotWeb.fmu"
    previous.write_bytes(b"previous build")
    monkeypatch.setenv("CC", "false")
    assert build_fmu.main(["--build-dir", str(tmp_path)]) == 2
    assert "compiling SlingshotWeb.so for x86_64-linux with false failed" in capsys.readouterr().err
    assert previous.read_bytes() == b"previous build"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["SlingshotWeb.fmu"]
