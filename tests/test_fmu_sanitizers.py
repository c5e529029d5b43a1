"""The FMU binaries under AddressSanitizer + UndefinedBehaviorSanitizer, and under valgrind.

The FMUs are built once with ``python build_fmu.py --sanitize --build-dir <tmp>``. The C driver
``tests/fmi_fuzz_harness.c`` (compiled here with ``-fsanitize=address,undefined`` against fmpy's
FMI headers) dlopen-s each sanitized binary and runs a CS and an ME launch, FMU-state round trips,
every bad input, and 10,000 FMI calls in random order with random arguments (fixed seed); see the
harness's header comment. A run passes when it exits 0 (its own checks hold) and neither
sanitizer printed a report; ``abort_on_error``/``halt_on_error`` make any report fatal.

Three canaries keep these runs honest: the sanitized binaries carry the instrumentation, an
overflow of the caller's array inside the FMU is reported, and LeakSanitizer detects a leak in
this sandbox (where ptrace may be restricted; if it does not, the canary fails and says so).
The same harness built without sanitizers runs under ``valgrind --error-exitcode=1`` against the
ordinary build.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import fmpy
import pytest
from fmpy import extract, read_model_description

ROOT = Path(__file__).resolve().parents[1]
HARNESS = Path(__file__).with_name("fmi_fuzz_harness.c")
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"
SANITIZE = ["-fsanitize=address,undefined", "-fno-sanitize-recover=undefined",
            "-fno-omit-frame-pointer"]
ENVIRONMENT = {"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=1",
               "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}
SANITIZER_REPORTS = ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error:",
                     "SUMMARY: UndefinedBehaviorSanitizer", "SUMMARY: AddressSanitizer")
SEED = 20240607
CALLS = 10_000
VALGRIND_CALLS = 10_000
TIMEOUT = 300  # s; a healthy run takes well under a second (a hang is reported as such)
TYPES = {"Real": "R", "Float64": "R", "Integer": "I", "Int32": "I", "Boolean": "B"}


def _compile(output: Path, flags: list[str], source: Path = HARNESS) -> Path:
    command = ["gcc", "-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-Werror", *flags,
               f"-I{FMI_HEADERS}", str(source), "-o", str(output), "-ldl", "-lm"]
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, f"{' '.join(command)}\n{result.stderr}"
    return output


def _variable_table(fmu: Path, output: Path) -> Path:
    """The harness's view of the model description: one variable a line."""
    def number(value, kind):
        return repr(float(value)) if value not in (None, "") and kind != "B" else "nan"

    lines = []
    for v in read_model_description(str(fmu)).modelVariables:
        kind = TYPES[v.type]
        lines.append(f"{v.valueReference} {kind} {v.causality} {v.variability} "
                     f"{number(v.start, kind)} {number(v.min, kind)} {number(v.max, kind)} "
                     f"{v.name}")
    output.write_text("\n".join(lines) + "\n")
    return output


class Target:
    """One FMU binary the harness can drive."""

    def __init__(self, fmu: Path, folder: Path):
        self.fmu = fmu
        unzipped = Path(extract(str(fmu), unzipdir=str(folder)))
        self.library = next((unzipped / "binaries").glob("*/*.so"))
        self.guid = read_model_description(str(fmu)).guid
        self.variables = _variable_table(fmu, folder / "variables.txt")

    def arguments(self, version: int, *extra) -> list[str]:
        return [str(version), str(self.library), self.guid, str(self.variables),
                *map(str, extra)]


@pytest.fixture(scope="module")
def sanitized(tmp_path_factory):
    """Sanitized FMUs and the sanitized harness: {version: Target}, harness path."""
    folder = tmp_path_factory.mktemp("sanitized")
    build = subprocess.run([sys.executable, "build_fmu.py", "--sanitize", "--build-dir",
                            str(folder / "build")], cwd=ROOT, capture_output=True, text=True)
    assert build.returncode == 0, build.stdout + build.stderr
    targets = {2: Target(folder / "build" / "SlingshotWeb.fmu", folder / "fmi2"),
               3: Target(folder / "build" / "SlingshotWeb3.fmu", folder / "fmi3")}
    harness = _compile(folder / "harness_asan", SANITIZE)
    return targets, harness


def _run(command: list[str], env_extra: dict | None = None, timeout: float = TIMEOUT):
    env = dict(os.environ)
    env.update(env_extra or {})
    try:
        return subprocess.run(command, capture_output=True, text=True, env=env,
                              timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        pytest.fail(f"{' '.join(command)} did not finish within {timeout} s "
                    f"(an FMI call hangs?)\n{exc.stderr}")


def _summary(stdout: str) -> str:
    return "\n".join(line for line in stdout.splitlines()
                     if line.startswith(("CS launch", "ME launch", "deterministic", "random",
                                         "harness")))


# ---------------------------------------------------------------------------------------------
# canaries


@pytest.mark.parametrize("version", [2, 3])
def test_sanitized_libraries_are_instrumented(sanitized, version):
    """The --sanitize build really carries ASan and UBSan (their runtime entry points are
    imported by the FMU binary)."""
    targets, _ = sanitized
    symbols = subprocess.run(["nm", "-D", "--undefined-only", str(targets[version].library)],
                             capture_output=True, text=True, check=True).stdout
    assert "__asan_report_" in symbols or "__asan_init" in symbols, symbols[:2000]
    assert "__ubsan_handle_" in symbols, symbols[:2000]


@pytest.mark.parametrize("version", [2, 3])
def test_address_sanitizer_reports_an_overflow_inside_the_fmu(sanitized, version):
    """The harness deliberately hands getReal an array one element short: ASan must report the
    FMU's own write past it (so the FMU's code is checked, not only the harness's)."""
    targets, harness = sanitized
    result = _run([str(harness), *targets[version].arguments(version, "--canary-overflow")],
                  ENVIRONMENT)
    assert result.returncode != 0
    assert "heap-buffer-overflow" in result.stderr and "WRITE" in result.stderr, result.stderr
    assert "instance_get_real" in result.stderr, result.stderr


def test_leak_sanitizer_works_in_this_sandbox(tmp_path):
    """LeakSanitizer needs to stop the process's threads (ptrace-like); some sandboxes forbid
    it. A program that leaks 1234 bytes must be reported, else the leak checks of the runs
    below would pass silently."""
    source = tmp_path / "leak.c"
    source.write_text('#include <stdlib.h>\n#include <stdio.h>\n'
                      'int main(void) { char *p = malloc(1234); p[0] = 1; p = NULL;\n'
                      '  printf("%p\\n", (void *)p); return 0; }\n')
    program = _compile(tmp_path / "leak", SANITIZE + ["-O0"], source)  # -O0: keep the malloc
    result = _run([str(program)], ENVIRONMENT)
    assert result.returncode != 0 and "LeakSanitizer: detected memory leaks" in result.stderr, (
        "LeakSanitizer does not work in this sandbox (ptrace restricted?): the leak checks "
        f"of the sanitizer runs are NOT effective.\nrc={result.returncode}\n{result.stderr}")
    assert "1234 byte(s)" in result.stderr


# ---------------------------------------------------------------------------------------------
# the harness runs


@pytest.mark.parametrize("version", [2, 3])
def test_harness_under_address_and_undefined_behaviour_sanitizers(sanitized, version):
    """Launches, state round trips, every bad input and 10,000 random FMI calls: exit 0, no
    sanitizer report (memory errors, leaks, undefined behaviour)."""
    targets, harness = sanitized
    result = _run([str(harness), *targets[version].arguments(version, SEED, CALLS)],
                  ENVIRONMENT)
    print(_summary(result.stdout))
    reports = [r for r in SANITIZER_REPORTS if r in result.stderr]
    assert not reports, result.stderr[-6000:]
    assert "HANG" not in result.stderr, result.stderr[-3000:]
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-6000:]
    assert f"harness fmi{version}:" in result.stdout and " 0 check failures" in result.stdout
    random_line = next(line for line in result.stdout.splitlines() if line.startswith("random"))
    assert int(random_line.split()[2]) >= CALLS, random_line


@pytest.mark.parametrize("version", [2, 3])
def test_harness_calls_every_exported_function_with_null_and_bad_arguments(sanitized, version):
    """The harness's part 3b (also run inside the full run above) calls exactly the functions
    the library exports: each with a NULL instance (Error, no crash) and on live instances with
    NULL pointers, sizes that do not fit and unknown value references, under ASan/UBSan."""
    targets, harness = sanitized
    result = _run([str(harness), *targets[version].arguments(version, "--list-functions")],
                  ENVIRONMENT)
    reports = [r for r in SANITIZER_REPORTS if r in result.stderr]
    assert not reports, result.stderr[-6000:]
    assert result.returncode == 0, result.stderr[-3000:]
    called = set(result.stdout.split())
    exported = set(subprocess.run(
        ["nm", "-D", "--defined-only", "--format=posix", str(targets[version].library)],
        capture_output=True, text=True, check=True).stdout.split("\n"))
    exported = {line.split()[0] for line in exported if line.strip()}
    exported = {name for name in exported if name.startswith(f"fmi{version}")}
    assert called == exported, (sorted(exported - called), sorted(called - exported))
    assert len(called) >= (44 if version == 2 else 75)


@pytest.mark.parametrize("version", [2, 3])
def test_harness_under_valgrind(fmu_paths, tmp_path, version):
    """The same harness without sanitizers, against the ordinary build, under memcheck:
    no invalid access, no use of uninitialised values, no definite or indirect leak."""
    valgrind = shutil.which("valgrind")
    assert valgrind, "valgrind is not installed"
    harness = _compile(tmp_path / "harness", [])
    target = Target(fmu_paths[version], tmp_path / "fmu")
    result = _run([valgrind, "-q", "--error-exitcode=99", "--leak-check=full",
                   "--errors-for-leak-kinds=definite,indirect", str(harness),
                   *target.arguments(version, SEED, VALGRIND_CALLS)])
    print(_summary(result.stdout))
    assert result.returncode != 99, f"valgrind found errors:\n{result.stderr[-6000:]}"
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-6000:]
    assert " 0 check failures" in result.stdout
