"""Every path that computes step metrics gives the numbers `slingctl metrics` gives for the same
parameter set (issue 23, item 1).

The paths: a sweep through the batch library in this process, on a local process pool and on a
Dask LocalCluster; the Sobol study's blocks; a sweep's launch-by-launch grid path (Model Exchange,
FMUs without the batch library); the design search's evaluator; the dashboard's server-side
metrics. Each gets random parameter sets (hypothesis, with a fixed seed: CI tests the same sets
every run) over every settable variable of the FMU, each drawn in a window inside its declared range
(:data:`WINDOWS`), on a random preset, and is compared with ``slingctl metrics --preset P --set
NAME=VALUE ... --json`` run in this process.

Tolerance
---------
Every metric is compared in units of the step ``y_eq - y(0)`` (or of the response's largest
swing from its start, where a web pushed by an input force swings many steps): values (peak,
overshoot, undershoot) directly, times through the set's response ``r(t) = (y(t) - y(0)) / step``
read exactly (the batch library's dense output) at both times. A time agrees when the response
at the path's time is within :data:`EPSILON` of the response at `metrics`' time: on a steep
crossing a tight time tolerance (``EPSILON / r'``: 30 µs at Simulation 1's 10 % and 90 %
crossings, 0.25 ms at its ±1 BL settling), on a flat peak, two nearly equal peaks or a touch of
a band edge a loose one, as the metric itself is conditioned. The rise time, a difference, may
differ by the sum of its two crossings' tolerances. The paper's settling rule counts every
extremum: two readings may settle at different in-band extrema where a wiggle shorter than one
grid's interval comes first, and that alone is accepted for it. A settling time (2 % or ±1 BL)
is a last crossing of the band edge: two readings agree when the response between them stays
within the band widened by EPSILON, however far apart they are (a swing that touches the edge by
1e-5 of the step is a crossing on one grid and none on another). The paper's rule starts at the
main peak: where two readings find equally high peaks (within EPSILON) more than
:data:`DISTINCT_PEAKS` apart, as on a plateau, they start the rule at different extrema and may
settle at different ones, or one at none. An event within :data:`END_MARGIN` of the record's
end may be seen by one path alone.

A launch the batch library cannot integrate (a model that runs away: the reference formulation
with far-stretched lines creates energy, MODEL.md section 4) has no exact response to compare
with. `metrics` flags such a launch NOT VALID; a path then agrees when it flags it not valid too,
or fails it.

`metrics` reads its 0.1 ms grid, the grid paths 0.5 ms (sweep), 0.1 ms (design) and 0.25 ms
(dashboard), each finer where the response needs it (:mod:`slingctl.readout`); the batch paths
locate exact events. A line between 8 samples of the t² start reads a crossing to about 4e-4 of
the step, on each of two grids; over the sets drawn here the largest difference was 5.4e-4.
:data:`EPSILON` is 2e-3: above both, and far below what a wrong reading moves (a release 10 ms
late moves Simulation 1's response at its metric times by 0.011 to 0.83 of the step).

The validity flag is compared too, except within :data:`VALIDITY_MARGINS` of a threshold: the
batch library takes a launch's extremes at the solver's step ends, the grid paths at samples,
and the two differ by up to 0.5 % of the stored energy.
"""

import contextlib
import functools
import io
import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, seed, settings
from hypothesis import strategies as st

from slingctl import Simulator
from slingctl.batch import BatchLauncher
from slingctl.cli import main
from slingctl.dashboard.app import STOP_KEY, Dashboard
from slingctl.design import Axis, _Evaluator
from slingctl.errors import SlingctlError
from slingctl.parameters import PRESETS, resolve, settable
from slingctl.requirements import parse_requirement
from slingctl.sweep import dask_client, process_pool, run_sweep
from slingctl.sweep.evaluate import LaunchSettings, evaluate
from slingctl.sweep.executors import as_executor
from slingctl.sweep.study import OUTPUTS, block_task, run_blocks
from slingctl.validity import DISSIPATION_TOLERANCE, ENERGY_GAIN_LIMIT

#: Where each settable variable is drawn: ("log" | "lin", low, high), "count" (low, high) or a
#: "switch". Every window lies inside the FMU's declared range; log windows span 0.1x to 10x
#: the reference (0.01x to 100x for the scales the paper sweeps).
WINDOWS = {
    "spider.mass": ("log", 1.6e-7, 1.6e-5),
    "spider.diameter": ("log", 1.3e-4, 1.3e-2),
    "spider.bodyLength": ("log", 3.5e-4, 8.75e-3),
    "spider.dragCoefficient": ("lin", 0.0, 10.0),
    "radial.count": ("count", 1, 32),
    "radial.E": ("log", 4.5e8, 4.5e10),
    "radial.diameter": ("log", 3e-7, 3e-6),
    "radial.restLength": ("lin", 0.02, 0.06),
    "radial.length": ("lin", 0.0, 0.1),
    "radial.stiffnessScale": ("log", 0.01, 100.0),
    "radial.xFactor": ("lin", 0.0, 2.0),
    "radial.stiffnessAsymmetry": ("lin", -0.95, 0.95),
    "radial1.restLengthChange": ("lin", -0.0078, 0.0034),  # 30 % prestrain to 10 % slack
    "radial2.restLengthChange": ("lin", -0.0078, 0.0034),
    "capture.segmentsPerRadial": ("count", 0, 30),
    "capture.segmentLength": ("lin", 0.0, 0.02),
    "tension.E": ("log", 3.5e8, 3.5e10),
    "tension.diameter": ("log", 3e-7, 3e-6),
    "tension.restLength": ("lin", 0.02, 0.2),
    "tension.stiffnessScale": ("log", 0.01, 100.0),
    "air.viscosity": ("log", 1.85e-6, 1.85e-4),
    "air.density": ("lin", 0.0, 10.0),
    "web.dragScale": ("log", 0.01, 100.0),
    "formulation.trueTensionDirection": ("switch",),
    "formulation.dragOpposesVelocity": ("switch",),
    "formulation.signedQuadraticDrag": ("switch",),
    "release.x0": ("lin", -5e-3, 5e-3),
    "release.y0": ("lin", -0.03, 0.01),
    "release.time": ("lin", -0.05, 0.05),
    "solver.tolerance": ("log", 1e-10, 1e-5),
    "input.force.x": ("lin", -1e-4, 1e-4),
    "input.force.y": ("lin", -1e-4, 1e-4),
    "input.tensionRestLengthChange": ("lin", -5e-3, 5e-3),
}
#: Releases nearer the rest height than this (but the rest height itself) are left out: a step
#: of a micrometre (or of 1e-240 m, which the FMU accepts) is read off solver noise and the input
#: forces, and its metrics mean nothing.
SMALLEST_STEP = 1e-3
STOP_TIME = 0.2
#: Largest difference of a metric between two paths, as a fraction of the step (module doc).
EPSILON = 2e-3
#: Peak times further apart than this (s) are two peaks, not two readings of one: more than the
#: coarsest grid's interval (0.5 ms) from which a reading refines its vertex.
DISTINCT_PEAKS = 1e-3
#: An event this near the end of the record (s, two of the sweep grid's intervals) may be seen by
#: one path and not by another.
END_MARGIN = 1e-3
#: The 2 % band of the relative settling time (LaunchSettings' default), as a fraction of the step.
RELATIVE_BAND = 0.02
#: How near a validity threshold the paths may disagree: |x| / Lre, the energy gain and (as a
#: factor on its threshold) the lowest dissipated energy.
VALIDITY_MARGINS = {"anchor": 1e-2, "energy": 0.02, "dissipation": 3.0}
#: Parameter sets per call of a batch path, and calls: 200 sets per path.
SETS, CALLS = 25, 8
#: Sets of a path that launches one set per call.
SINGLE_SETS = 200
TIMES = ("rise_start_time", "rise_end_time", "peak_time", "settling_time_relative",
         "settling_time_absolute", "settling_time_paper")
VALUES = ("peak", "overshoot", "undershoot")
METRICS = ("rise_time",) + TIMES + VALUES
#: A requirement on every metric, so that a design point carries them all.
REQUIREMENTS = ("rise<1s", "peak_time<1s", "settling_rel<1s", "settling_abs<1s",
                "settling_paper<1s", "peak<1m", "overshoot<100%", "undershoot<100%")

#: The seed of every test here: CI draws the same sets on every run, and the tests that draw
#: the same kind of example draw the same sets (so `metrics` runs once for each).
SEED = 23
CI = settings(database=None, deadline=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
#: A failing batch is not shrunk (each step would rerun it): the message names each set that
#: disagrees, and how.
BATCHES = settings(CI, max_examples=CALLS, phases=[Phase.explicit, Phase.generate])


def _value(name, window):
    kind = window[0]
    if kind == "switch":
        return st.booleans()
    if kind == "count":
        return st.integers(window[1], window[2])
    if name == "release.y0":
        numbers = st.one_of(st.just(0.0), st.floats(window[1], -SMALLEST_STEP),
                            st.floats(SMALLEST_STEP, window[2]))
    elif kind == "log":
        numbers = st.floats(math.log10(window[1]), math.log10(window[2])).map(lambda e: 10.0 ** e)
    else:
        numbers = st.floats(window[1], window[2])
    return numbers


#: A parameter set: any subset of the settable variables, each in its window.
parameter_sets = st.fixed_dictionaries({}, optional={n: _value(n, w) for n, w in WINDOWS.items()})
presets = st.sampled_from(sorted(PRESETS))


@pytest.fixture(scope="module")
def fmu(fmu_paths):
    return fmu_paths[2]


@pytest.fixture(scope="module")
def launcher(fmu):
    return BatchLauncher(fmu)


@pytest.fixture(scope="module", autouse=True)
def simulator(fmu):
    """A Simulator open for the whole module: every `metrics` command in this process then
    shares its extraction of the FMU instead of unpacking the file again (30 ms a launch)."""
    with Simulator(fmu) as sim:
        yield sim


@pytest.fixture(scope="module")
def pool():
    with process_pool(2) as executor:
        yield executor


@pytest.fixture(scope="module")
def dashboard(simulator):
    return Dashboard(simulator)


@pytest.fixture(scope="module")
def dask(fmu):
    with dask_client(local_workers=2) as client:
        yield client


def test_the_windows_cover_every_settable_variable_inside_its_range(fmu):
    table = settable(fmu)
    assert set(WINDOWS) == set(table)
    for name, window in WINDOWS.items():
        info = table[name]
        if window[0] == "switch":
            assert info.type == "Boolean", name
        else:
            assert info.min <= window[1] < window[2] <= info.max, name


# ---- the single launch: `slingctl metrics` -------------------------------------------------------


def _text(value) -> str:
    return str(value).lower() if isinstance(value, bool) else repr(value)


def metrics_command(fmu, preset: str, values: dict, stop_time: float = STOP_TIME) -> dict | None:
    """`slingctl metrics --json` of a parameter set; None where it refuses the set (exit 2)."""
    return _metrics_command(str(fmu), preset, json.dumps(values), stop_time)


@functools.cache
def _metrics_command(fmu: str, preset: str, values: str, stop_time: float) -> dict | None:
    argv = ["metrics", "--fmu", fmu, "--preset", preset, "--json", "--stop-time", repr(stop_time)]
    for name, value in json.loads(values).items():
        argv += ["--set", f"{name}={_text(value)}"]
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        status = main(argv)
    if status == 2:
        return None
    assert status == 0
    return json.loads(out.getvalue())


class Response:
    """A launch's response r(t) = (y(t) - y(0)) / step and its slope, read exactly (dense
    output of the batch library) at the metric times it is asked for (from the release)."""

    def __init__(self, launcher, values: dict, times) -> None:
        self.launcher, self.values = launcher, values
        self.t0 = max(0.0, float(values.get("release.time", 0.0)))  # the FMU lets go at 0 at once
        self.times = np.unique([0.0, *(self._clock(t) for t in times if math.isfinite(t))])
        states = launcher.trajectory(values, self.times, stop_time=STOP_TIME)
        self.step = -states[0, 2]  # to the rest point y = 0
        self.band = float(values.get("spider.bodyLength", 1.75e-3)) / abs(self.step or 1.0)
        with np.errstate(invalid="ignore", divide="ignore"):  # a zero step: no metric exists
            self.r = (states[:, 2] - states[0, 2]) / self.step
            self.slope = states[:, 3] / self.step

    def _clock(self, t: float) -> float:
        return min(max(self.t0 + float(t), 0.0), STOP_TIME)

    def _at(self, series, t: float) -> float:
        k = int(np.searchsorted(self.times, self._clock(t)))
        assert self.times[k] == self._clock(t), "a time the response was not read at"
        return float(series[k])

    def at(self, t: float) -> float:
        return self._at(self.r, t)

    def widest_swing(self, t_a: float, t_b: float) -> float:
        """Largest |r - 1| between times `t_a` and `t_b`, read every microsecond or finer."""
        low, high = sorted((self._clock(t_a), self._clock(t_b)))
        times = np.linspace(low, high, max(2, min(20001, int((high - low) / 1e-6) + 2)))
        states = self.launcher.trajectory(self.values, times, stop_time=STOP_TIME)
        return float(np.max(np.abs((states[:, 2] - states[0, 2]) / self.step - 1.0)))

    def at_the_end(self, t: float) -> bool:
        """Whether `t` lies within END_MARGIN of the record's end, where one grid sees a turn
        or a crossing that another's last samples have not reached."""
        return math.isfinite(t) and self._clock(t) >= STOP_TIME - END_MARGIN

    def time_tolerance(self, t: float) -> float:
        """How far a time may move at `t` for the response to move by EPSILON."""
        return EPSILON / max(abs(self._at(self.slope, t)), 1e-300)

    def in_band_turn(self, t: float, mean_slope: float) -> bool:
        """Whether the response turns at `t` inside the ±1 BL band (up to EPSILON): an extremum
        the paper's rule may settle at. Turning: a slope below 1 % of `mean_slope`."""
        slow = abs(self._at(self.slope, t)) <= 0.01 * mean_slope
        return slow and abs(self.at(t) - 1.0) < self.band + EPSILON


def disagreements(reference: dict, got: dict, response: Response) -> list[str]:
    """The metrics of `got` (a path's, by name; NaN where none) that disagree with the
    `metrics` command's interpolated `reference`, as text.

    Errors are in units of the response's reach: the step, or the response's largest excursion
    from its start where that is larger (a web pushed by an input force may swing many steps
    the wrong way, and a reading's error grows with the swing)."""
    step = response.step
    reach = max([1.0] + [abs(v) for v in (reference["peak"] and reference["peak"] / step,
                                          reference["undershoot"]) if v is not None])
    wrong = []
    for name in METRICS:
        if name not in got:
            continue
        if name == "settling_time_paper" and _distinct_peaks(reference, got):
            continue  # the rule starts at another of two equal peaks
        want, value = (math.nan if m[name] is None else float(m[name]) for m in (reference, got))
        if math.isnan(want) or math.isnan(value):
            found = value if math.isnan(want) else want
            if math.isnan(want) != math.isnan(value) and not response.at_the_end(found):
                wrong.append(f"{name} {value!r}, metrics {want!r}")
            continue
        if name in VALUES:  # fractions of the step
            error = abs(value - want) / (abs(step) if name == "peak" else 1.0)
        elif name == "rise_time":
            allowed = (response.time_tolerance(reference["rise_start_time"])
                       + response.time_tolerance(reference["rise_end_time"]))
            error = EPSILON * abs(value - want) / allowed
        else:
            error = abs(response.at(value) - response.at(want))
            if name == "settling_time_paper" and reference["peak_time"] > 0.0 and all(
                    response.in_band_turn(t, abs(reference["peak"] / step)
                                          / reference["peak_time"]) for t in (value, want)):
                continue  # the rule's first in-band extremum: a wiggle one grid does not see
            band = {"settling_time_relative": RELATIVE_BAND,
                    "settling_time_absolute": response.band}.get(name)
            if (band is not None and error > EPSILON * reach
                    and response.widest_swing(value, want) < band + EPSILON * reach):
                continue  # two last crossings of an edge the response only touches between
        if not error <= EPSILON * reach:
            wrong.append(f"{name} {value!r}, metrics {want!r} ({error / reach:.2g} of the "
                         f"reach, {reach:.3g} steps)")
    return wrong


def _distinct_peaks(reference: dict, got: dict) -> bool:
    """Whether `got` found its main peak at another extremum than `reference` (the peaks
    themselves are compared as values: equal within EPSILON where this is asked)."""
    times = [m.get("peak_time") for m in (reference, got)]
    return (all(t is not None and math.isfinite(t) for t in times)
            and abs(times[0] - times[1]) > DISTINCT_PEAKS)


def validity_disagrees(reference: dict, valid: bool, values: dict) -> bool:
    """Whether a path's validity flag differs from `metrics`' away from the thresholds."""
    verdict = reference["validity"]
    if bool(valid) == verdict["valid"]:
        return False
    rest_length = float(values.get("radial.restLength", 0.03395))
    lowest = -verdict["lowest_dissipation"] / DISSIPATION_TOLERANCE
    near = (abs(verdict["x_max"] / rest_length - 1.0) < VALIDITY_MARGINS["anchor"]
            or abs(verdict["energy_gain"] - ENERGY_GAIN_LIMIT) < VALIDITY_MARGINS["energy"]
            or 1.0 / VALIDITY_MARGINS["dissipation"] < lowest < VALIDITY_MARGINS["dissipation"])
    return not near


def check_path(path: str, fmu, launcher, preset: str, sets, results) -> None:
    """Assert that each of `results` (per set: None for a refused set, else a mapping with the
    metrics and optionally ``valid``) agrees with `metrics` of the same set."""
    base = resolve(fmu, preset)
    problems = []
    for values, result in zip(sets, results):
        reference = metrics_command(fmu, preset, values)
        where = f"{path}, preset {preset}, set {values}"
        if reference is None:
            if result is not None:
                problems.append(f"{where}: refused by metrics")
            continue
        model = reference["model"]["interpolated"]
        times = [model[n] for n in TIMES] + [result[n] for n in TIMES if n in (result or {})]
        try:  # the exact launch, to STOP_TIME whatever the times
            response = Response(launcher, {**base, **values},
                                [math.nan if t is None else t for t in times])
        except SlingctlError:  # it runs away: the batch library fails it
            if reference["validity"]["valid"] or (result or {}).get("valid", False):
                problems.append(f"{where}: the launch runs away (the batch library fails it), "
                                f"yet metrics says valid {reference['validity']['valid']}, "
                                f"{path} {None if result is None else result.get('valid')}")
            continue
        if result is None:
            problems.append(f"{where}: refused by {path}")
            continue
        wrong = disagreements(model, result, response)
        if "valid" in result and validity_disagrees(reference, result["valid"],
                                                    {**base, **values}):
            wrong.append(f"valid {result['valid']}, metrics {reference['validity']}")
        if wrong:
            problems.append(f"{where}: " + "; ".join(wrong))
    assert not problems, "\n".join(problems)


# ---- batch paths: many sets per call ---------------------------------------------------------------


def _rows(path) -> list:
    """A sweep file's rows as check_path takes them (None for a failed set)."""
    from slingctl.sweep import read_results
    frame = read_results(path)
    return [None if row["status"] == "failed" else row for row in frame.to_dict("records")]


batches = st.tuples(presets, st.lists(parameter_sets, min_size=SETS, max_size=SETS,
                                     unique_by=lambda values: json.dumps(values, sort_keys=True)))


#: Where a sweep runs (the fixture of its executor; None: this process, as a small sweep does),
#: and its base as a preset's name or as values.
SWEEPS = {"sweep": (None, "name"), "process pool": ("pool", "values"), "dask": ("dask", "name")}


@pytest.mark.parametrize("where", SWEEPS)
@seed(SEED)
@settings(BATCHES)
@given(batch=batches)
def test_a_sweep_gives_the_metrics_of_each_set(fmu, launcher, request, tmp_path_factory, where,
                                               batch):
    """Through the batch library: in this process, on a local pool, on Dask."""
    preset, sets = batch
    executor, base = SWEEPS[where]
    output = tmp_path_factory.mktemp("sweep") / "sweep.csv"
    run_sweep(sets, output=output, base=preset if base == "name" else dict(resolve(fmu, preset)),
              executor=executor and request.getfixturevalue(executor), chunk_size=7,
              progress=False, fmu=fmu)
    check_path(where, fmu, launcher, preset, sets, _rows(output))


@seed(SEED)
@settings(BATCHES)
@given(batch=batches)
def test_a_sobol_study_block_gives_the_metrics_of_each_set(fmu, launcher, dask, batch):
    """The study's rows set every variable: the set's value, else the preset's, else the FMU's."""
    preset, sets = batch
    names = sorted(WINDOWS)
    base = resolve(fmu, preset)
    table = settable(fmu)
    kinds = {"Boolean": bool, "Integer": int, "Real": float}
    full = [{name: kinds[table[name].type](values.get(name, base.get(name, table[name].start)))
             for name in names} for values in sets]
    points = np.array([[float(values[name]) for name in names] for values in full])
    outputs = np.full((len(points), len(OUTPUTS)), np.nan)

    def take(first, values):
        outputs[first:first + len(values)] = values
    run_blocks(as_executor(dask), block_task(fmu, LaunchSettings(preset=preset,
                                                                 stop_time=STOP_TIME), names),
               [(first, points[first:first + 10]) for first in range(0, len(points), 10)], take,
               workers=2)
    # a failed launch is all NaN in the study (as one released at the rest height)
    results = [None if np.isnan(row).all() and metrics_command(fmu, preset, values) is None
               else dict(zip(OUTPUTS, row)) for values, row in zip(sets, outputs)]
    check_path("sobol study", fmu, launcher, preset, sets, results)  # the same launches as full


# ---- single-launch paths ---------------------------------------------------------------------------

singles = st.tuples(presets, parameter_sets)


@seed(SEED)
@settings(CI, max_examples=SINGLE_SETS)
@given(single=singles)
def test_a_sweep_launch_on_an_output_grid_gives_the_metrics_of_the_set(fmu, launcher, simulator,
                                                                       single):
    """The sweep's path for Model Exchange and FMUs the batch library was not built from."""
    preset, values = single
    row = evaluate(simulator, LaunchSettings(preset=preset, stop_time=STOP_TIME), values)
    check_path("grid sweep", fmu, launcher, preset, [values],
               [None if row["status"] == "failed" else row])


def _design_point(fmu, preset: str, values: dict):
    """The design search's evaluation of `values`: the positive numbers whose preset value is
    positive are its varied axes (log multiples of that value), the rest its base."""
    base = resolve(fmu, preset)
    table = settable(fmu)
    axes, fixed = [], dict(base)
    for name, value in values.items():
        reference = float(base.get(name, table[name].start or 0.0))
        if table[name].type == "Real" and value > 0.0 and reference > 0.0:
            axes.append(Axis(name, min(value, reference), max(value, reference), reference))
        else:
            fixed[name] = value
    if not axes:  # the search varies at least one parameter: here at its reference value
        mass = float(base.get("spider.mass", table["spider.mass"].start))
        axes.append(Axis("spider.mass", mass / 10.0, mass * 10.0, mass))
    evaluator = _Evaluator(fmu, fixed, axes, [parse_requirement(r) for r in REQUIREMENTS],
                           margin=0.0)
    try:
        return evaluator.at({a.name: float(values.get(a.name, a.reference)) for a in axes})
    finally:
        evaluator.close()


@seed(SEED)
@settings(CI, max_examples=SINGLE_SETS)
@given(single=singles)
def test_the_design_search_evaluates_a_design_to_the_metrics_of_the_set(fmu, launcher, single):
    preset, values = single
    point = _design_point(fmu, preset, values)
    failed = point.note.startswith("the launch failed")
    result = None if failed else {**point.metrics, "valid": point.valid}
    check_path("design", fmu, launcher, preset, [values], [result])


@seed(SEED)
@settings(CI, max_examples=SINGLE_SETS)
@given(single=singles)
def test_the_dashboard_computes_the_metrics_of_the_set(fmu, launcher, dashboard, single):
    """The page's server side (`Dashboard.analyse`, the run every view draws): a design holds
    every parameter of the chosen preset."""
    preset, values = single
    try:
        metrics = dashboard.analyse({**PRESETS[preset], **values, STOP_KEY: STOP_TIME}).metrics
    except SlingctlError:  # the page says why in one line
        metrics = None
    check_path("dashboard", fmu, launcher, preset, [values],
               [None if metrics is None else metrics.to_dict()])


# ---- the single launch itself, and the example ------------------------------------------


@seed(SEED)
@settings(CI, max_examples=50)
@given(single=singles, steps=st.integers(-500, 500))
def test_metrics_reads_a_set_by_its_own_release_and_body_length(fmu, launcher, single, steps):
    """Times are from the set's own release: a release `steps` output intervals later, with as
    much more horizon, changes none of them (a release.time before 0 lets go at 0); the ±1 BL
    settling time is where the response last leaves the set's own body length about the rest
    point (read on the dense response)."""
    preset, values = single
    values = {**values, "release.time": 0.0}
    release = steps * 1e-4
    now = metrics_command(fmu, preset, values)
    later = metrics_command(fmu, preset, {**values, "release.time": release},
                            STOP_TIME + max(release, 0.0))
    assert (now is None) == (later is None)
    if now is None:
        return
    base = resolve(fmu, preset)
    model, shifted = now["model"]["interpolated"], later["model"]["interpolated"]
    times = [m[n] for m in (model, shifted) for n in TIMES if m[n] is not None]
    response = Response(launcher, {**base, **values}, times)
    assert not disagreements(model, shifted, response)
    settled = model["settling_time_absolute"]
    if settled is None or response.step == 0.0:
        return
    after = np.linspace(settled, STOP_TIME, 2001)[1:]
    dense = Response(launcher, {**base, **values}, [settled, *after])
    assert abs(abs(dense.at(settled) - 1.0) - dense.band) < EPSILON or settled == 0.0
    assert max(abs(dense.at(t) - 1.0) for t in after) < dense.band + EPSILON


def test_a_swept_release_time_leaves_the_metrics_as_metrics_gives_them(fmu, tmp_path, capsys):
    """Issue 23's example: `sweep --grid release.time=0,0.01` gives each row the peak time
    `metrics --set release.time=0.01` gives (21.67 ms, from the release; MODEL.md section 6)."""
    output = tmp_path / "release.csv"
    assert main(["sweep", "--fmu", str(fmu), "--grid", "release.time=0,0.01", "-o", str(output),
                 "--no-progress"]) == 0
    from slingctl.sweep import read_results
    rows = read_results(output)
    single = metrics_command(fmu, "sim1", {"release.time": 0.01})["model"]["interpolated"]
    assert single["peak_time"] == pytest.approx(0.02167, abs=5e-6)
    for name in TIMES:
        assert rows[name].to_numpy() == pytest.approx(single[name], abs=1e-6), name


def test_metrics_says_when_it_read_a_finer_grid_than_asked(fmu, capsys):
    """A web 100 times stiffer rises in under a millisecond: read on a grid that gives the rise
    16 samples, which the JSON and the table both say."""
    reading = metrics_command(fmu, "sim1", {"radial.stiffnessScale": 100.0})
    rise = reading["model"]["interpolated"]["rise_time"]
    assert reading["output_interval"] <= rise / 16 < 1e-4
    assert main(["metrics", "--fmu", str(fmu), "--set", "radial.stiffnessScale=100"]) == 0
    assert "read on a finer grid" in capsys.readouterr().out


def test_metrics_reads_a_line_snapping_taut_at_the_peak_on_a_finer_grid(fmu, launcher):
    """A light spider on a stiff web turns within a few samples of 0.1 ms (its tension line
    snaps taut, a radial goes slack at the turn): the parabola through the peak's neighbours
    read it 0.2 % of the step low; `metrics` reads it on a finer grid, to 2e-4 of the step of
    the exact peak (the batch library's dense output, every microsecond)."""
    values = {
        "solver.tolerance": 1.3739800138052442e-07, "spider.diameter": 0.001,
        "spider.bodyLength": 0.0013742950964206026, "spider.mass": 2.450757271409156e-07,
        "tension.diameter": 3.0000000000000013e-06, "formulation.signedQuadraticDrag": False,
        "radial.count": 22, "radial.E": 1725275975.4062493, "radial.xFactor": 0.293475971542883,
        "tension.E": 1539663470.5538905, "radial.restLength": 0.053986325104422195,
        "air.density": 5.960464477539063e-08, "capture.segmentLength": 0.014899155591001379,
        "release.x0": 1e-16, "tension.restLength": 0.16563712647821943,
        "formulation.dragOpposesVelocity": False, "input.force.y": 1e-08,
        "radial.stiffnessScale": 12.56046717151556, "input.force.x": 0.0,
        "air.viscosity": 9.032460648808507e-06, "web.dragScale": 19.484906434443655,
        "release.y0": -0.015, "formulation.trueTensionDirection": False,
        "spider.dragCoefficient": 7.931745864532582,
        "tension.stiffnessScale": 0.04927309595157172,
        "input.tensionRestLengthChange": -1.175494351e-38, "release.time": -0.004199963893303536,
        "radial.diameter": 1.8984435453500815e-06, "radial.length": 0.08924649972585484,
        "capture.segmentsPerRadial": 12}
    reading = metrics_command(fmu, "sim2", values)
    model = reading["model"]["interpolated"]
    dense = launcher.trajectory({**resolve(fmu, "sim2"), **values},
                                np.arange(0.0, STOP_TIME, 1e-6), stop_time=STOP_TIME)
    exact = float(np.max(dense[:, 2] - dense[0, 2]))
    assert reading["output_interval"] < 1e-4
    assert model["peak"] == pytest.approx(exact, abs=2e-4 * 0.015)
