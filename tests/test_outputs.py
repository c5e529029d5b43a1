"""The outputs of every command: one writer at a time (OS locks, tried with real processes),
never replacing a file slingctl did not write without --overwrite, old results kept until the
new ones are complete, writes flushed to the disk before the rename, bounded unpacking."""

import json
import os
import signal
import subprocess
import sys
import time
import zipfile
from contextlib import contextmanager
from pathlib import Path

import pytest

from slingctl import SlingctlError, archives, fileio
from slingctl.cli import main
from slingctl.outputlock import OutputLock, lock_path
from slingctl.outputs import RESULTS_LOCK, Outputs
from slingctl.ownership import written_by
from slingctl.provenance import sidecar_path
from slingctl.sweep.store import partial_path

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(
    [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])}
#: A sweep of 240 sets that takes a few seconds on two workers.
SWEEP = ["sweep", "--preset", "sim2", "--log-multiples", "radial.stiffnessScale=0.3:3:120",
         "--grid", "spider.mass=1.6mg,2mg", "--chunk-size", "8", "--workers", "2",
         "--no-progress"]
#: One of 1,200 sets, which runs for several seconds: long enough for a second to start.
LONG_SWEEP = [*SWEEP[:4], "radial.stiffnessScale=0.3:3:600", *SWEEP[5:]]
FOREIGN = b"someone else's file\n"

HOLDER = """
import sys
from pathlib import Path
from slingctl.outputlock import OutputLock
lock_file = Path(sys.argv[2]) if len(sys.argv) > 2 else None
lock = OutputLock(Path(sys.argv[1]), "slingctl holder", lock_file).acquire()
print("locked", flush=True)
sys.stdin.read()
lock.release()
"""


@contextmanager
def held(output: Path, lock_file: Path | None = None):
    """Another process holding the lock of `output` while the block runs; yields its pid."""
    process = subprocess.Popen([sys.executable, "-c", HOLDER, str(output),
                                *([str(lock_file)] if lock_file else [])], env=ENV,
                               stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert process.stdout.readline().strip() == "locked"
        yield process.pid
    finally:
        process.stdin.close()
        process.wait(timeout=30)


def _error(capsys) -> str:
    """The one error line on stderr (beside progress: "<prog>: <step> ..." and bars)."""
    lines = [line for chunk in capsys.readouterr().err.strip().splitlines()
             for line in chunk.split("\r") if line.strip()]
    errors = [line for line in lines if not line.endswith(" ...") and "%|" not in line]
    assert len(errors) == 1 and ": error: " in errors[0], lines
    return errors[0]


# -- item 9: one writer per output --------------------------------------------------------------

#: (name, arguments given the output path, output kind) for every command that writes files.
WRITERS = [
    ("launch", lambda o: ["launch", "-o", str(o)], "file"),
    ("sweep", lambda o: ["sweep", "--grid", "web.dragScale=1,2", "--no-progress", "-o",
                         str(o)], "file"),
    ("sobol", lambda o: ["sobol", "--n", "8", "--workers", "1", "-o", str(o)], "folder"),
    ("report", lambda o: ["report", "-o", str(o)], "folder"),
    ("closedloop --ssp", lambda o: ["closedloop", "--ssp", str(o)], "file"),
    ("closedloop --figure", lambda o: ["closedloop", "--figure", str(o.with_suffix(".png"))],
     "png"),
    ("bode --plot", lambda o: ["bode", "--plot", str(o.with_suffix(".png"))], "png"),
    ("rlocus --plot", lambda o: ["rlocus", "--vary", "tension.stiffnessScale=0.5:2:3",
                                 "--plot", str(o.with_suffix(".svg"))], "svg"),
    ("design --plot-map", lambda o: ["design", "--require", "overshoot<10%", "--vary",
                                     "web.dragScale", "--vary", "tension.stiffnessScale",
                                     "--plot-map", str(o.with_suffix(".pdf"))], "pdf"),
    ("analysis", lambda o: ["analysis", "fig45", "--quick", "--out", str(o)], "results"),
    ("fmu export", lambda o: ["fmu", "export", str(o)], "fmus"),
]


def _locked_output(kind: str, output: Path) -> tuple[Path, Path | None]:
    """(the output whose lock to hold, its lock file) for a writer of this kind."""
    if kind in ("png", "svg", "pdf"):
        return output.with_suffix(f".{kind}"), None
    if kind == "results":
        output.mkdir()
        return output, output / RESULTS_LOCK
    if kind == "fmus":
        output.mkdir()
        return output / "SlingshotWeb.fmu", None
    return output, None


@pytest.mark.parametrize("name, arguments, kind", WRITERS, ids=[w[0] for w in WRITERS])
def test_a_second_writer_is_refused_naming_the_first(fmu_paths, tmp_path, capsys, name,
                                                     arguments, kind):
    output = tmp_path / "out"
    target, lock_file = _locked_output(kind, output)
    before = sorted(tmp_path.rglob("*"))
    with held(target, lock_file) as pid:
        assert main(arguments(output)) == 2
    message = _error(capsys)
    assert f"is being written by process {pid} (slingctl holder)" in message, message
    assert sorted(tmp_path.rglob("*")) == before  # nothing written, nothing left


def test_two_real_sweeps_into_one_file_the_second_is_refused(fmu_paths, tmp_path):
    """Item 9 as reported: two `sweep -o c.csv --overwrite` a moment apart."""
    path = tmp_path / "c.csv"
    command = [sys.executable, "-m", "slingctl", *LONG_SWEEP, "-o", str(path), "--overwrite"]
    first = subprocess.Popen(command, env=ENV, cwd=tmp_path, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not (lock_path(path).exists() or _rows(path) >= 1):  # the sweep has begun
            assert first.poll() is None and time.monotonic() < deadline, "no sweep started"
            time.sleep(0.01)
        # held still while the second starts (a fast machine finishes 1200 launches before
        # a second Python is up); a stopped writer still holds its lock
        first.send_signal(signal.SIGSTOP)
        try:
            assert first.poll() is None, "the first sweep ended before the second started"
            second = subprocess.run(command, env=ENV, cwd=tmp_path, capture_output=True,
                                    text=True, timeout=120)
        finally:
            first.send_signal(signal.SIGCONT)
        out, err = first.communicate(timeout=300)
    finally:
        if first.poll() is None:
            first.kill()
    assert second.returncode == 2, second.stderr
    assert second.stderr.count("\n") == 1
    assert f"is being written by process {first.pid} (slingctl sweep)" in second.stderr
    assert first.returncode == 0, err
    assert "1200 launches" in out
    lines = path.read_text().splitlines()
    assert [line.split(",")[0] for line in lines[1:]] == [str(i) for i in range(1200)]
    assert main([*LONG_SWEEP, "-o", str(path), "--resume"]) == 0  # one whole sweep
    assert not lock_path(path).exists()


def test_a_killed_writer_leaves_its_lock_to_the_next(tmp_path):
    output = tmp_path / "a.csv"
    process = subprocess.Popen([sys.executable, "-c", HOLDER, str(output)], env=ENV,
                               stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert process.stdout.readline().strip() == "locked"
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=30)
    assert lock_path(output).exists()  # the file stays; the lock went with the process
    with OutputLock(output, "next") as lock:
        assert lock.held
    assert not lock_path(output).exists()


# -- item 10: never replace a file slingctl did not write without --overwrite ------------------

def _foreign_target(name: str, kind: str, output: Path) -> Path:
    """Put someone else's file where the writer `name` writes; returns it."""
    if kind in ("png", "svg", "pdf"):
        target = output.with_suffix(f".{kind}")
    elif kind == "folder":
        output.mkdir()
        target = output / ("report.json" if name == "report" else "study.json")
    elif kind == "results":
        output.mkdir()
        target = output / "fig45_forces.png"
    elif kind == "fmus":
        output.mkdir()
        target = output / "SlingshotWeb.fmu"
    else:
        target = output
    target.write_bytes(FOREIGN)
    return target


@pytest.mark.parametrize("name, arguments, kind", WRITERS, ids=[w[0] for w in WRITERS])
def test_a_file_slingctl_did_not_write_is_kept(fmu_paths, tmp_path, capsys, name, arguments,
                                               kind):
    output = tmp_path / "out"
    target = _foreign_target(name, kind, output)
    assert main(arguments(output)) == 2
    message = _error(capsys)
    assert "not written by slingctl" in message and "--overwrite" in message, message
    assert target.read_bytes() == FOREIGN
    assert not [p for p in tmp_path.rglob("*") if p.name.endswith((".part", ".lock"))]


def test_launch_keeps_a_sweeps_results_and_records(fmu_paths, tmp_path, capsys):
    sweep = tmp_path / "kr.csv"
    assert main(["sweep", "--grid", "web.dragScale=1,2", "--no-progress", "-o", str(sweep)]) == 0
    made = {p: p.read_bytes() for p in (sweep, sidecar_path(sweep))}
    for target in made:
        assert main(["launch", "-o", str(target)]) == 2
        assert "results of `slingctl sweep`" in _error(capsys)
    assert {p: p.read_bytes() for p in made} == made
    assert main(["launch", "-o", str(tmp_path / "l.csv")]) == 0
    assert main(["launch", "-o", str(tmp_path / "l.csv.json")]) == 2  # another file's record
    assert "record of how l.csv was made" in _error(capsys)


def test_slingctl_replaces_its_own_files_and_others_with_overwrite(fmu_paths, tmp_path, capsys):
    csv, ssp = tmp_path / "a.csv", tmp_path / "loop.ssp"
    csv.write_bytes(FOREIGN)
    assert main(["launch", "-o", str(csv), "--overwrite"]) == 0
    assert written_by(csv) == "slingctl launch"
    assert main(["launch", "-o", str(csv), "--set", "web.dragScale=2"]) == 0  # its own
    assert json.loads(sidecar_path(csv).read_text())["set"] == ["web.dragScale=2"]
    folder = tmp_path / "fmus"
    folder.mkdir()
    (folder / "SlingshotWeb.fmu").write_bytes(FOREIGN)
    assert main(["fmu", "export", str(folder), "--overwrite"]) == 0
    assert main(["fmu", "export", str(folder)]) == 0  # its own FMUs now
    assert written_by(folder / "SlingshotWeb3.fmu") == "slingctl fmu"
    assert main(["closedloop", "--ssp", str(ssp), "--figure", str(tmp_path / "c.png")]) == 0
    assert written_by(ssp) == written_by(tmp_path / "c.png") == "slingctl"
    capsys.readouterr()


def test_every_figure_format_carries_the_mark_and_the_same_bytes(tmp_path):
    """Figures are slingctl's (ownership) and reproducible: no date in SVG or PDF."""
    from matplotlib.figure import Figure
    from slingctl.figures import write_figure
    for fmt in ("png", "svg", "pdf"):
        paths = [tmp_path / f"{k}.{fmt}" for k in "ab"]
        for path in paths:
            fig = Figure()
            fig.add_subplot().plot([0, 1], [1, 0])
            write_figure(fig, path)
            time.sleep(0.01 if fmt == "png" else 1.1)  # a date would differ by a second
        assert paths[0].read_bytes() == paths[1].read_bytes(), fmt
        assert written_by(paths[0]) == "slingctl"
        paths[0].write_bytes(paths[0].read_bytes().replace(b"slingctl", b"somebody"))
        assert written_by(paths[0]) is None


# -- item 11: old results stay until the new ones are complete -----------------------------------

def test_an_interrupted_overwriting_sweep_keeps_the_old_file_and_resumes(fmu_paths, tmp_path):
    path = tmp_path / "c.csv"
    assert main(["sweep", "--grid", "web.dragScale=1,2", "--no-progress", "-o", str(path)]) == 0
    old = {p: p.read_bytes() for p in (path, sidecar_path(path))}
    command = [sys.executable, "-m", "slingctl", *SWEEP, "-o", str(path), "--overwrite"]
    with open(tmp_path / "stderr.txt", "w") as stderr:
        process = subprocess.Popen(command, env=ENV, cwd=tmp_path, stderr=stderr)
        try:
            deadline = time.monotonic() + 120
            while _rows(partial_path(path)) < 16:
                assert process.poll() is None and time.monotonic() < deadline
                time.sleep(0.005)
            process.send_signal(signal.SIGINT)
            assert process.wait(timeout=60) == 130
        finally:
            if process.poll() is None:
                process.kill()
    assert {p: p.read_bytes() for p in old} == old  # the old sweep is whole
    assert "keeps the earlier sweep" in (tmp_path / "stderr.txt").read_text()
    assert 16 <= _rows(partial_path(path)) < 240
    assert main([*SWEEP, "-o", str(path), "--resume"]) == 0
    assert not partial_path(path).exists() and not sidecar_path(partial_path(path)).exists()
    fresh = tmp_path / "fresh.csv"
    assert main([*SWEEP, "-o", str(fresh)]) == 0
    assert path.read_bytes() == fresh.read_bytes()


def _rows(path: Path) -> int:
    return max(0, path.read_bytes().count(b"\n") - 1) if path.exists() else 0


def test_a_failing_launch_keeps_the_old_csv_and_sidecar(fmu_paths, tmp_path, capsys,
                                                        monkeypatch):
    csv = tmp_path / "a.csv"
    assert main(["launch", "-o", str(csv)]) == 0
    old = {p: p.read_bytes() for p in (csv, sidecar_path(csv))}

    def disk_full(*args, **kwargs):
        raise OSError(28, "No space left on device", "a.csv.json")
    monkeypatch.setattr(json, "dumps", disk_full)  # writing the sidecar, after the CSV
    assert main(["launch", "-o", str(csv), "--set", "web.dragScale=2"]) == 2
    assert "No space left" in _error(capsys)
    assert {p: p.read_bytes() for p in old} == old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "a.csv.json"]


def test_a_failing_analysis_keeps_the_old_results_whole(fmu_paths, tmp_path, capsys,
                                                        monkeypatch):
    folder = tmp_path / "fig45"
    assert main(["analysis", "fig45", "--quick", "--out", str(folder)]) == 0
    old = {p: p.read_bytes() for p in folder.iterdir()}
    from slingctl.analysis import fig45

    def disk_full(path, data):
        raise OSError(28, "No space left on device", str(path))
    monkeypatch.setattr(fig45, "write_json", disk_full)  # after the figures and tables
    assert main(["analysis", "fig45", "--quick", "--out", str(folder)]) == 2
    assert "No space left" in _error(capsys)
    assert {p: p.read_bytes() for p in folder.iterdir()} == old


def test_a_failing_sobol_study_keeps_the_old_study(fmu_paths, tmp_path, capsys, monkeypatch):
    folder = tmp_path / "study"
    assert main(["sobol", "--n", "8", "--workers", "1", "-o", str(folder)]) == 0
    old = {p: p.read_bytes() for p in folder.iterdir()}
    assert main(["sobol", "--n", "8", "--workers", "1", "-o", str(folder)]) == 2
    assert "results of `slingctl sobol`" in _error(capsys)  # a long run's: --overwrite only

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr("slingctl.analysis.sobol.indices_table", broken)  # after every launch
    assert main(["sobol", "--n", "8", "--seed", "3", "--workers", "1", "-o", str(folder),
                 "--overwrite"]) == 2
    assert "No space left" in _error(capsys)
    assert {p: p.read_bytes() for p in folder.iterdir()} == old
    # the launches are kept, summed, for --resume (which replaces the old study when done)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study", "study.partial"]
    assert sorted(p.name for p in (tmp_path / "study.partial").iterdir()) == [
        "state.json", "study.json"]
    monkeypatch.undo()
    assert main(["sobol", "--n", "8", "--seed", "3", "--workers", "1", "-o", str(folder),
                 "--resume"]) == 0
    assert json.loads((folder / "study.json").read_text())["seed"] == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study"]


# -- item 12: durable writes ---------------------------------------------------------------------

@pytest.fixture
def disk_events(monkeypatch):
    """Record fsync (of which file or folder) and rename calls, in order."""
    events = []
    real_fsync, real_replace, real_rename = os.fsync, os.replace, os.rename

    def fsync(descriptor):
        events.append(("fsync", os.path.realpath(f"/proc/self/fd/{descriptor}")))
        real_fsync(descriptor)

    def rename(kind, real):
        def call(source, target, **kwargs):
            events.append((kind, os.path.realpath(source), os.path.realpath(target)))
            return real(source, target, **kwargs)
        return call
    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(os, "replace", rename("replace", real_replace))
    monkeypatch.setattr(os, "rename", rename("rename", real_rename))
    return events


def _synced_before_renamed(events, target: Path) -> None:
    """The data reached the disk before it took `target`'s name, and the name after."""
    target = os.path.realpath(target)
    moves = [k for k, e in enumerate(events) if e[0] != "fsync" and e[2] == target]
    assert moves, f"{target} was not renamed into place"
    k = moves[-1]
    source = events[k][1]
    synced = [e[1] for e in events[:k] if e[0] == "fsync"]
    assert source in synced or any(s.startswith(source + os.sep) for s in synced), events
    assert ("fsync", os.path.dirname(target)) in events[k + 1:], events


@pytest.mark.skipif(sys.platform != "linux", reason="reads /proc/self/fd")
def test_every_atomic_writer_syncs_the_file_and_its_folder(fmu_paths, tmp_path, disk_events):
    target = tmp_path / "t.txt"
    fileio.write_text(target, "x")
    _synced_before_renamed(disk_events, target)
    with Outputs("slingctl test") as out:
        claimed = out.claim(tmp_path / "o.txt")
        with out.staged(claimed) as tmp:
            tmp.write_text("y")
        folder = out.claim_folder(tmp_path / "f", {"a"}, "a", "folder")
        with out.staged_folder(folder) as staging:
            (staging / "a").write_text("{}")
    _synced_before_renamed(disk_events, claimed)
    _synced_before_renamed(disk_events, folder)
    from slingctl.report import Heading, Report, write_report
    write_report(Report(data={}, figures={}, blocks=(Heading("A report", 1),)),
                 tmp_path / "report")
    _synced_before_renamed(disk_events, tmp_path / "report")
    from slingctl.sweep.store import ResultFile
    with ResultFile.open(tmp_path / "s.csv", ("index", "a")) as store:
        store.append([["0", "1"]])
        store.finish()
    _synced_before_renamed(disk_events, tmp_path / "s.csv")


# -- item 11: bounded unpacking ------------------------------------------------------------------

def _bomb(path: Path, size: int, inner: str = "resources/big.bin") -> Path:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("SystemStructure.ssd", "<x/>")
        archive.writestr("modelDescription.xml", "<fmiModelDescription/>")
        with archive.open(inner, "w", force_zip64=True) as handle:
            for _ in range(size >> 20):
                handle.write(bytes(1 << 20))
    return path


def test_an_ssp_or_fmu_bomb_is_refused_in_one_line(fmu_paths, tmp_path, capsys):
    bomb = _bomb(tmp_path / "bomb.ssp", 300 << 20)
    assert bomb.stat().st_size < 400_000
    assert main(["closedloop", "--run", str(bomb)]) == 2
    assert "unpacks to more than 100 MiB" in _error(capsys)
    fmu = _bomb(tmp_path / "bomb.fmu", 200 << 20)
    assert main(["launch", "--fmu", str(fmu), "-o", str(tmp_path / "a.csv")]) == 2
    assert "unpacks to more than 100 MiB" in _error(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bomb.fmu", "bomb.ssp"]


def test_unpacking_counts_bytes_whatever_the_archive_declares(tmp_path, monkeypatch):
    """An archive whose headers understate its sizes is stopped by the bytes written."""
    archive = _bomb(tmp_path / "lies.ssp", 3 << 20)
    monkeypatch.setattr(archives, "MAX_UNPACKED_BYTES", 2 << 20)
    # as if the declared sizes were small: the check of the headers lets everything through
    monkeypatch.setattr(archives, "checked_members", lambda opened, *_: opened.infolist())
    with pytest.raises(SlingctlError, match="unpacks to more than 2 MiB"):
        archives.extract(archive, tmp_path / "out", "SSP")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("name", ["/etc/passwd", "../outside.txt", "a/../../outside.txt"])
def test_an_entry_outside_the_folder_is_refused(tmp_path, name):
    path = tmp_path / "evil.ssp"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr(name, "x")
    with pytest.raises(SlingctlError, match="points outside"):
        archives.extract(path, tmp_path / "out", "SSP")
    assert not (tmp_path / "outside.txt").exists()


# -- item 12: numbers in files from others -------------------------------------------------------

@pytest.mark.parametrize("member, old, new, words", [
    ("resources/web.ssv", b'value="', b'value="\xc2\xb2', "is not a valid float value"),
    ("resources/web.ssv", b'<ssv:Real value="', b'<ssv:Real value="1,5', "not a valid float"),
    ("SystemStructure.ssd", b'stopTime="', b'stopTime="\xc2\xb2', "DefaultExperiment stopTime"),
])
def test_numbers_an_ssp_holds_are_read_or_refused_in_one_line(fmu_paths, tmp_path, member,
                                                               old, new, words):
    from slingctl import closedloop
    from slingctl.ssp import read_ssp, write_ssp
    values = {"web.dragScale": 2.0}
    good = write_ssp(tmp_path / "good.ssp", closedloop.system(values, {}, stop_time=0.2))
    read_ssp(good, tmp_path / "good")
    bad = tmp_path / "bad.ssp"
    with zipfile.ZipFile(good) as source, zipfile.ZipFile(bad, "w") as target:
        for name in source.namelist():
            data = source.read(name)
            target.writestr(name, data.replace(old, new, 1) if name == member else data)
    with pytest.raises(SlingctlError, match=words):
        read_ssp(bad, tmp_path / "unpacked")
