"""Tables for numpy and pandas and the ROS message: `DexterityMap.to_numpy` /
`to_pandas`, `Plan.to_numpy`, `Trajectory.to_joint_trajectory`. The oracles are the
CLI's files for the same map: `export` (CSV), `plan --out` (CSV), `follow --out` (JSON)."""

import json
import math
import sys

import numpy as np
import pytest

import dexspace as ds
from conftest import COARSE_GOAL, COARSE_START, need


def read_csv(path, header):
    with open(path) as f:
        assert f.readline().strip() == header
    return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


@pytest.fixture(scope="module")
def coarse_plan(coarse_map):
    return ds.plan(coarse_map, COARSE_START, COARSE_GOAL)


def test_map_to_numpy_is_the_cli_export(coarse_map, coarse_cli):
    table = coarse_map.to_numpy()
    assert table.dtype == np.float64 and table.shape == (len(coarse_map), 4)
    np.testing.assert_array_equal(table, read_csv(coarse_cli["export"], "x,y,z,D"))
    # Cubes of D = 0 are rows too, as export lists them.
    assert np.any(table[:, 3] == 0)
    # Each row's D is the map's answer at that centre.
    np.testing.assert_array_equal(coarse_map.query(table[:, :3]), table[:, 3])


def test_map_to_pandas_is_the_same_table(coarse_map):
    pandas = need("pandas")
    df = coarse_map.to_pandas()
    assert isinstance(df, pandas.DataFrame)
    assert list(df.columns) == ["x", "y", "z", "D"]
    assert all(df[c].dtype == np.float64 for c in df.columns)
    np.testing.assert_array_equal(df.to_numpy(), coarse_map.to_numpy())


def test_to_pandas_without_pandas_names_it(coarse_map, monkeypatch):
    # `None` in sys.modules makes `import pandas` raise ImportError, as if absent.
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match=r"DexterityMap.to_pandas needs pandas, an optional dependency: pip install pandas") as e:
        coarse_map.to_pandas()
    assert isinstance(e.value.__cause__, ImportError)  # the import's own error, chained


def test_plan_to_numpy_is_the_cli_plan_csv(coarse_plan, coarse_cli):
    table = coarse_plan.to_numpy()
    assert table.dtype == np.float64 and table.shape == (coarse_plan.nodes, 4)
    np.testing.assert_array_equal(table, read_csv(coarse_cli["plan"], "x,y,z,D"))
    np.testing.assert_array_equal(table[:, :3], coarse_plan.path)
    np.testing.assert_array_equal(table[:, 3], coarse_plan.dexterity)


def test_to_joint_trajectory_is_the_cli_json(failed, coarse_map, coarse_plan, coarse_cli):
    t = ds.follow(failed, coarse_map, coarse_plan)
    # The CLI's --max-joint-speed 30 (deg/s) is 30° in rad/s here.
    message = t.to_joint_trajectory(max_joint_speed=math.radians(30))
    with open(coarse_cli["traj_json"]) as f:
        cli = json.load(f)
    assert message == cli
    assert message["joint_names"] == ["j1", "j2", "j3", "j4", "j5", "j6", "j7"]
    assert len(message["points"]) == len(t)
    positions = np.array([p["positions"] for p in message["points"]])
    np.testing.assert_array_equal(positions, t.q)
    # Joint 6 is locked: it never moves.
    assert all(p["velocities"][5] == 0.0 for p in message["points"])
    speeds = np.abs([p["velocities"] for p in message["points"]])
    assert speeds.max() <= math.radians(30) * (1 + 1e-12)
    # Slower limits take longer; the defaults (60°/s) are faster than 30°/s.
    end = lambda m: m["points"][-1]["time_from_start"]  # noqa: E731
    seconds = lambda m: end(m)["sec"] + end(m)["nanosec"] * 1e-9  # noqa: E731
    assert seconds(t.to_joint_trajectory()) < seconds(message)
    with pytest.raises(ValueError, match=r"to_joint_trajectory: max_joint_speed -1: must be a finite value > 0 \(rad/s\)"):
        t.to_joint_trajectory(max_joint_speed=-1.0)
    with pytest.raises(ValueError, match=r"to_joint_trajectory: max_joint_acceleration NaN: must be a finite value > 0 \(rad/s²\)"):
        t.to_joint_trajectory(max_joint_acceleration=float("nan"))
