"""The outputs of one command: claimed before its work, written beside, put in place at its end.

A command names every file and folder it writes before it starts its work: :meth:`Outputs.claim`
(a file), :meth:`Outputs.claim_folder` (a folder it writes whole: a report, a Sobol study) or
:meth:`Outputs.claim_results` (a results folder it adds files to: an analysis). Each is checked
(a place that can be written; the rule of :mod:`slingctl.ownership`) and locked
(:mod:`slingctl.outputlock`) until the command ends. The work writes into temporaries beside
them (:meth:`Outputs.staged`, ...); only when the command succeeds are they moved over the old
ones, each flushed to the disk first (:func:`slingctl.fileio.replace`). A failure or an
interruption leaves every old output as it was, and nothing new.

Use it as a context manager: the block's normal end commits, an exception discards.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Collection, Iterator

from .errors import SlingctlError, write_error
from .fileio import check_output_file, check_writable_folder, create_temporary, replace, \
    sync_folder
from .outputlock import OutputLock
from .ownership import check_replaceable

#: The lock file of a results folder, inside it (its parent need not be writable: --out .).
RESULTS_LOCK = ".slingctl-results.lock"


def add_overwrite_option(parser) -> None:
    """--overwrite: replace output files slingctl did not write (:mod:`slingctl.ownership`)."""
    parser.add_argument("--overwrite", action="store_true",
                        help="replace existing output files even if slingctl did not write "
                             "them (without it, only files slingctl wrote are replaced)")


def check_results_folder(out: str | os.PathLike | None) -> None:
    """Refuse, before any work, an ``--out`` that cannot become a results folder (None: the
    default folder, checked when it is claimed).

    Raises
    ------
    SlingctlError
        For an empty path, a path that is a file or below one, or a place that cannot be
        written.
    """
    if out is None:
        return
    if str(out).strip() == "":
        raise SlingctlError("the results folder path is empty: give a folder, e.g. --out "
                            "results/mine")
    folder = Path(out)
    for place in (folder, *folder.absolute().parents):
        if os.path.lexists(place) and not place.is_dir():
            raise SlingctlError(f"cannot make the results folder {folder}: {place} is a "
                                "file; give a folder with --out")
        if place.exists():
            check_writable_folder(place, folder)
            return


def _new_folder(beside: Path, name: str, output: Path) -> Path:
    """An empty folder `beside`/.`name`.XXXX.part with the mode the umask gives, to become
    (part of) `output`."""
    try:
        folder = Path(tempfile.mkdtemp(prefix=f".{name}.", suffix=".part", dir=beside))
    except OSError as exc:
        raise write_error(exc, output) from None
    umask = os.umask(0)
    os.umask(umask)
    folder.chmod(0o777 & ~umask)  # mkdtemp makes it private; an output folder is not
    return folder


@contextmanager
def _named_as(staging: Path, output: Path, whole: bool) -> Iterator[None]:
    """Errors of the block say `output`, the file or folder the user asked for, never
    `staging`, the temporary it is written as.

    An ``OSError`` becomes the one-line :func:`slingctl.errors.write_error` of `output` (of
    the same file inside `output` for a folder): every one of them when the block only writes
    `staging` (`whole`), else only those of a file inside `staging`. A
    :class:`~slingctl.errors.SlingctlError` that names `staging` names `output` instead.
    """
    try:
        yield
    except OSError as exc:
        meant = _meant(exc, staging, output)
        if meant is None and not whole:
            raise
        raise write_error(exc, meant or output) from None
    except SlingctlError as exc:
        text = str(exc)
        if str(staging) not in text:
            raise
        raise SlingctlError(text.replace(str(staging), str(output))) from None


def _meant(exc: OSError, staging: Path, output: Path) -> Path | None:
    """The output that the file `exc` names stands for, if it is `staging` or inside it."""
    for name in (exc.filename, exc.filename2):
        if name in (None, ""):
            continue
        try:
            return output / Path(name).relative_to(staging)
        except (TypeError, ValueError):
            continue
    return None


def _files(folder: Path) -> list[Path]:
    """Every file below `folder`, relative to it, sorted."""
    return sorted(p.relative_to(folder) for p in folder.rglob("*") if not p.is_dir())


class Outputs:
    """What one command writes.

    Parameters
    ----------
    command : str
        The command (``"slingctl launch"``), named to a second writer of the same output.
    overwrite : bool
        The user gave ``--overwrite``: files slingctl did not write may be replaced.
    """

    def __init__(self, command: str, overwrite: bool = False) -> None:
        self.command, self.overwrite = command, overwrite
        self._locks: list[OutputLock] = []
        self._kinds: dict[Path, str] = {}  # claimed output -> "file", "folder" or "results"
        self._staged: dict[Path, Path] = {}  # claimed output -> its temporary, in claim order
        self._made: list[Path] = []  # results folders this command created

    # -- claiming ----------------------------------------------------------------------------

    def _lock(self, output: Path, lock_file: Path | None = None) -> None:
        lock = OutputLock(output, self.command, lock_file)
        self._locks.append(lock.acquire())

    def claim(self, path, what: str = "output file", sidecar: bool = False) -> Path:
        """Claim the file `path`: it can be written, may be replaced, and is locked.

        `sidecar` says that `path` is the sidecar of a results file this command writes too
        (:func:`slingctl.ownership.check_replaceable`).

        Returns
        -------
        pathlib.Path
            `path`, claimed.

        Raises
        ------
        SlingctlError
            For a path that cannot be a file, an existing file slingctl did not write (without
            overwrite), or a file another process writes.
        """
        path = check_output_file(path, what)
        if path not in self._kinds:
            self._lock(path)
            check_replaceable(path, self.overwrite, sidecar=sidecar)
            self._kinds[path] = "file"
        return path

    def claim_folder(self, folder, contents: Collection[str], marker: str,
                     what: str) -> Path:
        """Claim a folder this command writes whole, replacing a previous one.

        Parameters
        ----------
        folder : path-like
            The folder: missing, or holding only names in `contents`.
        contents : collection of str
            The names such a folder holds.
        marker : str
            The one of them that says slingctl wrote the folder (e.g. ``report.json``).
        what : str
            What the folder is, for messages ("report", "Sobol study").

        Raises
        ------
        SlingctlError
            For a file in the way, a parent that is not a writable folder, a folder holding
            anything but `contents` (never replaced: those files are someone's), a folder
            slingctl did not write (without overwrite), or one another process writes.
        """
        if str(folder).strip() == "":
            raise SlingctlError(f"the {what} folder path is empty: give a folder name")
        folder = Path(folder)
        parent = folder.absolute().parent
        if os.path.lexists(folder) and not folder.is_dir():
            raise SlingctlError(f"cannot write the {what} to {folder}: it is a file, not a "
                                "folder; give a folder")
        if not parent.is_dir():
            raise SlingctlError(f"cannot write the {what} to {folder}: {parent} is not an "
                                "existing folder; create it or choose another")
        check_writable_folder(parent, folder)
        self._lock(folder)
        if folder.is_dir():
            names = [p.name for p in folder.iterdir()]
            foreign = sorted(n for n in names if n not in contents)
            if foreign:
                raise SlingctlError(f"{folder} holds files that are not a {what}'s "
                                    f"({', '.join(foreign[:3])}{', ...' if len(foreign) > 3 else ''}"
                                    "): choose another folder or empty it")
            if names:
                check_replaceable(folder / marker, self.overwrite)
                if marker not in names and not self.overwrite:
                    raise SlingctlError(f"{folder} holds no {marker}, so it was not written "
                                        "by slingctl: replace it with --overwrite, or write "
                                        "elsewhere")
        self._kinds[folder] = "folder"
        return folder

    def claim_results(self, folder) -> Path:
        """Claim a results folder this command adds files to (created if missing).

        Each file it writes there replaces an old one only by the rule of
        :mod:`slingctl.ownership`, checked when the command ends (before any is replaced);
        the folder is locked by a file inside it, ``.slingctl-results.lock``.
        """
        check_results_folder(folder)
        folder = Path(folder)
        if not folder.exists():
            try:
                folder.mkdir(parents=True)
            except OSError as exc:
                raise SlingctlError(f"cannot create the results folder {folder}: "
                                    f"{exc.strerror}") from None
            self._made.append(folder)
        self._lock(folder, folder / RESULTS_LOCK)
        self._kinds[folder] = "results"
        return folder

    # -- writing -----------------------------------------------------------------------------

    def _stage(self, output: Path, kind: str, temporary: Path) -> None:
        if self._kinds.get(output) != kind:
            raise ValueError(f"{output} was not claimed as a {kind} of this command")
        self._discard(self._staged.pop(output, None))
        self._staged[output] = temporary

    @contextmanager
    def staged(self, path) -> Iterator[Path]:
        """A new file beside the claimed file `path`, to write; it replaces `path` when the
        command ends well (and is removed if the block fails)."""
        path = Path(path)
        temporary = create_temporary(path)
        try:
            with _named_as(temporary, path, whole=True):
                yield temporary
        except BaseException:
            temporary.unlink(missing_ok=True)
            raise
        self._stage(path, "file", temporary)

    @contextmanager
    def staged_folder(self, folder) -> Iterator[Path]:
        """A new empty folder beside the claimed `folder` (of :meth:`claim_folder` or
        :meth:`claim_results`), to write into; it takes `folder`'s place (whole, or file by
        file for a results folder) when the command ends well."""
        folder = Path(folder)
        kind = self._kinds.get(folder, "folder")
        beside = folder if kind == "results" else folder.absolute().parent
        staging = _new_folder(beside, folder.name or "results", folder)
        try:
            with _named_as(staging, folder, whole=False):
                yield staging
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise
        self._stage(folder, kind, staging)

    # -- ending ------------------------------------------------------------------------------

    def commit(self) -> None:
        """Put every staged output in place (claimed last first: a sidecar before its file)."""
        for output in reversed(list(self._staged)):
            kind = self._kinds[output]
            if kind == "results":
                staging = self._staged[output]
                for name in _files(staging):
                    check_replaceable(output / name, self.overwrite,
                                      sidecar=(staging / name).with_suffix("").is_file())
        for output in reversed(list(self._staged)):
            staging = self._staged.pop(output)
            kind = self._kinds[output]
            if kind == "file":
                replace(staging, output)
            elif kind == "folder":
                _swap_folder(staging, output)
            else:
                for name in _files(staging):
                    (output / name).parent.mkdir(parents=True, exist_ok=True)
                    replace(staging / name, output / name)
                shutil.rmtree(staging, ignore_errors=True)
        self._made.clear()

    @staticmethod
    def _discard(staging: Path | None) -> None:
        if staging is None:
            return
        if staging.is_dir():
            shutil.rmtree(staging, ignore_errors=True)
        else:
            staging.unlink(missing_ok=True)

    def close(self) -> None:
        """Remove what is staged and not committed, and every folder this command made for
        nothing; give up the locks."""
        for staging in self._staged.values():
            self._discard(staging)
        self._staged.clear()
        for lock in reversed(self._locks):
            lock.release()
        self._locks.clear()
        for folder in reversed(self._made):
            try:
                folder.rmdir()
            except OSError:  # not empty: someone else's files arrived meanwhile
                pass
        self._made.clear()

    def __enter__(self) -> "Outputs":
        return self

    def __exit__(self, kind, value, traceback) -> None:
        try:
            if kind is None:
                self.commit()
        finally:
            self.close()


def _swap_folder(staging: Path, folder: Path) -> None:
    """Put the complete folder `staging` in the place of `folder` (which may exist)."""
    old = staging.with_suffix(".old")
    if folder.exists():
        folder.rename(old)
    try:
        replace(staging, folder)
    except BaseException:
        if old.exists():
            old.rename(folder)
        raise
    shutil.rmtree(old, ignore_errors=True)
    sync_folder(folder.absolute().parent)
