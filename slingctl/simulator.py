"""Run launches through the FMU with fmpy: load and instantiate once, reset between launches."""

from __future__ import annotations

import atexit
import ctypes
import logging
import multiprocessing.util
import os
import shutil
import tempfile
import math
import threading
from ctypes import c_int, c_size_t, c_void_p
from functools import lru_cache
from pathlib import Path
from typing import Callable, Mapping, Sequence

import fmpy
import numpy as np
from fmpy import simulate_fmu
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi3 import FMU3Model, FMU3Slave

from . import parameters as params
from .archives import extract
from .errors import SlingctlError
from .fmulog import STATUS_CATEGORIES, FmuLog
from .locate import fmu_path, native_library
from .modeldesc import model_description, variables
from .pyloop import PythonLoop
from .trajectory import Columns, Trajectory

INTERFACES = ("cs", "me")
#: Most memory the samples of one launch may take, in bytes (checked before allocating).
MEMORY_LIMIT = 2 * 1024**3


def check_memory(samples: int, columns: int) -> None:
    """Refuse a launch whose `samples` x `columns` float64 outputs exceed :data:`MEMORY_LIMIT`.

    Parameters
    ----------
    samples, columns : int
        Rows (time samples) and columns (outputs) of the record.

    Raises
    ------
    SlingctlError
        If ``8 * samples * columns`` bytes exceed :data:`MEMORY_LIMIT`.
    """
    need = samples * columns * 8
    if need > MEMORY_LIMIT:
        raise SlingctlError(f"{samples:,} samples x {columns} outputs would need "
                            f"{need / 1024**3:,.1f} GiB, over the limit of "
                            f"{MEMORY_LIMIT / 1024**3:g} GiB per launch: shorten the stop time, "
                            "widen the output interval or record fewer outputs")


def _output_names(fmu: Path) -> tuple[list[str], list[str]]:
    """Real and Boolean outputs of the FMU, in declaration order."""
    outputs = [v for v in variables(fmu).values() if v.causality == "output"]
    return ([v.name for v in outputs if v.type == "Real"],
            [v.name for v in outputs if v.type == "Boolean"])


def time_grid(stop_time: float, output_interval: float, columns: int = 1) -> np.ndarray:
    """Sample times 0, h, 2h, ... stop_time; stop_time must be a whole number of intervals.

    The grid is refused before it is allocated when `columns` outputs on it would take more
    than :data:`MEMORY_LIMIT`.

    Parameters
    ----------
    stop_time : float
        The horizon, s (> 0).
    output_interval : float
        The spacing h, s, in (0, stop_time].
    columns : int
        How many outputs will be recorded on the grid (for the memory check).

    Returns
    -------
    numpy.ndarray
        ``stop_time / output_interval + 1`` times in s, from 0 to exactly `stop_time`.

    Raises
    ------
    SlingctlError
        For a non-positive or non-finite time, a grid that does not end on `stop_time`, or one
        too large for memory.

    Examples
    --------
    >>> time_grid(0.2, 0.05)
    array([0.  , 0.05, 0.1 , 0.15, 0.2 ])
    """
    return _grid_times(float(stop_time), _grid_steps(stop_time, output_interval, columns))


def _grid_steps(stop_time: float, output_interval: float, columns: int) -> int:
    """The number of intervals of a checked grid (see `time_grid` for the checks)."""
    if not (math.isfinite(stop_time) and stop_time > 0):
        raise SlingctlError("stop time must be a positive number of seconds, not "
                            f"{float(stop_time)!r}")
    if not (math.isfinite(output_interval) and 0 < output_interval <= stop_time):
        raise SlingctlError("output interval must be in (0, stop time], not "
                            f"{float(output_interval)!r}")
    steps = round(stop_time / output_interval)
    check_memory(steps + 1, columns)
    if abs(steps * output_interval - stop_time) > 1e-9 * stop_time:
        raise SlingctlError(f"stop time {stop_time} s is not a whole number of output intervals "
                            f"of {output_interval} s")
    return steps


def _grid_times(stop_time: float, steps: int) -> np.ndarray:
    return np.arange(steps + 1) * (stop_time / steps)


#: Launch grids of up to this many samples are made once per process and shared.
SHARED_GRID_SAMPLES = 100_001


@lru_cache(maxsize=64)
def _checked_steps(stop_time: float, output_interval: float, columns: int) -> int:
    return _grid_steps(stop_time, output_interval, columns)  # a refusal is never cached


def _read_only_grid(stop_time: float, steps: int) -> np.ndarray:
    times = _grid_times(stop_time, steps)
    times.flags.writeable = False
    return times


_shared_grid = lru_cache(maxsize=16)(_read_only_grid)


def launch_grid(stop_time: float, output_interval: float, columns: int) -> np.ndarray:
    """`time_grid`, read-only: a launch's ``Trajectory.time``.

    Launches on the same grid of up to :data:`SHARED_GRID_SAMPLES` samples share one array
    (made once per process), so a launch does not remake its sample times.
    """
    steps = _checked_steps(stop_time, output_interval, columns)
    make = _shared_grid if steps + 1 <= SHARED_GRID_SAMPLES else _read_only_grid
    return make(float(stop_time), steps)


LOOP_LIBRARY = "slingctl_csloop"
_logger = logging.getLogger("slingctl")


@lru_cache(maxsize=1)
def _grid_loops() -> ctypes.CDLL | None:
    """slingctl's compiled co-simulation master loop for this platform (built by build_fmu.py),
    or None, after a one-line warning, when there is none: launches then step in Python."""
    path = native_library(LOOP_LIBRARY)
    try:
        library = ctypes.CDLL(str(path)) if path is not None else None
    except OSError as exc:  # e.g. a library for another architecture
        path, library = f"{path} ({exc})", None
    if library is None:
        _logger.warning("slingctl: warning: no usable native stepping loop for %s (%s); using "
                        "the slower Python loop", fmpy.platform_tuple,
                        path or "build it with `python build_fmu.py`")
        return None
    for name in ("slingctl_fmi2_grid", "slingctl_fmi3_grid"):
        function = getattr(library, name)
        function.argtypes = [c_void_p, c_void_p, c_void_p, c_void_p, c_void_p, c_size_t,
                             c_void_p, c_size_t, c_void_p, c_void_p, c_size_t, c_void_p,
                             ctypes.POINTER(c_size_t)]
        function.restype = c_int
    return library


def _stepping_loop(slave, version: str, real_vrs: list[int], bool_vrs: list[int]):
    """The native loop if this platform has one, else the Python loop."""
    kind = _CoSimulationLoop if _grid_loops() is not None else PythonLoop
    return kind(slave, version, real_vrs, bool_vrs)


class _CoSimulationLoop:
    """The time loop of one Co-Simulation instance: one C call steps the whole grid."""

    def __init__(self, slave, version: str, real_vrs: list[int], bool_vrs: list[int]) -> None:
        dll = slave.dll
        names = (("fmi2DoStep", "fmi2GetReal", "fmi2GetBoolean") if version == "2"
                 else ("fmi3DoStep", "fmi3GetFloat64", "fmi3GetBoolean"))
        loops = _grid_loops()
        self.grid = loops.slingctl_fmi2_grid if version == "2" else loops.slingctl_fmi3_grid
        self.bool_dtype = np.int32 if version == "2" else np.bool_
        self.real_vrs = np.array(real_vrs, dtype=np.uint32)
        self.bool_vrs = np.array(bool_vrs, dtype=np.uint32)
        self._rows = c_size_t(0)
        # the arguments that stay the same from call to call, converted to ctypes once (the
        # arrays above live as long as the loop, so their addresses do not change)
        self._instance_and_functions = (c_void_p(slave.component),
                                        *(ctypes.cast(dll[n], c_void_p) for n in names))
        self._real_vrs = (c_void_p(self.real_vrs.ctypes.data), c_size_t(len(real_vrs)))
        self._bool_vrs = (c_void_p(self.bool_vrs.ctypes.data), c_size_t(len(bool_vrs)))
        self._rows_at = ctypes.byref(self._rows)
        self._times, self._times_at = None, 0  # the last grid and its address (grids are shared)

    def run(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, str | None]:
        """Step through `times`; returns the samples and the failing call, if any."""
        if times is not self._times:
            self._times = np.ascontiguousarray(times, dtype=float)
            self._times_at = self._times.ctypes.data
        times = self._times
        reals = np.empty((len(times), len(self.real_vrs)))
        bools = np.empty((len(times), len(self.bool_vrs)), dtype=self.bool_dtype)
        status = self.grid(*self._instance_and_functions, self._times_at, len(times),
                           *self._real_vrs, _address(reals), *self._bool_vrs, _address(bools),
                           self._rows_at)
        done = self._rows.value
        if status > 1:
            where = "reading the outputs" if done == 0 else f"doStep at t = {times[done - 1]:.6g} s"
            return reals[:done], bools[:done], where
        return reals, bools, None


def _address(array: np.ndarray) -> int:
    """The address of a new (writable, C-contiguous) array's data; cheaper than ``.ctypes.data``."""
    return ctypes.addressof(ctypes.c_char.from_buffer(array)) if array.size else 0


class _Extractions:
    """Each FMU file extracted once per process, into a temporary folder that is removed when
    the last Simulator using it closes, and at exit for those never closed: by atexit, and in
    multiprocessing workers (which leave through ``os._exit``) by multiprocessing's finalizers.
    A forked child never removes the folders of its parent."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._folders: dict[tuple, tuple[str, int]] = {}  # key: (folder, pid of its maker)
        self._users: dict[tuple, int] = {}
        self._finalizer_pid = None
        atexit.register(self.remove_all)

    def acquire(self, fmu: Path) -> tuple[tuple, str]:
        """The key and the folder of `fmu`'s extraction (made on first use)."""
        stat = fmu.stat()
        key = (str(fmu.resolve()), stat.st_mtime_ns, stat.st_size)
        with self._lock:
            if self._finalizer_pid != os.getpid():
                multiprocessing.util.Finalize(self, self.remove_all, exitpriority=0)
                self._finalizer_pid = os.getpid()
            if self._folders.get(key, ("", os.getpid()))[1] != os.getpid():
                del self._folders[key]  # a forked parent's: it may remove it at any time
            if key not in self._folders:
                folder = tempfile.mkdtemp(prefix="slingctl-fmu-")
                try:
                    extract(fmu, folder, "FMU")
                except BaseException:
                    shutil.rmtree(folder, ignore_errors=True)
                    raise
                self._folders[key], self._users[key] = (folder, os.getpid()), 0
            self._users[key] += 1
            return key, self._folders[key][0]

    def release(self, key: tuple) -> None:
        """One user of the extraction `key` is done; the last one removes the folder."""
        with self._lock:
            self._users[key] -= 1
            if self._users[key] == 0:
                folder, pid = self._folders.pop(key)
                del self._users[key]
                if pid == os.getpid():
                    shutil.rmtree(folder, ignore_errors=True)

    def remove_all(self) -> None:
        """Remove every extraction this process made (at exit)."""
        with self._lock:
            for folder, pid in self._folders.values():
                if pid == os.getpid():
                    shutil.rmtree(folder, ignore_errors=True)
            self._folders.clear()
            self._users.clear()


_EXTRACTIONS = _Extractions()


def remove_extractions() -> None:
    """Remove the FMU folders this process extracted (for a process about to ``os._exit``)."""
    _EXTRACTIONS.remove_all()


class Simulator:
    """Launches of the slingshot web through one loaded FMU.

    Parameters
    ----------
    fmu : path, optional
        The FMU; default the one `build_fmu.py` wrote for `fmi_version`.
    fmi_version : {"2", "3"}
        Which FMI version's FMU to use (ignored when `fmu` is given; read from the file).
    interface : {"cs", "me"}
        Co-Simulation (the FMU's own adaptive solver; default) or Model Exchange (fmpy's CVode).

    Examples
    --------
    >>> with Simulator() as sim:                                   # doctest: +SKIP
    ...     trajectory = sim.launch(preset="sim2", overrides={"radial.E": 3.5e9})
    """

    def __init__(self, fmu: str | Path | None = None, fmi_version: str = "2",
                 interface: str = "cs") -> None:
        if interface not in INTERFACES:
            raise SlingctlError(f"interface must be 'cs' or 'me', not {interface!r}")
        self.fmu = Path(fmu) if fmu is not None else fmu_path(fmi_version)
        self.model_description = model_description(self.fmu)
        self.fmi_version = self.model_description.fmiVersion[0]
        self.interface = interface
        self.variables = variables(self.fmu)
        self.real_outputs, self.bool_outputs = _output_names(self.fmu)
        self._log = FmuLog()
        #: Serialises the public calls that drive the instance: a Simulator may be shared by
        #: threads (the dashboard's sessions, linearise's cached one).
        self._lock = threading.RLock()
        missing = [n for n in ("position.y", "release.time") if n not in self.variables]
        if missing:
            raise SlingctlError(f"{self.fmu} is not a slingshot-web FMU (it has no "
                                f"{', '.join(missing)}): give the path of SlingshotWeb.fmu")
        self._instance = self._extraction = None
        try:
            self._extraction, self._unzipped = _EXTRACTIONS.acquire(self.fmu)
            self._instance = self._instantiate()
        except Exception as exc:  # noqa: BLE001 - a damaged binary: OSError, fmpy's Exception
            detail = " ".join(str(exc).split()) or type(exc).__name__
            self.close()
            raise SlingctlError(f"cannot load the FMU {self.fmu} ({detail}): rebuild it with "
                                "`python build_fmu.py`") from None
        self._loops: dict[tuple, _CoSimulationLoop | PythonLoop] = {}
        self._places: dict[tuple, dict[str, tuple[int, int]]] = {}  # Columns of each output set
        self._settable = params.settable(self.fmu)  # what this instance's launches check against

    # -- life cycle -----------------------------------------------------------------------------

    def _instantiate(self):
        md = self.model_description
        kinds = {("2", "cs"): FMU2Slave, ("2", "me"): FMU2Model,
                 ("3", "cs"): FMU3Slave, ("3", "me"): FMU3Model}
        unit = md.coSimulation if self.interface == "cs" else md.modelExchange
        instance = kinds[(self.fmi_version, self.interface)](
            guid=md.guid, unzipDirectory=self._unzipped, modelIdentifier=unit.modelIdentifier,
            instanceName="slingctl")
        if self.fmi_version == "2":
            self._callbacks = self._log.fmi2_callbacks()  # kept alive with the instance
            instance.instantiate(callbacks=self._callbacks)
        else:
            instance.instantiate(logMessage=self._log.fmi3_logger())
        # the messages an error quotes, without logEvents' chatter (with loggingOn = false an
        # FMI 3 FMU logs nothing, an FMI 2 FMU no Discard)
        instance.setDebugLogging(True, list(STATUS_CATEGORIES))
        return instance

    def close(self) -> None:
        """Free the FMU instance, unload it and give up its extracted folder."""
        with self._lock:
            if self._instance is not None:
                self._instance.freeInstance()
                self._instance = None
            if self._extraction is not None:
                _EXTRACTIONS.release(self._extraction)
                self._extraction = None

    def __enter__(self) -> "Simulator":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:  # pragma: no cover - best effort at interpreter exit
        try:
            self.close()
        except Exception:
            pass

    # -- launches -------------------------------------------------------------------------------

    def resolve(self, preset: str = "sim1", overrides: Mapping | None = None,
                assignments: Sequence[str] = ()) -> dict:
        """Checked parameter values for a preset plus overrides (see `parameters.resolve`)."""
        return params.resolve(self.fmu, preset, overrides, assignments)

    def checked(self, values: Mapping) -> dict:
        """`values` checked against the FMU's settable variables (read when it opened): each
        converted to its variable's type and range-checked; an unknown name gets close matches
        (see `parameters.checked_values`)."""
        return params.checked_values(values, self._settable, self.fmu)

    def _apply(self, values: Mapping) -> None:
        inst = self._instance
        if self.fmi_version == "2":
            setters = {"Real": inst.setReal, "Integer": inst.setInteger, "Boolean": inst.setBoolean}
        else:
            setters = {"Real": inst.setFloat64, "Integer": inst.setInt32, "Boolean": inst.setBoolean}
        for name, value in values.items():
            info = self.variables[name]
            self.call(lambda: setters[info.type]([info.vr], [value]), f"setting {name}")

    @property
    def instance(self):
        """The fmpy FMU instance (FMU2Slave, FMU2Model, FMU3Slave or FMU3Model)."""
        return self._instance

    def call(self, action, what: str):
        """Run `action()`; an FMU error becomes a SlingctlError quoting the FMU's last message."""
        try:
            return action()
        except Exception as exc:  # fmpy raises FMICallException on an error status
            raise SlingctlError(f"the FMU refused {what}: {self._log.last()}") from exc

    def _open_instance(self):
        """The FMU instance; a closed Simulator is a SlingctlError."""
        if self._instance is None:
            raise SlingctlError("this Simulator is closed (close() or the end of its `with` "
                                "block freed the FMU): create a new Simulator to launch again")
        return self._instance

    def initialize(self, values: Mapping) -> None:
        """Reset the instance, set `values` and run the FMU's initialisation."""
        with self._lock:
            self._initialize(values)

    def _initialize(self, values: Mapping) -> None:
        inst = self._open_instance()
        self.call(inst.reset, "reset")  # allowed in every state: no terminate needed
        self._apply(values)
        if self.fmi_version == "2":
            self.call(lambda: inst.setupExperiment(startTime=0.0), "setupExperiment")
            self.call(inst.enterInitializationMode, "enterInitializationMode")
        else:
            self.call(lambda: inst.enterInitializationMode(startTime=0.0),
                       "enterInitializationMode")
        self.call(inst.exitInitializationMode, "the parameters")

    def calculated_parameters(self, values: Mapping, names: Sequence[str]) -> dict[str, float]:
        """Values the FMU calculates at initialisation (e.g. ``radial.stiffness``) for `values`."""
        unknown = [n for n in names if n not in self.variables]
        if unknown:
            raise SlingctlError(f"not variables of the FMU: {', '.join(unknown)}")
        with self._lock:
            self._initialize(values)
            get = self._instance.getReal if self.fmi_version == "2" else self._instance.getFloat64
            numbers = self.call(lambda: get([self.variables[n].vr for n in names]),
                                "reading values")
        return dict(zip(names, map(float, numbers)))

    def launch(self, values: Mapping | None = None, *, preset: str = "sim1",
               overrides: Mapping | None = None, assignments: Sequence[str] = (),
               stop_time: float = 0.2, output_interval: float = 1e-4,
               outputs: Sequence[str] | None = None,
               progress: Callable[[float], None] | None = None) -> Trajectory:
        """Run one launch and return every output on the grid 0, h, ..., stop_time.

        Parameters
        ----------
        values : mapping, optional
            Parameter values over the FMU defaults (e.g. from `resolve`; numbers, or strings
            with a unit such as ``"4.5GPa"``), checked like `overrides`; if given, preset,
            overrides and assignments are ignored.
        preset, overrides, assignments
            See `parameters.resolve`.
        stop_time, output_interval : float
            Horizon and output spacing in s.
        outputs : sequence of str, optional
            Record only these outputs (faster); default every output of the FMU.
        progress : callable, optional
            Called with the model time reached, in s, after each step of a Model Exchange
            launch (a Co-Simulation launch runs in one native call and does not call it).
        """
        values = (self.resolve(preset, overrides, assignments) if values is None
                  else self.checked(values))
        with self._lock:
            return self._launch(values, stop_time, output_interval, outputs, progress)

    def _launch(self, values: dict, stop_time: float, output_interval: float,
                outputs: Sequence[str] | None,
                progress: Callable[[float], None] | None = None) -> Trajectory:
        self._open_instance()
        reals_wanted, bools_wanted = self._select(outputs)
        times = launch_grid(stop_time, output_interval,
                            columns=1 + len(reals_wanted) + len(bools_wanted))
        params.check_release(values, self.variables, stop_time)
        if self.interface == "me":
            return self._launch_me(values, times, stop_time, output_interval, reals_wanted,
                                   bools_wanted, progress)
        self._initialize(values)
        key = (tuple(reals_wanted), tuple(bools_wanted))
        if key not in self._loops:
            self._loops[key] = _stepping_loop(
                self._instance, self.fmi_version, [self.variables[n].vr for n in reals_wanted],
                [self.variables[n].vr for n in bools_wanted])
        reals, bools, failure = self._loops[key].run(times)
        if failure:
            raise SlingctlError(f"the launch failed at {failure}: {self._log.last()}")
        return self._trajectory(times, reals, bools, values, reals_wanted, bools_wanted)

    def _select(self, outputs: Sequence[str] | None) -> tuple[list[str], list[str]]:
        if outputs is None:
            return self.real_outputs, self.bool_outputs
        unknown = [n for n in outputs if n not in self.real_outputs + self.bool_outputs]
        if unknown:
            raise SlingctlError(f"not outputs of the FMU: {', '.join(unknown)} "
                                f"(outputs are: {', '.join(self.real_outputs + self.bool_outputs)})")
        return ([n for n in self.real_outputs if n in outputs],
                [n for n in self.bool_outputs if n in outputs])

    def _launch_me(self, values, times, stop_time, output_interval, real_names,
                   bool_names, progress=None) -> Trajectory:
        self.call(self._instance.reset, "reset")
        names = real_names + bool_names
        stepped = None if progress is None else (lambda time, _: progress(time) or True)
        result = self.call(lambda: simulate_fmu(
            self._unzipped, fmi_type="ModelExchange", fmu_instance=self._instance,
            model_description=self.model_description, start_values=dict(values),
            stop_time=stop_time, output_interval=output_interval, output=names,
            relative_tolerance=1e-10, terminate=False, initialize=True,
            step_finished=stepped), "the launch")
        reals = np.column_stack([np.interp(times, result["time"], result[n]) for n in real_names]
                                + [np.empty((len(times), 0))])
        bools = np.column_stack([np.interp(times, result["time"], result[n].astype(float)) > 0.5
                                 for n in bool_names] + [np.empty((len(times), 0), bool)])
        return self._trajectory(times, reals, bools, values, real_names, bool_names)

    def _trajectory(self, times, reals, bools, values, real_names, bool_names) -> Trajectory:
        key = (tuple(real_names), tuple(bool_names))
        places = self._places.get(key)
        if places is None:
            places = self._places[key] = {**{n: (0, i) for i, n in enumerate(real_names)},
                                          **{n: (1, i) for i, n in enumerate(bool_names)}}
        return Trajectory(time=times, values=Columns(places, (reals, bools)),
                          parameters=dict(values),
                          release_time=params.release_time(values, self.variables))
