"""ds.survey: single and double failures, each case against the map of its locks."""

import numpy as np
import pytest

import dexspace as ds

# Coarse settings: 4 m cubes, the position task (two locks leave 5 joints of the
# paper arm, too few for poses), 20 000 samples.
COARSE = dict(voxel=4.0, attitudes="position", samples=20_000, seed=1)


def test_a_double_failure_case_is_the_mean_d_of_the_map_with_both_locks():
    arm = ds.Robot.load("paper-7r")
    s = ds.survey(arm, angles=2, pairs=True, **COARSE)
    assert len(s["pairs"]) == 21 and len(s["cases"]) == 84
    grid = next(p for p in s["pairs"] if tuple(p["joints"]) == (1, 4))
    np.testing.assert_allclose(grid["values_a"], np.radians([-90.0, 90.0]), atol=1e-12)
    for ka, x in enumerate(grid["values_a"]):
        for kb, y in enumerate(grid["values_b"]):
            locked = arm.lock({1: x, 4: y})
            m = ds.DexterityMap.build(locked, workspace="sampled", **COARSE)
            assert grid["mean_dexterity"][ka][kb] == pytest.approx(m.mean_dexterity, abs=1e-12)


def test_a_single_failure_survey_lists_every_joint_at_every_value():
    arm = ds.Robot.load("paper-7r")
    s = ds.survey(arm, angles=1, **COARSE)
    assert [c["lock"]["joint"] for c in s["cases"]] == list(range(1, 8))
    assert all(c["lock"]["value"] == pytest.approx(0.0, abs=1e-12) for c in s["cases"])
    # Joint 2 at 0° lines up joints 1 and 3: no degenerate warning for the position task,
    # whose 3 constraints 6 joints still meet.
    assert 0.0 < s["healthy_mean_dexterity"] <= 1.0


def test_bad_survey_input_raises_value_error():
    arm = ds.Robot.load("paper-7r")
    with pytest.raises(ValueError, match="angles"):
        ds.survey(arm, angles=0)
    with pytest.raises(ValueError, match="pairs"):
        ds.survey(arm.lock({j: 0.0 for j in range(1, 6)}), pairs=True, **COARSE)
