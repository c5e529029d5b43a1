"""Benchmark: the cost of one 200 ms launch of the SlingshotWeb FMU, by way of driving it.

For each FMI version and each communication step (1 ms and 0.1 ms) it times, as milliseconds
per launch (median of ``--repeats`` runs, after one warm-up):

  baseline     ``fmpy.simulate_fmu(filename, ...)``: extract, read the model description,
               load, instantiate, simulate, free - what a first-time user writes;
  fmpy reuse   ``fmpy.simulate_fmu`` on the extracted folder with a pre-instantiated
               ``fmu_instance`` and the parsed model description, ``reset`` before each launch;
  slingctl     ``slingctl.simulator.Simulator.launch`` (instantiated once, reset per launch,
               its ctypes stepping loop), every output recorded; and with one output only;
  C doStep     through ctypes: reset, initialize, a single ``doStep`` of 0.2 s (the adaptive
               integration alone, no per-step overhead; the same for both steps);
  C loop       a small C driver (compiled here from the source below with ``cc -O2``) that
               dlopen-s the FMU binary and times reset + initialize + N ``doStep`` calls of the
               communication step, and a single 0.2 s ``doStep``, in-process with
               ``clock_gettime`` - no Python at all.

Every row's ratio is its time over the baseline's at the same communication step, measured in
the same run (so machine load affects both alike; the load average is recorded). Results go to
``bench/results/bench_fmu.json``.

Usage: ``python bench/bench_fmu.py [--repeats 7] [--fmi-version 2] [--fmi-version 3]``
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import fmpy
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from slingctl.simulator import Simulator  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results" / "bench_fmu.json"
FMUS = {2: ROOT / "build" / "SlingshotWeb.fmu", 3: ROOT / "build" / "SlingshotWeb3.fmu"}
STOP = 0.2
STEPS = (1e-3, 1e-4)

C_DRIVER = r"""
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

static void *lib;
static void *sym(const char *name) {
    void *p = dlsym(lib, name);
    if (!p) { fprintf(stderr, "missing %s\n", name); exit(2); }
    return p;
}
static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}
static int cmp(const void *a, const void *b) {
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}
static void logger2(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c,
                    fmi2String m, ...) { (void)e; (void)n; (void)s; (void)c; fprintf(stderr, "%s\n", m); }
static void logger3(fmi3InstanceEnvironment e, fmi3Status s, fmi3String c, fmi3String m) {
    (void)e; (void)s; (void)c; fprintf(stderr, "%s\n", m);
}

/* usage: driver VERSION LIBRARY GUID STEP REPEATS -> "loop_ms single_ms" (medians) */
int main(int argc, char **argv) {
    const int version = atoi(argv[1]), repeats = atoi(argv[5]);
    const double h = atof(argv[4]);
    const int n = (int)(0.2 / h + 0.5);
    double *loop = calloc(repeats, sizeof(double)), *single = calloc(repeats, sizeof(double));
    int failed = 0;
    lib = dlopen(argv[2], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    if (version == 2) {
        fmi2InstantiateTYPE *inst = (fmi2InstantiateTYPE *)sym("fmi2Instantiate");
        fmi2ResetTYPE *reset = (fmi2ResetTYPE *)sym("fmi2Reset");
        fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)sym("fmi2SetupExperiment");
        fmi2EnterInitializationModeTYPE *enter = (fmi2EnterInitializationModeTYPE *)sym("fmi2EnterInitializationMode");
        fmi2ExitInitializationModeTYPE *exitI = (fmi2ExitInitializationModeTYPE *)sym("fmi2ExitInitializationMode");
        fmi2DoStepTYPE *step = (fmi2DoStepTYPE *)sym("fmi2DoStep");
        fmi2FreeInstanceTYPE *freeI = (fmi2FreeInstanceTYPE *)sym("fmi2FreeInstance");
        fmi2CallbackFunctions cb = {logger2, calloc, free, NULL, NULL};
        fmi2Component c = inst("bench", fmi2CoSimulation, argv[3], "", &cb, 0, 0);
        if (!c) return 3;
        for (int r = 0; r <= repeats; r++) { /* r == 0: warm-up */
            double t0 = now();
            failed |= reset(c);
            failed |= setup(c, 0, 0.0, 0.0, 0, 0.0);
            failed |= enter(c);
            failed |= exitI(c);
            for (int k = 0; k < n; k++) failed |= step(c, k * h, h, 1);
            if (r) loop[r - 1] = now() - t0;
            t0 = now();
            failed |= reset(c);
            failed |= setup(c, 0, 0.0, 0.0, 0, 0.0);
            failed |= enter(c);
            failed |= exitI(c);
            failed |= step(c, 0.0, 0.2, 1);
            if (r) single[r - 1] = now() - t0;
        }
        freeI(c);
    } else {
        fmi3InstantiateCoSimulationTYPE *inst = (fmi3InstantiateCoSimulationTYPE *)sym("fmi3InstantiateCoSimulation");
        fmi3ResetTYPE *reset = (fmi3ResetTYPE *)sym("fmi3Reset");
        fmi3EnterInitializationModeTYPE *enter = (fmi3EnterInitializationModeTYPE *)sym("fmi3EnterInitializationMode");
        fmi3ExitInitializationModeTYPE *exitI = (fmi3ExitInitializationModeTYPE *)sym("fmi3ExitInitializationMode");
        fmi3DoStepTYPE *step = (fmi3DoStepTYPE *)sym("fmi3DoStep");
        fmi3FreeInstanceTYPE *freeI = (fmi3FreeInstanceTYPE *)sym("fmi3FreeInstance");
        fmi3Instance c = inst("bench", argv[3], "", 0, 0, 0, 0, NULL, 0, NULL, logger3, NULL);
        fmi3Boolean a, b, d;
        double last;
        if (!c) return 3;
        for (int r = 0; r <= repeats; r++) {
            double t0 = now();
            failed |= reset(c);
            failed |= enter(c, 0, 0.0, 0.0, 0, 0.0);
            failed |= exitI(c);
            for (int k = 0; k < n; k++) failed |= step(c, k * h, h, 1, &a, &b, &d, &last);
            if (r) loop[r - 1] = now() - t0;
            t0 = now();
            failed |= reset(c);
            failed |= enter(c, 0, 0.0, 0.0, 0, 0.0);
            failed |= exitI(c);
            failed |= step(c, 0.0, 0.2, 1, &a, &b, &d, &last);
            if (r) single[r - 1] = now() - t0;
        }
        freeI(c);
    }
    if (failed) { fprintf(stderr, "an FMI call failed\n"); return 4; }
    qsort(loop, repeats, sizeof(double), cmp);
    qsort(single, repeats, sizeof(double), cmp);
    printf("%.6f %.6f\n", 1e3 * loop[repeats / 2], 1e3 * single[repeats / 2]);
    return 0;
}
"""


def median_ms(action, repeats: int) -> tuple[float, list[float]]:
    """Median wall time of `action()` in ms over at least `repeats` runs, after one warm-up
    run; cheap actions are repeated more (up to 200 runs, about 0.3 s in all)."""
    t0 = time.perf_counter()
    action()
    warm_up = time.perf_counter() - t0
    repeats = max(repeats, min(200, int(0.3 / max(warm_up, 1e-6))))
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        action()
        samples.append(1e3 * (time.perf_counter() - t0))
    return statistics.median(samples), samples


class Reused:
    """One pre-instantiated FMU, reused for every launch (reset in between)."""

    def __init__(self, version: int, folder: Path):
        self.version = version
        self.folder = str(extract(str(FMUS[version]), unzipdir=str(folder)))
        self.md = read_model_description(self.folder)
        cls = FMU2Slave if version == 2 else FMU3Slave
        self.fmu = cls(guid=self.md.guid, unzipDirectory=self.folder,
                       modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="bench")
        self.fmu.instantiate()

    def fmpy_launch(self, h: float):
        self.fmu.reset()
        return simulate_fmu(self.folder, fmi_type="CoSimulation", fmu_instance=self.fmu,
                            model_description=self.md, stop_time=STOP, output_interval=h,
                            initialize=True, terminate=False)

    def single_do_step(self):
        """reset, initialize, one doStep of the whole launch."""
        f = self.fmu
        f.reset()
        if self.version == 2:
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
        else:
            f.enterInitializationMode(startTime=0.0)
        f.exitInitializationMode()
        f.doStep(0.0, STOP)

    def close(self):
        self.fmu.freeInstance()


def c_driver(folder: Path) -> Path | None:
    """Compile the C timing driver; None (and a note) when no compiler is available."""
    cc = os.environ.get("CC", "cc")
    if shutil.which(cc) is None:
        print(f"note: no C compiler ({cc}): the C loop rows are left out")
        return None
    source = folder / "bench_driver.c"
    source.write_text(C_DRIVER)
    program = folder / "bench_driver"
    subprocess.run([cc, "-std=c99", "-O2", f"-I{Path(fmpy.__file__).parent / 'c-code'}",
                    str(source), "-o", str(program), "-ldl"], check=True)
    return program


def run_c_driver(program: Path, version: int, folder: str, guid: str, h: float,
                 repeats: int) -> tuple[float, float]:
    library = next(Path(folder, "binaries").glob("*/*.so"))
    out = subprocess.run([str(program), str(version), str(library), guid, repr(h),
                          str(repeats)], capture_output=True, text=True, check=True).stdout
    loop, single = map(float, out.split())
    return loop, single


def bench_version(version: int, repeats: int, folder: Path, program: Path | None) -> list[dict]:
    rows = []
    reused = Reused(version, folder / f"fmi{version}")
    sim = Simulator(FMUS[version])
    values = sim.resolve("sim1")
    try:
        single_ms, single_samples = median_ms(reused.single_do_step, repeats)
        for h in STEPS:
            label = f"{h * 1e3:g} ms"
            cases = [
                ("baseline: fmpy.simulate_fmu(filename)",
                 lambda: simulate_fmu(str(FMUS[version]), fmi_type="CoSimulation",
                                      stop_time=STOP, output_interval=h)),
                ("fmpy.simulate_fmu, instance reused + reset", lambda: reused.fmpy_launch(h)),
                ("slingctl Simulator.launch, all outputs",
                 lambda: sim.launch(values, stop_time=STOP, output_interval=h)),
                ("slingctl Simulator.launch, position.y only",
                 lambda: sim.launch(values, stop_time=STOP, output_interval=h,
                                    outputs=["position.y"])),
            ]
            measured = []
            for name, action in cases:
                ms, samples = median_ms(action, max(3, repeats // 2) if "baseline" in name
                                        else repeats)
                measured.append((name, ms, samples))
            measured.append(("C doStep(0, 0.2 s) via ctypes, reset + init", single_ms,
                             single_samples))
            if program is not None:
                loop, single = run_c_driver(program, version, reused.folder, reused.md.guid, h,
                                            max(repeats, 9))
                measured.append((f"C driver: reset + init + {round(STOP / h)} doSteps", loop,
                                 []))
                measured.append(("C driver: reset + init + doStep(0, 0.2 s)", single, []))
            baseline = measured[0][1]
            for name, ms, samples in measured:
                rows.append({"fmi": version, "step": label, "case": name, "ms": ms,
                             "ratio": ms / baseline, "samples_ms": samples})
    finally:
        reused.close()
        sim.close()
    return rows


def table(rows: list[dict]) -> str:
    lines = [f"{'FMI':>3}  {'step':>6}  {'case':<48} {'ms/launch':>10} {'x baseline':>11}"]
    for r in rows:
        lines.append(f"{r['fmi']:>3}  {r['step']:>6}  {r['case']:<48} {r['ms']:>10.3f} "
                     f"{r['ratio']:>11.4f}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="timed runs per case (median)")
    parser.add_argument("--fmi-version", type=int, choices=(2, 3), action="append",
                        help="FMI version(s) to time (default both)")
    args = parser.parse_args(argv)
    versions = args.fmi_version or [2, 3]
    missing = [str(FMUS[v]) for v in versions if not FMUS[v].exists()]
    if missing:
        print(f"missing {', '.join(missing)}: run `python build_fmu.py` first", file=sys.stderr)
        return 2
    load_before = os.getloadavg()
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-fmu-") as tmp:
        program = c_driver(Path(tmp))
        for version in versions:
            rows += bench_version(version, args.repeats, Path(tmp), program)
    load_after = os.getloadavg()
    print(table(rows))
    print(f"\nmedians of {args.repeats} runs; load average {load_before[0]:.2f} before, "
          f"{load_after[0]:.2f} after, on {os.cpu_count()} CPUs")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps({
        "benchmark": "one 200 ms launch of the SlingshotWeb FMU",
        "repeats": args.repeats, "stop_time_s": STOP,
        "machine": {"cpus": os.cpu_count(), "load_average_before": load_before,
                    "load_average_after": load_after, "python": sys.version.split()[0],
                    "fmpy": fmpy.__version__, "platform": platform.platform()},
        "rows": rows}, indent=2) + "\n")
    print(f"written {RESULTS.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
