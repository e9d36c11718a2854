"""Reads a `dexspace export --format reuleaux` file with h5py and checks it against
the map's own CSV export and `dexspace query` answers (called by tests/external/reuleaux.rs).

Expected values come from outside the exporter: the CSV (x,y,z,D per cube), the
paper's Z-Y-X Euler grid rebuilt here from its formula, and the reached attitude
indices that `dexspace query --json` reports for a few cubes.

usage: reuleaux_check.py H5 CSV STEP_DEG VOXEL SPOT_JSON
"""
import json
import sys

import h5py
import numpy as np


def rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def ry(b):
    c, s = np.cos(b), np.sin(b)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rx(g):
    c, s = np.cos(g), np.sin(g)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def quat_to_matrix(q):
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def main():
    h5_path, csv_path, step, voxel, spot_path = sys.argv[1:6]
    step, voxel = float(step), float(voxel)
    n = round(360 / step)
    # Index (ia·n + ib)·n + ig for alpha = ia·Δ, beta = ib·Δ, gamma = ig·Δ.
    angles = np.radians(np.arange(n) * step)
    grid = [rz(a) @ ry(b) @ rx(g) for a in angles for b in angles for g in angles]
    count = len(grid)

    table = np.loadtxt(csv_path, delimiter=",", skiprows=1, ndmin=2)
    reached_cubes = table[table[:, 3] > 0]

    with h5py.File(h5_path, "r") as f:
        spheres_ds = f["/Spheres/sphere_dataset"]
        poses_ds = f["/Poses/poses_dataset"]
        assert spheres_ds.dtype == np.float64, spheres_ds.dtype
        assert spheres_ds.ndim == 2 and spheres_ds.shape[1] == 4, spheres_ds.shape
        res = spheres_ds.attrs["Resolution"]
        assert res.dtype == np.float32 and res.shape == (1,), (res.dtype, res.shape)
        assert abs(float(res[0]) - voxel) < 1e-6, res
        assert poses_ds.dtype == np.float32, poses_ds.dtype
        assert poses_ds.ndim == 2 and poses_ds.shape[1] == 10, poses_ds.shape
        assert poses_ds.chunks is not None, "poses dataset is not chunked"
        assert poses_ds.maxshape == (None, 10), poses_ds.maxshape
        spheres = spheres_ds[()]
        poses = poses_ds[()]

    # Spheres: exactly the CSV's cubes with D > 0, D in percent.
    assert spheres.shape[0] == reached_cubes.shape[0], (spheres.shape, reached_cubes.shape)
    want = {tuple(np.round(r[:3], 6)): 100 * r[3] for r in reached_cubes}
    got = {tuple(np.round(r[:3], 6)): r[3] for r in spheres}
    assert want.keys() == got.keys(), "sphere centres differ from the CSV's cubes with D > 0"
    for k in want:
        assert abs(want[k] - got[k]) < 1e-9, (k, want[k], got[k])

    # Poses: per sphere, D·count rows at the centre, each a distinct member of the grid.
    per_sphere = {}
    for row in poses:
        sphere = tuple(np.round(row[:3].astype(np.float64), 5))
        assert np.allclose(row[:3], row[3:6]), row
        q = row[6:].astype(np.float64)
        assert abs(np.linalg.norm(q) - 1) < 1e-6, q
        m = quat_to_matrix(q)
        matches = [i for i, g in enumerate(grid) if np.abs(g - m).max() < 1e-5]
        assert len(matches) == 1, (row, matches)
        per_sphere.setdefault(sphere, []).append(matches[0])
    assert len(per_sphere) == spheres.shape[0], (len(per_sphere), spheres.shape)
    for r in spheres:
        key = tuple(np.round(r[:3], 5))
        indices = per_sphere[key]
        assert len(set(indices)) == len(indices), ("duplicate pose", key)
        assert len(indices) == round(r[3] / 100 * count), (key, len(indices), r[3])
    assert poses.shape[0] == sum(len(v) for v in per_sphere.values())

    # A few cubes: the reached attitudes are the ones `dexspace query` reports.
    spots = json.load(open(spot_path))
    for spot in spots:
        key = tuple(np.round(np.array(spot["centre"], dtype=np.float64), 5))
        assert sorted(per_sphere.get(key, [])) == sorted(spot["reached"]), (key, spot)
    print(f"ok: {spheres.shape[0]} spheres, {poses.shape[0]} poses, {len(spots)} cubes checked")


if __name__ == "__main__":
    main()
