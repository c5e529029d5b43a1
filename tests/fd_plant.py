"""The web's linear model from central differences of the FMU, driven through fmpy directly
(no slingctl code): an independent path to the matrices slingctl's loop and structure tools
read from the FMU's directional derivatives."""

from __future__ import annotations

import ctypes

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model

STATES = ("position.x", "velocity.x", "position.y", "velocity.y")
LINE = "input.tensionRestLengthChange"
N_STATES = 5      # the four mechanical states and energy.dissipated


class FdWeb:
    """One Model Exchange instance of the web FMU (FMI 2.0) with parameter values set."""

    def __init__(self, fmu, values: dict, folder) -> None:
        md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        settable = {v.name: v for v in md.modelVariables
                    if v.causality in ("parameter", "input") and v.variability != "constant"}
        self.fmu = FMU2Model(guid=md.guid, unzipDirectory=extract(str(fmu), str(folder)),
                             modelIdentifier=md.modelExchange.modelIdentifier,
                             instanceName="fd")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for name, value in values.items():
            v = settable[name]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type in ("Integer", "Enumeration"):
                self.fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])
        self.fmu.exitInitializationMode()
        while self.fmu.newDiscreteStates()[1]:
            pass
        self.fmu.enterContinuousTimeMode()
        self.fmu.setTime(float(values.get("release.time", 0.0)))

    def derivatives(self, state, line: float = 0.0) -> np.ndarray:
        self.fmu.setReal([self.vr[LINE]], [float(line)])
        full = (ctypes.c_double * N_STATES)(*np.asarray(state, float), 0.0)
        self.fmu.setContinuousStates(full, N_STATES)
        out = (ctypes.c_double * N_STATES)()
        self.fmu.getDerivatives(out, N_STATES)
        return np.array(out[:4])

    def plant(self, state, line: float = 0.0, steps=(1e-9, 1e-7, 1e-9, 1e-7),
              line_step: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
        """(A, b): central differences w.r.t. the states and the line input (the steps small
        enough not to cross a line's switch at the taut points of the tests)."""
        state = np.asarray(state, float)
        A = np.empty((4, 4))
        for j, h in enumerate(steps):
            e = np.zeros(4)
            e[j] = h
            A[:, j] = (self.derivatives(state + e, line) - self.derivatives(state - e, line)) \
                / (2.0 * h)
        b = (self.derivatives(state, line + line_step) - self.derivatives(state, line - line_step)) \
            / (2.0 * line_step)
        return A, b

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
