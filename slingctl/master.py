"""slingctl's own co-simulation master: a system of FMI 2.0 Co-Simulation FMUs at a fixed step.

The algorithm is libcosim's fixed-step one, so the two give the same numbers at the same step:

1. instantiate every component, set its parameters, initialise it;
2. transfer: read every connected output and set the input it feeds;
3. every component does one ``doStep(t, h)`` with the inputs it holds (Jacobi: no component
   sees another's new outputs within the step), then transfer again; repeat to the stop time.

Each component's recorded variables are read after initialisation and after every step.
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from .archives import extract
from .errors import SlingctlError
from .fmulog import FmuLog
from .modeldesc import model_description, variables
from .ssp import System

#: Tolerance of "the stop time is a whole number of steps", relative to the step.
STEP_SLACK = 1e-9


@dataclass(frozen=True)
class Result:
    """What a master run recorded.

    Attributes
    ----------
    time : numpy.ndarray
        0, h, 2h, ..., stop (s).
    values : dict
        ``{"component.variable": numpy.ndarray}`` on the time grid.
    """

    time: np.ndarray
    values: dict

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[name]


def steps(stop_time: float, step: float) -> int:
    """The number of steps of size `step` to `stop_time`; an error unless it is whole.

    Parameters
    ----------
    stop_time, step : float
        The horizon and the communication step, s.

    Returns
    -------
    int

    Raises
    ------
    SlingctlError
        If either is not positive or `stop_time` is not a whole number of steps.

    Examples
    --------
    >>> steps(0.2, 5e-4)
    400
    """
    if not (step > 0.0 and stop_time > 0.0):
        raise SlingctlError(f"the step ({step!r} s) and stop time ({stop_time!r} s) must be "
                            "positive")
    n = round(stop_time / step)
    if n < 1 or abs(n * step - stop_time) > STEP_SLACK * step:
        raise SlingctlError(f"the stop time {stop_time:g} s is not a whole number of "
                            f"{step:g}-s steps")
    return n


class _Slave:
    """One component: its fmpy slave, the value references it needs, its log, and whether it
    may be terminated (initialised, and no call failed: FMI 2 allows fmi2Terminate only then)."""

    def __init__(self, name: str, fmu: Path, folder: Path) -> None:
        md = model_description(fmu)
        if md.fmiVersion != "2.0" or md.coSimulation is None:
            raise SlingctlError(f"component '{name}': {fmu.name} is not an FMI 2.0 "
                                "Co-Simulation FMU (the master runs those)")
        self.name = name
        self.vars = variables(fmu)
        self.log = FmuLog()
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=str(extract(fmu, folder / name)),
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.instantiated = self.initialised = self.failed = False

    def instantiate(self) -> None:
        self._callbacks = self.log.fmi2_callbacks()  # kept alive with the instance
        self.call("instantiating", lambda: self.slave.instantiate(callbacks=self._callbacks))
        self.instantiated = True

    def initialise(self, parameters: Mapping, start_time: float) -> None:
        self.call("setting the parameters of", lambda: self.set(parameters))
        self.call("initialising", lambda: self.slave.setupExperiment(None, start_time))
        self.call("initialising", self.slave.enterInitializationMode)
        self.call("initialising", self.slave.exitInitializationMode)
        self.initialised = True

    def call(self, what: str, action):
        """Run `action()`; an FMU error becomes a SlingctlError quoting the FMU's message."""
        try:
            return action()
        except FMICallException:
            self.failed = True
            raise SlingctlError(f"{what} '{self.name}' failed: {self.log.last()}") from None

    def free(self) -> None:
        """Terminate (when FMI 2 allows it) and free the instance."""
        if self.initialised and not self.failed:
            try:
                self.slave.terminate()
            except FMICallException:
                pass
        if self.instantiated:
            self.slave.freeInstance()

    def set(self, values: Mapping) -> None:
        for name, value in values.items():
            info = self.vars[name]
            if info.type == "Boolean":
                self.slave.setBoolean([info.vr], [bool(value)])
            elif info.type == "Integer":
                self.slave.setInteger([info.vr], [int(value)])
            else:
                self.slave.setReal([info.vr], [float(value)])

    def real(self, name: str) -> float:
        """The value of the Real variable `name`."""
        return self.call("reading the outputs of",
                         lambda: self.slave.getReal([self.vars[name].vr]))[0]


def run_system(system: System, step: float, stop_time: float | None = None,
               record: Mapping[str, Sequence[str]] | None = None) -> Result:
    """Run `system` with a fixed communication step.

    Parameters
    ----------
    system : System
        As :func:`slingctl.ssp.read_ssp` returns it (checked).
    step : float
        Communication step, s.
    stop_time : float, optional
        Default: the system's default experiment.
    record : mapping, optional
        ``{component: [Real variable names]}`` to record; default every connected output.

    Returns
    -------
    Result
    """
    stop = system.stop_time if stop_time is None else stop_time
    n = steps(stop - system.start_time, step)
    if record is None:
        record = {}
        for k in system.connections:
            record.setdefault(k.start_element, [])
            if k.start_connector not in record[k.start_element]:
                record[k.start_element].append(k.start_connector)
    folder = Path(tempfile.mkdtemp(prefix="slingctl-master-"))
    slaves: dict[str, _Slave] = {}
    try:
        for c in system.components:
            slaves[c.name] = _Slave(c.name, c.fmu, folder)
        for c in system.components:
            slaves[c.name].instantiate()
            slaves[c.name].initialise(c.parameters, system.start_time)
        links = [(slaves[k.start_element], k.start_connector, slaves[k.end_element],
                  k.end_connector) for k in system.connections]
        names = [(c, v) for c, vs in record.items() for v in vs]
        rows = np.empty((n + 1, len(names)))
        time = system.start_time + step * np.arange(n + 1)

        def transfer_and_record(k: int) -> None:
            values = [(dst, d, src.real(s)) for src, s, dst, d in links]
            for dst, d, value in values:
                dst.call(f"setting {d} at t = {time[k]:.9g} s of", lambda: dst.set({d: value}))
            rows[k] = [slaves[c].real(v) for c, v in names]

        transfer_and_record(0)
        for k in range(n):
            for s in slaves.values():
                s.call(f"the step at t = {time[k]:.9g} s of",
                       lambda s=s, k=k: s.slave.doStep(time[k], step))
            transfer_and_record(k + 1)
        return Result(time, {f"{c}.{v}": rows[:, i] for i, (c, v) in enumerate(names)})
    finally:
        for s in slaves.values():
            s.free()
        shutil.rmtree(folder, ignore_errors=True)
