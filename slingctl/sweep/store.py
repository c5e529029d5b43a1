"""The result file of a sweep: CSV, one line per parameter set, appended as chunks finish.

The file has a header line, then one line per finished parameter set whose first cell is the
set's index in the sweep. Every chunk's lines are written in one go and flushed, so a sweep that
is interrupted (Ctrl-C, a kill) keeps every finished chunk; a kill in the middle of a write can
leave a truncated last line (even half a character), which resuming drops. When every set is
done the lines are sorted by index, so an interrupted and resumed sweep ends with the same bytes
as an uninterrupted one.

While a sweep runs, it holds the lock of its file (:mod:`slingctl.outputlock`): a second sweep
into the same file is refused, naming the first. A sweep that replaces an existing file
(``overwrite``) writes its rows beside it, into ``<file>.partial``, and replaces the old file
only when every set is done: a failure or an interruption leaves the old results whole, and
``resume`` continues the partial file.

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
from ..fileio import atomic_path, check_output_file, replace
from ..outputlock import OutputLock
from ..ownership import written_by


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


def partial_path(path: str | os.PathLike) -> Path:
    """Where a sweep replacing `path` writes its rows until it is done: ``<path>.partial``."""
    path = Path(path)
    return path.with_name(path.name + ".partial")


def _index(cell: str) -> int | None:
    """The parameter set index a row's first cell holds, or None (ASCII digits only: ``"²"``
    passes ``str.isdigit`` but is no number)."""
    return int(cell) if cell.isascii() and cell.isdigit() else None


class ResultFile:
    """An open sweep result file; create it with :meth:`open`.

    Attributes
    ----------
    path : Path
        The CSV file the finished sweep is in.
    work : Path
        The file rows are appended to: `path`, or ``<path>.partial`` while a sweep replaces an
        existing `path` (:func:`partial_path`).
    columns : tuple of str
        Its header; the first column is ``index``.
    done : dict of int to list of str
        The rows already in the file when it was opened (for a resumed sweep), by index.
    created : bool
        Whether this open made the work file (rather than resuming one).
    appended : int
        Rows written since the file was opened.
    """

    def __init__(self, path: Path, columns: Sequence[str], done: dict[int, list[str]],
                 created: bool = True, work: Path | None = None,
                 lock: OutputLock | None = None) -> None:
        self.path, self.columns, self.done = path, tuple(columns), done
        self.work = path if work is None else work
        self.created, self.appended = created, 0
        self._lock = lock
        self._handle = open(self.work, "a", encoding="utf-8", newline="")

    @classmethod
    def open(cls, path, columns: Sequence[str], *, resume: bool = False,
             overwrite: bool = False, record: dict | None = None,
             command: str = "slingctl sweep") -> "ResultFile":
        """Open `path` for a sweep with these columns, holding its lock until :meth:`close`.

        Parameters
        ----------
        path : path-like
            The CSV file.
        columns : sequence of str
            The header; the first must be ``index``.
        resume : bool
            Keep the rows of an existing file (it must be this sweep's: same header) and append;
            an interrupted replacement (``<path>.partial``) is continued first.
        overwrite : bool
            Replace an existing file once this sweep is done (its rows go to
            ``<path>.partial`` until then).
        record : dict, optional
            What the sweep is made with (:func:`slingctl.provenance.record`): written as the
            sidecar of a new file, compared with the sidecar of a resumed one.
        command : str
            Who writes the file, named to a second writer the lock refuses.

        Raises
        ------
        SlingctlError
            If another process writes the file, if the file exists and neither `resume` nor
            `overwrite` is given, if a resumed file was made with another `record` (each
            difference named) or has other columns, or if a complete line is not a row.
        """
        path = check_output_file(path, "sweep results file")
        if resume and overwrite:
            raise SlingctlError("resume and overwrite exclude each other: choose one")
        lock = OutputLock(path, command).acquire()
        try:
            work, resumed = _work_file(path, resume, overwrite)
            done = _open_rows(work, tuple(columns), resumed, record, path)
            return cls(path, columns, done, created=not resumed, work=work, lock=lock)
        except BaseException:
            lock.release()
            raise

    def append(self, rows: Sequence[Sequence[str]]) -> None:
        """Write rows of cells (one chunk) and flush them to the operating system."""
        try:
            self._handle.write(_csv_text(rows))
            self._handle.flush()
        except OSError as exc:  # e.g. the disk filled up: the rows before these are kept
            raise write_error(exc, self.path) from None
        self.appended += len(rows)

    def close(self) -> None:
        """Close the file (what was appended stays) and give up its lock."""
        self._handle.close()
        if self._lock is not None:
            self._lock.release()

    def __enter__(self) -> "ResultFile":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def discard(self) -> None:
        """Close and remove the work file and its sidecar (a new sweep that failed before any
        row; an old file it was to replace stays)."""
        self._handle.close()
        self.work.unlink(missing_ok=True)
        provenance.sidecar_path(self.work).unlink(missing_ok=True)
        self.close()

    def finish(self) -> list[list[str]]:
        """Close, write the file sorted by index (atomically, over any old one), and return its
        rows in order."""
        self._handle.close()
        try:
            rows = _read_rows(self.work, self.columns)
            ordered = [rows[index] for index in sorted(rows)]
            with atomic_path(self.path) as tmp:
                tmp.write_text(_csv_text([self.columns, *ordered]), encoding="utf-8")
                if self.work != self.path and provenance.sidecar_path(self.work).exists():
                    replace(provenance.sidecar_path(self.work), provenance.sidecar_path(self.path))
            if self.work != self.path:
                self.work.unlink()
        finally:
            self.close()
        return ordered


def _work_file(path: Path, resume: bool, overwrite: bool) -> tuple[Path, bool]:
    """(the file rows go to, whether it is resumed) for a sweep into `path`."""
    partial = partial_path(path)
    if resume:
        for work in (partial, path):
            if work.exists():
                return work, True
        return path, False
    if overwrite:
        for stale in (partial, provenance.sidecar_path(partial)):
            stale.unlink(missing_ok=True)
        return (partial if path.exists() else path), False
    if partial.exists():
        raise SlingctlError(f"{partial} holds an unfinished sweep that is to replace {path}: "
                            "continue it (--resume) or start again (--overwrite)")
    if path.exists() and written_by(path) is None:
        raise SlingctlError(f"{path} exists and was not written by slingctl: replace it with "
                            "--overwrite, or write elsewhere")
    if path.exists():
        raise SlingctlError(f"{path} exists: resume that sweep (--resume) or replace it "
                            "(--overwrite)")
    return path, False


def _open_rows(work: Path, columns: tuple[str, ...], resumed: bool, record: dict | None,
               path: Path) -> dict[int, list[str]]:
    """The rows already in `work` (none for a new file, which gets its sidecar and header);
    a failed write is named as one of `path`, the results file `work` becomes."""
    if resumed:
        if record is not None:
            _check_record(work, record)
        done = _read_rows(work, columns)
        if not done:
            work.write_text(_csv_text([columns]), encoding="utf-8")
        return done
    if record is not None:
        provenance.write(work, record)
    try:
        work.write_text(_csv_text([columns]), encoding="utf-8")
    except OSError as exc:  # e.g. a full disk: leave neither a header nor a sidecar
        provenance.sidecar_path(work).unlink(missing_ok=True)
        work.unlink(missing_ok=True)
        raise write_error(exc, path) from None
    return {}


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

    The file is cut after its last complete line before it is decoded, so a kill in the middle
    of a multi-byte character (``µJ``) loses only that line. A file whose header itself is
    incomplete has no rows.
    """
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1
    if end < len(data):  # a line cut short by a kill: it is redone
        os.truncate(path, end)
    try:
        text = data[:end].decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        if line == 1:
            raise SlingctlError(f"{path} is not a sweep results file (it is not text): use "
                                "another output file, or --overwrite") from None
        raise SlingctlError(f"{path} line {line} is not UTF-8 text, so not a row of this "
                            f"sweep: {_MENDING}") from None
    lines = text.splitlines()
    if not lines:
        return {}
    if tuple(_parse(lines[0].removeprefix("\ufeff"))) != columns:  # a BOM an editor added
        raise SlingctlError(f"{path} has other columns than this sweep's: it holds another "
                            "sweep (use another output file, or --overwrite)")
    rows: dict[int, list[str]] = {}
    for number, cells in enumerate(csv.reader(lines[1:]), start=2):
        index = _index(cells[0]) if len(cells) == len(columns) else None
        if index is None:
            raise SlingctlError(f"{path} line {number} is not a row of this sweep: {_MENDING}")
        rows.setdefault(index, cells)
    return rows


#: What to do with a damaged line of a results file (not --overwrite: it drops every row).
_MENDING = ("delete that line and resume again (its parameter set is launched again; "
            "--overwrite would discard every finished row)")
