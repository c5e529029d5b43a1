"""The examples in the docstrings run: every slingctl module and the lessons' check helpers
under doctest (examples marked ``+SKIP`` need a built FMU or a cluster and are shown only)."""

import doctest
import importlib
import pkgutil
import sys
from pathlib import Path

import slingctl

LESSONS_DIR = Path(__file__).resolve().parents[1] / "docs" / "lessons"


def _modules():
    yield slingctl
    for info in pkgutil.walk_packages(slingctl.__path__, prefix="slingctl."):
        if not info.name.endswith("__main__"):
            yield importlib.import_module(info.name)
    sys.path.insert(0, str(LESSONS_DIR))
    yield importlib.import_module("lesson_check")


def test_docstring_examples_pass(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)        # an example that writes a file writes it here
    attempted, failures = 0, []
    for module in _modules():
        result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE,
                                 report=False)
        attempted += result.attempted
        if result.failed:
            failures.append(f"{module.__name__}: {result.failed} of {result.attempted} failed")
    assert not failures, "; ".join(failures)
    assert attempted >= 5, f"only {attempted} docstring examples ran"
