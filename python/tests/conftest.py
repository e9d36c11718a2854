"""Shared fixtures: the paper's scenario, a small map, the CLI binary for oracles."""

import importlib
import os
import pathlib
import subprocess

import numpy as np
import pytest

import dexspace as ds

ROOT = pathlib.Path(__file__).resolve().parents[2]

# The paper's scenario (docs/conventions.md): joint 6 locked at 149°, 1 m cubes,
# Z-Y-X Euler grid of step 72° (125 attitudes), 200 000 samples, seed 1.
PAPER_LOCK = {6: np.radians(149.0)}
PAPER_START = (0.0, 6.0, -3.0)
PAPER_GOAL = (0.0, -3.0, 1.0)

# A small map for file round trips: 2 m cubes, 27 uniform attitudes, 20 000 samples.
SMALL = dict(voxel=2.0, attitudes="uniform:27", samples=20_000, seed=3)


def cli_binary() -> pathlib.Path:
    """The `dexspace` CLI built from the repository root (DEXSPACE_BIN overrides)."""
    path = pathlib.Path(os.environ.get("DEXSPACE_BIN", ROOT / "target" / "release" / "dexspace"))
    if not path.exists():
        pytest.skip(f"CLI binary {path} not built (cargo build --release)")
    return path


def need(module: str):
    """Imports an optional test dependency; skips without it (fails under CI=true)."""
    try:
        return importlib.import_module(module)
    except ImportError:
        reason = f"{module} is not installed: scripts/python-tests.sh installs it into .venv-py"
        if os.environ.get("CI") == "true":
            pytest.fail(reason + "; CI=true skips nothing")
        pytest.skip(reason)


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(cli_binary()), *args], capture_output=True, text=True, check=False)


@pytest.fixture(scope="session")
def arm() -> ds.Robot:
    return ds.Robot.load("paper-7r")


@pytest.fixture(scope="session")
def failed(arm) -> ds.Robot:
    return arm.lock(PAPER_LOCK)


@pytest.fixture(scope="session")
def paper_map(failed) -> ds.DexterityMap:
    return ds.DexterityMap.build(failed, voxel=1.0, attitudes="euler:72", samples=200_000, seed=1)


@pytest.fixture(scope="session")
def small_map(failed) -> ds.DexterityMap:
    return ds.DexterityMap.build(failed, **SMALL)


# The notebook's coarse map (examples/quickstart.ipynb): 2 m cubes, the 120° Euler grid
# (27 attitudes), 20 000 samples, seed 1; its plan from COARSE_START to COARSE_GOAL.
COARSE = dict(voxel=2.0, attitudes="euler:120", samples=20_000, seed=1)
COARSE_START = (0.0, 6.0, -4.0)
COARSE_GOAL = (0.0, -4.0, 2.0)


@pytest.fixture(scope="session")
def coarse_map(failed) -> ds.DexterityMap:
    return ds.DexterityMap.build(failed, **COARSE)


@pytest.fixture(scope="session")
def coarse_cli(tmp_path_factory) -> dict:
    """The CLI's files of the coarse scenario, the oracle of the viewer and table tests:
    `map` (.dexmap), `plan` (plan CSV), `traj` (follow CSV), `traj_json` (JointTrajectory
    at 30°/s), `export` (export CSV) and `page` (view of the map, the plan and the
    trajectory), made by `dexspace map/plan/follow/export/view`."""
    d = tmp_path_factory.mktemp("coarse")
    f = {k: str(d / n) for k, n in [("map", "coarse.dexmap"), ("plan", "plan.csv"), ("traj", "traj.csv"),
                                     ("traj_json", "traj.json"), ("export", "cubes.csv"), ("page", "view.html")]}
    point = lambda p: ",".join(f"{v:g}" for v in p)  # noqa: E731
    steps = [
        ["map", "--lock", "6=149", "--voxel", str(COARSE["voxel"]), "--attitudes", COARSE["attitudes"],
         "--samples", str(COARSE["samples"]), "--seed", str(COARSE["seed"]), "--quiet", "--out", f["map"]],
        ["plan", "--map", f["map"], "--start", point(COARSE_START), "--goal", point(COARSE_GOAL),
         "--out", f["plan"]],
        ["follow", "--map", f["map"], "--plan", f["plan"], "--out", f["traj"]],
        ["follow", "--map", f["map"], "--plan", f["plan"], "--max-joint-speed", "30", "--out", f["traj_json"]],
        ["export", "--map", f["map"], "--out", f["export"]],
        ["view", "--map", f["map"], "--plan", f["plan"], "--trajectory", f["traj"], "--out", f["page"]],
    ]
    for args in steps:
        r = run_cli(*args)
        assert r.returncode == 0, f"dexspace {' '.join(args)}: {r.stderr}"
    return f
