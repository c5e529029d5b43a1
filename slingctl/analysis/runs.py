"""Launches of parameter sets read as step responses about the rest point: one table row each.

Every analysis reads a launch the same way (MODEL.md section 5): y(t) is a step response from
y0 to the rest point, so the final value is the true equilibrium y_eq = 0 (absolute), not the
last sample; a run that never enters the settling band by the horizon is *not settled* (its
settling time is NaN and the ``settled`` flag is False), not a number.

In the reference formulation the x-drag is anti-damping while y < 0 (MODEL.md section 4), and with
much web drag the x-motion grows without bound; a row records the largest |x| and whether the
spider went past a radial anchor (``left_web``), where the model's geometry no longer means
anything.
"""

from __future__ import annotations

import math
from typing import Mapping


from ..metrics import step_metrics
from ..progress import advance
from ..simulator import Simulator
from ..trajectory import Trajectory
from ..validity import DRAG_SWITCH, ENERGIES, RADIAL_REST_LENGTH, check_launch, sweep_columns

#: Horizon of a launch in s (the paper stops its simulations at 200 ms).
HORIZON = 0.2
#: Output spacing in s: fine enough that interpolated metrics agree with 1e-4 s to < 0.05 ms.
OUTPUT_INTERVAL = 2e-4
#: The outputs a metrics run records: positions, and the energies the validity check reads.
RECORDED = ("position.x", "position.y") + ENERGIES
#: Step metrics kept per run (SI units: s, m; overshoot and undershoot as fractions).
METRICS = ("rise_time", "peak", "peak_time", "overshoot", "undershoot",
           "settling_time_absolute", "settling_time_paper", "settling_time_relative")
#: Units of the columns :func:`response_row` adds to the metrics.
ROW_UNITS = {"settled": "", "settled_paper": "", "x_max": "m", "left_web": ""}
#: Absolute position of the rest point, the final value of every model launch.
REST_POINT = 0.0


def response_row(trajectory: Trajectory, radial_rest_length: float,
                 body_length: float = 1.75e-3) -> dict:
    """The step metrics and flags of one launch.

    Parameters
    ----------
    trajectory : Trajectory
        A launch that recorded at least ``position.x`` and ``position.y``.
    radial_rest_length : float
        Lre in m: a spider farther than this from the rest point along x has passed an anchor.
    body_length : float
        BL in m, the half-width of the settling band.

    Returns
    -------
    dict
        The `METRICS` (NaN where undefined), ``settled`` / ``settled_paper`` (whether the classical
        +-1 BL and the paper's settling times exist), ``x_max`` (largest |x|, m), ``left_web``
        (past a radial anchor) and the :func:`slingctl.validity.sweep_columns` flag.
    """
    m = step_metrics(trajectory.time, trajectory.y, final_value=REST_POINT,
                     absolute_band=body_length, t0=trajectory.release_time)
    row = {name: getattr(m, name) for name in METRICS}
    row["settled"] = math.isfinite(m.settling_time_absolute)
    row["settled_paper"] = math.isfinite(m.settling_time_paper)
    # the validity check of every slingctl view; the drag switch's default only words the advice
    validity = check_launch(trajectory, {RADIAL_REST_LENGTH: radial_rest_length, DRAG_SWITCH: 0})
    row["x_max"] = validity.x_max
    row["left_web"] = any(p.key == "anchor" for p in validity.problems)
    row.update(sweep_columns(validity))
    return row


def metrics_as_field(t, y, convention: str = "on-sample") -> dict:
    """The `METRICS` of a response read as the field launch is (MODEL.md section 5).

    The final value is the last sample, not the rest point: a measured launch has no known
    equilibrium, and the paper's Table 2 reads its field column this way (on-sample).
    """
    m = step_metrics(t, y, convention=convention)
    return {name: getattr(m, name) for name in METRICS}


class Launcher:
    """Runs launches of one base parameter set with overrides, through one loaded FMU.

    Parameters
    ----------
    preset : str
        Base preset (``sim1``, ``sim2``, ``consistent``, ``1d``).
    fixed : mapping, optional
        Overrides applied to every launch on top of the preset.
    fmu : path, optional
        The FMU (default: the built FMI 2.0 FMU).
    stop_time, output_interval : float
        Horizon and output spacing in s.
    bar : optional
        A bar of :meth:`slingctl.progress.Progress.bar` each launch advances.
    """

    def __init__(self, preset: str = "sim2", fixed: Mapping | None = None, fmu=None, *,
                 stop_time: float = HORIZON, output_interval: float = OUTPUT_INTERVAL,
                 bar=None) -> None:
        self.simulator = Simulator(fmu=fmu)
        self.bar = bar
        self.preset = preset
        self.fixed = dict(fixed or {})
        self.stop_time = stop_time
        self.output_interval = output_interval
        self.simulator.resolve(preset, self.fixed)  # fail early on a bad base

    def values(self, overrides: Mapping | None = None) -> dict:
        """Checked parameter values of the base with `overrides`."""
        return self.simulator.resolve(self.preset, {**self.fixed, **(overrides or {})})

    def launch(self, overrides: Mapping | None = None, outputs=RECORDED) -> Trajectory:
        """One launch of the base with `overrides`, recording `outputs` (None: all)."""
        trajectory = self.simulator.launch(self.values(overrides), stop_time=self.stop_time,
                                           output_interval=self.output_interval,
                                           outputs=outputs)
        advance(self.bar)
        return trajectory

    def parameter(self, name: str, values: Mapping) -> float:
        """The value of a parameter in a resolved set, or the FMU's default for it."""
        return float(values.get(name, self.simulator.variables[name].start))

    def metrics(self, trajectory: Trajectory) -> dict:
        """`response_row` of a launch of this launcher, with its Lre and BL."""
        values = trajectory.parameters
        return response_row(trajectory, self.parameter("radial.restLength", values),
                            self.parameter("spider.bodyLength", values))

    def row(self, overrides: Mapping | None = None) -> tuple[dict, Trajectory]:
        """Metrics row (overrides first) and trajectory of one launch."""
        trajectory = self.launch(overrides)
        return {**dict(overrides or {}), **self.metrics(trajectory)}, trajectory

    def close(self) -> None:
        """Unload the FMU."""
        self.simulator.close()

    def __enter__(self) -> "Launcher":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
