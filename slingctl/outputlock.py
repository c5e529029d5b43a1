"""One writer per output: an operating-system lock held while slingctl writes a file or folder.

Two commands writing the same output would mix their results; the second is refused at once,
in one line naming the process that writes it. The lock is taken on a small file beside the
output, ``.<name>.lock`` (``c.csv`` -> ``.c.csv.lock``), which holds the writer's process id and
command. The operating system releases the lock when the writer ends, however it ends: a
killed writer may leave the file behind, and the next writer simply takes it over. The writer
that ends normally removes it. POSIX systems lock with ``fcntl.flock``, Windows with
``msvcrt.locking``.
"""

from __future__ import annotations

import os
from pathlib import Path

from .errors import SlingctlError, write_error

if os.name == "nt":  # pragma: no cover - exercised on Windows only
    import msvcrt

    #: Windows locks a byte range, and a locked range cannot be read by others: lock a byte
    #: far past the text, so the holder's line stays readable.
    _LOCKED_BYTE = 1 << 30

    def _try_lock(descriptor: int) -> bool:
        os.lseek(descriptor, _LOCKED_BYTE, os.SEEK_SET)
        try:
            msvcrt.locking(descriptor, msvcrt.LK_NBLCK, 1)
        except OSError:
            return False
        return True

    def _unlock(descriptor: int) -> None:
        os.lseek(descriptor, _LOCKED_BYTE, os.SEEK_SET)
        msvcrt.locking(descriptor, msvcrt.LK_UNLCK, 1)
else:
    import fcntl

    def _try_lock(descriptor: int) -> bool:
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False
        return True

    def _unlock(descriptor: int) -> None:
        fcntl.flock(descriptor, fcntl.LOCK_UN)


def lock_path(output: str | os.PathLike) -> Path:
    """The lock file of an output: ``results/c.csv`` -> ``results/.c.csv.lock``."""
    output = Path(output)
    return output.with_name(f".{output.name}.lock")


def _holder(descriptor: int) -> str:
    """Who holds the lock, as its file says: "process 1234 (slingctl sweep)"."""
    os.lseek(descriptor, 0, os.SEEK_SET)
    text = os.read(descriptor, 500).decode("utf-8", "replace").strip()
    pid, _, command = text.partition(" ")
    if not pid.isascii() or not pid.isdigit():
        return "another process"
    return f"process {pid}" + (f" ({command})" if command else "")


def _same_file(descriptor: int, path: Path) -> bool:
    """Whether `descriptor` is still the file at `path` (its last holder may have removed it)."""
    try:
        now = os.stat(path)
    except FileNotFoundError:
        return False
    held = os.fstat(descriptor)
    return (held.st_dev, held.st_ino) == (now.st_dev, now.st_ino)


class OutputLock:
    """The lock of one output; take it with :meth:`acquire` or as a context manager.

    Parameters
    ----------
    output : path-like
        The file or folder to be written (it need not exist; its folder must).
    command : str
        Who writes it, for the message another writer gets (e.g. ``"slingctl sweep"``).
    lock_file : path-like, optional
        The lock file (default :func:`lock_path` of `output`).
    """

    def __init__(self, output: str | os.PathLike, command: str,
                 lock_file: str | os.PathLike | None = None) -> None:
        self.output, self.command = Path(output), command
        self.path = lock_path(output) if lock_file is None else Path(lock_file)
        self._descriptor: int | None = None

    def acquire(self) -> "OutputLock":
        """Take the lock, or refuse at once if another process holds it.

        Raises
        ------
        SlingctlError
            If another process writes the output (naming its process id and command), or the
            lock file cannot be made.
        """
        while True:
            try:
                descriptor = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
            except OSError as exc:  # named as the output's: the lock file is slingctl's
                raise write_error(exc, self.output) from None
            if not _try_lock(descriptor):
                holder = _holder(descriptor)
                os.close(descriptor)
                raise SlingctlError(f"{self.output} is being written by {holder}: wait until "
                                    "it ends, or write to another file")
            if _same_file(descriptor, self.path):
                break
            os.close(descriptor)  # taken over from a holder that removed it: lock the new one
        self._descriptor = descriptor
        try:
            os.ftruncate(descriptor, 0)
            os.write(descriptor, f"{os.getpid()} {self.command}\n".encode())
        except OSError as exc:  # e.g. a full disk: leave no lock file behind
            self.release()
            raise write_error(exc, self.output) from None
        return self

    def release(self) -> None:
        """Give the lock up and remove its file (nothing if it is not held)."""
        descriptor, self._descriptor = self._descriptor, None
        if descriptor is None:
            return
        if os.name != "nt":  # removed while locked, so no one can lock the removed file
            self.path.unlink(missing_ok=True)
        _unlock(descriptor)
        os.close(descriptor)
        if os.name == "nt":  # pragma: no cover - an open file cannot be removed there
            try:
                self.path.unlink(missing_ok=True)
            except PermissionError:  # another writer has it open: it is theirs now
                pass

    @property
    def held(self) -> bool:
        """Whether this object holds the lock."""
        return self._descriptor is not None

    def __enter__(self) -> "OutputLock":
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
