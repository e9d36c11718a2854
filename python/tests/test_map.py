"""Dexterity maps: the CLI's files and export as oracles, queries, progress, Ctrl-C."""

import math
import os
import signal
import threading
import time

import numpy as np
import pytest

import dexspace as ds
from conftest import ROOT, SMALL, run_cli


def read_export(path):
    """The CLI's `export` CSV: header x,y,z,D then full-precision rows."""
    with open(path) as f:
        assert f.readline().strip() == "x,y,z,D"
    return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def test_arrays_equal_the_cli_export(small_map, tmp_path):
    path = tmp_path / "small.dexmap"
    small_map.save(path)
    out = tmp_path / "small.csv"
    r = run_cli("export", "--map", str(path), "--out", str(out))
    assert r.returncode == 0, r.stderr
    rows = read_export(out)
    assert rows.shape == (len(small_map), 4)
    np.testing.assert_array_equal(small_map.centres, rows[:, :3])
    np.testing.assert_array_equal(small_map.dexterity, rows[:, 3])


def test_cli_map_file_loads_and_equals_the_python_build(small_map, tmp_path):
    path = tmp_path / "cli.dexmap"
    r = run_cli(
        "map", "--lock", "6=149", "--voxel", str(SMALL["voxel"]), "--attitudes", SMALL["attitudes"],
        "--samples", str(SMALL["samples"]), "--seed", str(SMALL["seed"]), "--quiet", "--out", str(path),
    )
    assert r.returncode == 0, r.stderr
    cli = ds.DexterityMap.load(path)
    assert cli.header == small_map.header
    np.testing.assert_array_equal(cli.centres, small_map.centres)
    np.testing.assert_array_equal(cli.reached, small_map.reached)


def test_save_load_round_trip(small_map, tmp_path):
    path = tmp_path / "m.dexmap"
    small_map.save(str(path))
    again = ds.DexterityMap.load(str(path))
    assert again.header == small_map.header and again.stats == small_map.stats
    np.testing.assert_array_equal(again.keys, small_map.keys)
    np.testing.assert_array_equal(again.reached, small_map.reached)


def test_save_overwrites_like_numpy_save(small_map, tmp_path):
    # Over the very file the map was loaded from, and over a file of another kind.
    path = tmp_path / "m.dexmap"
    small_map.save(path)
    ds.DexterityMap.load(path).save(path)
    assert ds.DexterityMap.load(path).header == small_map.header
    other = tmp_path / "robot.dexmap"
    other.write_text('name = "r"\nconvention = "modified-dh"\n')
    small_map.save(other)
    np.testing.assert_array_equal(ds.DexterityMap.load(other).reached, small_map.reached)


def test_array_shapes_and_consistency(small_map):
    n, k = len(small_map), small_map.attitude_count
    assert k == 27 and n > 0
    assert small_map.centres.shape == (n, 3)
    assert small_map.dexterity.shape == (n,)
    assert small_map.reached.shape == (n, k) and small_map.reached.dtype == np.bool_
    assert small_map.voxel == 2.0
    np.testing.assert_array_equal(small_map.centres, small_map.keys * 2.0)
    np.testing.assert_allclose(small_map.dexterity, small_map.reached.mean(axis=1), atol=1e-15)
    assert small_map.mean_dexterity == pytest.approx(small_map.dexterity.mean())
    h = small_map.header
    assert h["robot"] == "paper-7r" and h["dof"] == 6 and h["samples"] == 20_000
    # The file's header as written: joints 0-based there, values in rad.
    (lock,) = h["locks"]
    assert lock["source_index"] == 5 and lock["name"] == "j6"
    assert lock["value"] == pytest.approx(math.radians(149))


def test_rotations_are_the_euler_grid(paper_map):
    # Δ = 72°: every R = Rz(α)·Ry(β)·Rx(γ) with α, β, γ ∈ {0, 72, …, 288}°, α outermost.
    def rz(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    def ry(b):
        return np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])

    def rx(g):
        return np.array([[1, 0, 0], [0, math.cos(g), -math.sin(g)], [0, math.sin(g), math.cos(g)]])

    angles = np.radians(np.arange(0, 360, 72))
    expected = [rz(a) @ ry(b) @ rx(g) for a in angles for b in angles for g in angles]
    np.testing.assert_allclose(paper_map.rotations, np.array(expected), atol=1e-12)


def test_query(small_map):
    c, d = small_map.centres, small_map.dexterity
    np.testing.assert_array_equal(small_map.query(c), d)
    # Any point of a cube answers for the cube (cubes are centred on key · voxel).
    np.testing.assert_array_equal(small_map.query(c + 0.99 * small_map.voxel / 2), d)
    assert small_map.query(c[0]) == d[0]
    far = small_map.query([[500.0, 0, 0], [0, 0, -500.0]])
    assert far.shape == (2,) and np.isnan(far).all()
    big = np.repeat(c, 20_000 // len(c) + 1, axis=0)  # past the parallel threshold
    np.testing.assert_array_equal(small_map.query(big), np.repeat(d, 20_000 // len(c) + 1))


def test_build_is_deterministic(failed, small_map):
    again = ds.DexterityMap.build(failed, **SMALL)
    np.testing.assert_array_equal(again.reached, small_map.reached)


def test_progress_callback_sees_every_stage(failed):
    seen = []
    ds.DexterityMap.build(failed, voxel=2.0, attitudes="uniform:8", samples=5000, seed=1, ik="numeric",
                          progress=lambda stage, done, total: seen.append((stage, done, total)))
    stages = [s for s, _, _ in seen]
    assert "workspace samples" in stages and "seeded IK pass" in stages
    assert all(0 <= done <= total for _, done, total in seen)
    finals = {s: (d, t) for s, d, t in seen}
    assert all(d == t for d, t in finals.values())


def test_progress_bar_goes_to_stderr(failed, capsys):
    ds.DexterityMap.build(failed, voxel=2.0, attitudes="uniform:8", samples=5000, seed=1, ik="numeric",
                          progress=True)
    err = capsys.readouterr().err
    assert "seeded IK pass" in err and "#" in err


class Stop(Exception):
    pass


def test_callback_exception_cancels_the_build(failed):
    calls = []

    def stop(stage, done, total):
        calls.append(stage)
        raise Stop(stage)

    with pytest.raises(Stop):
        ds.DexterityMap.build(failed, voxel=2.0, attitudes="uniform:100", samples=20_000, progress=stop)
    assert len(calls) == 1  # the build stopped reporting: it was cancelled


def test_build_releases_the_gil(failed):
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(1)
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    try:
        ds.DexterityMap.build(failed, voxel=2.0, attitudes="uniform:27", samples=20_000, seed=2, ik="numeric")
    finally:
        done.set()
        t.join()
    assert len(ticks) > 10


@pytest.mark.skipif(os.name != "posix", reason="needs SIGINT")
def test_ctrl_c_interrupts_a_build(failed):
    # SIGINT 0.3 s into a build of several seconds. How soon the build stops depends on
    # where the library's progress hook is called (after each cube's IK work today).
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            ds.DexterityMap.build(failed, voxel=2.0, attitudes="uniform:100", samples=20_000, ik="numeric")
    finally:
        timer.cancel()


def test_ik_keyword_chooses_the_solver(failed):
    # Joint 6 locked leaves a closed-form chain: auto and analytic decide every pair
    # analytically, and reach every pair the numerical solver reaches.
    kw = dict(voxel=2.5, attitudes="uniform:8", samples=5000, seed=1)
    auto = ds.DexterityMap.build(failed, **kw)
    numeric = ds.DexterityMap.build(failed, ik="numeric", **kw)
    assert auto.header["ik"] == "analytic" and numeric.header["ik"] == "numeric"
    np.testing.assert_array_equal(auto.centres, numeric.centres)
    assert not (numeric.reached & ~auto.reached).any()
    # A 4R chain with general axes: no closed form (the healthy Panda has one now,
    # through the 1-D search over its joint 7).
    general = ds.Robot.load(ROOT / "crates" / "dexspace-cli" / "tests" / "fixtures" / "general_axes.urdf")
    with pytest.raises(ValueError, match="no analytic decomposition"):
        ds.DexterityMap.build(general, ik="analytic", **kw)
    with pytest.raises(ValueError, match="ik `fast`"):
        ds.DexterityMap.build(failed, ik="fast", **kw)
