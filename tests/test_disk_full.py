"""A full disk: every command that writes says, in one line, which file it could not write and
that the disk is full, and leaves no half-written output. The disk is a real one: a tmpfs
filled up (to its last page, or but one: room for the output's lock file, not for its data),
mounted in a private mount namespace (``unshare``) for the one command."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FILL = "filler"
PAGE = 4096
#: Mount the full disk on $0 ({size} bytes, {filled} of them filled), run the command, list
#: what is left on the disk into $0.left.
SCRIPT = ('mount -t tmpfs -o size={size} none "$0" || exit 99; '
          'dd if=/dev/zero of="$0/{fill}" bs={filled} count=1 2>/dev/null; '
          '"$@"; status=$?; ls -A "$0" > "$0.left"; exit $status')


def _namespaces_work() -> bool:
    if shutil.which("unshare") is None:
        return False
    probe = subprocess.run(["unshare", "-rm", "true"], capture_output=True)
    return probe.returncode == 0


pytestmark = pytest.mark.skipif(not _namespaces_work(),
                                reason="needs unshare with user and mount namespaces")

#: The command (output under FULL/), the file or folder it writes first, and the pages left
#: free on the disk (room for the lock files of the outputs, not for their data: the error
#: names the output, not the temporary file the data is written to first).
COMMANDS = [
    (["launch", "-o", "FULL/l.csv", "--stop-time", "50ms"], "FULL/l.csv"),
    (["sweep", "--grid", "web.dragScale=1,2", "--workers", "1", "--no-progress", "-o",
      "FULL/s.csv", "--stop-time", "50ms"], "FULL/s.csv"),
    (["report", "-o", "FULL/rep", "--stop-time", "50ms"], "FULL/rep"),
    (["fmu", "export", "FULL/fmus"], "FULL/fmus/"),
    (["closedloop", "--stop-time", "0.02", "--ssp", "FULL/loop.ssp"], "FULL/loop.ssp"),
    (["bode", "--input", "input.force.y", "--output", "position.y", "--stop-time", "50ms",
      "--plot", "FULL/bode.png"], "FULL/bode.png"),
    (["sobol", "--n", "8", "--workers", "1", "-o", "FULL/sob", "--stop-time", "0.05"],
     "FULL/sob:"),
    (["launch", "-o", "FULL/l.csv", "--stop-time", "50ms"], "FULL/l.csv:", 2),
    (["sobol", "--n", "8", "--workers", "1", "-o", "FULL/sob", "--stop-time", "0.05"],
     "FULL/sob/outputs.npy:", 1),
]
COMMANDS = [(*c, 0) if len(c) == 2 else c for c in COMMANDS]


@pytest.mark.parametrize("argv, target, free", COMMANDS,
                         ids=[f"{c[0][0]}-{c[2]}free" for c in COMMANDS])
def test_a_full_disk_is_named_with_the_file(argv, target, free, tmp_path, fmu_paths):
    full = tmp_path / "full"
    full.mkdir()
    argv = [a.replace("FULL", str(full)) for a in argv]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    done = subprocess.run(["unshare", "-rm", "sh", "-c", SCRIPT.format(fill=FILL, size=(free + 1) * PAGE, filled=PAGE), str(full),
                           sys.executable, "-m", "slingctl", *argv], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 2, done.stderr
    lines = [line for line in done.stderr.splitlines() if ": error: " in line]
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    wanted = target.replace("FULL", str(full))
    assert lines[0].startswith(f"slingctl {argv[0]}: error: cannot write {wanted}"), lines[0]
    assert "No space left on device: the disk is full" in lines[0]
    left = (tmp_path / "full.left").read_text().split()
    assert left == [FILL], left  # nothing half-written beside the filler
