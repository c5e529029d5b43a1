"""A launch's outputs as `Trajectory.values`: columns of the recorded samples, made on use."""

from __future__ import annotations

import numpy as np
import pytest

from slingctl import Simulator
from slingctl.errors import SlingctlError
from slingctl.trajectory import Columns


def test_columns_are_views_of_the_samples_made_once_and_booleans_read_as_bool():
    reals = np.arange(12.0).reshape(4, 3)
    flags = np.array([[0], [1], [1], [0]], dtype=np.int32)  # FMI 2 Booleans are ints
    columns = Columns({"a": (0, 0), "c": (0, 2), "taut": (1, 0)}, (reals, flags))
    assert list(columns) == ["a", "c", "taut"] and len(columns) == 3
    assert np.array_equal(columns["c"], [2.0, 5.0, 8.0, 11.0])
    assert np.shares_memory(columns["c"], reals) and columns["c"] is columns["c"]
    assert columns["taut"].dtype == np.bool_ and columns["taut"].tolist() == [False, True, True,
                                                                            False]
    assert "b" not in columns and "a" in columns
    with pytest.raises(KeyError):
        columns["b"]


@pytest.mark.parametrize("version", [2, 3])
def test_a_launch_gives_each_output_in_fmu_order_and_shares_its_read_only_times(fmu_paths,
                                                                              version):
    with Simulator(fmu_paths[version]) as sim:
        first = sim.launch(preset="sim2", stop_time=0.02, output_interval=1e-4)
        second = sim.launch(preset="sim1", stop_time=0.02, output_interval=1e-4)
        names = sim.real_outputs + sim.bool_outputs
        alone = sim.launch(preset="sim2", stop_time=0.02, output_interval=1e-4,
                           outputs=["position.y", "taut.tension"])
    assert first.names == names
    assert first["taut.tension"].dtype == np.bool_ and first["position.y"].dtype == np.float64
    assert np.array_equal(first["position.y"], alone["position.y"])
    assert np.array_equal(first["taut.tension"], alone["taut.tension"])
    assert not np.array_equal(first["position.y"], second["position.y"])
    assert first.time is second.time and not first.time.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        first.time[0] = 1.0
    with pytest.raises(SlingctlError, match="no output 'position.z'"):
        first["position.z"]
