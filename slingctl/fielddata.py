"""Load a measured launch trajectory from CSV or a MATLAB ``.mat`` file.

The measured launch lives outside the project, in ``shared/data`` beside the
project root (``../shared/data``); it is read from there, never copied.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

CSV_COLUMNS = ("time_s", "x_m", "y_m")
MAT_VARIABLES = ("time", "X_spider", "Y_spider")
MIN_SAMPLES = 3
#: Said when the shared recording is asked for and absent (an installed slingctl, no checkout).
NOT_SHIPPED = ("the field recording TCR71A_kinematics.csv is not shipped with slingctl (a project "
               "checkout reads it from ../shared/data/)")


@dataclass(frozen=True, eq=False)
class FieldTrajectory:
    """A measured launch, relative to its first frame.

    Attributes
    ----------
    t : numpy.ndarray
        Time from the first frame, s (``t[0] == 0``), strictly increasing.
    x, y : numpy.ndarray
        Displacement from the first sample, m (``x[0] == y[0] == 0``); the
        launch is along +y.
    source : pathlib.Path
        The file the trajectory was read from.

    The arrays are read-only.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    source: Path


def default_field_data_path() -> Path:
    """Path of the shared field recording (CSV), ``<project>/../shared/data``.

    Returns
    -------
    pathlib.Path
        ``.../shared/data/TCR71A_kinematics.csv`` (not checked for existence).
    """
    data_dir = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"
    return (data_dir / "TCR71A_kinematics.csv").resolve()


def shared_recording_text() -> str:
    """How help texts name the shared recording: its path, or that it is not shipped."""
    path = default_field_data_path()
    if path.is_file():
        return f"the shared recording {path}"
    return ("the shared recording, not shipped with slingctl (a project checkout reads "
            "../shared/data/TCR71A_kinematics.csv)")


def load_field_data(path) -> FieldTrajectory:
    """Read a measured trajectory from CSV or MATLAB ``.mat``.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.csv`` file with a header row holding the columns ``time_s``,
        ``x_m``, ``y_m`` (in any order; other columns such as ``vy_m_per_s``
        and ``ay_m_per_s2`` are ignored), or a MATLAB v4-v7.2 ``.mat`` file
        holding the vectors ``time``, ``X_spider``, ``Y_spider`` (others
        ignored).  Time in s, positions in m, absolute (camera frame).

    Returns
    -------
    FieldTrajectory
        Time from the first frame and positions relative to the first
        sample.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        If the file type is not ``.csv``/``.mat``, a column or variable is
        missing or not numeric, the vectors differ in length, there are fewer
        than 3 samples, a value is NaN or infinite, or time is not strictly
        increasing.  The message names the file and says how to fix it.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(_not_found(path))
    suffix = path.suffix.lower()
    if suffix == ".csv":
        names, (t, x, y) = CSV_COLUMNS, _read_csv(path)
    elif suffix == ".mat":
        names, (t, x, y) = MAT_VARIABLES, _read_mat(path)
    else:
        raise ValueError(
            f"{path}: unsupported file type {path.suffix!r}; give a .csv with columns "
            f"{', '.join(CSV_COLUMNS)} or a .mat with variables {', '.join(MAT_VARIABLES)}")
    _check(path, names, t, x, y)
    return FieldTrajectory(t=_frozen(t - t[0]), x=_frozen(x - x[0]), y=_frozen(y - y[0]),
                           source=path)


def _not_found(path: Path) -> str:
    """What to say when `path` is not a file: the shared recording is not shipped, or where it
    is when it exists."""
    shared = default_field_data_path()
    if path.resolve() == shared:
        return f"{NOT_SHIPPED}: pass a recording with --field PATH"
    where = f"; the shared recording is at {shared}" if shared.is_file() else ""
    return f"field data file not found: {path}. Pass the path of a .csv or .mat trajectory{where}"


def _read_csv(path):
    # utf-8-sig: a byte-order mark, as Excel's "CSV UTF-8" writes, is not part of the header
    with path.open(newline="", encoding="utf-8-sig") as f:
        rows = [row for row in csv.reader(f) if any(cell.strip() for cell in row)]
    if not rows:
        raise ValueError(f"{path}: the file is empty; expected a header row "
                         f"{','.join(CSV_COLUMNS)} followed by one row per sample")
    header = [name.strip() for name in rows[0]]
    missing = [name for name in CSV_COLUMNS if name not in header]
    if missing:
        raise ValueError(
            f"{path}: missing column(s) {', '.join(missing)} (found: {', '.join(header)}); "
            f"the header row must name the columns {', '.join(CSV_COLUMNS)}")
    columns = []
    for name in CSV_COLUMNS:
        j = header.index(name)
        columns.append(np.array([_csv_number(path, row, j, name, line)
                                 for line, row in enumerate(rows[1:], start=2)]))
    return tuple(columns)


def _csv_number(path, row, j, name, line):
    cell = row[j].strip() if j < len(row) else ""
    if not cell:
        return math.nan  # a missing value; reported by _check with the sample index
    try:
        return float(cell)
    except ValueError:
        raise ValueError(f"{path}, line {line}: column {name} holds {cell!r}, which is not "
                         f"a number; fix or remove that row") from None


def _read_mat(path):
    try:
        import scipy.io  # only .mat files need it
        contents = scipy.io.loadmat(path)
    except NotImplementedError:
        raise ValueError(f"{path}: MATLAB v7.3 (HDF5) files cannot be read; re-save it with "
                         f"save(..., '-v7') or export it as CSV") from None
    except ValueError as exc:
        raise ValueError(f"{path}: not a readable MATLAB .mat file ({exc})") from None
    found = sorted(k for k in contents if not k.startswith("__"))
    missing = [name for name in MAT_VARIABLES if name not in contents]
    if missing:
        raise ValueError(
            f"{path}: missing variable(s) {', '.join(missing)} (found: {', '.join(found)}); "
            f"the file must hold the vectors {', '.join(MAT_VARIABLES)}")
    vectors = [_mat_vector(path, name, contents[name]) for name in MAT_VARIABLES]
    lengths = {name: v.size for name, v in zip(MAT_VARIABLES, vectors)}
    if len(set(lengths.values())) != 1:
        raise ValueError(f"{path}: the variables differ in length "
                         f"({', '.join(f'{k}: {n}' for k, n in lengths.items())}); "
                         f"they must hold one value per frame")
    return tuple(vectors)


def _mat_vector(path, name, value):
    array = np.asarray(value)
    if array.dtype.kind not in "iuf" or sum(n > 1 for n in array.shape) > 1:
        raise ValueError(f"{path}: variable {name} must be a real numeric vector, got "
                         f"{array.dtype} array of shape {array.shape}")
    return array.astype(float).ravel()


def _check(path, names, t, x, y):
    if t.size < MIN_SAMPLES:
        raise ValueError(f"{path}: only {t.size} sample(s); at least {MIN_SAMPLES} are needed "
                         f"for a launch trajectory")
    for name, values in zip(names, (t, x, y)):
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise ValueError(f"{path}: {name} is missing, NaN or infinite at sample {bad[0]} "
                             f"(0-based, {bad.size} bad value(s)); fill or remove those frames")
    steps = np.flatnonzero(np.diff(t) <= 0)
    if steps.size:
        k = int(steps[0]) + 1
        raise ValueError(f"{path}: {names[0]} is not strictly increasing at sample {k} "
                         f"(t = {float(t[k - 1])!r} then {float(t[k])!r}); sort the frames by time and "
                         f"drop duplicates")


def _frozen(array):
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array
