"""Every class of expected failure of the CLI: one line on stderr, exit status 2, no traceback,
no file left behind and every file that was there unchanged; a bug is a traceback that says so.

Classes: corrupt or unreadable input files (FMU, field CSV and .mat, sweep results and their
sidecars), output paths that cannot be written, requests past the memory limit, values a library
would reject later (ports, sizes, counts, quantities), ambiguous designs, missing optional
packages, usage errors.
"""

import os
import re
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from slingctl import errors
from slingctl.cli import main

ROOT = Path(__file__).resolve().parents[1]
GRID = ["--grid", "radial.E=3GPa,4GPa"]
QUICK = ["--no-progress", "--workers", "1"]


@pytest.fixture
def work(tmp_path, monkeypatch, fmu_paths):
    """A working folder holding every kind of bad input file, and the current directory."""
    real = fmu_paths[2].read_bytes()
    (tmp_path / "text.fmu").write_text("this is not an FMU\n")
    (tmp_path / "truncated.fmu").write_bytes(real[:3000])
    with zipfile.ZipFile(tmp_path / "nodescription.fmu", "w") as archive:
        archive.writestr("readme.txt", "no modelDescription.xml")
    with zipfile.ZipFile(tmp_path / "badxml.fmu", "w") as archive:
        archive.writestr("modelDescription.xml", "<fmiModelDescription fmiVersion=")
    (tmp_path / "folder.fmu").mkdir()
    (tmp_path / "binary.csv").write_bytes(bytes(range(256)) * 4)
    (tmp_path / "empty.csv").write_text("")
    (tmp_path / "columns.csv").write_text("t,x,y\n0,0,0\n1,1,1\n2,2,2\n")
    (tmp_path / "words.csv").write_text("time_s,x_m,y_m\n0,0,0\n1,one,1\n2,2,2\n")
    (tmp_path / "backwards.csv").write_text("time_s,x_m,y_m\n0,0,0\n2,1,1\n1,2,2\n")
    (tmp_path / "field.txt").write_text("time_s,x_m,y_m\n")
    t = np.linspace(0, 0.1, 50)
    scipy.io.savemat(tmp_path / "full.mat", {"time": t, "X_spider": t, "Y_spider": t})
    (tmp_path / "truncated.mat").write_bytes((tmp_path / "full.mat").read_bytes()[:300])
    (tmp_path / "full.mat").unlink()
    (tmp_path / "existing.csv").write_text("index,radial.E\nkeep me\n")
    (tmp_path / "damaged.csv").write_text("index,radial.E\n")
    (tmp_path / "damaged.csv.json").write_text("{not json")
    (tmp_path / "a-folder").mkdir()
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _read_only_folder(work: Path) -> Path:
    """A folder this process cannot write into (root writes everywhere but /sys)."""
    if os.geteuid() == 0:
        return Path("/sys")
    folder = work / "read-only"
    folder.mkdir()
    folder.chmod(0o555)
    return folder


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*"))}


def _run(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exc:  # argparse's usage errors
        return exc.code


# (id, argv, what the one line says); "{ro}" is a read-only folder, "{fmu}" the built FMU
CASES = [
    # -- FMU files that are not FMUs, in every command that reads one
    ("launch-text-fmu", ["launch", "--fmu", "text.fmu"], "text.fmu is not a readable FMU"),
    ("metrics-truncated-fmu", ["metrics", "--fmu", "truncated.fmu"], "is not a readable FMU"),
    ("damping-no-description", ["damping", "--fmu", "nodescription.fmu"],
     "no item named 'modelDescription.xml'"),
    ("report-bad-xml", ["report", "--fmu", "badxml.fmu", "-o", "rep"], "is not a readable FMU"),
    ("table2-text-fmu", ["table2", "--fmu", "text.fmu"], "is not a readable FMU"),
    ("params-text-fmu", ["params", "--fmu", "text.fmu"], "is not a readable FMU"),
    ("sweep-text-fmu", ["sweep", "--fmu", "text.fmu", *GRID, "-o", "s.csv", *QUICK],
     "is not a readable FMU"),
    ("dashboard-text-fmu", ["dashboard", "--fmu", "text.fmu"], "is not a readable FMU"),
    ("launch-folder-fmu", ["launch", "--fmu", "folder.fmu"], "is not a readable FMU"),
    ("launch-missing-fmu", ["launch", "--fmu", "missing.fmu"], "FMU not found: missing.fmu"),
    # -- field records
    ("metrics-binary-csv", ["metrics", "--field", "binary.csv"], "is not UTF-8 text"),
    ("metrics-empty-csv", ["metrics", "--field", "empty.csv"], "the file is empty"),
    ("damping-columns-csv", ["damping", "--field", "columns.csv"], "missing column(s) time_s"),
    ("metrics-words-csv", ["metrics", "--field", "words.csv"], "line 3: column x_m holds"),
    ("metrics-backwards-csv", ["metrics", "--field", "backwards.csv"],
     "not strictly increasing"),
    ("metrics-truncated-mat", ["metrics", "--field", "truncated.mat"], "truncated.mat"),
    ("report-txt-field", ["report", "--field", "field.txt", "-o", "rep"],
     "unsupported file type '.txt'"),
    ("table2-missing-field", ["table2", "--field", "missing.csv"], "field data file not found"),
    ("dashboard-binary-field", ["dashboard", "--field", "binary.csv"], "is not UTF-8 text"),
    # -- output paths
    ("launch-empty-output", ["launch", "-o", ""], "argument -o/--output: the path is empty"),
    ("launch-folder-output", ["launch", "-o", "a-folder"], "it is a folder"),
    ("launch-no-parent", ["launch", "-o", "nowhere/x.csv"], "folder nowhere does not exist"),
    ("launch-read-only", ["launch", "--stop-time", "10ms", "-o", "{ro}/x.csv"],
     "cannot write"),
    ("sweep-empty-output", ["sweep", *GRID, "-o", "", *QUICK], "path is empty"),
    ("sweep-folder-output", ["sweep", *GRID, "-o", "a-folder", *QUICK], "it is a folder"),
    ("sweep-read-only", ["sweep", *GRID, "-o", "{ro}/s.csv", *QUICK], "cannot write"),
    ("report-bad-set", ["report", "--set", "radial.E=stiff", "-o", "rep"],
     "'stiff' is not a number"),
    ("report-memory", ["report", "--stop-time", "1000", "--output-interval", "1us", "-o", "rep"],
     "over the limit"),
    ("report-file-output", ["report", "-o", "existing.csv"], "it is a file, not a folder"),
    ("report-read-only", ["report", "-o", "{ro}/rep"], "{ro}"),
    ("analysis-file-out", ["analysis", "formulations", "--quick", "--out", "existing.csv"],
     "existing.csv is a file"),
    ("analysis-empty-out", ["analysis", "formulations", "--quick", "--out", ""],
     "argument --out: the path is empty"),
    # -- sweep results files
    ("sweep-exists", ["sweep", *GRID, "-o", "existing.csv", *QUICK],
     "existing.csv exists and was not written by slingctl: replace it with --overwrite"),
    ("sweep-resume-no-record", ["sweep", *GRID, "-o", "existing.csv", "--resume", *QUICK],
     "has no record of how it was made"),
    ("sweep-resume-damaged-record", ["sweep", *GRID, "-o", "damaged.csv", "--resume", *QUICK],
     "damaged.csv.json is damaged"),
    ("describe-no-record", ["sweep", "--describe", "existing.csv"], "has no record"),
    ("describe-damaged", ["sweep", "--describe", "damaged.csv"], "is damaged"),
    ("describe-missing", ["sweep", "--describe", "missing.csv"],
     "missing.csv not found: check the path"),
    # -- past the memory limit
    ("launch-memory", ["launch", "--stop-time", "1000", "--output-interval", "1us"],
     "GiB, over the limit of 2 GiB"),
    ("metrics-memory", ["metrics", "--stop-time", "100", "--output-interval", "1e-6"],
     "over the limit"),
    ("sweep-memory", ["sweep", *GRID, "--stop-time", "1e4", "--output-interval", "1e-6",
                      "-o", "s.csv", *QUICK], "over the limit"),
    ("sweep-too-many-sets", ["sweep", "--grid", "radial.E=3GPa,4GPa", "--lhs",
                             "web.dragScale=0.5:2", "--samples", "5000000", "-o", "s.csv",
                             *QUICK], "10,000,000 parameter sets, more than the 2,000,000"),
    # -- values a library would reject later: ports, sizes, counts, quantities
    ("dashboard-port-range", ["dashboard", "--port", "70000"], "'70000' is not a TCP port"),
    ("dashboard-port-word", ["dashboard", "--port", "http"], "'http' is not a TCP port"),
    ("sweep-workers", ["sweep", *GRID, "--workers", "0", "--no-progress", "-o", "s.csv"],
     "number of workers must be at least 1"),
    ("sweep-chunk", ["sweep", *GRID, "--chunk-size", "0", "-o", "s.csv", *QUICK],
     "chunk size must be at least 1"),
    ("sweep-samples", ["sweep", "--lhs", "radial.E=1GPa:2GPa", "--samples", "0", "-o",
                       "s.csv", *QUICK], "number of samples must be at least 1"),
    ("sweep-sobol-count", ["sweep", "--sobol", "radial.E=1GPa:2GPa", "--samples", "5", "-o",
                           "s.csv", *QUICK], "power of 2"),
    ("sweep-local-cluster", ["sweep", *GRID, "--local-cluster", "0", "-o", "s.csv",
                             "--no-progress"], "at least 1 worker"),
    ("launch-negative-stop", ["launch", "--stop-time", "-1"], "stop time must be a positive"),
    # a negative quantity is the option's value, not an unknown option
    ("launch-negative-stop-unit", ["launch", "--stop-time", "-1ms"],
     "stop time must be a positive number of seconds, not -0.001"),
    ("launch-negative-stop-exponent", ["launch", "--stop-time", "-1e-3"],
     "stop time must be a positive number of seconds, not -0.001"),
    ("launch-release-after-stop", ["launch", "--set", "release.time=1s"],
     "release.time = 1 s is not before the stop time 0.2 s"),
    ("launch-stop-unit", ["launch", "--stop-time", "5kg"], "unit 'kg' does not convert"),
    ("launch-stop-word", ["launch", "--stop-time", "soon"], "'soon' is not a number"),
    ("launch-grid", ["launch", "--stop-time", "1ms", "--output-interval", "0.3ms"],
     "not a whole number of output intervals"),
    ("metrics-final-unit", ["metrics", "--final-value", "5kg"], "--final-value must be rest"),
    ("launch-out-of-range", ["launch", "--set", "radial.E=5TPa"],
     "outside its valid range [1e+06, 1e+12] Pa"),
    ("launch-not-number", ["launch", "--set", "radial.E=stiff"], "'stiff' is not a number"),
    ("launch-whole-number", ["launch", "--set", "radial.count=2.5"], "is a whole number"),
    ("launch-switch", ["launch", "--set", "formulation.trueTensionDirection=maybe"],
     "is a switch"),
    ("launch-misspelt", ["launch", "--set", "radial.stifness=2"], "did you mean"),
    ("launch-viscosity-unit", ["launch", "--set", "air.viscosity=18kg"],
     "air.viscosity is in Pa.s"),
    # -- ambiguous designs
    ("sweep-empty-item", ["sweep", "--grid", "radial.E=1GPa,,2GPa", "-o", "s.csv", *QUICK],
     "has an empty item"),
    ("sweep-two-axes", ["sweep", *GRID, "--log-multiples", "radial.E=0.5:2:3", "-o", "s.csv",
                        *QUICK], "radial.E is set by two parts of the design"),
    ("sweep-multiples-of-zero", ["sweep", "--preset", "1d", "--log-multiples",
                                 "release.x0=0.5:2:3", "-o", "s.csv", *QUICK],
     "every multiple of 0 is 0"),
    ("sweep-range-twice", ["sweep", "--lhs", "radial.E=1GPa:2GPa", "--lhs",
                           "radial.E=3GPa:4GPa", "--samples", "4", "-o", "s.csv", *QUICK],
     "gives radial.E twice"),
    ("sweep-set-and-axis", ["sweep", "--set", "radial.E=3GPa", *GRID, "-o", "s.csv", *QUICK],
     "--set radial.E and the design both set radial.E"),
    ("sweep-nothing", ["sweep", "-o", "s.csv", *QUICK], "nothing to sweep"),
    ("sweep-lhs-without-samples", ["sweep", "--lhs", "radial.E=1GPa:2GPa", "-o", "s.csv",
                                   *QUICK], "need --samples N"),
    # -- options that would be ignored, or given twice
    ("bode-curves-without-json", ["bode", "--curves"], "--curves adds every omega, magnitude "
     "and phase to the JSON: it needs --json"),
    ("launch-set-twice", ["launch", "--set", "radial.E=4GPa", "--set", "radial.E = 5GPa"],
     "radial.E is set twice ('radial.E=4GPa' and 'radial.E = 5GPa'): set each parameter once"),
    ("closedloop-controller-set-twice", ["closedloop", "--controller-set", "controller.kp=1",
                                         "--controller-set", "controller.kp=2"],
     "controller.kp is set twice"),
    ("describe-with-others", ["sweep", "--describe", "existing.csv", *GRID, "--workers", "2"],
     "takes no other option but --json: drop --grid, --workers"),
    ("sweep-seed-without-sample", ["sweep", *GRID, "--seed", "3", "-o", "s.csv", *QUICK],
     "--seed seeds a sample: it needs --lhs or --sobol"),
    ("closedloop-run-and-set", ["closedloop", "--run", "loop.ssp", "--set", "web.dragScale=2",
                                "--stop-time", "0.1"],
     "--set and --stop-time do not apply to --run, which runs the SSP as it is"),
    ("fmi-version-with-fmu", ["metrics", "--fmu", "any.fmu", "--fmi-version", "3"],
     "--fmi-version picks a built FMU and does not apply with --fmu"),
    ("design-plot-pareto-skipped", ["design", "--require", "overshoot<20%", "--vary",
                                    "web.dragScale", "--no-pareto", "--plot-pareto", "p.png"],
     "--plot-pareto draws the Pareto front, which --no-pareto skips"),
    ("design-plot-map-one-axis", ["design", "--require", "overshoot<20%", "--vary",
                                  "web.dragScale", "--plot-map", "m.png"],
     "--plot-map draws maps over two varied parameters"),
    # -- '-' (standard output) where a command writes files
    ("launch-stdout-and-json", ["launch", "-o", "-", "--json"],
     "-o - writes the CSV to standard output, where --json would write too"),
    ("launch-stdout-overwrite", ["launch", "-o", "-", "--overwrite"],
     "--overwrite does not apply to -o -, which replaces no file: drop it"),
    ("sweep-stdout", ["sweep", *GRID, "-o", "-", *QUICK], "'-' means standard output"),
    ("report-stdout", ["report", "-o", "-"], "'-' means standard output"),
    ("sobol-stdout", ["sobol", "-o", "-"], "'-' means standard output"),
    ("fmu-export-stdout", ["fmu", "export", "-"], "'-' means standard output"),
    ("closedloop-figure-stdout", ["closedloop", "--figure", "-"], "'-' means standard output"),
    ("bode-plot-stdout", ["bode", "--plot", "-"], "'-' means standard output"),
    ("rlocus-plot-stdout", ["rlocus", "--vary", "web.dragScale=0.5:2", "--plot", "-"],
     "'-' means standard output"),
    ("analysis-out-stdout", ["analysis", "formulations", "--quick", "--out", "-"],
     "'-' means standard output"),
    # -- usage errors (argparse, in the same one-line form)
    ("launch-preset", ["launch", "--preset", "sim9"], "invalid choice: 'sim9'"),
    ("sweep-resume-overwrite", ["sweep", *GRID, "--resume", "--overwrite"],
     "not allowed with argument --resume"),
    ("unknown-option", ["metrics", "--colour"], "unrecognized arguments: --colour"),
]


def test_launch_writes_its_csv_to_stdout_with_dash(work, fmu_paths, capsys):
    """`launch -o -` wrote a file named '-'; standard output claims, locks and stages no file."""
    assert main(["launch", "--stop-time", "20ms", "-o", "l.csv"]) == 0
    capsys.readouterr()
    before = sorted(work.rglob("*"))
    assert main(["launch", "--stop-time", "20ms", "-o", "-"]) == 0
    captured = capsys.readouterr()
    assert captured.out.encode() == (work / "l.csv").read_bytes()
    assert captured.err == "" and sorted(work.rglob("*")) == before  # no '-', sidecar, lock


def test_a_negative_quantity_is_a_value_not_an_option(fmu_paths, capsys):
    import json
    assert main(["metrics", "--final-value", "-5mm", "--stop-time", "50ms", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["final_value"] == "-5mm"
    assert out["model"]["on-sample"]["final_value"] == pytest.approx(-5e-3, abs=1e-15)


@pytest.mark.parametrize("argv, message", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_expected_failure_is_one_line_exit_2_and_leaves_files_alone(work, fmu_paths, capsys,
                                                                    argv, message):
    read_only = _read_only_folder(work)
    argv = [a.replace("{ro}", str(read_only)) for a in argv]
    message = message.replace("{ro}", str(read_only))
    if "--fmu" not in argv and argv[0] not in ("analysis", "closedloop", "fmu") and \
            "--describe" not in argv:
        argv += ["--fmu", str(fmu_paths[2])]
    before = _snapshot(work)
    code = _run(argv)
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert code == 2, captured.err
    assert len(lines) == 1, captured.err
    assert re.match(rf"slingctl {argv[0]}( {argv[1]})?: error: ", lines[0]), lines[0]
    assert message in lines[0]
    assert "Traceback" not in captured.err and "np.float64" not in captured.err
    assert _snapshot(work) == before  # nothing left behind, nothing changed


def test_there_are_forty_cases_or_more():
    assert len(CASES) >= 40
    assert len({c[0] for c in CASES}) == len(CASES)


def test_a_missing_optional_package_names_the_extra(work, fmu_paths, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "dash", None)  # `import dash` fails as if not installed
    monkeypatch.delitem(sys.modules, "slingctl.dashboard.app", raising=False)
    before = _snapshot(work)
    assert _run(["dashboard", "--fmu", str(fmu_paths[2])]) == 2
    err = capsys.readouterr().err
    assert err.splitlines() == ['slingctl dashboard: error: this needs the optional package '
                                'dash, which is not installed: pip install "slingctl[dashboard]"']
    assert _snapshot(work) == before


def test_a_port_in_use_is_one_line(work, fmu_paths, capsys):
    import socket
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert _run(["dashboard", "--fmu", str(fmu_paths[2]), "--port", str(port)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and f"cannot listen on port {port}" in err[0]
    assert "choose another --port" in err[0]


def test_a_bug_shows_its_traceback_and_where_to_report_it(work, capsys, monkeypatch):
    from slingctl.commands import params

    def broken(args):
        raise ZeroDivisionError("a slip in the code")
    monkeypatch.setattr(params, "run", broken)
    assert _run(["params"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err and "ZeroDivisionError: a slip in the code" in err
    last = err.splitlines()[-1]
    assert last.startswith("slingctl params: this is a bug in slingctl")
    assert errors.REPORT_BUGS_TO in last


def test_version(capsys):
    assert _run(["--version"]) == 0
    from slingctl import __version__
    assert capsys.readouterr().out.strip() == f"slingctl {__version__}"


def test_output_files_get_the_umask_mode(work, fmu_paths):
    old = os.umask(0o022)
    try:
        assert _run(["launch", "--fmu", str(fmu_paths[2]), "--stop-time", "5ms", "-o",
                     "l.csv"]) == 0
        assert _run(["sweep", "--fmu", str(fmu_paths[2]), *GRID, "--stop-time", "20ms",
                     "-o", "s.csv", *QUICK]) == 0
        os.umask(0o027)
        assert _run(["launch", "--fmu", str(fmu_paths[2]), "--stop-time", "5ms", "-o",
                     "g.csv"]) == 0
    finally:
        os.umask(old)
    for name in ("l.csv", "l.csv.json", "s.csv", "s.csv.json"):
        assert (work / name).stat().st_mode & 0o777 == 0o644, name
    assert (work / "g.csv").stat().st_mode & 0o777 == 0o640


def test_a_results_folder_below_missing_folders_is_accepted_an_unwritable_one_refused(work):
    from slingctl.analysis.output import check_results_folder
    before = _snapshot(work)
    check_results_folder(work / "new" / "deeper" / "results")  # made later, parents and all
    check_results_folder(work / "a-folder")
    assert _snapshot(work) == before  # the probe leaves nothing behind
    with pytest.raises(errors.SlingctlError, match="cannot write"):
        check_results_folder(_read_only_folder(work) / "new" / "results")
