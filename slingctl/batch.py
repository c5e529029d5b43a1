"""Many launches in one foreign call: slingctl's batch library (``slingctl/native/batch.c``).

``build_fmu.py`` compiles the web FMU's own C sources with ``batch.c`` into
``build/slingctl_batch.so`` under the FMU's GUID, so a batch launch is the co-simulation FMU's
``doStep`` (same variable checks and messages, same solver steps) with no FMI calls and no Python
per launch. The step-response metrics are located as events on the solver's continuous output
(``eventmetrics.c``). :class:`BatchLauncher` refuses an FMU whose GUID is not the library's
(another build or another model): callers then use the FMU itself.
"""

from __future__ import annotations

import ctypes
import math
from ctypes import c_char_p, c_double, c_int, c_size_t, c_void_p
from functools import lru_cache
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .errors import SlingctlError
from .locate import native_library
from .modeldesc import model_description, variables
from .readout import REST_POINT, RISE_LIMITS, SETTLING_BAND, Readout, readout

LIBRARY = "slingctl_batch"
#: Bytes kept of each launch's error message.
MESSAGE_SIZE = 512
#: The numbers per launch that ``slingctl_batch_launch`` writes, in its order.
FIELDS = ("rise_start", "rise_end", "peak", "peak_time", "minimum", "settling_relative",
          "settling_absolute", "settling_paper", "extrema_after_peak", "initial", "switches",
          "steps", "x_max", "energy_stored", "energy_max", "dissipated_min", "work_max")
_KINDS = {"Real": 0, "Integer": 1, "Boolean": 2}
#: The version of the library's entry points this module calls (``batch.c``).
INTERFACE_VERSION = 3


@lru_cache(maxsize=1)
def _library() -> ctypes.CDLL:
    path = native_library(LIBRARY)
    if path is None:
        raise SlingctlError(f"slingctl's batch library ({LIBRARY}) is not built for this "
                            "platform: build it (and the FMUs) with `python build_fmu.py`")
    library = ctypes.CDLL(str(path))
    stale = SlingctlError(f"{path} is from another version of slingctl: rebuild it with "
                          "`python build_fmu.py`")
    if not hasattr(library, "slingctl_batch_interface_version"):
        raise stale
    library.slingctl_batch_interface_version.restype = c_int
    if library.slingctl_batch_interface_version() != INTERFACE_VERSION:
        raise stale
    library.slingctl_batch_guid.restype = c_char_p
    library.slingctl_batch_metric_count.restype = c_size_t
    library.slingctl_batch_launch.argtypes = [
        c_size_t, c_size_t, c_void_p, c_void_p, c_void_p, c_double, c_void_p, c_double,
        c_double, c_double, c_void_p, c_int, c_void_p, c_void_p, c_size_t]
    library.slingctl_batch_launch.restype = c_size_t
    library.slingctl_batch_trajectory.argtypes = [
        c_size_t, c_void_p, c_void_p, c_void_p, c_double, c_void_p, c_size_t, c_void_p,
        c_void_p, c_size_t]
    library.slingctl_batch_trajectory.restype = c_int
    if library.slingctl_batch_metric_count() != len(FIELDS):
        raise stale
    return library


class BatchLauncher:
    """Launches of the FMU's model through the batch library.

    Parameters
    ----------
    fmu : path
        The FMU whose model to launch; its GUID must be the library's.

    Raises
    ------
    SlingctlError
        If the library is missing or was built from other sources than the FMU.
    """

    def __init__(self, fmu: str | Path) -> None:
        self.fmu = Path(fmu)
        self.library = _library()
        guid = self.library.slingctl_batch_guid().decode()
        if model_description(self.fmu).guid != guid:
            raise SlingctlError(f"{self.fmu} was not built from the sources of the batch library "
                                "(GUIDs differ): rebuild both with `python build_fmu.py`")
        self.variables = variables(self.fmu)

    def _columns(self, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        unknown = [n for n in names if n not in self.variables]
        if unknown:
            raise SlingctlError(f"not variables of the FMU: {', '.join(unknown)}")
        vrs = np.array([self.variables[n].vr for n in names], dtype=np.uint32)
        kinds = np.array([_KINDS[self.variables[n].type] for n in names], dtype=np.int32)
        return vrs, kinds

    def matrix(self, names: Sequence[str], base: Mapping,
               sets: Sequence[Mapping]) -> np.ndarray:
        """One row per set of `names`' values: the set's own, else `base`'s, else the FMU's
        start value (floats)."""
        defaults = {name: self.variables[name].start for name in names if name in self.variables}
        rows = np.empty((len(sets), len(names)))
        for k, values in enumerate(sets):
            merged = {**defaults, **base, **values}
            rows[k] = [float(merged[name]) for name in names]
        return rows

    def readouts(self, names: Sequence[str], rows: np.ndarray,
                 final_value: float = REST_POINT) -> list[Readout]:
        """How each launch of :meth:`launch` is read: the :func:`slingctl.readout.readout` of
        its row's values (the FMU's defaults for the parameters `names` leave out)."""
        return [readout(dict(zip(names, row)), self.variables, final_value)
                for row in np.asarray(rows, dtype=float).tolist()]

    def launch(self, names: Sequence[str], rows: np.ndarray, *, stop_time: float,
               final_value: float = REST_POINT,
               with_metrics: bool = True) -> tuple[np.ndarray, list[str]]:
        """Launch every row of `rows` (values of `names`) from 0 to `stop_time`.

        Each launch's events are located as its :meth:`readouts` reads it (its own final value
        and body-length band). With ``with_metrics=False`` the launches only integrate (every
        number is NaN): the cost of the integration alone, for benchmarks.

        Returns
        -------
        numpy.ndarray, list of str
            Per launch the numbers of :data:`FIELDS` (times absolute, responses as fractions
            of the step; NaN where a launch failed or an event never happened), and its error
            message ("" if it ran).
        """
        vrs, kinds = self._columns(names)
        rows = np.ascontiguousarray(rows, dtype=float)
        if rows.ndim != 2 or rows.shape[1] != len(names):
            raise SlingctlError(f"need one row of {len(names)} values per launch, "
                                f"not an array of shape {rows.shape}")
        readouts = self.readouts(names, rows, final_value)
        finals = np.array([r.final_value for r in readouts], dtype=float)
        bands = np.array([r.absolute_band for r in readouts], dtype=float)
        out = np.empty((len(rows), len(FIELDS)))
        messages = ctypes.create_string_buffer(len(rows) * MESSAGE_SIZE)
        low, high = RISE_LIMITS
        self.library.slingctl_batch_launch(
            len(rows), len(names), rows.ctypes.data, vrs.ctypes.data, kinds.ctypes.data,
            stop_time, finals.ctypes.data, low, high, SETTLING_BAND, bands.ctypes.data,
            int(with_metrics), out.ctypes.data, messages, MESSAGE_SIZE)
        raw = messages.raw
        texts = [raw[k * MESSAGE_SIZE:(k + 1) * MESSAGE_SIZE].split(b"\0", 1)[0]
                 .decode("utf-8", "replace") for k in range(len(rows))]
        return out, texts

    @staticmethod
    def events(numbers: np.ndarray) -> dict:
        """One launch's row of :meth:`launch` numbers by the names of :data:`FIELDS` (its
        metrics: ``Readout.events`` of its entry of :meth:`readouts`)."""
        return dict(zip(FIELDS, numbers.tolist()))

    @staticmethod
    def metric_arrays(numbers: np.ndarray, readouts: Sequence[Readout]) -> dict[str, np.ndarray]:
        """The main metrics of many launches at once, from their rows of :meth:`launch`
        numbers and their :meth:`readouts` (each as :class:`StepMetrics` names it; NaN where it
        does not exist).

        Returns
        -------
        dict of str to ndarray
            ``rise_time``, ``peak``, ``peak_time``, ``overshoot``, ``settling_time_relative``,
            ``settling_time_absolute``, ``settling_time_paper``.
        """
        column = {name: numbers[:, i] for i, name in enumerate(FIELDS)}
        release = np.array([r.release_time for r in readouts], dtype=float)
        step = np.array([r.final_value for r in readouts], dtype=float) - column["initial"]
        arrays = {"rise_time": column["rise_end"] - column["rise_start"],
                  "peak": column["peak"] * step,
                  "peak_time": column["peak_time"] - release,
                  "overshoot": np.maximum(column["peak"] - 1.0, 0.0),
                  "settling_time_relative": column["settling_relative"] - release,
                  "settling_time_absolute": column["settling_absolute"] - release,
                  "settling_time_paper": column["settling_paper"] - release}
        for values in arrays.values():  # no step (released at the rest height): no metric
            values[step == 0.0] = np.nan
        return arrays

    def trajectory(self, values: Mapping, times, stop_time: float | None = None) -> np.ndarray:
        """States (x, vx, y, vy, energy.dissipated) of one launch of `values` at `times`."""
        names = list(values)
        vrs, kinds = self._columns(names)
        row = np.array([float(values[n]) for n in names])
        times = np.ascontiguousarray(times, dtype=float)
        stop = float(times[-1]) if stop_time is None else stop_time
        if not (times[0] >= 0 and np.all(np.diff(times) > 0) and math.isclose(
                max(stop, times[-1]), stop)):
            raise SlingctlError("times must increase from 0 to at most the stop time")
        states = np.empty((len(times), 5))
        message = ctypes.create_string_buffer(MESSAGE_SIZE)
        if self.library.slingctl_batch_trajectory(
                len(names), row.ctypes.data, vrs.ctypes.data, kinds.ctypes.data, stop,
                times.ctypes.data, len(times), states.ctypes.data, message, MESSAGE_SIZE):
            raise SlingctlError(f"the launch failed: {message.value.decode('utf-8', 'replace')}")
        return states
