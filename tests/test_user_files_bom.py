"""Every reader of a user's file takes it with a UTF-8 byte-order mark, as Excel's "CSV UTF-8"
and some editors save it (and with Windows line ends): the field recording, a results sidecar
(``sweep --describe``, ``--resume``), a sweep's results file, an SSP's XML. Each is read again
with and without the mark and must give the same."""

import json
import zipfile

import numpy as np
import pytest

from slingctl.cli import main
from slingctl.fielddata import load_field_data

from test_metrics import DATA_DIR

FIELD = DATA_DIR / "TCR71A_kinematics.csv"
BOM = b"\xef\xbb\xbf"


def with_bom(source, target, windows_lines=False):
    data = source.read_bytes()
    if windows_lines:
        data = data.replace(b"\r\n", b"\n").replace(b"\n", b"\r\n")
    target.write_bytes(BOM + data)
    return target


@pytest.mark.parametrize("windows_lines", [False, True])
def test_a_field_csv_with_a_bom_reads_as_without(tmp_path, windows_lines):
    marked = load_field_data(with_bom(FIELD, tmp_path / "excel.csv", windows_lines))
    plain = load_field_data(FIELD)
    for a, b in ((marked.t, plain.t), (marked.x, plain.x), (marked.y, plain.y)):
        np.testing.assert_array_equal(a, b)


def test_metrics_takes_a_field_csv_with_a_bom(tmp_path, fmu_paths, capsys):
    marked = with_bom(FIELD, tmp_path / "excel.csv", windows_lines=True)
    results = []
    for field in (FIELD, marked):
        assert main(["metrics", "--fmu", str(fmu_paths[2]), "--field", str(field),
                     "--stop-time", "50ms", "--json"]) == 0
        results.append(json.loads(capsys.readouterr().out)["field"]["on-sample"])
    assert results[0] == results[1]
    assert results[0]["peak_time"] == pytest.approx(0.02081, abs=1e-5)  # MODEL.md section 5


def test_a_field_csv_in_another_encoding_says_so(tmp_path, fmu_paths, capsys):
    latin = tmp_path / "latin.csv"
    latin.write_bytes(FIELD.read_bytes().replace(b"time_s", b"time_s\xb5", 1))
    assert main(["metrics", "--fmu", str(fmu_paths[2]), "--field", str(latin)]) == 2
    err = capsys.readouterr().err
    assert "is not UTF-8 text" in err and "CSV UTF-8" in err and len(err.splitlines()) == 1


def test_sweep_sidecar_and_results_with_a_bom(tmp_path, fmu_paths, capsys):
    out = tmp_path / "s.csv"
    sweep = ["sweep", "--fmu", str(fmu_paths[2]), "--grid", "web.dragScale=1,2,3", "-o",
             str(out), "--workers", "1", "--no-progress", "--stop-time", "50ms"]
    assert main(sweep) == 0
    capsys.readouterr()
    assert main(["sweep", "--describe", str(out)]) == 0
    plain = capsys.readouterr().out
    side = out.with_name("s.csv.json")
    side.write_bytes(BOM + side.read_bytes())  # the sidecar opened and saved in an editor
    assert main(["sweep", "--describe", str(out)]) == 0
    assert capsys.readouterr().out == plain
    # the results file saved with a mark, its last row lost: --resume redoes only that row
    lines = out.read_bytes().splitlines(keepends=True)
    out.write_bytes(BOM + b"".join(lines[:-1]))
    assert main([*sweep, "--resume"]) == 0
    assert "3 ok, 0 failed, 2 from the earlier run" in capsys.readouterr().out
    from slingctl.sweep.results import read_results
    frame = read_results(out)
    assert list(frame.index) == [0, 1, 2] and list(frame["web.dragScale"]) == [1.0, 2.0, 3.0]


def test_an_ssp_whose_xml_has_a_bom(tmp_path, fmu_paths):
    from slingctl import closedloop as cl
    from slingctl import parameters as params
    from slingctl.ssp import SSD_NAME, read_ssp, write_ssp
    values = params.resolve(cl.web_fmu(), "sim1")
    source = write_ssp(tmp_path / "loop.ssp", cl.system(values, {}))
    marked = tmp_path / "marked.ssp"
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(marked, "w") as new:
        for item in old.infolist():
            data = old.read(item)
            if item.filename.endswith((".ssd", ".ssv")):
                data = BOM + data
            new.writestr(item, data)
    assert SSD_NAME.endswith(".ssd")
    a, b = read_ssp(source, tmp_path / "a"), read_ssp(marked, tmp_path / "b")
    assert [c.name for c in a.components] == [c.name for c in b.components]
    assert [dict(c.parameters) for c in a.components] == [dict(c.parameters)
                                                          for c in b.components]
