"""A finished sweep's results: the counts, and the result file read back as a DataFrame."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .evaluate import TEXT_COLUMNS


def read_results(path):
    """A sweep's result file as a pandas DataFrame indexed by ``index``, numbers exact.

    Empty cells (a metric that does not exist, no error) read as NaN; the text columns
    (status, error, convention, reasons) are strings even when all empty.

    Parameters
    ----------
    path : path-like
        The sweep's CSV file.

    Returns
    -------
    pandas.DataFrame
        One row per parameter set; values and metrics in SI units.
    """
    import pandas as pd  # a dependency, imported here: sweep workers never read results
    # pandas 3 parses floats exactly by default; pandas 2 only with its round-trip parser
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    return pd.read_csv(path, index_col="index", keep_default_na=False, na_values=[""],
                       dtype=dict.fromkeys(TEXT_COLUMNS, str), **exact)


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep.

    Attributes
    ----------
    path : Path
        The CSV file: one row per parameter set, sorted by index.
    launches : int
        Number of parameter sets.
    failed : int
        How many of them failed (their ``error`` column says why).
    reused : int
        How many rows were already in the file from an interrupted run (``resume``).
    """

    path: Path
    launches: int
    failed: int
    reused: int

    def to_dataframe(self):
        """The rows as a pandas DataFrame indexed by ``index`` (see :func:`read_results`)."""
        return read_results(self.path)
