"""Every analysis script runs end to end in --quick mode and writes files that parse; the
`slingctl analysis` command runs them and reports bad input in one line."""

import json
import re
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import matplotlib.image
import pandas as pd
import pytest

from slingctl.analysis import ANALYSES
from slingctl.cli import main

ROOT = Path(__file__).resolve().parents[1]

#: Files each analysis must write (stems of figures get .png and .svg).
EXPECTED = {
    "fig45": {"figures": ["fig45_displacement", "fig45_forces"],
              "tables": ["metrics.csv", "field_vs_simulations.csv", "fig45.json"]},
    "fig67": {"figures": ["fig6", "fig7"],
              "tables": ["sweep.csv", "claims.json", "claims.md", "summary.json"]},
    "sensitivity": {"figures": ["indices", "convergence"],
                    "tables": ["runs.csv", "convergence.csv", "indices.csv", "indices.md",
                               "sensitivity.json"]},
    "fit": {"figures": ["fit"],
            "tables": ["fit_parameters.csv", "fit_metrics.csv", "fit_residuals.csv",
                       "fit.json"]},
    "formulations": {"figures": ["formulations"],
                     "tables": ["formulations.csv", "formulations.md", "formulations.json"]},
    "models": {"figures": ["models_fits", "models_criteria", "models_profiles"],
               "tables": ["models_candidates.csv", "models_parameters.csv", "models_curves.csv",
                          "models_crossvalidation.csv", "models_synthetic.csv", "models.md",
                          "models.json"]},
}


def check_parses(path: Path) -> None:
    """The file is a readable PNG, SVG, CSV, JSON or Markdown table with content."""
    if path.suffix == ".png":
        assert matplotlib.image.imread(path).ndim == 3
    elif path.suffix == ".svg":
        assert ElementTree.parse(path).getroot().tag.endswith("svg")
    elif path.suffix == ".csv":
        assert len(pd.read_csv(path)) > 0
    elif path.suffix == ".json":
        assert json.loads(path.read_text())
    elif path.suffix == ".md":
        assert re.search(r"^\|(:?-{3,}:?\|)+$", path.read_text(), re.M)  # a table's rule line
    else:
        pytest.fail(f"unexpected file {path.name}")


def test_every_analysis_has_expectations():
    assert set(EXPECTED) == set(ANALYSES)


@pytest.mark.parametrize("name", list(ANALYSES))
def test_script_quick_run_writes_files_that_parse(name, fmu_paths, tmp_path):
    out = tmp_path / name
    done = subprocess.run([sys.executable, str(ROOT / "analysis" / f"{name}.py"), "--quick",
                           "--out", str(out)], cwd=tmp_path, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    expected = {f"{stem}.{ext}" for stem in EXPECTED[name]["figures"] for ext in ("png", "svg")}
    expected |= set(EXPECTED[name]["tables"])
    written = {p.name for p in out.iterdir()}
    assert expected <= written
    assert not [n for n in written if n.endswith(".part")]  # no leftover temporary files
    for file_name in sorted(written):
        check_parses(out / file_name)
    assert f"wrote {len(written)} files" in done.stdout
    # its steps were shown while it worked (issue 23 item 21), on stderr
    assert re.search(rf"^analysis/{name}\.py: .+ \.\.\.$", done.stderr, re.M), done.stderr
    if name == "sensitivity":  # quick numbers say they are not meaningful
        assert "QUICK RUN" in done.stdout and "not meaningful" in done.stdout


def test_command_runs_an_analysis(fmu_paths, tmp_path, capsys):
    assert main(["analysis", "formulations", "--quick", "--out", str(tmp_path)]) == 0
    assert "formulations: wrote" in capsys.readouterr().out
    rows = pd.read_csv(tmp_path / "formulations.csv")
    assert len(rows) == 12  # 2 bases x 6 variants


@pytest.mark.parametrize("argv, message", [
    (["analysis", "fit", "--parameters", "Kr,Kr"], "parameters to fit must be distinct"),
    (["analysis", "fit", "--field", "missing.csv"], "field data file not found"),
    (["analysis", "sensitivity", "--n-max", "48"], "power of 2"),
    (["analysis", "models", "--candidates", "reference,nonsense"], "unknown candidate(s) nonsense"),
])
def test_command_reports_bad_input_in_one_line(argv, message, fmu_paths, tmp_path, capsys):
    assert main(argv + ["--out", str(tmp_path / "never")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not (tmp_path / "never").exists()
