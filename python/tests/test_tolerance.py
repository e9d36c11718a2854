"""ds.tolerance: every joint failing at each instant of a trajectory (docs/tolerance.md).
The trajectory is a straight joint-space line made here; the lock values come from it,
the goal attitude from the robot's FK, and each recoverable cell is checked against
ds.recover of the same failure, whose end the FK puts at the goal."""

import numpy as np
import pytest

import dexspace as ds

FROM = np.radians([0, 90, 0, 0, 0, 90, 0])
TO = np.radians([20, 60, 30, -40, 50, 120, 10])
LINE = np.array([FROM + t * (TO - FROM) for t in np.linspace(0.0, 1.0, 21)])
GOAL = (0.0, -3.0, 1.0)


def test_the_cells_are_what_recover_decides():
    arm = ds.Robot.load("paper-7r")
    t = ds.tolerance(arm, LINE, GOAL, every=10, joints=[4, "j6"])
    assert len(t) == 6
    cells = t.to_numpy()
    assert cells.shape == (6, 8)
    assert list(cells[:, 0]) == [4, 4, 4, 6, 6, 6]
    assert list(cells[:, 1]) == [0, 10, 20] * 2
    for joint, sample, s, lock, ok, length, extra, min_d in cells:
        q = LINE[int(sample)]
        assert lock == pytest.approx(q[int(joint) - 1], abs=1e-12)
        # The goal attitude defaults to the last row's, by the robot's FK.
        r = ds.recover(arm, q, int(joint), GOAL, goal_attitude=arm.fk(LINE[-1])[:3, :3])
        assert (r is not None) == bool(ok)
        if r is not None:
            assert length == pytest.approx(r.length, abs=1e-9)
            assert np.allclose(arm.fk(r.q[-1])[:3, 3], GOAL, atol=1e-6)
            assert 0.0 <= min_d <= 1.0
        else:
            assert np.isnan(length) and np.isnan(extra)
    assert t.survived == int(cells[:, 4].sum())
    assert t.surviving_fraction == pytest.approx(t.survived / 6)
    summary = t.summary
    assert summary["cells"] == 6 and [j["joint"] for j in summary["joints"]] == [4, 6]
    # Joint 4 locked at 0 (row 0, the `initial` configuration) cannot reach (0, -3, 1).
    assert cells[0, 4] == 0


def test_a_csv_path_gives_the_same_cells_and_bad_input_is_a_value_error(tmp_path):
    arm = ds.Robot.load("paper-7r")
    path = tmp_path / "line.csv"
    rows = "\n".join(",".join(repr(float(v)) for v in np.degrees(q)) for q in LINE)
    path.write_text("j1,j2,j3,j4,j5,j6,j7\n" + rows + "\n")
    from_csv = ds.tolerance(arm, path, GOAL, every=10, joints=[6])
    from_array = ds.tolerance(arm, LINE, GOAL, every=10, joints=[6])
    assert np.allclose(from_csv.to_numpy(), from_array.to_numpy(), equal_nan=True, atol=1e-9)
    with pytest.raises(ValueError, match="every"):
        ds.tolerance(arm, LINE, every=0)
    with pytest.raises(ValueError, match="joints"):
        ds.tolerance(arm, LINE, joints=["j9"])
    with pytest.raises(ValueError, match="trajectory"):
        ds.tolerance(arm, LINE[:, :6])
    with pytest.raises(ValueError, match="no column for joint"):
        bad = tmp_path / "plan.csv"
        bad.write_text("x,y,z,D\n0,6,-3,0.5\n")
        ds.tolerance(arm, bad)


def test_to_pandas_has_the_csv_columns():
    pandas = pytest.importorskip("pandas")
    arm = ds.Robot.load("paper-7r")
    frame = ds.tolerance(arm, LINE, GOAL, every=20, joints=[4]).to_pandas()
    assert isinstance(frame, pandas.DataFrame)
    assert list(frame.columns) == [
        "joint", "name", "sample", "s", "lock_value", "recoverable", "reason", "length", "extra", "min_dexterity",
    ]
    assert frame["reason"][0] == "goal-outside-workspace"
