"""Write output files atomically: a reader never sees a half-written file, an error leaves none.

A file is written under a temporary name in its folder and renamed over the target only when it
is complete. Before the rename the file's data is flushed to the disk (``fsync``), and after it
the folder's entry, so that after a power loss the target holds the old file or the new one,
never an empty one. Files get the mode the umask gives (0644 under umask 022), as any tool's.
"""

from __future__ import annotations

import argparse
import os
import secrets
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from .errors import SlingctlError, write_error


#: The output path that means standard output (``slingctl launch -o -``).
STDOUT = "-"
_NOT_STDOUT = (f"'{STDOUT}' means standard output, which only `slingctl launch -o -` writes "
               "to: give a file or folder name (./- for a file named '-')")


def output_path(text: str) -> Path:
    """An argparse ``type=`` for an output path: an empty string is refused, not read as ".",
    and so is ``-`` (standard output, which only ``launch`` writes to).

    Raises
    ------
    argparse.ArgumentTypeError
        For an empty or blank path, or ``-`` (a usage error: one line, exit status 2).
    """
    if not text.strip():
        raise argparse.ArgumentTypeError("the path is empty: give a file or folder name")
    if text == STDOUT:
        raise argparse.ArgumentTypeError(_NOT_STDOUT)
    return Path(text)


def output_path_or_stdout(text: str) -> Path | str:
    """:func:`output_path`, or :data:`STDOUT` for ``-``."""
    return STDOUT if text == STDOUT else output_path(text)


def check_writable_folder(folder: Path, target: Path) -> None:
    """Refuse a folder this process cannot create files in (also for root, e.g. /sys).

    The probe is a temporary file named after `target` created in `folder` (which need not be
    `target`'s parent: an existing ancestor of a results folder still to be made).
    """
    create_temporary(Path(folder) / Path(target).name).unlink()


def check_output_file(path: str | os.PathLike, what: str = "output file") -> Path:
    """Refuse an output path that cannot be a file before any work is done.

    Parameters
    ----------
    path : path-like
        Where a file is to be written.
    what : str
        What the file is, for the message (e.g. "CSV file").

    Returns
    -------
    pathlib.Path

    Raises
    ------
    SlingctlError
        For an empty path, an existing folder, a missing parent folder, or a parent that is
        not a folder.
    """
    path = _file_path(path, what)
    check_writable_folder(path.parent, path)
    return path


#: File types a figure is written as (by suffix; matplotlib's own formats).
FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def check_figure_path(path, suffixes: tuple[str, ...] = FIGURE_SUFFIXES) -> Path:
    """`path` as a Path if its suffix is one of `suffixes` (default ``.png``, ``.svg``,
    ``.pdf``) and :func:`check_output_file` accepts it; else a SlingctlError. Checked before any
    work, without importing matplotlib."""
    path = Path(path)
    if path.suffix.lower() not in suffixes:
        raise SlingctlError(f"a figure is written as {', '.join(suffixes)}: not {path}")
    return check_output_file(path, "figure")


def _file_path(path: str | os.PathLike, what: str) -> Path:
    """`path`, refused if it cannot be a file (the checks of :func:`check_output_file` but
    the write probe)."""
    if str(path).strip() == "":
        raise SlingctlError(f"the {what} path is empty: give a file name, e.g. -o results.csv")
    if str(path) == STDOUT:
        raise SlingctlError(f"cannot write the {what} to {_NOT_STDOUT}")
    path = Path(path)
    if path.is_dir():
        raise SlingctlError(f"cannot write the {what} {path}: it is a folder; give a file "
                            f"name, e.g. {path / 'results.csv'}")
    folder = path.parent
    if not folder.exists():
        raise SlingctlError(f"cannot write {path}: folder {folder} does not exist (create it "
                            "first)")
    if not folder.is_dir():
        raise SlingctlError(f"cannot write {path}: {folder} is not a folder")
    return path


def sync_file(path: str | os.PathLike) -> None:
    """Flush the data of the file `path` to the disk (``fsync``)."""
    descriptor = os.open(path, os.O_RDWR | getattr(os, "O_BINARY", 0))
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def sync_folder(folder: str | os.PathLike) -> None:
    """Flush the entries of `folder` (a rename or a new file in it) to the disk.

    Windows keeps a folder's entries with the file's own flush; it cannot open a folder.
    """
    if os.name == "nt":
        return
    descriptor = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def sync_tree(folder: str | os.PathLike) -> None:
    """Flush every file and folder below `folder`, and `folder` itself, to the disk."""
    for place, _, files in os.walk(folder, topdown=False):
        for name in files:
            sync_file(Path(place) / name)
        sync_folder(place)


def replace(source: str | os.PathLike, target: str | os.PathLike) -> None:
    """Move the complete file or folder `source` over `target` durably.

    `source` is flushed to the disk first, then renamed (atomic in one folder), then the
    folder's entry is flushed: after a power loss `target` is the old one or the new one.
    """
    source, target = Path(source), Path(target)
    if source.is_dir():
        sync_tree(source)
    else:
        sync_file(source)
    os.replace(source, target)
    sync_folder(target.parent)


def create_temporary(path: Path) -> Path:
    """A new empty file beside `path` (``.<name>.XXXXXXXX.part``), created with mode 0666 less
    the umask."""
    for _ in range(100):
        tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.part")
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            return tmp
        except FileExistsError:
            continue
        except OSError as exc:
            raise write_error(exc, path) from None
    raise SlingctlError(f"cannot write {path}: no free temporary name in {path.parent}")


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside `path`; it replaces `path` only if the block succeeds."""
    path = _file_path(path, "output file")
    tmp = create_temporary(path)  # refuses a folder it cannot write to, as the probe would
    try:
        yield tmp
        replace(tmp, path)
    except OSError as exc:  # e.g. the disk filled up: say so of `path`, not of the temporary
        tmp.unlink(missing_ok=True)
        raise write_error(exc, path) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write `text` to `path` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


@contextmanager
def new_folder(folder: str | os.PathLike) -> Iterator[Path]:
    """Create `folder` (and missing parents) for the block; remove what it created if the
    block fails, so a failed command leaves no empty folders behind.

    Raises
    ------
    SlingctlError
        If the folder cannot be created (the path, the system's words, what to do).
    """
    folder = Path(folder)
    created = [p for p in (folder, *folder.parents) if not p.exists()]
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise write_error(exc, folder) from None
    try:
        yield folder
    except BaseException:
        for path in created:  # deepest first
            try:
                path.rmdir()
            except OSError:  # not empty (it holds what the block kept) or gone
                break
        raise
