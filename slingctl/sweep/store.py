"""The result file of a sweep: CSV, one line per parameter set, appended as chunks finish.

The file has a header line, then one line per finished parameter set whose first cell is the
set's index in the sweep. Every chunk's lines are written in one go and flushed, so a sweep that
is interrupted (Ctrl-C, a kill) keeps every finished chunk; a kill in the middle of a write can
leave a truncated last line, which resuming drops. When every set is done the lines are sorted by
index, so an interrupted and resumed sweep ends with the same bytes as an uninterrupted one.

Beside the file, its sidecar ``<file>.json`` (:mod:`slingctl.provenance`) records what the sweep
was made with; it is written before the first line and never changed, and a resume that would
make the file with anything else is refused, naming each difference.
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path
from typing import Sequence

from .. import provenance
from ..errors import SlingctlError, write_error
from ..fileio import atomic_path, check_output_file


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
    created : bool
        Whether this open made the file (rather than resuming one).
    appended : int
        Rows written since the file was opened.
    """

    def __init__(self, path: Path, columns: Sequence[str], done: dict[int, list[str]],
                 created: bool = True) -> None:
        self.path, self.columns, self.done = path, tuple(columns), done
        self.created, self.appended = created, 0
        self._handle = open(path, "a", encoding="utf-8", newline="")

    @classmethod
    def open(cls, path, columns: Sequence[str], *, resume: bool = False,
             overwrite: bool = False, record: dict | None = None) -> "ResultFile":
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
        record : dict, optional
            What the sweep is made with (:func:`slingctl.provenance.record`): written as the
            sidecar of a new file, compared with the sidecar of a resumed one.

        Raises
        ------
        SlingctlError
            If the file exists and neither `resume` nor `overwrite` is given, if a resumed
            file was made with another `record` (each difference named) or has other columns,
            or if a complete line is not a row.
        """
        path = check_output_file(path, "sweep results file")
        if resume and overwrite:
            raise SlingctlError("resume and overwrite exclude each other: choose one")
        done: dict[int, list[str]] = {}
        if path.exists() and not (resume or overwrite):
            raise SlingctlError(f"{path} exists: resume that sweep (--resume) or replace it "
                                "(--overwrite)")
        resumed = resume and path.exists()
        if resumed and record is not None:
            _check_record(path, record)
        if resumed:
            done = _read_rows(path, tuple(columns))
        if not resumed:
            if record is not None:
                provenance.write(path, record)
            try:
                path.write_text(_csv_text([columns]), encoding="utf-8")
            except OSError as exc:
                provenance.sidecar_path(path).unlink(missing_ok=True)
                path.unlink(missing_ok=True)
                raise write_error(exc, path) from None
        elif not done:
            path.write_text(_csv_text([columns]), encoding="utf-8")
        return cls(path, columns, done, created=not resumed)

    def append(self, rows: Sequence[Sequence[str]]) -> None:
        """Write rows of cells (one chunk) and flush them to the operating system."""
        try:
            self._handle.write(_csv_text(rows))
            self._handle.flush()
        except OSError as exc:  # e.g. the disk filled up: the rows before these are kept
            raise write_error(exc, self.path) from None
        self.appended += len(rows)

    def close(self) -> None:
        """Close the file (what was appended stays)."""
        self._handle.close()

    def __enter__(self) -> "ResultFile":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def discard(self) -> None:
        """Close and remove the file and its sidecar (a new sweep that failed before any row)."""
        self.close()
        self.path.unlink(missing_ok=True)
        provenance.sidecar_path(self.path).unlink(missing_ok=True)

    def finish(self) -> list[list[str]]:
        """Close, rewrite the file sorted by index (atomically), and return its rows in order."""
        self.close()
        rows = _read_rows(self.path, self.columns)
        ordered = [rows[index] for index in sorted(rows)]
        with atomic_path(self.path) as tmp:
            tmp.write_text(_csv_text([self.columns, *ordered]), encoding="utf-8")
        return ordered


def _check_record(path: Path, record: dict) -> None:
    """Refuse to resume `path` when its sidecar differs from `record` in any compared item."""
    try:
        found = provenance.read(path)
    except SlingctlError as exc:
        raise SlingctlError(f"cannot resume {path}: {exc}") from None
    changes = provenance.differences(found, record)
    if changes:
        raise SlingctlError(f"{path} holds another sweep: {'; '.join(changes)}. Resume with "
                            "the settings it was made with (`slingctl sweep --describe "
                            f"{path}`), or use another output file, or --overwrite")


def _read_rows(path: Path, columns: tuple[str, ...]) -> dict[int, list[str]]:
    """The complete rows of `path` by index (the first of repeats); drops a truncated last line.

    A file whose header itself is incomplete has no rows.
    """
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise SlingctlError(f"{path} is not a sweep results file (it is not text): use another "
                            "output file, or --overwrite") from None
    end = text.rfind("\n") + 1
    if end < len(text):  # a line cut short by a kill: it is redone
        os.truncate(path, len(text[:end].encode("utf-8")))
    lines = text[:end].splitlines()
    if not lines:
        return {}
    if tuple(_parse(lines[0].removeprefix("\ufeff"))) != columns:  # a BOM an editor added
        raise SlingctlError(f"{path} has other columns than this sweep's: it holds another "
                            "sweep (use another output file, or --overwrite)")
    rows: dict[int, list[str]] = {}
    for number, cells in enumerate(csv.reader(lines[1:]), start=2):
        if len(cells) != len(columns) or not cells[0].isdigit():
            raise SlingctlError(f"{path} line {number} is not a row of this sweep")
        rows.setdefault(int(cells[0]), cells)
    return rows

