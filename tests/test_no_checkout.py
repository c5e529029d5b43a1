"""slingctl installed without a checkout: the package alone, its FMUs in ``slingctl/_built/`` as a
wheel lays them out (`buildtools/wheel.py`), nothing of the project beside it. The shared field
recording is not shipped: every command that reads it by default says so in one line and how
to pass one (``--field PATH``), and no help text names a checkout's ``build/`` or a path inside
the installed package. (tests/test_platforms_wheel.py checks the same against a real wheel.)
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT

FIELD = ROOT.parent / "shared" / "data" / "TCR71A_kinematics.csv"
#: Commands that read the shared recording unless given --field PATH.
NEEDS_RECORDING = (["table2"], ["analysis", "fig45", "--quick"], ["analysis", "fit", "--quick"],
                   ["dashboard", "--field"])


@pytest.fixture(scope="module")
def site(fmu_paths, tmp_path_factory) -> Path:
    """A folder holding only the package, with the checkout's build/ as its ``_built/``."""
    site = tmp_path_factory.mktemp("site")
    ignore = shutil.ignore_patterns("__pycache__", "_built")
    shutil.copytree(ROOT / "slingctl", site / "slingctl", ignore=ignore)
    shutil.copytree(ROOT / "build", site / "slingctl" / "_built",
                    ignore=shutil.ignore_patterns("docs", "*.o", "tmp*"))
    return site


def run_installed(site: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(site)}
    return subprocess.run([sys.executable, "-m", "slingctl", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("command", NEEDS_RECORDING, ids=" ".join)
def test_a_command_reading_the_recording_says_it_is_not_shipped(site, tmp_path, command):
    result = run_installed(site, tmp_path, *command)
    assert result.returncode == 2, result.stderr
    word = command[0]
    assert result.stderr.count("\n") == 1, result.stderr
    assert result.stderr.startswith(f"slingctl {word}: error: the field recording "
                                    "TCR71A_kinematics.csv is not shipped with slingctl")
    assert result.stderr.endswith("pass a recording with --field PATH\n")
    assert str(site) not in result.stderr
    assert list(tmp_path.iterdir()) == []  # no results folder begun


@pytest.mark.skipif(not FIELD.is_file(), reason="the shared recording is not beside the checkout")
def test_with_field_given_the_installed_table2_runs(site, tmp_path):
    result = run_installed(site, tmp_path, "table2", "--field", str(FIELD), "--json")
    assert result.returncode == 0, result.stderr
    assert '"field"' in result.stdout


def _help_texts(site: Path, cwd: Path) -> dict[str, str]:
    """`--help` of slingctl, of every command and of every analysis, in the installed copy."""
    from slingctl.analysis import ANALYSES
    from slingctl.cli import build_parser
    commands = list(build_parser([]).get_default("commands"))
    calls = [[], *([c] for c in commands), *(["analysis", a] for a in ANALYSES)]
    texts = {}
    for call in calls:
        result = run_installed(site, cwd, *call, "--help")
        assert result.returncode == 0, (call, result.stderr)
        texts[" ".join(call) or "slingctl"] = result.stdout
    return texts


def test_no_help_names_build_as_a_default_or_a_path_in_the_package(site, tmp_path):
    texts = _help_texts(site, tmp_path)
    assert len(texts) > 15
    for name, text in texts.items():
        flat = " ".join(text.split())
        assert "default: build/" not in flat, (name, flat)
        assert str(site) not in flat, (name, flat)
    for name in ("table2", "report", "analysis fig45", "analysis fit", "dashboard"):
        assert "not shipped with slingctl" in " ".join(texts[name].split()), name
