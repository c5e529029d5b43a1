"""What a sweep was made with: the sidecar, `--describe`, and `--resume` refusing every changed
setting (each named) while an identical resume still ends with the uninterrupted bytes."""

import json
from pathlib import Path

import pytest

from slingctl import __version__, provenance
from slingctl.cli import main
from slingctl.sweep import runner

QUICK = ["--no-progress", "--workers", "1", "--stop-time", "20ms"]
DESIGN = ["--preset", "sim2", "--set", "tension.E=3GPa", "--grid", "radial.E=3GPa,5GPa",
          "--lhs", "web.dragScale=0.5:2:log", "--samples", "3"]


def _sweep(fmu: Path, path: Path, *extra) -> int:
    return main(["sweep", *DESIGN, *QUICK, "--fmu", str(fmu), "-o", str(path), *extra])


def _copy(source: Path, target: Path) -> Path:
    """Copy a results file with its sidecar."""
    target.write_bytes(source.read_bytes())
    provenance.sidecar_path(target).write_bytes(provenance.sidecar_path(source).read_bytes())
    return target


def _interrupt(path: Path, rows: int) -> None:
    """Keep the header and `rows` rows (and half a line), as a killed sweep leaves its file."""
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:1 + rows]) + lines[1 + rows][:7])


@pytest.fixture(scope="module")
def made(fmu_paths, tmp_path_factory):
    """A finished sweep without --seed (so it drew one), and the seed it recorded."""
    path = tmp_path_factory.mktemp("made") / "lhs.csv"
    assert _sweep(fmu_paths[2], path) == 0
    seed = json.loads(provenance.sidecar_path(path).read_text())["design"]["seed"]
    return path, seed


def test_the_sidecar_records_everything_that_made_the_file(made, fmu_paths):
    path, seed = made
    data = provenance.read(path)
    assert data["slingctl_version"] == __version__ and data["made_by"] == "slingctl sweep"
    assert data["fmu_guid"].startswith("{") and len(data["fmu_binary_sha256"]) == 64
    assert data["fmu_path"] == str(fmu_paths[2].resolve())
    assert (data["fmi_version"], data["interface"]) == ("2.0", "cs")
    assert data["preset"] == "sim2" and data["set"] == ["tension.E=3GPa"]
    assert data["design"] == {"grid": ["radial.E=3GPa,5GPa"], "log_multiples": [],
                              "lhs": ["web.dragScale=0.5:2:log"], "sobol": [], "samples": 3,
                              "seed": seed}
    assert isinstance(seed, int) and 0 <= seed < 2**32
    assert data["parameter_sets"]["count"] == 6
    assert (data["stop_time_s"], data["output_interval_s"]) == (0.02, 5e-4)
    assert data["metric_convention"] == runner.metric_convention(fmu_paths[2], "cs")
    header = path.read_text().splitlines()[0].split(",")
    assert list(data["units"]) == header  # every column has its unit
    assert (data["units"]["radial.E"], data["units"]["peak"], data["units"]["rise_time"],
            data["units"]["overshoot"], data["units"]["status"]) == ("Pa", "m", "s", "1", "")
    rows = [line.split(",") for line in path.read_text().splitlines()[1:]]
    convention = header.index("convention")
    assert {row[convention] for row in rows} == {data["metric_convention"]}


def test_describe_prints_the_recorded_configuration(made, capsys):
    path, seed = made
    assert main(["sweep", "--describe", str(path)]) == 0
    text = capsys.readouterr().out
    for line in ("made by: slingctl sweep", f"slingctl version: {__version__}", "preset: sim2",
                 "--set: tension.E=3GPa", "design grid: radial.E=3GPa,5GPa",
                 f"design seed: {seed}", "stop time: 0.02 s", "output interval: 0.0005 s",
                 "metric convention: ", "peak [m]"):
        assert line in text, line
    assert main(["sweep", "--describe", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == provenance.read(path)


def test_an_identical_resume_gives_the_uninterrupted_bytes_and_reuses_the_seed(made, fmu_paths,
                                                                            tmp_path):
    path, seed = made
    copy = tmp_path / "lhs.csv"
    assert _sweep(fmu_paths[2], copy, "--seed", str(seed)) == 0
    assert copy.read_bytes() == path.read_bytes()  # the recorded seed makes the same file
    _interrupt(copy, 2)
    assert _sweep(fmu_paths[2], copy, "--resume") == 0  # no --seed: the file's is used
    assert copy.read_bytes() == path.read_bytes()
    assert provenance.sidecar_path(copy).read_bytes() == \
        provenance.sidecar_path(path).read_bytes()


CHANGES = [
    ("preset", ["--preset", "sim1"], ["preset: sim2 in the file, sim1 now"]),
    ("set", ["--set", "tension.E=4GPa"], ["--set: tension.E=3GPa in the file, "
                                          "tension.E=4GPa now"]),
    ("grid", ["--grid", "radial.E=3GPa,6GPa"], ["design grid: radial.E=3GPa,5GPa in the file"]),
    ("samples", ["--samples", "4"], ["design samples: 3 in the file, 4 now"]),
    ("seed", ["--seed", "{other}"], ["design seed: {seed} in the file, {other} now"]),
    ("stop-time", ["--stop-time", "30ms"], ["stop time: 0.02 s in the file, 0.03 s now"]),
    ("output-interval", ["--output-interval", "1ms"],
     ["output interval: 0.0005 s in the file, 0.001 s now"]),
    ("interface", ["--interface", "me"], ["interface: cs in the file, me now"]),
    ("fmu", ["--fmu", "{fmi3}"], ["FMI version: 2.0 in the file, 3.0 now",
                                  "FMU binary (SHA-256)"]),
    ("two-at-once", ["--preset", "1d", "--stop-time", "40ms"],
     ["preset: sim2 in the file, 1d now", "stop time: 0.02 s in the file, 0.04 s now"]),
]


def _replace(argv: list, option: str, value: str) -> list:
    """`argv` with `option`'s value replaced (its first occurrence), or the option added."""
    if option in argv:
        i = argv.index(option)
        return argv[:i + 1] + [value] + argv[i + 2:]
    return argv + [option, value]


@pytest.mark.parametrize("change, expected", [c[1:] for c in CHANGES], ids=[c[0] for c in CHANGES])
def test_resume_with_a_changed_setting_is_refused_naming_it(made, fmu_paths, tmp_path, capsys,
                                                            change, expected):
    path, seed = made
    copy = _copy(path, tmp_path / "lhs.csv")
    _interrupt(copy, 2)
    before = copy.read_bytes()
    names = {"{other}": str(seed + 1), "{seed}": str(seed), "{fmi3}": str(fmu_paths[3])}
    argv = ["sweep", *DESIGN, *QUICK, "--fmu", str(fmu_paths[2]), "-o", str(copy), "--resume"]
    for option, value in zip(change[::2], change[1::2]):
        argv = _replace(argv, option, names.get(value, value))
    assert main(argv) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("slingctl sweep: error: ")
    assert "holds another sweep" in err[0] and "--describe" in err[0]
    for phrase in expected:
        phrase = phrase.replace("{seed}", str(seed)).replace("{other}", str(seed + 1))
        assert phrase in err[0], err[0]
    assert copy.read_bytes() == before  # the interrupted file is kept as it was


def test_resume_refuses_a_file_of_another_slingctl_version(made, fmu_paths, tmp_path, capsys,
                                                           monkeypatch):
    path, _ = made
    copy = _copy(path, tmp_path / "lhs.csv")
    monkeypatch.setattr(provenance, "__version__", "9.9.9")
    assert _sweep(fmu_paths[2], copy, "--resume") == 2
    err = capsys.readouterr().err
    assert f"slingctl version: {__version__} in the file, 9.9.9 now" in err


def test_resume_refuses_another_metric_convention(made, fmu_paths, tmp_path, capsys,
                                                  monkeypatch):
    path, _ = made
    copy = _copy(path, tmp_path / "lhs.csv")
    recorded = provenance.read(copy)["metric_convention"]
    monkeypatch.setattr(runner, "metric_convention", lambda fmu, interface: "on-sample")
    assert _sweep(fmu_paths[2], copy, "--resume") == 2
    assert f"metric convention: {recorded} in the file, on-sample now" in \
        capsys.readouterr().err


def test_launch_csv_has_a_sidecar_with_units(fmu_paths, tmp_path, capsys):
    path = tmp_path / "l.csv"
    assert main(["launch", "--fmu", str(fmu_paths[2]), "--preset", "sim2", "--set",
                 "radial.E=3.5GPa", "--stop-time", "10ms", "-o", str(path)]) == 0
    data = provenance.read(path)
    assert data["made_by"] == "slingctl launch" and data["preset"] == "sim2"
    assert data["set"] == ["radial.E=3.5GPa"] and data["values"]["radial.E"] == 3.5e9
    assert list(data["units"]) == path.read_text().splitlines()[0].split(",")
    assert data["units"]["time"] == "s" and data["units"]["position.y"] == "m"


def test_analysis_tables_and_numbers_say_what_made_them(fmu_paths, tmp_path, capsys):
    out = tmp_path / "formulations"
    assert main(["analysis", "formulations", "--quick", "--out", str(out), "--fmu",
                 str(fmu_paths[2])]) == 0
    assert "wrote 6 files" in capsys.readouterr().out  # the sidecar is one of them
    table = provenance.read(out / "formulations.csv")
    assert table["made_by"] == "slingctl analysis formulations"
    assert table["options"]["quick"] is True and table["fmu_path"] == str(fmu_paths[2])
    header = (out / "formulations.csv").read_text().splitlines()[0].split(",")
    assert set(table["units"]) <= set(header) and table["units"]["peak"] == "m"
    numbers = json.loads((out / "formulations.json").read_text())
    assert numbers["made_with"]["fmu_binary_sha256"] == table["fmu_binary_sha256"]
    assert numbers["units"]["rise_time"] == "s"
    assert numbers["units"]["formulation.trueTensionDirection"] == ""  # a switch has no unit
