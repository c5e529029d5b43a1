"""What a long command tells its user while it works, on stderr: its steps as lines
(``slingctl design: sweeping 729 grid designs ...``) and counted work as a tqdm bar, as the
sweep's. Silent for the Python API and under ``--json`` (stdout is then data alone, and
stderr stays quiet too).
"""

from __future__ import annotations

import sys
from contextlib import contextmanager


class Progress:
    """Progress of one command on stderr; ``Progress(None)`` (:data:`SILENT`) says nothing.

    Parameters
    ----------
    prog : str or None
        How the command's lines start (``"slingctl design"``, ``"analysis/fig67.py"``).
    """

    def __init__(self, prog: str | None) -> None:
        self.prog = prog

    @property
    def shown(self) -> bool:
        """Whether anything is shown (bars included)."""
        return self.prog is not None

    def __call__(self, step: str) -> None:
        """Say that `step` starts: one line ``<prog>: <step> ...``."""
        if self.shown:
            print(f"{self.prog}: {step} ...", file=sys.stderr, flush=True)

    @contextmanager
    def bar(self, total: int | None, what: str, unit: str = "launch"):
        """A tqdm bar of `total` units (None: a count without an end) on stderr, or None when
        silent; advance it with ``bar.update(n)``."""
        if not self.shown:
            yield None
            return
        from tqdm.auto import tqdm
        with tqdm(total=total, desc=what, unit=unit, dynamic_ncols=True,
                  file=sys.stderr) as shown:
            yield shown


#: Says nothing: the default of every function that takes a Progress.
SILENT = Progress(None)


def for_command(command: str, quiet: bool = False) -> Progress:
    """The Progress of ``slingctl <command>``, silent when `quiet` (e.g. under ``--json``)."""
    return SILENT if quiet else Progress(f"slingctl {command}")


def advance(bar, n: int = 1) -> None:
    """Advance a bar of :meth:`Progress.bar` by `n` (nothing for a silent one)."""
    if bar is not None:
        bar.update(n)
