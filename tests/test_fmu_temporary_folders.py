"""slingctl extracts each FMU once per process and leaves no temporary folder behind (issue 13
item 7): a closed Simulator gives its folder up, linearise's cached instances, Model Exchange
launches and sweep workers (which leave through ``os._exit``) clean up at exit.

Each scenario runs in a fresh interpreter whose TMPDIR is an empty folder of the test's own, so
only slingctl's folders are counted there."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(code: str, tmp_path: Path, *args: str) -> tuple[subprocess.CompletedProcess, Path]:
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    env = dict(os.environ, TMPDIR=str(temporary), PYTHONPATH=str(ROOT))
    result = subprocess.run([sys.executable, "-c", textwrap.dedent(code), *args], cwd=tmp_path,
                            env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    return result, temporary


def test_one_extraction_per_process_removed_at_close_and_at_exit(fmu_paths, tmp_path):
    result, temporary = _run(f"""
        import os, sys
        from slingctl import Simulator
        from slingctl.linearise import linearise
        tmp = os.environ["TMPDIR"]
        a, b = Simulator({str(fmu_paths[2])!r}), Simulator({str(fmu_paths[2])!r}, interface="me")
        a.launch(stop_time=0.01)
        b.launch(stop_time=0.01)
        b.launch(stop_time=0.01)
        linearise(preset="sim2", fmu={str(fmu_paths[2])!r})
        print("while running", len(os.listdir(tmp)))
        a.close()
        b.close()
        c = Simulator({str(fmu_paths[3])!r})
        c.close()
        print("after close", len(os.listdir(tmp)))
        Simulator({str(fmu_paths[3])!r}).launch(stop_time=0.01)  # never closed
        """, tmp_path)
    lines = dict(line.rsplit(" ", 1) for line in result.stdout.splitlines())
    # one folder for the FMI 2 FMU, shared by both Simulators, linearise's cached ones and the
    # Model Exchange launches; linearise's instances keep it until exit
    assert lines == {"while running": "1", "after close": "1"}, result.stdout
    assert not list(temporary.iterdir()), list(temporary.iterdir())


def test_a_sweep_with_worker_processes_leaves_no_folder(fmu_paths, tmp_path):
    _result, temporary = _run("""
        import sys
        from slingctl.cli import main
        sys.exit(main(sys.argv[1:]))
        """, tmp_path, "sweep", "--fmu", str(fmu_paths[2]), "--preset", "sim2",
        "--log-multiples", "radial.stiffnessScale=0.5:2:4", "--workers", "2",
        "-o", str(tmp_path / "sweep.csv"))
    assert len((tmp_path / "sweep.csv").read_text().splitlines()) == 5
    assert not list(temporary.iterdir()), list(temporary.iterdir())
