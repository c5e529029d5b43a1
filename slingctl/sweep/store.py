"""The result file of a sweep: CSV, one line per parameter set, appended as chunks finish.

The file has a header line, then one line per finished parameter set whose first cell is the
set's index in the sweep. Every chunk's lines are written in one go and flushed, so a sweep that
is interrupted (Ctrl-C, a kill) keeps every finished chunk; a kill in the middle of a write can
leave a truncated last line, which resuming drops. When every set is done the lines are sorted by
index, so an interrupted and resumed sweep ends with the same bytes as an uninterrupted one.
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path
from typing import Sequence

from ..errors import SlingctlError
from ..fileio import atomic_path


def format_cell(value) -> str:
    """One CSV cell: "" for None and NaN, exact ``repr`` for floats, one line for text."""
    if isinstance(value, float):  # numpy floats too; not bool
        return "" if value != value else float.__repr__(value)
    if value is None:
        return ""
    if isinstance(value, str):
        return " ".join(value.split())
    return str(value)


def format_row(values: Sequence) -> list[str]:
    """The cells of one row."""
    return [format_cell(value) for value in values]


def _csv_text(rows: Sequence[Sequence[str]]) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerows(rows)
    return buffer.getvalue()


def _parse(line: str) -> list[str]:
    return next(csv.reader([line]))


class ResultFile:
    """An open sweep result file; create it with :meth:`open`.

    Attributes
    ----------
    path : Path
        The CSV file.
    columns : tuple of str
        Its header; the first column is ``index``.
    done : dict of int to list of str
        The rows already in the file when it was opened (for a resumed sweep), by index.
    """

    def __init__(self, path: Path, columns: Sequence[str], done: dict[int, list[str]]) -> None:
        self.path, self.columns, self.done = path, tuple(columns), done
        self._handle = open(path, "a", encoding="utf-8", newline="")

    @classmethod
    def open(cls, path, columns: Sequence[str], *, resume: bool = False,
             overwrite: bool = False) -> "ResultFile":
        """Open `path` for a sweep with these columns.

        Parameters
        ----------
        path : path-like
            The CSV file.
        columns : sequence of str
            The header; the first must be ``index``.
        resume : bool
            Keep the rows of an existing file (it must be this sweep's: same header) and append.
        overwrite : bool
            Replace an existing file.

        Raises
        ------
        SlingctlError
            If the file exists and neither `resume` nor `overwrite` is given, if its header is
            not `columns`, or if a complete line is not a row.
        """
        path = Path(path)
        if resume and overwrite:
            raise SlingctlError("resume and overwrite exclude each other: choose one")
        if not path.parent.is_dir():
            raise SlingctlError(f"cannot write {path}: folder {path.parent} does not exist")
        done: dict[int, list[str]] = {}
        if path.exists() and not (resume or overwrite):
            raise SlingctlError(f"{path} exists: resume that sweep (--resume) or replace it "
                                "(--overwrite)")
        if resume and path.exists():
            done = _read_rows(path, tuple(columns))
        if not done:
            path.write_text(_csv_text([columns]), encoding="utf-8")
        return cls(path, columns, done)

    def append(self, rows: Sequence[Sequence[str]]) -> None:
        """Write rows of cells (one chunk) and flush them to the operating system."""
        self._handle.write(_csv_text(rows))
        self._handle.flush()

    def close(self) -> None:
        """Close the file (what was appended stays)."""
        self._handle.close()

    def __enter__(self) -> "ResultFile":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def finish(self) -> list[list[str]]:
        """Close, rewrite the file sorted by index (atomically), and return its rows in order."""
        self.close()
        rows = _read_rows(self.path, self.columns)
        ordered = [rows[index] for index in sorted(rows)]
        with atomic_path(self.path) as tmp:
            tmp.write_text(_csv_text([self.columns, *ordered]), encoding="utf-8")
        return ordered


def _read_rows(path: Path, columns: tuple[str, ...]) -> dict[int, list[str]]:
    """The complete rows of `path` by index (the first of repeats); drops a truncated last line.

    A file whose header itself is incomplete has no rows.
    """
    text = path.read_text(encoding="utf-8")
    end = text.rfind("\n") + 1
    if end < len(text):  # a line cut short by a kill: it is redone
        os.truncate(path, len(text[:end].encode("utf-8")))
    lines = text[:end].splitlines()
    if not lines:
        return {}
    if tuple(_parse(lines[0])) != columns:
        raise SlingctlError(f"{path} has other columns than this sweep's: it holds another "
                            "sweep (use another output file, or --overwrite)")
    rows: dict[int, list[str]] = {}
    for number, line in enumerate(lines[1:], start=2):
        cells = _parse(line)
        if len(cells) != len(columns) or not cells[0].isdigit():
            raise SlingctlError(f"{path} line {number} is not a row of this sweep")
        rows.setdefault(int(cells[0]), cells)
    return rows

