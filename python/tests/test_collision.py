"""Collision checks from Python (`collision=`, `scene=`, `floor=`, `srdf=`), as the CLI's
`--collision --scene --floor --srdf` (docs/collision.md), on robots/ur5-collision.toml:
capsules of radius 0.045 m over the last DH segments, so the tool point (the flange) lies
on the last capsule's axis, 0.045 m inside its surface."""

import filecmp
import subprocess

import numpy as np
import pytest

import dexspace as ds
from conftest import ROOT, cli_binary

UR5 = ROOT / "robots" / "ur5-collision.toml"
CELL = ROOT / "robots" / "cell-scene.toml"
# The last link's capsule radius (robots/ur5-collision.toml): a tool point lower than
# this below the floor puts that capsule through it.
TOOL_RADIUS = 0.045
# The pose task: the analytic solver decides every pair, so a blocked count is exact
# (a numeric stage's is a lower bound, docs/collision.md).
MAP = dict(voxel=0.2, attitudes="uniform:27", samples=20_000, seed=1)
# The box of robots/cell-scene.toml: centre, half sizes and margin (m).
BOX_CENTRE = np.array([0.45, 0.3, 0.15])
BOX_HALF = np.array([0.1, 0.15, 0.15])
BOX_MARGIN = 0.02


@pytest.fixture(scope="module")
def arm():
    return ds.Robot.load(UR5)


@pytest.fixture(scope="module")
def maps(arm):
    free = ds.DexterityMap.build(arm, **MAP, collision="none")
    floor = ds.DexterityMap.build(arm, **MAP, floor=0.0)
    return free, floor


def test_a_floor_empties_every_cube_whose_centre_is_below_it(maps):
    free, floor = maps
    z = floor.centres[:, 2]
    below = z < -TOOL_RADIUS
    assert below.any() and (free.dexterity[below] > 0).any(), "the kinematic map reaches below the floor"
    assert (floor.dexterity[below] == 0).all()
    # Above the floor the arm still reaches: the floor did not empty the map.
    assert (floor.dexterity[z > 0.3] > 0).any()
    # Same cubes, and the floor only removes attitudes.
    np.testing.assert_array_equal(free.centres, floor.centres)
    assert (floor.dexterity <= free.dexterity + 1e-12).all()


def test_blocked_counts_are_the_attitudes_the_floor_removed(maps):
    free, floor = maps
    assert free.blocked is None
    blocked = floor.blocked
    assert blocked.shape == (len(floor),) and blocked.dtype == np.uint32
    removed = np.rint((free.dexterity - floor.dexterity) * floor.attitude_count).astype(np.int64)
    np.testing.assert_array_equal(blocked.astype(np.int64), removed)
    assert floor.stats["collision_blocked"] == int(blocked.sum())
    assert floor.header["collision"]["mode"] == "all"


def test_the_python_map_is_the_cli_map_byte_for_byte(maps, tmp_path):
    _, floor = maps
    mine = tmp_path / "py.dexmap"
    floor.save(mine)
    theirs = tmp_path / "cli.dexmap"
    args = [str(cli_binary()), "map", "--robot", str(UR5), "--voxel", "0.2", "--attitudes", "uniform:27"]
    args += ["--samples", "20000", "--seed", "1", "--floor", "0", "--out", str(theirs), "--quiet"]
    subprocess.run(args, check=True, capture_output=True)
    assert filecmp.cmp(mine, theirs, shallow=False)


def inside_box(points):
    # Distance from a point to the box, against the margin (both m).
    outside = np.maximum(np.abs(points - BOX_CENTRE) - BOX_HALF, 0.0)
    return np.linalg.norm(outside, axis=1) <= BOX_MARGIN


def test_a_plan_with_the_scene_keeps_its_waypoints_out_of_the_box(arm):
    m = ds.DexterityMap.build(arm, voxel=0.1, attitudes="position", samples=20_000, seed=1, collision="none")
    start, goal = (0.4, 0.6, 0.1), (0.4, 0.0, 0.1)
    through = ds.plan(m, start, goal, cost="plain")
    assert through is not None and inside_box(through.path).any(), "the straight plan crosses the box"
    around = ds.plan(m, start, goal, cost="plain", scene=CELL)
    assert around is not None and not inside_box(around.path).any()
    # collision="self" ignores the scene, as `plan --collision self` does.
    ignored = ds.plan(m, start, goal, cost="plain", scene=CELL, collision="self")
    np.testing.assert_array_equal(ignored.path, through.path)


def test_follow_checks_the_floor_and_reports_its_clearance(arm):
    m = ds.DexterityMap.build(arm, voxel=0.1, attitudes="directions:20", samples=20_000, seed=1, floor=0.0)
    p = ds.plan(m, (0.4, -0.3, 0.3), (0.4, 0.3, 0.3), cost="plain")
    assert p is not None
    t = ds.follow(arm, m, p, floor=0.0)
    assert t is not None and t.followed
    c = t.clearance
    assert c["certified"] and c["min_gap"] > 0.0
    # The last capsule holds the ball of TOOL_RADIUS around the tool point, so at the
    # lowest sample its gap to the floor, and so the least gap, is at most this.
    lowest = t.positions[:, 2].min()
    assert c["min_gap"] <= lowest - TOOL_RADIUS + 1e-9
    unchecked = ds.follow(arm, m, p, collision="none")
    assert unchecked.clearance is None


def test_bad_collision_keywords_are_one_line_errors(arm):
    with pytest.raises(ValueError, match="collision `sideways`"):
        ds.DexterityMap.build(arm, **MAP, collision="sideways")
    with pytest.raises(ValueError, match="floor.*value NaN is not a finite height"):
        ds.DexterityMap.build(arm, **MAP, floor=float("nan"))
    with pytest.raises(FileNotFoundError):
        ds.DexterityMap.build(arm, **MAP, scene=ROOT / "no-such-scene.toml")
    with pytest.raises(ValueError, match="no collision geometry|geometry"):
        ds.DexterityMap.build(ds.Robot.load("paper-7r"), voxel=2.0, attitudes="euler:120", collision="self")
    # recover and tolerance take the same keywords: a robot without geometry cannot be
    # checked for self-collision.
    paper = ds.Robot.load("paper-7r")
    q = np.radians([0.0, 90.0, 0.0, 0.0, 0.0, 90.0, 0.0])
    with pytest.raises(ValueError, match="recover: .*no collision geometry"):
        ds.recover(paper, q, 6, (0.0, -3.0, 1.0), collision="self")
    with pytest.raises(ValueError, match="tolerance: .*no collision geometry"):
        ds.tolerance(paper, np.array([q, q]), collision="self")
