"""Long commands show their progress on stderr and stay quiet under --json (issue 23 item 21):
design, bode, rlocus and sobol; `sobol` and `analysis sensitivity` print (and record) how many
launches' metrics were capped at the horizon, counted here from the files they wrote."""

import json
import re

import numpy as np
import pandas as pd
import pytest

from slingctl.cli import main
from slingctl.sweep.study import CAPPED, OUTPUTS


def _run(capsys, argv):
    status = main(argv)
    captured = capsys.readouterr()
    assert status == 0, captured.err
    return captured.out, captured.err


@pytest.mark.parametrize("argv, steps, bar", [
    (["design", "--require", "overshoot<20%", "--vary", "web.dragScale=0.5:4", "--grid", "3",
      "--no-pareto"], ["slingctl design: launching the 3 designs of the grid ...",
                       "slingctl design: refining from the nearest feasible grid designs ..."],
     "refinement"),
    (["bode", "--point", "release", "--output", "position.y"],
     ["slingctl bode: loading python-control ...", "slingctl bode: launching preset sim1 ...",
      "slingctl bode: linearising at the launch's operating points ..."],
     "frequency responses"),
    (["rlocus", "--vary", "web.dragScale=0.5:2:3", "--no-refine"],
     ["slingctl rlocus: linearising the reference design ..."], "launch and linearise"),
])
def test_long_commands_show_progress_and_are_quiet_under_json(fmu_paths, capsys, argv, steps,
                                                             bar):
    argv = argv + ["--fmu", str(fmu_paths[2])]
    out, err = _run(capsys, argv)
    lines = err.splitlines()
    for step in steps:
        assert step in lines, err
    assert re.search(rf"{bar}: .*100%", err) or re.search(rf"{bar}: \d+", err), err
    out, err = _run(capsys, argv + ["--json"])
    assert err == "" and json.loads(out)


def test_sobol_prints_and_records_the_capped_fractions(fmu_paths, capsys, tmp_path):
    folder = tmp_path / "study"
    out, err = _run(capsys, ["sobol", "--n", "16", "--workers", "1", "--fmu", str(fmu_paths[2]),
                             "-o", str(folder), "--keep-outputs"])
    assert "sobol: " in err and "100%" in err  # the launches' bar
    outputs = np.load(folder / "outputs.npy")
    counted = {name: float(np.mean(~np.isfinite(outputs[:, OUTPUTS.index(name)])))
               for name in CAPPED}
    assert counted["settling_time_paper"] > 0  # the sample has launches that never settle
    line = next(row for row in out.splitlines() if row.startswith("capped at the 200 ms"))
    for name, share in counted.items():
        assert f"{name} {100 * share:.1f} %" in line
    table = pd.read_csv(folder / "indices.csv")
    for name, share in counted.items():
        assert np.allclose(table[table.output == name].capped_fraction, share)
    assert json.loads((folder / "study.json").read_text())["capped"] == pytest.approx(counted)
    out, err = _run(capsys, ["sobol", "--n", "16", "--workers", "1", "--fmu", str(fmu_paths[2]),
                             "-o", str(tmp_path / "again"), "--json"])
    assert err == "" and json.loads(out)["capped"] == pytest.approx(counted)


def test_sensitivity_says_what_was_capped_and_that_quick_is_no_result(fmu_paths, capsys,
                                                                      tmp_path):
    out, err = _run(capsys, ["analysis", "sensitivity", "--quick", "--n-max", "8", "--levels",
                             "2", "--fmu", str(fmu_paths[2]), "--out", str(tmp_path)])
    assert "slingctl analysis sensitivity: launching the Saltelli sample: 56 launches ..." in err
    assert "QUICK RUN (N = 8)" in out and "not meaningful" in out
    runs = pd.read_csv(tmp_path / "runs.csv")
    line = next(row for row in out.splitlines() if "capped at the horizon" in row)
    for name in ("rise_time", "settling_time_absolute", "settling_time_paper"):
        share = float(runs[name].isna().mean())
        assert f"{name} {100 * share:.1f} %" in line
        assert runs[f"{name}_capped"].mean() == pytest.approx(share)
    summary = json.loads((tmp_path / "sensitivity.json").read_text())
    assert summary["quick"] is True and summary["caveat"].startswith("QUICK RUN")
    assert (tmp_path / "indices.md").read_text().startswith("> QUICK RUN")
