"""Task modes of a map: position (D in {0, 1}), axis (tool z along a direction,
roll free) named by the attitude set, with the CLI's messages."""

import math

import numpy as np
import pytest

import dexspace as ds
from conftest import run_cli


@pytest.fixture(scope="module")
def ur5_locked() -> ds.Robot:
    return ds.Robot.load("ur5").lock({3: math.radians(45)})


@pytest.fixture(scope="module")
def ur5_roll_locked() -> ds.Robot:
    # Joint 6 turns about the tool z axis: with it held, five joints serve the axis task.
    return ds.Robot.load("ur5").lock({6: 0.0})


def test_position_task_dexterity_is_zero_or_one(ur5_locked):
    m = ds.DexterityMap.build(ur5_locked, voxel=0.4, samples=3000, seed=2, attitudes="position")
    assert m.task == "position" and m.header["task"] == "position"
    assert m.attitude_count == 1
    assert set(np.unique(m.dexterity)) <= {0.0, 1.0}
    np.testing.assert_array_equal(m.dexterity, m.reached[:, 0].astype(float))
    # Every sampled cube holds an FK point of the arm, but with the elbow locked the
    # reachable positions form a shell and many centres lie just off it.
    assert 0.0 < m.dexterity.mean() < 1.0


def test_axis_task_reaches_directions_on_a_five_joint_arm(ur5_roll_locked):
    m = ds.DexterityMap.build(ur5_roll_locked, voxel=0.4, samples=3000, seed=2, attitudes="directions:20")
    assert m.task == "axis" and m.header["attitudes"] == "directions:20"
    assert m.attitude_count == 20
    d = m.directions
    assert d.shape == (20, 3)
    # Hand formula of the spherical Fibonacci set: z_i = 1 - (2i + 1)/N, unit vectors.
    np.testing.assert_allclose(d[:, 2], 1 - (2 * np.arange(20) + 1) / 20, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(m.rotations[:, :, 2], d)
    assert m.mean_dexterity > 0
    # D is the fraction of directions reached.
    np.testing.assert_allclose(m.dexterity, m.reached.mean(axis=1))


def test_axis_task_of_100_directions_as_on_the_cli(ur5_roll_locked, tmp_path):
    m = ds.DexterityMap.build(ur5_roll_locked, voxel=1.0, samples=500, seed=4, attitudes="directions:100")
    assert m.attitude_count == 100
    path = tmp_path / "cli.dexmap"
    r = run_cli("map", "--robot", "ur5", "--lock", "6=0", "--attitudes", "directions:100", "--voxel", "1", "--samples", "500",
                "--seed", "4", "--quiet", "--out", str(path))
    assert r.returncode == 0, r.stderr
    cli = ds.DexterityMap.load(path)
    assert cli.task == "axis"
    np.testing.assert_array_equal(cli.reached, m.reached)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(attitudes="directions:0"), "attitudes directions:0"),
        (dict(attitudes="uniform:0"), "attitudes uniform:0"),
        (dict(attitudes="euler:7"), "attitudes euler:7: attitude step 7° does not divide 360°"),
        (dict(attitudes="drill:5"), "attitudes drill:5: .*unknown kind `drill`"),
    ],
)
def test_bad_attitude_sets_raise_value_error_naming_the_keyword(ur5_locked, kwargs, message):
    # One keyword names the set and with it the task (the CLI's --attitudes).
    with pytest.raises(ValueError, match=message):
        ds.DexterityMap.build(ur5_locked, voxel=1.0, samples=100, **kwargs)


def test_the_task_and_directions_keywords_are_gone(ur5_locked):
    for gone in (dict(task="axis"), dict(directions=10)):
        with pytest.raises(TypeError):
            ds.DexterityMap.build(ur5_locked, voxel=1.0, samples=100, **gone)


def test_a_task_the_free_joints_cannot_meet_warns_as_the_cli_does(ur5_locked, ur5_roll_locked):
    small = dict(voxel=0.6, samples=500, seed=2)
    # Five free joints, six constraints.
    with pytest.warns(UserWarning, match=r'5 free joints .* but attitudes="euler:DEG\|uniform:N" has 6 constraints, .*; attitudes="directions:N" \(5 constraints\) fits'):
        ds.DexterityMap.build(ur5_locked, attitudes="uniform:2", **small)
    # Joint 6 only rolls the tool: under the axis task four joints count.
    healthy_but_one = ds.Robot.load("ur5").lock({1: 0.0})
    with pytest.warns(UserWarning, match="joint `wrist_3` turns about the tool z axis"):
        ds.DexterityMap.build(healthy_but_one, attitudes="directions:4", **small)
    # A task that fits: no warning.
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ds.DexterityMap.build(ur5_roll_locked, attitudes="directions:4", **small)


def test_follow_on_an_axis_map_tracks_the_tool_z_axis(ur5_roll_locked):
    m = ds.DexterityMap.build(ur5_roll_locked, voxel=0.2, samples=20_000, seed=1, attitudes="directions:20")
    p = ds.plan(m, (0.4, 0.2, 0.2), (-0.2, 0.4, 0.4))
    assert p is not None
    t = ds.follow(ur5_roll_locked, m, p)
    assert t is not None and t.followed and t.solver == "numeric"
    # FK of the healthy arm at the full joint vectors: the positions and the tool z axes
    # of the reported attitudes (their roll is the one reached).
    T = ds.Robot.load("ur5").fk(t.q)
    np.testing.assert_allclose(T[:, :3, 3], t.positions, atol=1e-6)
    np.testing.assert_allclose(T[:, :3, 2], t.rotations[:, :, 2], atol=1e-6)
    with pytest.raises(ValueError, match="axis task"):
        ds.follow(ur5_roll_locked, m, p, ik="analytic")


def test_ik_solves_the_axis_task_where_the_rolled_pose_is_out_of_reach(ur5_roll_locked):
    rng = np.random.default_rng(4)
    roll = np.array([[math.cos(0.9), -math.sin(0.9), 0, 0], [math.sin(0.9), math.cos(0.9), 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    qs = rng.uniform(-1.5, 1.5, size=(5, 5))
    Ts = ur5_roll_locked.fk(qs) @ roll  # the same tool point and z axis, the roll turned
    solved = ur5_roll_locked.ik_batch(Ts, task="axis", seed=2)
    assert not np.isnan(solved).any()
    F = ur5_roll_locked.fk(solved)
    np.testing.assert_allclose(F[:, :3, 3], Ts[:, :3, 3], atol=1e-6)
    np.testing.assert_allclose(F[:, :3, 2], Ts[:, :3, 2], atol=1e-6)
    q = ur5_roll_locked.ik(Ts[0], task="axis")
    assert q is not None
    # Five joints with the roll joint locked cannot turn the tool about its z axis.
    assert ur5_roll_locked.ik(Ts[0]) is None
    with pytest.raises(ValueError, match="ik: task `roll`: expected pose, axis or position"):
        ur5_roll_locked.ik(Ts[0], task="roll")
