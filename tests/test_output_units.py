"""Units in every results file: each command that writes CSV or JSON files is run once, and in
everything they wrote every CSV column has its unit in the file's sidecar (the one mechanism,
`slingctl.provenance.unit_of`), and every number of report.json, of a Sobol study's
study.json and of the analyses' JSON documents but claims.json has a unit in the document's
``units`` (the outermost key's above it that has one, else the ``unit`` of the object holding
it). A unit that changes from row to row names the column holding it, and every row there holds
a unit."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT
from slingctl import provenance
from slingctl.analysis import ANALYSES
from slingctl.units import PER_ROW, SI_UNITS

FIELD = ROOT.parent / "shared" / "data" / "TCR71A_kinematics.csv"
#: Units slingctl writes beyond the SI units of the unit table: "" text or switch, percent,
#: body lengths, bytes, and the FMU's own declared units.
OTHER_UNITS = {"", "%", "BL", "B", "J", "W", "m/s2", "1/s"}


def _run(folder: Path, *argv: str) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    result = subprocess.run([sys.executable, "-m", "slingctl", *argv], cwd=folder, env=env,
                            capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, (argv, result.stderr[-2000:])


@pytest.fixture(scope="module")
def outputs(fmu_paths, tmp_path_factory) -> Path:
    """A folder with what launch, sweep, sobol, report and every analysis (--quick) write."""
    folder = tmp_path_factory.mktemp("outputs")
    field = ["--field", str(FIELD)] if FIELD.is_file() else []
    _run(folder, "launch", "--preset", "sim2", "-o", "launch.csv")
    _run(folder, "sweep", "--grid", "web.dragScale=0.5,2", "-o", "sweep.csv", "--no-progress")
    _run(folder, "sobol", "--n", "4", "--workers", "1", "-o", "sobol")
    _run(folder, "report", *field, "-o", "report")
    for name in ANALYSES:
        _run(folder, "analysis", name, "--quick", "--out", name,
             *(field if name in ("fig45", "fit") else []))
    return folder


def test_every_command_wrote_its_files(outputs):
    written = {p.relative_to(outputs).as_posix() for p in outputs.rglob("*.csv")}
    assert {"launch.csv", "sweep.csv", "sobol/indices.csv", "fig67/sweep.csv",
            "fit/fit_parameters.csv", "sensitivity/indices.csv"} <= written
    assert len(written) >= 13


def test_every_csv_column_has_a_unit_in_its_sidecar(outputs):
    for path in sorted(outputs.rglob("*.csv")):
        with open(path, newline="", encoding="utf-8") as handle:
            header, *rows = list(csv.reader(handle))
        units = provenance.read(path)["units"]
        assert [c for c in header if c not in units] == [], path.name
        for column, unit in units.items():
            if unit.startswith(PER_ROW):
                holder = header.index(unit.removeprefix(PER_ROW))
                named = {row[holder] for row in rows}   # "x Kr,ref": a multiple of a reference
                assert named and all(u in set(SI_UNITS) | OTHER_UNITS or u.startswith("x ")
                                     for u in named), (path.name, named)
            else:
                assert unit in set(SI_UNITS) | OTHER_UNITS, (path.name, column, unit)


def _unitless_numbers(node, units: dict, where: str = "", unit: str | None = None) -> list:
    """Paths of the numbers in `node` with no unit: none of the keys above them has one, nor
    the object holding them (`slingctl.provenance.with_units`)."""
    if isinstance(node, dict):
        here = unit if unit is not None else (
            node.get("unit") if isinstance(node.get("unit"), str) else None)
        return [p for k, v in node.items()
                for p in _unitless_numbers(v, units, f"{where}/{k}",
                                           here if unit is not None else units.get(k, here))]
    if isinstance(node, list):
        return [p for v in node for p in _unitless_numbers(v, units, f"{where}[]", unit)]
    if isinstance(node, (int, float)) and not isinstance(node, bool) and unit is None:
        return [where]
    return []


@pytest.mark.parametrize("name", ["report/report.json", "sobol/study.json", "fig45/fig45.json",
                                  "fig67/summary.json", "fit/fit.json",
                                  "formulations/formulations.json",
                                  "sensitivity/sensitivity.json"])
def test_every_number_of_a_json_document_has_a_unit(outputs, name):
    """claims.json is not among them: each claim's numbers are its evidence, named as the
    claim words it (claims.md), not quantities of one kind."""
    document = json.loads((outputs / name).read_text())
    units = document.pop("units")
    assert sorted(set(_unitless_numbers(document, units))) == []


def test_every_analysis_json_records_what_made_it_and_its_units(outputs):
    documents = [p for name in ANALYSES for p in (outputs / name).glob("*.json")
                 if not p.name.endswith(".csv.json")]
    assert len(documents) >= 6
    for path in documents:
        document = json.loads(path.read_text())
        assert document["made_with"]["made_by"].startswith("slingctl analysis")
        assert document["units"] and all(isinstance(u, str) for u in document["units"].values())
