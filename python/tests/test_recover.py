"""ds.recover: a joint fails where the arm stands (docs/recover.md). Expected values by
hand: the paper arm's `initial` configuration puts the tool at (1.5, 0, 11.2) m with the
identity attitude (docs/conventions.md §1)."""

import numpy as np
import pytest

import dexspace as ds

INITIAL = np.radians([0, 90, 0, 0, 0, 90, 0])


def test_recover_starts_at_q_and_ends_at_the_goal():
    arm = ds.Robot.load("paper-7r")
    t = ds.recover(arm, INITIAL, 6, (0.0, -3.0, 1.0))
    assert t is not None and t.followed
    assert np.array_equal(t.q[0], INITIAL)
    assert np.all(t.q[:, 5] == INITIAL[5])
    end = arm.fk(t.q[-1])
    assert np.allclose(end[:3, 3], [0, -3, 1], atol=1e-6)
    assert np.allclose(end[:3, :3], np.eye(3), atol=1e-6)


def test_an_unrecoverable_failure_is_none_and_bad_input_a_value_error():
    arm = ds.Robot.load("paper-7r")
    # Joint 4 (the elbow) locked at 0: the goal is outside the degraded workspace.
    assert ds.recover(arm, INITIAL, 4, (0.0, -3.0, 1.0)) is None
    with pytest.raises(ValueError, match="q"):
        ds.recover(arm, INITIAL[:6], 6, (0.0, -3.0, 1.0))
    with pytest.raises(ValueError, match="fail"):
        ds.recover(arm, INITIAL, "j9", (0.0, -3.0, 1.0))
    with pytest.raises(ValueError, match="voxel"):
        ds.recover(arm, INITIAL, 6, (0.0, -3.0, 1.0), voxel=-1.0)
