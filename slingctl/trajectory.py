"""A launch's outputs on a time grid, with conversions to numpy, pandas and CSV."""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import numpy as np

from .errors import SlingctlError
from .fileio import atomic_path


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

    def to_csv(self, path: str | os.PathLike) -> Path:
        """Write time and every output as CSV, atomically (no partial file on failure)."""
        with atomic_path(path) as tmp, open(tmp, "w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["time"] + self.names)
            columns = [self.time] + [self.values[n] for n in self.names]
            for row in zip(*columns):
                writer.writerow([_cell(v) for v in row])
        return Path(path)


def _cell(value) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "1" if value else "0"
    return repr(float(value))
