"""A launch's outputs on a time grid, with conversions to numpy, pandas and CSV."""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, Mapping

import numpy as np

from .errors import SlingctlError
from .fileio import atomic_path


class Columns(Mapping):
    """Outputs by name over sample arrays with one column per output, each column made on use.

    A launch records its outputs as rows of a few 2-D arrays; this mapping gives column ``i`` of
    array ``k`` under its name as a view (Boolean columns as ``bool``), made the first time it
    is read, so a launch does not make two dozen views of which a caller reads a few.

    Parameters
    ----------
    places : mapping of str to (int, int)
        Each output's array and column, in output order.
    arrays : sequence of ndarray
        The sample arrays, shape (times, columns).
    """

    def __init__(self, places: Mapping[str, tuple[int, int]], arrays) -> None:
        self._places, self._arrays, self._made = places, arrays, {}

    def __getitem__(self, name: str) -> np.ndarray:
        column = self._made.get(name)
        if column is None:
            array, i = self._places[name]
            column = self._arrays[array][:, i]
            if column.dtype != np.float64 and column.dtype != np.bool_:
                column = column.astype(bool)  # FMI 2 Booleans are ints
            self._made[name] = column
        return column

    def __iter__(self) -> Iterator[str]:
        return iter(self._places)

    def __len__(self) -> int:
        return len(self._places)

    def __repr__(self) -> str:
        return f"Columns({', '.join(self._places)})"


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Every FMU output of one launch, sampled at ``time``.

    Attributes
    ----------
    time : ndarray
        Sample times in s (the release is at ``release_time``); from `Simulator.launch`
        read-only, one array shared by the launches on the same grid.
    values : mapping of str to ndarray
        One array per output variable (``position.y``, ``force.tension.y``, ``taut.tension``...).
    parameters : mapping
        The parameter values the launch ran with (only those set away from the FMU defaults).
    release_time : float
        When the spider let go, in s.
    """

    time: np.ndarray
    values: Mapping[str, np.ndarray]
    parameters: Mapping[str, float | int | bool] = field(default_factory=dict)
    release_time: float = 0.0

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.time
        try:
            return self.values[name]
        except KeyError:
            raise SlingctlError(f"the trajectory has no output '{name}' "
                                f"(it has: {', '.join(self.values)})") from None

    @property
    def names(self) -> list[str]:
        """Output names in FMU order."""
        return list(self.values)

    @property
    def x(self) -> np.ndarray:
        """Spider position x in m."""
        return self["position.x"]

    @property
    def y(self) -> np.ndarray:
        """Spider position y in m (the rest point is 0)."""
        return self["position.y"]

    def to_structured(self) -> np.ndarray:
        """A numpy structured array with a ``time`` field and one field per output."""
        dtype = [("time", "f8")] + [(n, self.values[n].dtype.str) for n in self.values]
        out = np.empty(len(self.time), dtype=dtype)
        out["time"] = self.time
        for name, column in self.values.items():
            out[name] = column
        return out

    def to_dataframe(self):
        """A pandas DataFrame indexed by time."""
        import pandas as pd  # a dependency, imported on use: launches do not need it
        return pd.DataFrame({n: self.values[n] for n in self.values},
                            index=pd.Index(self.time, name="time"))

    def to_csv(self, path: str | os.PathLike, progress=None) -> Path:
        """Write time and every output as CSV, atomically (no partial file on failure).

        `progress` as in :meth:`write_csv`.
        """
        with atomic_path(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as handle:
            self.write_csv(handle, progress)
        return Path(path)

    def write_csv(self, handle, progress=None) -> None:
        """Write time and every output as CSV to an open text `handle` (e.g. sys.stdout).

        `progress`, if given, is called with the number of rows written since its last call,
        every :data:`PROGRESS_ROWS` rows and at the end.
        """
        writer = csv.writer(handle)
        writer.writerow(["time"] + self.names)
        columns = [self.time] + [self.values[n] for n in self.names]
        for number, row in enumerate(zip(*columns), start=1):
            writer.writerow([_cell(v) for v in row])
            if progress is not None and number % PROGRESS_ROWS == 0:
                progress(PROGRESS_ROWS)
        if progress is not None:
            progress(len(self.time) % PROGRESS_ROWS)


#: Rows between two calls of a CSV writer's progress callback.
PROGRESS_ROWS = 10_000


def _cell(value) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "1" if value else "0"
    return repr(float(value))
