"""The FMU in tools other than fmpy, and rebuilt from its own sources.

fmpy (its co-simulation result at a 0.1 ms communication step) is the reference every other run is
compared with:

(a) libcosim (Open Simulation Platform, through libcosimpy) runs the FMI 2.0 co-simulation FMU
    with a fixed 0.1 ms step; the FMU's own integrator does the work inside each step, so the
    trajectories must agree to 1e-9 m, for the defaults (Simulation 1) and for Simulation 2.
(b) fmi-sim (the Rust FMI simulator) runs FMI 2.0 and FMI 3.0, co-simulation (1e-9 m again) and
    model exchange with its own fixed-step forward-Euler solver (tolerances derived below).
(c) the FMU's sources: delete binaries/, rebuild with fmpy's CMake build (the same route as
    `fmpy compile`), and require the rebuilt binary to give a trajectory identical to the shipped
    one's, bit for bit.

Nothing here is skipped: a missing tool is a failure that says how to install it.
"""

from __future__ import annotations

import ctypes
import math
import os
import shutil
import subprocess
import sys
import zipfile
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

import fmpy
from fmpy import read_model_description, simulate_fmu

# value references (fmu_src/variables.h)
VR_POSITION_X = 300
VR_POSITION_Y = 302
VR_RELEASE_X0 = 60

STOP_TIME = 0.2          # s, the simulations' horizon
DT = 1e-4                # s, communication step of the co-simulation runs
DT_NS = 100_000          # the same step in libcosim's unit: libcosim counts time in integer ns
STOP_NS = 200_000_000
Y0 = -0.012              # release.y0 default

# name -> start values (by variable name); Simulation 2 differs from Simulation 1 only in x0
CASES = {
    "sim1": {},
    "sim2": {"release.x0": -1.8e-3},
}
VR_OF = {"release.x0": VR_RELEASE_X0}

CS_TOL = 1e-15           # m: same FMU code, same communication grid; measured at most 1.1e-17 m

FMI_SIM_VERSION = "0.7.0"
FMI_SIM_HINT = (
    "fmi-sim (the Rust FMI simulator, crate fmi-sim {v}) is not installed: `.ci/run` installs it "
    "(it calls .ci/install_tools.sh, i.e. `cargo install fmi-sim --version {v} --locked`; CI "
    "installs it). Looked on PATH and in ~/.cargo/bin."
).format(v=FMI_SIM_VERSION)


# ------------------------------------------------------------------------------------------------
# fmpy reference
# ------------------------------------------------------------------------------------------------

@lru_cache(maxsize=None)
def _fmpy_cs(fmu: str, case: str):
    res = simulate_fmu(
        fmu,
        fmi_type="CoSimulation",
        stop_time=STOP_TIME,
        output_interval=DT,
        start_values=dict(CASES[case]),
        output=["position.x", "position.y"],
    )
    return res["time"].copy(), res["position.x"].copy(), res["position.y"].copy()


def fmpy_cs(fmu: Path, case: str):
    """fmpy's co-simulation result (time, x, y), 0.1 ms communication step, 200 ms."""
    return _fmpy_cs(str(fmu), case)


def grid_index(t, step=DT, atol=1e-12):
    """Index k of the times t = k*step; every t must lie on the grid (to atol seconds)."""
    t = np.asarray(t, dtype=float)
    k = np.rint(t / step).astype(np.int64)
    off = np.abs(t - k * step)
    assert off.max() <= atol, f"time {t[off.argmax()]!r} is not on the {step} s grid"
    return k


def on_common_points(t_a, v_a, t_b, v_b, step=DT):
    """Values of two records at the grid points (multiples of `step`) that both contain.

    Where a record holds a time twice (fmi-sim writes a row before and after event handling) the
    last row, the one after the event, is used. Returns (t, a, b)."""

    def last_per_time(t, v):
        t = np.asarray(t, dtype=float)
        v = np.asarray(v, dtype=float)
        on = np.abs(t / step - np.rint(t / step)) * step <= 1e-12
        k = np.rint(t[on] / step).astype(np.int64)
        v = v[on]
        table = {}
        for ki, vi in zip(k, v):
            table[int(ki)] = vi
        return table

    a = last_per_time(t_a, v_a)
    b = last_per_time(t_b, v_b)
    common = sorted(set(a) & set(b))
    return (np.array(common) * step,
            np.array([a[k] for k in common]),
            np.array([b[k] for k in common]))


def max_differences(run_a, run_b):
    """Number of common grid points of two (t, x, y) records and the largest |dx| and |dy| there."""
    (t_a, x_a, y_a), (t_b, x_b, y_b) = run_a, run_b
    t, ya, yb = on_common_points(t_a, y_a, t_b, y_b)
    _, xa, xb = on_common_points(t_a, x_a, t_b, x_b)
    return len(t), float(np.abs(xa - xb).max()), float(np.abs(ya - yb).max())


# ------------------------------------------------------------------------------------------------
# (a) libcosim through libcosimpy
# ------------------------------------------------------------------------------------------------

def run_libcosim(fmu: Path, stop_ns: int, step_ns: int, reals: dict[int, float]):
    """Run an FMI 2.0 co-simulation FMU alone in libcosim with a fixed step.

    Times are integer nanoseconds (libcosimpy truncates a float step to int: 1e-4 would become
    0 and crash libcosim). Real parameters are set by value reference as initial values. The
    outputs are read from a last-value observer after every single step.
    Returns (t [s], x, y) at t = step, 2 step, ..., stop."""
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimEnums import CosimErrorCode, CosimExecutionState
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)   # the default level logs every FMI call

    assert isinstance(step_ns, int) and step_ns > 0, "libcosim step must be a positive int (ns)"
    assert isinstance(stop_ns, int) and stop_ns % step_ns == 0

    execution = CosimExecution.from_step_size(step_size=step_ns)
    slave = CosimLocalSlave(fmu_path=str(fmu), instance_name="web")
    index = execution.add_local_slave(local_slave=slave)
    assert index >= 0, f"cosim_execution_add_slave failed: {get_last_error_message()}"

    for vr, value in reals.items():
        ok = execution.real_initial_value(slave_index=index, variable_reference=vr, value=value)
        assert ok, f"set real vr {vr} = {value}: {get_last_error_message()}"

    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer=observer)

    n = stop_ns // step_ns
    t = np.empty(n)
    x = np.empty(n)
    y = np.empty(n)
    for i in range(n):
        if not execution.step(step_count=1):
            status = execution.status()
            pytest.fail(
                f"libcosim step {i + 1} (t = {status.current_time} ns) failed: "
                f"{CosimErrorCode(status.error_code).name}: {get_last_error_message()}"
            )
        status = execution.status()
        assert CosimExecutionState(status.state) != CosimExecutionState.ERROR
        t[i] = status.current_time * 1e-9
        x[i], y[i] = observer.last_real_values(slave_index=index, variable_references=[VR_POSITION_X, VR_POSITION_Y])
    assert t[-1] == pytest.approx(stop_ns * 1e-9, abs=1e-15)
    return t, x, y


@pytest.mark.parametrize("case", list(CASES))
def test_libcosim_fmi2_cs_matches_fmpy(fmu_paths, case):
    fmu = fmu_paths[2]
    reals = {VR_OF[name]: value for name, value in CASES[case].items()}
    t_c, x_c, y_c = run_libcosim(fmu, STOP_NS, DT_NS, reals)
    t_f, x_f, y_f = fmpy_cs(fmu, case)

    assert len(t_c) == round(STOP_TIME / DT)
    n, dx, dy = max_differences((t_c, x_c, y_c), (t_f, x_f, y_f))
    assert n == round(STOP_TIME / DT), "every libcosim step must be a fmpy sample"
    print(f"libcosim vs fmpy ({case}): max|dy| = {dy:.3e} m, max|dx| = {dx:.3e} m over {n} points")
    assert dy <= CS_TOL, f"position.y: libcosim and fmpy differ by {dy:.3e} m (> {CS_TOL} m)"
    assert dx <= CS_TOL, f"position.x: libcosim and fmpy differ by {dx:.3e} m (> {CS_TOL} m)"

    # the parameter must have reached the FMU: Simulation 2 is millimetres away from Simulation 1
    if case != "sim1":
        _, _, y_1 = fmpy_cs(fmu, "sim1")
        _, a1, b1 = on_common_points(t_c, y_c, t_f, y_1)
        assert np.abs(a1 - b1).max() > 1e-5, "libcosim's run looks like Simulation 1: parameter ignored?"


@pytest.mark.parametrize("name", ["SlingshotWeb.fmu", "SlingshotController.fmu"])
def test_libcosim_loads_the_fmi2_fmu_without_error_lines(fmu_paths, tmp_path, name):
    """Issue 13 item 13 (the web) and issue 24 item 8 (the controller): FMI Library
    (libcosim's importer) printed "[error] ... Start attribute is required for this causality,
    variability and initial combination" twice on every load, for the explicit independent
    variable `time` (its default-initial table has no entry for an independent variable, and
    FMI 2.0 forbids a start value there). Every FMI 2 FMU now leaves the optional independent
    variable out. libcosim logs to the process's stderr, so the load runs in a child
    interpreter at libcosim's most verbose level. (libcosim reads FMI 1.0 and 2.0 only.)"""
    script = tmp_path / "load.py"
    script.write_text(
        "import sys\n"
        "from libcosimpy.CosimExecution import CosimExecution\n"
        "from libcosimpy.CosimSlave import CosimLocalSlave\n"
        "execution = CosimExecution.from_step_size(step_size=100000)\n"
        "slave = CosimLocalSlave(fmu_path=sys.argv[1], instance_name='web')\n"
        "assert execution.add_local_slave(local_slave=slave) >= 0\n"
        "assert execution.step(step_count=10)\n")
    fmu = fmu_paths[2].with_name(name)
    result = subprocess.run([sys.executable, str(script), str(fmu)], capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-3000:]
    log = result.stdout + result.stderr
    assert "FMI Library" in log, "libcosim's log was not captured"
    problems = [line for line in log.splitlines() if "[error]" in line or "[warning]" in line]
    assert not problems, "\n".join(problems)


# ------------------------------------------------------------------------------------------------
# (b) fmi-sim
# ------------------------------------------------------------------------------------------------

# fmi-sim 0.7.0 reads modelDescription.xml with fmi-schema 0.8.0, whose <Float64> element lacks
# the `unit` attribute FMI 3.0 allows there; the FMU therefore gives FMI 3.0 units through
# declared types (<Float64Type unit=...> + declaredType), which every tool here reads.


def fmi_sim_exe() -> str:
    exe = shutil.which("fmi-sim") or shutil.which("fmi-sim", path=str(Path.home() / ".cargo" / "bin"))
    if exe is None:
        pytest.fail(FMI_SIM_HINT)
    return exe


def _fmi_sim(cmd):
    env = dict(os.environ, RUST_LOG=os.environ.get("RUST_LOG", "warn"), RUST_BACKTRACE="0")
    # fmi-sim prints a line per recorded row on stdout: discard it, keep stderr for the report
    return subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)


def run_fmi_sim(fmu: Path, interface: str, interval: float, stop: float, start_values: dict,
                workdir: Path):
    """fmi-sim --model FMU -o CSV {co-simulation|model-exchange} --output-interval H -s 0 -f STOP
    [--init-values name=value ...]; returns (time, x, y) from its CSV (outputs only).

    For co-simulation H is the communication step; for model exchange it is also the step of
    fmi-sim's only solver, forward Euler (its --step and -n options are parsed but unused in
    0.7.0). The FMU's own tolerance applies (fmi-sim passes none: no DefaultExperiment tolerance)."""
    out_csv = workdir / f"fmi_sim_{interface}_{interval:g}.csv"

    def command(model):
        cmd = [fmi_sim_exe(), "--model", str(model), "-o", str(out_csv), interface,
               "--output-interval", repr(interval), "-s", "0", "-f", repr(stop)]
        for name, value in start_values.items():
            cmd += ["--init-values", f"{name}={value!r}"]
        return cmd

    cmd = command(fmu)
    proc = _fmi_sim(cmd)
    if proc.returncode != 0:
        pytest.fail(f"{' '.join(cmd)}\nexit status {proc.returncode}\n{proc.stderr[-4000:]}")
    with open(out_csv) as f:
        header = f.readline().strip().split(",")
    cols = [header.index(c) for c in ("time", "position.x", "position.y")]
    data = np.loadtxt(out_csv, delimiter=",", skiprows=1, usecols=cols, ndmin=2)
    out_csv.unlink()   # up to 70 MB for the finest model-exchange run
    return data[:, 0], data[:, 1], data[:, 2]


def check_start_values_applied(x, case):
    # fmi-sim ignores the status of its fmi2SetReal/fmi3SetFloat64 for start values: check the
    # value arrived through the output (x(0) = x0 while the spider holds the web)
    x0 = CASES[case].get("release.x0", -4.5e-4)
    assert x[0] == x0, f"position.x(0) = {x[0]!r}, expected release.x0 = {x0!r}"


@pytest.mark.parametrize("version", [2, 3], ids=["fmi2", "fmi3"])
def test_fmi_sim_reads_the_model_description(fmu_paths, version, tmp_path):
    """fmi-sim accepts the FMU as shipped, and fmpy's schema validation accepts it too."""
    fmu = fmu_paths[version]
    read_model_description(str(fmu), validate=True)
    cmd = [fmi_sim_exe(), "--model", str(fmu), "-o", str(tmp_path / "short.csv"), "co-simulation",
           "--output-interval", "1e-4", "-s", "0", "-f", "1e-3"]
    proc = _fmi_sim(cmd)
    assert proc.returncode == 0, f"{' '.join(cmd)}\nexit status {proc.returncode}\n{proc.stderr[-4000:]}"


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("version", [2, 3], ids=["fmi2", "fmi3"])
def test_fmi_sim_cs_matches_fmpy(fmu_paths, version, case, tmp_path):
    fmu = fmu_paths[version]
    t_s, x_s, y_s = run_fmi_sim(fmu, "co-simulation", DT, STOP_TIME, CASES[case], tmp_path)
    check_start_values_applied(x_s, case)
    t_f, x_f, y_f = fmpy_cs(fmu, case)
    n, dx, dy = max_differences((t_s, x_s, y_s), (t_f, x_f, y_f))
    assert n == round(STOP_TIME / DT) + 1
    print(f"fmi-sim CS FMI {version} vs fmpy ({case}): max|dy| = {dy:.3e} m, max|dx| = {dx:.3e} m")
    assert dy <= CS_TOL, f"position.y: fmi-sim CS and fmpy differ by {dy:.3e} m"
    assert dx <= CS_TOL, f"position.x: fmi-sim CS and fmpy differ by {dx:.3e} m"


# Model exchange: fmi-sim 0.7.0 integrates with forward Euler at a fixed step h equal to the output
# interval, and handles a state event at the end of the step in which an event indicator changed
# sign (no root finding). Its error is first order in h. For the lightly damped launch mode
# (MODEL.md section 7: omega ~ 290 rad/s, zeta ~ 0.12 at release) the Euler amplification factor
# per step is |1 + h lambda| = exp(-zeta omega h + omega^2 h^2 / 2 + ...), so the amplitude
# A0 exp(-zeta omega t) of the oscillation (A0 = |y0| = 12 mm) carries a relative error of
# omega^2 h t / 2; its absolute size A0 omega^2 h t exp(-zeta omega t) / 2 is largest at
# t = 1/(zeta omega), which gives the bound
#     |y_euler - y| <~ K h,  K = A0 omega / (2 e zeta) = 5.3 m/s,
# the tolerance used. (The nonlinear launch does better than this linear estimate: about 1.7 m/s
# for Simulation 1 and 2.2 m/s for Simulation 2.) The test also requires the error to be really
# first order: halving h must halve it (ratio 2 +- 0.3). At the peak (21.7 ms) the same estimate
# gives |error| <~ A0 exp(-zeta omega t) omega^2 t / 2 * h = 5.1 h m/s, under 1e-3 of the 15.07 mm
# peak for h <= 2.9e-6 s; the finer step, 2e-6 s, is used for the peak check.
ME_K = abs(Y0) * 290.0 / (2 * math.e * 0.12)     # m/s
ME_STEPS = (4e-6, 2e-6)


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("version", [2, 3], ids=["fmi2", "fmi3"])
def test_fmi_sim_me_euler_matches_fmpy(fmu_paths, version, case, tmp_path):
    fmu = fmu_paths[version]
    t_f, x_f, y_f = fmpy_cs(fmu, case)
    errors = []
    runs = {}
    for h in ME_STEPS:
        t_s, x_s, y_s = runs[h] = run_fmi_sim(fmu, "model-exchange", h, STOP_TIME, CASES[case], tmp_path)
        check_start_values_applied(x_s, case)
        # fmi-sim stops at the first grid time n*h >= stop; n*h rounds just below 0.2 for
        # n = 0.2/h, so it takes one step more (the common points end at 0.2 either way)
        assert STOP_TIME - 1e-12 <= t_s[-1] <= STOP_TIME + h * (1 + 1e-9)
        t, a, b = on_common_points(t_s, y_s, t_f, y_f)
        assert len(t) == round(STOP_TIME / DT) + 1
        err = np.abs(a - b).max()
        errors.append(err)
        print(f"fmi-sim ME FMI {version} Euler h = {h:g} s vs fmpy CS ({case}): max|dy| = {err:.3e} m "
              f"= {err / h:.2f} m/s * h (tolerance K h = {ME_K * h:.3e} m)")
        assert err <= ME_K * h, (
            f"fmi-sim ME (Euler, h = {h}) differs from fmpy by {err:.3e} m > K h = {ME_K * h:.3e} m")

    ratio = errors[0] / errors[1]
    print(f"  error ratio for h halved: {ratio:.3f} (first order: 2)")
    assert 1.7 <= ratio <= 2.3, f"Euler error not first order in h: ratio {ratio:.3f}"

    # the peak of y - y0 with the finer step, on-sample for both (fmi-sim's samples are h apart,
    # fmpy's 0.1 ms apart: near the peak that changes the maximum by < 1e-5 relative)
    t_s, x_s, y_s = runs[ME_STEPS[-1]]
    peak_s = (y_s - y_s[0]).max()
    peak_f = (y_f - y_f[0]).max()
    rel = abs(peak_s - peak_f) / peak_f
    print(f"  peak of y - y0: fmi-sim ME {peak_s * 1e3:.4f} mm, fmpy {peak_f * 1e3:.4f} mm, rel {rel:.2e}")
    assert rel <= 1e-3, f"peak differs by {rel:.2e} relative"


@pytest.mark.parametrize("version", [2, 3], ids=["fmi2", "fmi3"])
def test_fmi_sim_me_euler_equals_fmpy_euler(fmu_paths, version, tmp_path):
    """The same method at the same step in two importers: forward Euler x += h f(x) with events
    handled at the end of the step in both fmi-sim and fmpy (solver='Euler'), so the two must
    agree to rounding (1e-12 m allows for a different accumulation of the time grid; they are
    in fact bit-identical)."""
    fmu = fmu_paths[version]
    h = ME_STEPS[0]
    ref = simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="Euler", step_size=h,
                       output_interval=h, stop_time=STOP_TIME, output=["position.x", "position.y"])
    t_s, x_s, y_s = run_fmi_sim(fmu, "model-exchange", h, STOP_TIME, {}, tmp_path)
    t, a, b = on_common_points(t_s, y_s, ref["time"], ref["position.y"])
    assert len(t) == round(STOP_TIME / DT) + 1
    dy = np.abs(a - b).max()
    print(f"fmi-sim ME FMI {version} vs fmpy ME, both Euler h = {h:g} s: max|dy| = {dy:.3e} m")
    assert dy <= 1e-12, f"fmi-sim and fmpy Euler differ by {dy:.3e} m"


# ------------------------------------------------------------------------------------------------
# (c) the source FMU, rebuilt
# ------------------------------------------------------------------------------------------------

def rebuild_from_sources(fmu: Path, workdir: Path) -> Path:
    """Copy the FMU, delete its binaries/, compile sources/ with fmpy, zip it again.

    fmpy 0.3.32 has no fmpy.util.compile_platform_binary any more; its replacement is
    fmpy.build.build_platform_binary (CMake, Release; what `fmpy compile` runs), which reads the
    source file set from sources/buildDescription.xml (FMI 3) or the <SourceFiles> of
    modelDescription.xml (FMI 2)."""
    from fmpy.build import build_platform_binary
    from fmpy.util import create_zip_archive

    unzipdir = workdir / "unzipped"
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(unzipdir)
    assert (unzipdir / "sources").is_dir(), f"{fmu.name} has no sources/: not a source FMU"
    shutil.rmtree(unzipdir / "binaries")
    build_dir = workdir / "cmake-build"
    build_dir.mkdir()
    build_platform_binary(unzipdir, build_dir=build_dir)
    rebuilt = workdir / f"{fmu.stem}_rebuilt.fmu"
    create_zip_archive(rebuilt, unzipdir)
    return rebuilt


def _exported_fmi_functions(so: Path, names):
    lib = ctypes.CDLL(str(so))
    missing = [n for n in names if not hasattr(lib, n)]
    return missing


@pytest.mark.parametrize("version", [2, 3], ids=["fmi2", "fmi3"])
def test_rebuilt_from_sources_is_identical(fmu_paths, version, tmp_path):
    """The sources alone rebuild the FMU, and the rebuilt binary computes the same numbers.

    build_fmu.py compiles with gcc -std=c99 -O2; fmpy's CMake build uses -O3 (Release) and, for
    FMI 2 (no language given), gcc's default gnu17. The trajectories are still expected to be
    bit-identical: IEEE double arithmetic without -ffast-math is not reassociated at any -O level,
    and on x86-64 (no FMA in the baseline ISA) gnu mode's -ffp-contract=fast has nothing to
    contract. (On a target with FMA, e.g. aarch64, gnu mode may fuse multiply-adds and the last
    bits could differ: that would be a compiler-flag difference, not an FMU fault.)"""
    fmu = fmu_paths[version]
    rebuilt = rebuild_from_sources(fmu, tmp_path)

    md = read_model_description(str(rebuilt))
    ident = (md.coSimulation or md.modelExchange).modelIdentifier
    folder = fmpy.platform if md.fmiVersion == "2.0" else fmpy.platform_tuple
    so = tmp_path / "unzipped" / "binaries" / folder / f"{ident}{fmpy.sharedLibraryExtension}"
    assert so.is_file(), f"fmpy's build left no {so.relative_to(tmp_path)}"
    if version == 3:
        # fmpy's CMakeLists sets FMI3_FUNCTION_PREFIX= on Windows only: on Linux the sources
        # themselves must leave the exported names unprefixed
        names = ["fmi3GetVersion", "fmi3InstantiateCoSimulation", "fmi3InstantiateModelExchange",
                 "fmi3DoStep", "fmi3GetFloat64"]
    else:
        names = ["fmi2GetVersion", "fmi2Instantiate", "fmi2DoStep", "fmi2GetReal"]
    missing = _exported_fmi_functions(so, names)
    assert not missing, f"rebuilt {so.name} does not export {missing} (function-name prefix kept?)"

    outputs = ["position.x", "velocity.x", "position.y", "velocity.y", "energy.dissipated"]
    for fmi_type in ("CoSimulation", "ModelExchange"):
        kw = dict(fmi_type=fmi_type, stop_time=STOP_TIME, output_interval=DT, output=outputs)
        ref = simulate_fmu(str(fmu), **kw)
        new = simulate_fmu(str(rebuilt), **kw)
        assert len(ref) == len(new)
        for name in ["time"] + outputs:
            diff = np.abs(ref[name] - new[name]).max()
            print(f"FMI {version} {fmi_type} {name}: rebuilt vs shipped max|diff| = {diff:.3e}")
            assert np.array_equal(ref[name], new[name]), (
                f"FMI {version} {fmi_type}: {name} of the rebuilt binary differs from the shipped one's "
                f"(max {diff:.3e})")
