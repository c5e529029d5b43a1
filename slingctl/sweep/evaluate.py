"""One parameter set of a sweep: one launch, its step metrics, one row of plain values.

The launch is read as MODEL.md section 5 asks of sweeps, and as every other path reads it
(:mod:`slingctl.readout`, with the set's own values over the base): the final value is the web's
rest point, ``y_eq = 0`` absolute (a step of ``-y0``), not the last sample, times are from the
set's release, the ±1 BL band is the set's body length, and a run that never enters a settling
band is reported as not settled (NaN with a reason) rather than as a number. Metrics on an
output grid use the interpolated convention.

Metrics
-------
With the co-simulation interface a chunk of parameter sets is launched in one call of slingctl's
batch library (:mod:`slingctl.batch`: the FMU's own sources, the FMU's doStep), and every metric
is located as an event on the solver's continuous output (convention ``"events"``, no output
grid: the ``output_interval`` column is empty); it agrees with a 1e-12-tolerance reference
integration to about 1e-7 relative. The validity flag reads the extremes at the solver's step
ends. An FMU the library was not built from, and the Model Exchange interface, run launch by
launch through the FMU on an output grid (below).

Output grid
-----------
The FMU's co-simulation results do not depend on the communication step (1 ms and 0.01 ms agree
to 1e-11 m), so the grid only sets how finely the metrics are read off the samples. The worst
metric error against a 0.01 ms grid (times and peak relative; overshoot and undershoot as
fractions of the step; the worst is the rise time in almost every case: the linear
interpolation of the 10 % crossing, where the response curves most) was, for the presets and for
Simulation 2 with one scale changed:

=====================  =========  ==========  ==========  =======================
case                   1 ms       0.5 ms      0.1 ms      default: 0.5 ms, refined
=====================  =========  ==========  ==========  =======================
sim1                   3.6e-3     1.1e-3      3.8e-5      8.4e-5 (0.342 ms)
sim2                   3.2e-3     9.3e-4      7.2e-6      1.2e-4 (0.348 ms)
consistent             3.7e-3     9.9e-4      3.6e-5      8.2e-5 (0.343 ms)
radial x 0.1           1.2e-4     2.6e-5      1.7e-6      2.6e-5
radial x 10            4.4e-2     1.1e-2      4.5e-4      3.7e-4 (0.105 ms)
radial x 100           2.2e-1     1.4e-1      4.5e-3      1.2e-4 (0.0205 ms)
tension x 100          3.7e-3     9.3e-4      7.0e-6      1.2e-4 (0.348 ms)
drag x 0.01            4.7e-3     1.2e-3      5.8e-6      5.7e-5 (0.337 ms)
drag x 100             2.5e-2     1.2e-2      3.9e-4      1.1e-3 (0.127 ms)
=====================  =========  ==========  ==========  =======================

A fixed 1 ms grid misses the ~1e-3 target by a factor 3-4 at the reference parameters; 0.5 ms
meets it there (at 400 samples per launch instead of 2,000 for 0.1 ms), but no fixed grid holds it
over a 0.01x-100x stiffness sweep: a web 100 times stiffer rises in 0.75 ms. So the default grid is
0.5 ms, and a launch is run again on a finer grid where it needs one, by the rule every grid
reading follows (:func:`slingctl.readout.read_trajectory`): its rise time or its shortest swing
spans fewer than :data:`~slingctl.readout.RISE_SAMPLES` (16) output intervals, or its time to the
10 % crossing fewer than 8 (the ``output_interval`` column says which grid a row used). That keeps
every case above within 1.1e-3 (the presets rerun at about 0.34 ms, for their 2.7 ms to the 10 %
crossing).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from ..errors import SlingctlError
from ..metrics import step_metrics
from ..parameters import check_release, checked_values, resolve, settable
from ..readout import RISE_SAMPLES, launch_and_read
from ..simulator import Simulator
from ..validity import ENERGIES, check_extremes, check_failure, check_launch, sweep_columns

#: Default spacing of the output grid in s (see the module docstring).
OUTPUT_INTERVAL = 5e-4

#: Every key of ``StepMetrics.to_dict()`` but ``reasons``, in its order.
METRIC_COLUMNS = tuple(k for k in step_metrics([0.0, 1.0, 2.0], [0.0, 1.0, 1.0]).to_dict()
                       if k != "reasons")
#: The columns of a row after the parameter set's own values.
RESULT_COLUMNS = (("status", "error", "output_interval") + METRIC_COLUMNS
                  + ("reasons", "valid", "invalid_reason"))
#: The result columns that hold text.
TEXT_COLUMNS = ("status", "error", "convention", "reasons", "invalid_reason")
#: What a sweep launch records: y for the metrics, x and the energies for the validity flag.
RECORDED = ("position.x", "position.y") + ENERGIES


def columns(names) -> list[str]:
    """The columns of a sweep over parameters `names`: index, the values, the results."""
    return ["index", *names, *RESULT_COLUMNS]


def row_values(index: int, parameters: Mapping, names, result: Mapping) -> list:
    """One row in the order of ``columns(names)`` (None for a parameter the set does not set)."""
    return [index, *(parameters.get(name) for name in names),
            *(result[column] for column in RESULT_COLUMNS)]


@dataclass(frozen=True)
class LaunchSettings:
    """What every launch of a sweep shares.

    Attributes
    ----------
    preset : str
        Preset the parameter values start from.
    overrides : mapping
        Values set for every launch, on top of the preset (a set's own values win).
    stop_time : float
        Horizon in s.
    output_interval : float
        Spacing of the output grid in s.
    rise_samples : int
        Rerun on a finer grid when the rise time spans fewer intervals than this; 0 never does.
    """

    preset: str = "sim1"
    overrides: Mapping = field(default_factory=dict)
    stop_time: float = 0.2
    output_interval: float = OUTPUT_INTERVAL
    rise_samples: int = RISE_SAMPLES


def flag_columns(sim: Simulator, trajectory, preset: str | None = None) -> dict:
    """The validity flag of a sweep row (``valid``, ``invalid_reason``) from its launch, which
    recorded :data:`RECORDED` (:func:`slingctl.validity.check_launch`), started from `preset`."""
    return sweep_columns(check_launch(trajectory, sim.variables, preset))


def evaluate(sim: Simulator, settings: LaunchSettings, parameters: Mapping) -> dict:
    """Launch one parameter set and return its result columns.

    Parameters
    ----------
    sim : Simulator
        A loaded FMU (reset by each launch).
    settings : LaunchSettings
        What the sweep's launches share.
    parameters : mapping
        This set's parameter values.

    Returns
    -------
    dict
        One value for each of :data:`RESULT_COLUMNS`: ``status`` "ok" or "failed", ``error``
        (the message of a failure, else None), the grid used, every metric (NaN or
        None when it does not exist or the launch failed) and ``reasons``
        (``"metric: why; ..."`` for the NaN metrics of a launch that ran), ``valid`` and
        ``invalid_reason`` (:func:`flag_columns`; a failed launch is not valid).
    """
    try:
        values = sim.resolve(settings.preset, {**settings.overrides, **parameters})
        reading = launch_and_read(sim, values, stop_time=settings.stop_time,
                                  output_interval=settings.output_interval,
                                  outputs=RECORDED, rise_samples=settings.rise_samples)
    except SlingctlError as exc:
        return _failed(str(exc), settings.output_interval)
    return _result(reading.metrics(), reading.output_interval,
                   flag_columns(sim, reading.trajectory, settings.preset))


def _result(metrics, interval, flags: dict) -> dict:
    row = metrics.to_dict()
    reasons = "; ".join(f"{name}: {why}" for name, why in row.pop("reasons").items())
    return {"status": "ok", "error": None, "output_interval": interval, **row,
            "reasons": reasons or None, **flags}


def _failed(message: str, interval) -> dict:
    return {**dict.fromkeys(RESULT_COLUMNS), "status": "failed", "error": message,
            "output_interval": interval, **sweep_columns(check_failure(message))}


def evaluate_batch(launcher, settings: LaunchSettings, sets) -> list[dict]:
    """Launch parameter sets in one call of the batch library; their result columns.

    Parameters
    ----------
    launcher : slingctl.batch.BatchLauncher
        The batch library for the sweep's FMU.
    settings : LaunchSettings
        What the sweep's launches share (the grid settings are not used: metrics are events).
    sets : sequence of mapping
        The parameter sets.

    Returns
    -------
    list of dict
        For each set, as :func:`evaluate` returns; ``output_interval`` is None.
    """
    base = resolve(launcher.fmu, settings.preset, settings.overrides)
    known = settable(launcher.fmu)
    results: list = [None] * len(sets)
    launched, checked = [], []
    for k, values in enumerate(sets):
        try:
            values = checked_values(values, known, launcher.fmu)
            check_release({**base, **values}, launcher.variables, settings.stop_time)
            checked.append(values)
            launched.append(k)
        except SlingctlError as exc:
            results[k] = _failed(str(exc), None)
    names = list(dict.fromkeys([*base, *(name for values in checked for name in values)]))
    matrix = launcher.matrix(names, base, checked)
    numbers, messages = launcher.launch(names, matrix, stop_time=settings.stop_time)
    for k, values, row, how, message in zip(launched, checked, numbers,
                                            launcher.readouts(names, matrix), messages):
        if message:
            results[k] = _failed(message, None)
            continue
        events = launcher.events(row)
        flags = sweep_columns(check_extremes(
            events["x_max"], (events["energy_stored"], events["energy_max"],
                              events["dissipated_min"], events["work_max"]),
            {**base, **values}, launcher.variables, preset=settings.preset))
        results[k] = _result(how.events(events), None, flags)
    return results
