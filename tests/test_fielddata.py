"""Tests of slingctl.fielddata: the shared field launch and bad-input errors."""

from pathlib import Path

import numpy as np
import pytest
import scipy.io

from slingctl.fielddata import FieldTrajectory, default_field_data_path, load_field_data

DATA_DIR = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"
CSV_PATH = DATA_DIR / "TCR71A_kinematics.csv"
MAT_PATH = DATA_DIR / "TCR71A_Kinematics.mat"
HEADER = "time_s,x_m,y_m,vy_m_per_s,ay_m_per_s2\n"


def write_csv(path, text):
    path.write_text(text)
    return path


def test_default_path_is_shared_csv():
    assert default_field_data_path() == CSV_PATH.resolve()
    assert default_field_data_path().is_file()


@pytest.mark.parametrize("path", [CSV_PATH, MAT_PATH])
def test_field_launch_relative_to_first_frame(path):
    f = load_field_data(path)
    assert isinstance(f, FieldTrajectory) and f.source == path
    assert f.t.shape == f.x.shape == f.y.shape == (91,)
    assert f.t[0] == 0.0 and f.x[0] == 0.0 and f.y[0] == 0.0
    np.testing.assert_allclose(np.diff(f.t), 1.0 / 1057.0, rtol=1e-6)  # 1057 fps
    assert f.y[-1] == pytest.approx(12.3625e-3, abs=1e-7)  # launch displacement, m
    assert f.y.max() == pytest.approx(14.5793e-3, abs=1e-7)


def test_csv_and_mat_hold_the_same_trajectory():
    a, b = load_field_data(CSV_PATH), load_field_data(MAT_PATH)
    for name in ("t", "x", "y"):  # CSV: 10 significant digits of the .mat values
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-10)


def test_arrays_are_read_only():
    f = load_field_data(CSV_PATH)
    with pytest.raises(ValueError):
        f.y[0] = 1.0


def test_csv_column_order_and_offset_time(tmp_path):
    path = write_csv(tmp_path / "launch.csv",
                     "y_m,note,time_s,x_m\n1.0,a,10.0,5\n1.5,b,10.5,5\n3.0,c,11.0,6\n")
    f = load_field_data(path)
    np.testing.assert_array_equal(f.t, [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(f.x, [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(f.y, [0.0, 0.5, 2.0])


def test_mat_column_vectors_accepted(tmp_path):
    path = tmp_path / "launch.mat"
    scipy.io.savemat(path, {"time": np.array([[0.0], [1.0], [2.0]]),
                            "X_spider": [1.0, 1.0, 1.0], "Y_spider": [2.0, 3.0, 5.0]})
    np.testing.assert_array_equal(load_field_data(path).y, [0.0, 1.0, 3.0])


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="nothere.csv"):
        load_field_data(tmp_path / "nothere.csv")


@pytest.mark.parametrize("text, match", [
    ("", "empty"),
    ("time_s,x_m\n0,0\n1,0\n2,0\n", "missing column.*y_m"),
    (HEADER + "0,0,0,0,0\n1,0,1,0,0\n", "only 2 sample"),
    (HEADER + "0,0,0,0,0\n2,0,1,0,0\n1,0,2,0,0\n", "time_s is not strictly increasing at sample 2"),
    (HEADER + "0,0,0,0,0\n1,0,1,0,0\n1,0,2,0,0\n", "not strictly increasing"),
    (HEADER + "0,0,0,0,0\n1,0,nan,0,0\n2,0,2,0,0\n", "y_m is missing, NaN or infinite at sample 1"),
    (HEADER + "0,0,0,0,0\n1,,1,0,0\n2,0,2,0,0\n", "x_m is missing"),
    (HEADER + "0,0,0,0,0\n1,0,abc,0,0\n2,0,2,0,0\n", "line 3: column y_m holds 'abc'"),
])
def test_bad_csv(tmp_path, text, match):
    path = write_csv(tmp_path / "bad.csv", text)
    with pytest.raises(ValueError, match=match) as info:
        load_field_data(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize("variables, match", [
    ({"time": [0.0, 1.0, 2.0], "X_spider": [0.0, 0.0, 0.0]}, "missing variable.*Y_spider"),
    ({"time": [0.0, 1.0, 2.0], "X_spider": [0.0, 0.0], "Y_spider": [0.0, 1.0, 2.0]},
     "differ in length"),
    ({"time": [0.0, 1.0, 2.0], "X_spider": np.zeros((2, 3)), "Y_spider": [0.0, 1.0, 2.0]},
     "X_spider must be a real numeric vector"),
])
def test_bad_mat(tmp_path, variables, match):
    path = tmp_path / "bad.mat"
    scipy.io.savemat(path, variables)
    with pytest.raises(ValueError, match=match) as info:
        load_field_data(path)
    assert str(path) in str(info.value)


def test_not_a_mat_file_and_unsupported_type(tmp_path):
    fake = tmp_path / "fake.mat"
    fake.write_bytes(b"not a matlab file at all" * 10)
    with pytest.raises(ValueError, match="fake.mat"):
        load_field_data(fake)
    other = write_csv(tmp_path / "launch.txt", HEADER)
    with pytest.raises(ValueError, match="unsupported file type '.txt'"):
        load_field_data(other)
