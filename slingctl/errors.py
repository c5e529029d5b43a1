"""The one exception type users see, and the one place that turns any failure into a message.

:class:`SlingctlError` is a problem the user can fix, said in one line. :func:`user_message` maps
it and the other expected failures (a file that cannot be read or written, memory, an optional
package that is not installed) to that line; anything else is a bug (:func:`bug_report`).
"""

from __future__ import annotations

import errno

#: Where a bug is reported (printed under the traceback of an unexpected exception).
REPORT_BUGS_TO = "the slingshot-web issue tracker (README.md, 'Reporting a bug')"

#: Optional packages (top-level import name) -> the extra of slingctl that installs them.
EXTRAS = {"dash": "dashboard", "plotly": "dashboard", "kaleido": "dashboard",
          "dask": "dask", "distributed": "dask"}
#: What the default install carries (pyproject.toml): missing, the installation is broken.
DEPENDENCIES = ("fmpy", "control", "numpy", "scipy", "matplotlib", "pandas", "tqdm", "SALib")


class SlingctlError(Exception):
    """Bad input (parameter name, value, unit, file) or a failed launch, with what to do."""


#: What to do about a failed read or write, by errno.
_ADVICE = {
    errno.EACCES: "choose a place you can write to (or read), e.g. under your home folder",
    errno.EPERM: "choose a place you can write to (or read), e.g. under your home folder",
    errno.EROFS: "that file system is read-only: choose a place you can write to",
    errno.ENOSPC: "the disk is full: free some space on it or write elsewhere",
    getattr(errno, "EDQUOT", "EDQUOT"): "your disk quota is used up: free some space or write elsewhere",
    errno.EFBIG: "the file is larger than this file system (or a limit) allows: write "
                 "elsewhere or make less output (a shorter --stop-time, a wider "
                 "--output-interval)",
    errno.EISDIR: "give the path of a file, not of a folder",
    errno.ENOTDIR: "give the path of a file, not of a folder",
    errno.ENOENT: "check the path",
}


def _os_message(exc: OSError, path=None) -> str:
    """``<file>: <what the system says>: <what to do>``; the file is `path` when given (the
    file a write was for, rather than its temporary name), else the exception's."""
    where = path if path is not None else exc.filename
    where = "a file the system did not name" if where in (None, "") else str(where)
    what = exc.strerror or str(exc)
    return f"{where}: {what}: {_ADVICE.get(exc.errno, 'check the path and try again')}"


def write_error(exc: OSError, path) -> SlingctlError:
    """The one-line error of a failed write of `path` (the file or folder meant, not a
    temporary one): the path, the system's words and what to do (e.g. a full disk).

    Parameters
    ----------
    exc : OSError
        What the write raised.
    path : path-like
        What was being written.

    Returns
    -------
    SlingctlError
    """
    return SlingctlError("cannot write " + _os_message(exc, path))


def user_message(exc: BaseException) -> str | None:
    """The one-line message for an expected failure, or None when `exc` is a bug.

    Parameters
    ----------
    exc : BaseException
        What a command raised.

    Returns
    -------
    str or None
        ``str(exc)`` for a :class:`SlingctlError`; a message with the file and what to do for
        an ``OSError``; the extra to install for a missing optional package; what to reduce
        for a ``MemoryError``; None for anything else.
    """
    if isinstance(exc, SlingctlError):
        return " ".join(str(exc).split())
    if isinstance(exc, ModuleNotFoundError):
        top = (exc.name or "").split(".")[0]
        if top in EXTRAS:
            return (f"this needs the optional package {top}, which is not installed: "
                    f"pip install \"slingctl[{EXTRAS[top]}]\"")
        if top in DEPENDENCIES:
            return (f"the package {top}, which slingctl needs, is not installed: install "
                    "slingctl again (pip install slingctl, or pip install -e . in a checkout)")
        return None
    if isinstance(exc, MemoryError):
        return ("not enough memory for this request: shorten --stop-time, widen "
                "--output-interval or launch fewer parameter sets")
    if isinstance(exc, OSError) and exc.errno is not None:
        return " ".join(_os_message(exc).split())
    return None


def bug_report(command: str, version: str) -> str:
    """The line printed under the traceback of an unexpected exception.

    Parameters
    ----------
    command : str
        The slingctl command that failed.
    version : str
        slingctl's version.

    Returns
    -------
    str
        One line asking for a bug report, naming both.
    """
    return (f"slingctl {command}: this is a bug in slingctl {version}, not a mistake of yours: "
            f"please report it, with the command line and the traceback above, to "
            f"{REPORT_BUGS_TO}")
