"""Bad input raises ValueError with one line; missing files raise FileNotFoundError."""

import math

import numpy as np
import pytest

import dexspace as ds
from conftest import PAPER_GOAL, PAPER_START


def one_line(excinfo):
    text = str(excinfo.value)
    assert "\n" not in text and text
    return text


def test_missing_robot_file():
    with pytest.raises(FileNotFoundError) as e:
        ds.Robot.load("no/such/robot.toml")
    assert "no/such/robot.toml" in one_line(e)
    with pytest.raises(FileNotFoundError):
        ds.Robot.load("no/such/robot.urdf")


def test_unknown_robot_name():
    with pytest.raises(ValueError, match="unknown robot `nope`") as e:
        ds.Robot.load("nope")
    one_line(e)


def test_links_only_for_urdf():
    with pytest.raises(ValueError, match="only to .urdf robots"):
        ds.Robot.load("paper-7r", tip_link="tool")


def test_malformed_robot_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nconvention = "modified-dh"\n[[joints]]\na = 0\nalpha = 0\nd = 0\ntheta = 0\nlimits = [10, -10]\n')
    with pytest.raises(ValueError, match="limits") as e:
        ds.Robot.load(bad)
    assert str(bad) in one_line(e)


def test_lock_errors(arm):
    with pytest.raises(ValueError, match="unknown joint `9`"):
        arm.lock({9: 0.0})
    with pytest.raises(ValueError, match="unknown joint `j8`"):
        arm.lock({"j8": 0.0})
    with pytest.raises(ValueError, match="outside its limits"):
        arm.lock({6: 4.0})
    with pytest.raises(ValueError, match="locked twice"):
        arm.lock({6: 1.0, "j6": 1.0})
    with pytest.raises(ValueError, match="not finite"):
        arm.lock({6: math.nan})
    with pytest.raises(ValueError, match="at least one must stay free"):
        arm.lock({i: 0.0 for i in range(1, 8)})


def test_fk_errors(arm):
    with pytest.raises(ValueError, match="7"):
        arm.fk([0.0] * 6)
    with pytest.raises(ValueError, match="not finite"):
        arm.fk([0.0] * 6 + [math.inf])
    with pytest.raises(ValueError, match="limits"):
        arm.fk([0.0] * 6 + [4.0])
    with pytest.raises(ValueError):
        arm.fk("abc")
    with pytest.raises(ValueError):
        arm.fk(np.zeros((2, 2, 7)))


def test_ik_errors(failed):
    with pytest.raises(ValueError, match="4×4"):
        failed.ik(np.eye(3))
    T = np.eye(4)
    T[0, 0] = 2.0
    with pytest.raises(ValueError, match="not a rotation"):
        failed.ik(T)
    T = np.eye(4)
    T[3, 0] = 1.0
    with pytest.raises(ValueError, match="last row"):
        failed.ik(T)
    with pytest.raises(ValueError, match="q0"):
        failed.ik(np.eye(4), q0=[0.0] * 3)
    with pytest.raises(ValueError, match=r"\(m, 4, 4\)"):
        failed.ik_batch(np.eye(4))


def test_map_build_errors(failed):
    with pytest.raises(ValueError, match="voxel -1"):
        ds.DexterityMap.build(failed, voxel=-1.0)
    with pytest.raises(ValueError, match="samples 0"):
        ds.DexterityMap.build(failed, samples=0)
    with pytest.raises(ValueError, match="attitudes euler:7"):
        ds.DexterityMap.build(failed, attitudes="euler:7")
    with pytest.raises(ValueError, match="workspace `drill`"):
        ds.DexterityMap.build(failed, workspace="drill")
    with pytest.raises(ValueError):
        ds.DexterityMap.build(failed, progress="yes")


def test_map_files(tmp_path, small_map):
    with pytest.raises(FileNotFoundError):
        ds.DexterityMap.load(tmp_path / "missing.dexmap")
    junk = tmp_path / "junk.dexmap"
    junk.write_bytes(b"not a map at all")
    with pytest.raises(ValueError) as e:
        ds.DexterityMap.load(junk)
    assert str(junk) in one_line(e)
    with pytest.raises(FileNotFoundError):
        small_map.save(tmp_path / "no-dir" / "m.dexmap")


def test_plan_errors(small_map):
    with pytest.raises(ValueError, match="cost `fast`"):
        ds.plan(small_map, PAPER_START, PAPER_GOAL, cost="fast")
    with pytest.raises(ValueError, match="lam and k apply only"):
        ds.plan(small_map, PAPER_START, PAPER_GOAL, cost="plain", lam=0.5)
    with pytest.raises(ValueError, match="threshold"):
        ds.plan(small_map, PAPER_START, PAPER_GOAL, k=1.5)
    with pytest.raises(ValueError, match="start") as e:
        ds.plan(small_map, (500.0, 0.0, 0.0), PAPER_GOAL)
    one_line(e)
    with pytest.raises(ValueError, match="point"):
        ds.plan(small_map, (0.0, 1.0), PAPER_GOAL)


def test_follow_needs_the_maps_robot(arm, small_map):
    other = arm.lock({6: math.radians(100)})
    with pytest.raises(ValueError, match="different robot model"):
        ds.follow(other, small_map, np.array([[0.0, 6.0, -4.0]]))
    with pytest.raises(ValueError, match="different robot model"):
        ds.follow(ds.Robot.load("ur5"), small_map, np.array([[0.0, 6.0, -4.0]]))


def test_map_load_reads_through_the_input_policy(tmp_path):
    # The CLI refuses these in one line; DexterityMap.load read /dev/zero until memory ran
    # out and waited forever on a FIFO (issue #27). Now each is a one-line ValueError.
    import os

    fifo = tmp_path / "pipe.dexmap"
    os.mkfifo(fifo)
    for path, needle in [("/dev/zero", "/dev/zero"), (fifo, "pipe.dexmap"), (tmp_path, str(tmp_path))]:
        with pytest.raises(ValueError) as e:
            ds.DexterityMap.load(path)
        assert needle in one_line(e)


def test_negative_counts_name_their_keyword(failed):
    with pytest.raises(ValueError, match="samples -1"):
        ds.DexterityMap.build(failed, samples=-1)
    with pytest.raises(ValueError, match="seed -3"):
        ds.DexterityMap.build(failed, seed=-3)
