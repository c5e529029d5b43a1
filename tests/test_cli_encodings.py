"""Every slingctl command on a terminal that is not UTF-8 (PYTHONIOENCODING=ascii, cp1252 as a
Windows console, and a C locale, where files opened without an encoding are ASCII too): it ends
as it does on UTF-8, with ASCII fallbacks for the characters the encoding lacks (zeta, +-, u),
never in a UnicodeEncodeError after its files were written.

One interpreter per encoding runs every command in turn through ``slingctl.cli.main`` (its
streams are the real pipes, encoded as the terminal's), with a marker line between commands;
the dashboard, a server, runs in its own process.
"""

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from slingctl.analysis import ANALYSES
from slingctl.commands import COMMANDS

ROOT = Path(__file__).resolve().parents[1]
FIELD = ROOT.parent / "shared" / "data" / "TCR71A_kinematics.csv"
MARK = "=== slingctl-encoding-test {} ==="

DRIVER = """
import json, sys
from slingctl.cli import main
for k, argv in enumerate(json.loads(sys.argv[1])):
    for stream in (sys.stdout, sys.stderr):
        print({mark!r}.format(k), file=stream, flush=True)
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse: --help, usage errors
        code = exc.code
    sys.stdout.flush(); sys.stderr.flush()
    print({mark!r}.format("rc " + str(code)), file=sys.stderr, flush=True)
""".format(mark=MARK)

#: (argv, expected exit status, text the output must hold in (ascii, cp1252))
RUNS = [
    (["params"], 0, None),
    (["fmu", "export", "fmus"], 0, None),
    (["launch", "-o", "l.csv", "--stop-time", "50ms"], 0, None),
    (["metrics", "--field", str(FIELD)], 0, ("settling time, +-1 BL", "settling time, ±1 BL")),
    (["metrics", "--set", "web.dragScale=20", "--stop-time", "50ms"], 0,
     ("uJ", "µJ")),  # the validity verdict's energies
    (["metrics", "--set", "air.viscosity=2furlong"], 2, ("uPa.s", "µPa.s")),
    (["damping", "--stop-time", "50ms"], 0, None),
    (["table2"], 0, None),
    (["report", "-o", "rep", "--stop-time", "50ms"], 0, None),
    (["sweep", "--grid", "web.dragScale=1,2", "-o", "s.csv", "--workers", "1",
      "--stop-time", "50ms"], 0, None),
    (["sweep", "--describe", "s.csv"], 0, None),
    (["rlocus", "--vary", "tension.stiffnessScale=0.5:2:2", "--no-refine"], 0, None),
    (["bode", "--input", "input.force.y", "--output", "position.y", "--stop-time", "50ms"], 0,
     None),
    (["design", "--require", "overshoot<20%", "--vary", "web.dragScale", "--grid", "3",
      "--map-grid", "3", "--no-pareto", "--no-refine", "--workers", "1"], 0, None),
    (["closedloop", "--stop-time", "0.02"], 0, None),
    (["sobol", "--n", "8", "-o", "sob", "--workers", "1", "--stop-time", "0.05"], 0, None),
    (["analysis", "fit", "--quick", "--out", "fit"], 0, ("+-", "±")),
    (["analysis", "sensitivity", "--quick", "--out", "sens"], 0, ("+-", "±")),
    (["--help"], 0, None),
    (["--version"], 0, None),
    *[([name.replace("_", "-"), "--help"], 0, None) for name in sorted(COMMANDS)],
    *[(["analysis", name, "--help"], 0, None) for name in ANALYSES],
]


#: The terminals: name -> (environment, the encoding of its streams).
TERMINALS = {
    "ascii": ({"PYTHONIOENCODING": "ascii"}, "ascii"),
    "cp1252": ({"PYTHONIOENCODING": "cp1252"}, "cp1252"),
    "C-locale": ({"LC_ALL": "C", "LANG": "C", "PYTHONCOERCECLOCALE": "0", "PYTHONUTF8": "0"},
                 "ascii"),
}


def _environment(terminal: str) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONIOENCODING", "PYTHONUTF8")}
    return {**env, **TERMINALS[terminal][0], "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}


def _sections(text: str) -> list[str]:
    """The output of each command: the text after each start marker."""
    text = re.sub(r"^=== slingctl-encoding-test rc \S+ ===\n", "", text, flags=re.M)
    return re.split(r"^=== slingctl-encoding-test \d+ ===\n", text, flags=re.M)[1:]


@pytest.fixture(scope="module", params=list(TERMINALS))
def outputs(request, tmp_path_factory, fmu_paths):
    encoding = TERMINALS[request.param][1]
    folder = tmp_path_factory.mktemp(f"terminal-{request.param}")
    argv = [r[0] for r in RUNS]
    done = subprocess.run([sys.executable, "-c", DRIVER, json.dumps(argv)], cwd=folder,
                          env=_environment(request.param), capture_output=True, timeout=1800)
    # the bytes must be text in the terminal's encoding (nothing written past its streams)
    stdout, stderr = done.stdout.decode(encoding), done.stderr.decode(encoding)
    codes = re.findall(r"^=== slingctl-encoding-test rc (\S+) ===$", stderr, flags=re.M)
    return encoding, _sections(stdout), _sections(stderr), codes, done.returncode


def test_the_driver_ran_every_command(outputs):
    encoding, out, err, codes, status = outputs
    assert status == 0, err[-1][-3000:] if err else ""
    assert len(out) == len(err) == len(codes) == len(RUNS)


@pytest.mark.parametrize("k", range(len(RUNS)), ids=[" ".join(r[0][:2]) for r in RUNS])
def test_every_command_ends_as_on_utf8(outputs, k):
    encoding, out, err, codes, _ = outputs
    argv, expected, texts = RUNS[k]
    assert "Traceback" not in err[k] and "UnicodeEncodeError" not in err[k], err[k][-3000:]
    assert codes[k] == str(expected), (argv, err[k][-2000:])
    if expected == 2:
        assert err[k].strip().startswith(f"slingctl {argv[0]}: error: ")
        assert len(err[k].strip().splitlines()) == 1
    if texts:
        wanted = texts[0] if encoding == "ascii" else texts[1]
        assert wanted in out[k] + err[k], (argv, out[k][-2000:], err[k][-2000:])


@pytest.mark.parametrize("terminal", list(TERMINALS))
def test_the_dashboard_announces_itself(terminal, fmu_paths, tmp_path):
    encoding = TERMINALS[terminal][1]
    proc = subprocess.Popen([sys.executable, "-m", "slingctl", "dashboard", "--port", "0",
                             "--field", str(FIELD)], cwd=tmp_path, env=_environment(terminal),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        line = proc.stdout.readline().decode(encoding)
        assert line.startswith("slingctl dashboard: serving http://127.0.0.1:"), (
            line, proc.stderr.read1().decode(encoding, "replace") if proc.poll() else "")
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            _, err = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            _, err = proc.communicate()
    text = err.decode(encoding)
    assert "Traceback" not in text and "UnicodeEncodeError" not in text, text[-2000:]
