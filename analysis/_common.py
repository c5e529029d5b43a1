"""Shared start of the analysis scripts: find the `slingctl` package of this checkout and run.

The scripts are thin: each runs one analysis of `slingctl.analysis` with its command line
(``--out DIR``, ``--quick``, ``--fmu``, and the analysis's own options; ``--help`` lists them).
Results go to ``results/<name>/`` by default.
"""

from __future__ import annotations

import sys
from pathlib import Path

REPOSITORY = Path(__file__).resolve().parents[1]


def main(name: str) -> int:
    """Run the analysis `name` with this process's arguments; returns the exit status."""
    if str(REPOSITORY) not in sys.path:
        sys.path.insert(0, str(REPOSITORY))  # the checkout's package, installed or not
    from slingctl.analysis.script import main as run_analysis
    return run_analysis(name)
