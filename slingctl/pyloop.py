"""The co-simulation time loop in Python, for a platform without slingctl's native loop.

It steps like ``slingctl/native/csloop.c`` (doStep from each sample time to the next, then read
the outputs into that row) through fmpy's calls, at one foreign call per step and output type.
"""

from __future__ import annotations

import numpy as np


class PythonLoop:
    """The time loop of one Co-Simulation instance, one fmpy call at a time.

    Parameters
    ----------
    slave : fmpy.fmi2.FMU2Slave or fmpy.fmi3.FMU3Slave
        The instantiated and initialised FMU.
    version : {"2", "3"}
        Its FMI major version.
    real_vrs, bool_vrs : list of int
        Value references of the Real (Float64) and Boolean outputs to record.
    """

    def __init__(self, slave, version: str, real_vrs: list[int], bool_vrs: list[int]) -> None:
        self.slave, self.version = slave, version
        self.real_vrs, self.bool_vrs = list(real_vrs), list(bool_vrs)

    def run(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, str | None]:
        """Step through `times`; returns the samples and the failing call, if any."""
        slave = self.slave
        get_real = slave.getReal if self.version == "2" else slave.getFloat64
        reals = np.empty((len(times), len(self.real_vrs)))
        bools = np.zeros((len(times), len(self.bool_vrs)), dtype=bool)
        for k, t in enumerate(times):
            if k > 0:
                try:
                    slave.doStep(currentCommunicationPoint=times[k - 1],
                                 communicationStepSize=t - times[k - 1])
                except Exception:  # fmpy raises on an error status; the caller quotes the log
                    return reals[:k], bools[:k], f"doStep at t = {times[k - 1]:.6g} s"
            try:
                if self.real_vrs:
                    reals[k] = get_real(self.real_vrs)
                if self.bool_vrs:
                    bools[k] = slave.getBoolean(self.bool_vrs)
            except Exception:
                return reals[:k], bools[:k], "reading the outputs"
        return reals, bools, None
