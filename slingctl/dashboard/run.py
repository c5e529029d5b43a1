"""One launch analysed for the dashboard's views: trajectory, metrics, poles, equivalents.

Everything here calls slingctl's own API (the FMU through :class:`~slingctl.simulator.Simulator`,
:func:`~slingctl.metrics.step_metrics`, :func:`~slingctl.linearise.linearise`,
:func:`~slingctl.equivalent.equivalent_second_order`); no physics is computed in Python.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from ..equivalent import equivalent_second_order
from ..errors import SlingctlError
from ..fielddata import FieldTrajectory
from ..linearise import linearise
from ..metrics import StepMetrics, step_metrics
from ..parameters import settable
from ..readout import REST_POINT, RISE_LIMITS, launch_and_read
from ..simulator import Simulator
from ..trajectory import Trajectory
from ..validity import Validity, check_launch, outside_silk

#: Launch horizon of the page, s (MODEL.md section 5: simulations end at 200 ms).
STOP_TIME = 0.2
#: Output spacing of the page, s: dense enough for the metrics, light enough to redraw fast.
OUTPUT_INTERVAL = 2.5e-4
#: The preset under the page's values: Simulation 1 sets nothing, so only the values given count.
BASE_PRESET = "sim1"
#: Final value of every model run: the rest point, the web's only equilibrium (MODEL.md 5).
MODEL_FINAL_VALUE = REST_POINT


@dataclass(frozen=True, eq=False)
class Run:
    """A launch and what the dashboard shows about it.

    Attributes
    ----------
    parameters : mapping
        Every settable parameter of the FMU, SI: the values set, else the FMU's defaults.
    trajectory : Trajectory
        Every output of the launch.
    metrics : StepMetrics
        Step metrics of ``position.y`` with the rest point as final value (interpolated
        convention; on the dense grid it equals on-sample to within one output interval).
    operating_points : tuple of OperatingPoint
        The launch's linearisations (:func:`slingctl.linearise.linearise`).
    equivalents : tuple of SecondOrderEstimate
        Equivalent second-order systems of the whole launch.
    validity : Validity
        Whether the launch stays inside what its formulation represents
        (:func:`slingctl.validity.check_launch`).
    flags : tuple of str
        What no spider or silk can be, though the model runs it
        (:func:`slingctl.validity.outside_silk`).
    slow : str
        Why the launch has no operating points (it does not rise halfway to the rest point
        by the stop time: a slow launch, not a failure), else empty.
    """

    parameters: Mapping
    trajectory: Trajectory
    metrics: StepMetrics
    operating_points: tuple
    equivalents: tuple
    validity: Validity
    flags: tuple = ()
    slow: str = ""

    @property
    def body_length(self) -> float:
        """Body length BL in m (the unit of the settling band)."""
        return float(self.parameters["spider.bodyLength"])


def default_parameters(simulator: Simulator) -> dict:
    """Every settable parameter of the simulator's FMU at its declared start value.

    Parameters
    ----------
    simulator : Simulator
        The FMU's runner.

    Returns
    -------
    dict
        ``{name: value}``, Booleans as ``bool``, Integers as ``int``, Reals as ``float``.
    """
    kinds = {"Boolean": bool, "Integer": int, "Real": float}
    return {name: kinds[info.type](info.start or 0)
            for name, info in settable(simulator.fmu).items()}


def preset_parameters(simulator: Simulator, preset: str) -> dict:
    """Every settable parameter of a preset (its values over the FMU's defaults).

    Parameters
    ----------
    simulator : Simulator
        The FMU's runner.
    preset : str
        A key of :data:`slingctl.parameters.PRESETS`.

    Returns
    -------
    dict
        ``{name: value}`` for every settable parameter, checked by ``simulator.resolve``.
    """
    return {**default_parameters(simulator), **simulator.resolve(preset)}


def analyse(simulator: Simulator, values: Mapping, *, output_interval: float = OUTPUT_INTERVAL,
            stop_time: float = STOP_TIME) -> Run:
    """Launch once through the FMU and analyse the launch.

    Parameters
    ----------
    simulator : Simulator
        The FMU's runner (not thread-safe: a server holds a lock around this call).
    values : mapping
        Parameter values to set, SI; each is checked against the FMU's declared range first.
    output_interval, stop_time : float
        Output spacing and horizon in s.

    Returns
    -------
    Run
        The launch, its step metrics, operating points and equivalent second-order systems.

    Raises
    ------
    SlingctlError
        If a value is out of range or the launch fails.
    """
    checked, parameters, trajectory, metrics = launch_metrics(
        simulator, values, output_interval=output_interval, stop_time=stop_time)
    try:
        points, slow = linearise(checked, trajectory, fmu=simulator.fmu), ""
    except SlingctlError as exc:  # e.g. a launch too slow to rise halfway by the stop time
        points, slow = [], str(exc)
    equivalents = equivalent_second_order(trajectory, final_value=MODEL_FINAL_VALUE,
                                          operating_points=points)
    return Run(parameters=parameters, trajectory=trajectory, metrics=metrics,
               operating_points=tuple(points), equivalents=tuple(equivalents),
               validity=check_launch(trajectory, simulator.variables),
               flags=tuple(outside_silk(parameters, simulator.variables)), slow=slow)


def launch_metrics(simulator: Simulator, values: Mapping, *,
                   output_interval: float = OUTPUT_INTERVAL,
                   stop_time: float = STOP_TIME) -> tuple:
    """One launch and its step metrics (before the linearisation of :func:`analyse`), read as
    every path reads it (:func:`slingctl.readout.launch_and_read`: on a finer grid where it
    needs one).

    Returns
    -------
    tuple
        The checked values set, every parameter (SI), the Trajectory and its StepMetrics.
    """
    checked = simulator.resolve(BASE_PRESET, overrides=values)
    parameters = {**default_parameters(simulator), **checked}
    reading = launch_and_read(simulator, checked, stop_time=stop_time,
                              output_interval=output_interval, final_value=MODEL_FINAL_VALUE)
    return checked, parameters, reading.trajectory, reading.metrics()


@dataclass(frozen=True, eq=False)
class FieldRun:
    """A measured launch and its metrics, read as the paper reads it (MODEL.md section 5).

    Attributes
    ----------
    record : FieldTrajectory
        The recording, relative to its first frame.
    metrics : StepMetrics
        Final value the last frame, on-sample convention (the paper's Table 2 field column).
    equivalents : tuple of SecondOrderEstimate
        Equivalent second-order systems of the record, on-sample.
    """

    record: FieldTrajectory
    metrics: StepMetrics
    equivalents: tuple


def analyse_field(record: FieldTrajectory, body_length: float) -> FieldRun:
    """The step metrics and equivalent systems of a measured launch.

    Parameters
    ----------
    record : FieldTrajectory
        The recording.
    body_length : float
        Half-width of the settling band, m.

    Returns
    -------
    FieldRun
    """
    metrics = step_metrics(record.t, record.y, rise_limits=RISE_LIMITS,
                           absolute_band=body_length, convention="on-sample")
    equivalents = equivalent_second_order(record, final_value=None, convention="on-sample")
    return FieldRun(record=record, metrics=metrics, equivalents=tuple(equivalents))
