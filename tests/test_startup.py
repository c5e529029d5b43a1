"""Start-up: a command imports what it uses and nothing else.

``slingctl --version`` and ``--help`` import no command (they list them from
:data:`slingctl.commands.COMMANDS`), ``slingctl COMMAND --help`` imports only that command and
none of the packages that take a second or more to import (python-control, scipy, matplotlib,
pandas, Dash, Dask); a launch, its metrics and a sampled sweep do not import python-control or
scipy.stats. Each is checked in a fresh interpreter, from its ``sys.modules`` after the command.
How long start-up takes is measured in bench/bench_startup.py, not here.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from conftest import ROOT
from slingctl.commands import COMMANDS

#: Packages that take long to import; no --help imports one.
HEAVY = ("control", "scipy", "matplotlib", "pandas", "dash", "plotly", "dask", "distributed",
         "SALib")

PROBE = """
import json, sys
from slingctl.cli import main
try:
    main(sys.argv[2:])
except SystemExit:
    pass
with open(sys.argv[1], "w") as handle:
    json.dump(sorted(sys.modules), handle)
"""


def imported(tmp_path, *argv: str) -> set[str]:
    """The modules a fresh interpreter holds after `slingctl ARGV` (which must not fail)."""
    listing = tmp_path / "modules.json"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    result = subprocess.run([sys.executable, "-c", PROBE, str(listing), *argv], cwd=tmp_path,
                            env=env, capture_output=True, text=True, timeout=300)
    assert "error" not in result.stderr, result.stderr
    return set(json.loads(listing.read_text()))


def heavy(modules: set[str]) -> list[str]:
    return sorted(m for m in modules if m.split(".")[0] in HEAVY)


def commands_imported(modules: set[str]) -> list[str]:
    return sorted(m.rsplit(".", 1)[1] for m in modules
                  if m.startswith("slingctl.commands.") and not m.endswith("._common"))


@pytest.mark.parametrize("argv", [["--version"], ["--help"]], ids=" ".join)
def test_version_and_help_import_no_command_and_no_numpy(tmp_path, argv):
    modules = imported(tmp_path, *argv)
    assert commands_imported(modules) == []
    assert heavy(modules) == [] and "numpy" not in modules and "fmpy" not in modules


def test_help_lists_every_command_module():
    """COMMANDS, which --help lists without importing, names exactly the command modules."""
    modules = {p.stem for p in (ROOT / "slingctl" / "commands").glob("*.py")
               if not p.stem.startswith("_")}
    assert set(COMMANDS) == modules


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_command_help_imports_only_that_command_and_nothing_heavy(tmp_path, command):
    modules = imported(tmp_path, command, "--help")
    found = commands_imported(modules)   # design is built on rlocus, report on design
    assert command in found and len(found) <= 3, found
    assert heavy(modules) == []


@pytest.mark.parametrize("method", ["pidtune", "place", "lqr"])
def test_a_synth_method_help_imports_nothing_heavy(tmp_path, method):
    """``synth METHOD --help``: python-control and scipy are imported only to synthesise."""
    modules = imported(tmp_path, "synth", method, "--help")
    assert "synth" in commands_imported(modules) and heavy(modules) == []


@pytest.mark.parametrize("argv, unused", [
    (["launch", "-o", "l.csv"], ("control", "scipy", "matplotlib", "pandas")),
    (["metrics", "--json"], ("control", "scipy.stats", "matplotlib", "pandas")),
    (["damping", "--json"], ("control", "scipy.stats", "matplotlib", "pandas")),
    (["sweep", "--grid", "web.dragScale=1,2", "-o", "g.csv", "--no-progress"],
     ("control", "scipy", "matplotlib", "pandas")),
    (["sweep", "--lhs", "web.dragScale=0.5:2", "--lhs", "radial.E=1GPa:8GPa:log", "--samples",
      "3", "--seed", "1", "-o", "lhs.csv", "--no-progress"],
     ("control", "scipy", "matplotlib", "pandas")),
], ids=lambda v: " ".join(v[:2]) if isinstance(v, list) else None)
def test_a_command_imports_only_what_it_uses(fmu_paths, tmp_path, argv, unused):
    modules = imported(tmp_path, *argv)
    assert sorted(m for m in modules if m.split(".")[0] in unused or m in unused) == []


@settings(max_examples=60, deadline=None)
@given(d=st.integers(1, 6), n=st.integers(1, 300), seed=st.integers(0, 2**64 - 1))
def test_latin_hypercube_is_scipys_for_the_same_seed(d, n, seed):
    """The numpy Latin hypercube gives scipy's points (scipy.stats.qmc.LatinHypercube with
    ``rng=default_rng(seed)``, what slingctl drew before): a sweep file sampled by an earlier
    slingctl resumes with the same parameter sets."""
    from scipy.stats import qmc
    from slingctl.sweep.design import _unit_latin_hypercube
    expected = qmc.LatinHypercube(d=d, rng=np.random.default_rng(seed)).random(n)
    drawn = _unit_latin_hypercube(d, n, np.random.default_rng(seed))
    np.testing.assert_array_equal(drawn, expected)
    strata = np.sort(np.floor(drawn * n), axis=0)   # each of the n strata hit once per axis
    np.testing.assert_array_equal(strata, np.tile(np.arange(n)[:, None], (1, d)))


# ---- inputs before work ---------------------------------------------------------------------

WORK_PROBE = """
import ctypes, json, sys
loaded, launches = [], []
_init = ctypes.CDLL.__init__
def init(self, name, *args, **kwargs):
    loaded.append(str(name))
    _init(self, name, *args, **kwargs)
ctypes.CDLL.__init__ = init
from slingctl import simulator
_launch = simulator.Simulator.launch
def launch(self, *args, **kwargs):
    launches.append(1)
    return _launch(self, *args, **kwargs)
simulator.Simulator.launch = launch
from slingctl.cli import main
try:
    code = main(sys.argv[2:])
except SystemExit as exc:
    code = exc.code
with open(sys.argv[1], "w") as handle:
    json.dump({"code": code, "launches": len(launches), "libraries": loaded}, handle)
"""

#: One bad argument or output path per command: each is refused before the work begins.
BAD_INPUTS = [
    (["launch", "-o", "missing/x.csv"], "folder missing does not exist"),
    (["metrics", "--field", "missing.csv"], "field data file not found: missing.csv"),
    (["damping", "--field", "missing.csv"], "field data file not found: missing.csv"),
    (["report", "-o", "foreign"], "foreign holds files that are not a report's"),
    (["report", "--field", "missing.csv"], "field data file not found: missing.csv"),
    (["table2", "--field", "missing.csv"], "field data file not found: missing.csv"),
    (["bode", "--input", "input.force.z"], "unknown input input.force.z"),
    (["bode", "--output", "position.z"], "unknown output position.z"),
    (["bode", "--plot", "missing/b.png"], "folder missing does not exist"),
    (["rlocus", "--vary", "web.dragScale=0.5:2", "--plot", "b.txt"], "not b.txt"),
    (["design", "--require", "overshoot<10%", "--vary", "web.dragScale", "--plot-pareto",
      "missing/p.png"], "folder missing does not exist"),
    (["closedloop", "--ssp", "missing/loop.ssp"], "folder missing does not exist"),
    (["closedloop", "--figure", "missing/loop.png"], "folder missing does not exist"),
    (["closedloop", "--figure", "loop.svg"], "a figure is written as .png: not loop.svg"),
    (["closedloop", "--monte-carlo", "2", "--distribution-figure", "mc.svg"],
     "a figure is written as .png: not mc.svg"),
    (["synth", "lqr", "--ssp", "missing/loop.ssp"], "folder missing does not exist"),
    (["synth", "lqr", "--figure", "lqr.svg"], "a figure is written as .png: not lqr.svg"),
    (["synth", "pidtune", "--crossover", "300", "--monte-carlo", "2",
      "--distribution-figure", "missing/mc.png"], "folder missing does not exist"),
    (["sweep", "--grid", "web.dragScale=1,2", "-o", "missing/s.csv"],
     "folder missing does not exist"),
    (["sobol", "--n", "4", "-o", "foreign/mine.txt"], "mine.txt"),
    (["analysis", "fig67", "--quick", "--out", "foreign/mine.txt"], "mine.txt"),
]


@pytest.mark.parametrize("argv, message", BAD_INPUTS, ids=lambda v: " ".join(v[:3])
                         if isinstance(v, list) else None)
def test_a_bad_input_is_refused_before_any_work(fmu_paths, tmp_path, argv, message):
    """Exit status 2 with one line naming the problem, and no launch run, no stepping loop,
    batch library or controller FMU loaded, no file written."""
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "mine.txt").write_text("the user's own file")
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    listing = tmp_path / "outcome.json"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    result = subprocess.run([sys.executable, "-c", WORK_PROBE, str(listing), *argv],
                            cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    outcome = json.loads(listing.read_text())
    assert outcome["code"] == 2, result.stderr
    assert result.stderr.count("\n") == 1 and message in result.stderr, result.stderr
    assert outcome["launches"] == 0
    assert [lib for lib in outcome["libraries"]
            if "slingctl_" in lib or "SlingshotController" in lib] == []
    listing.unlink()
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before
