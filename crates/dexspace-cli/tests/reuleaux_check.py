"""Reads a `dexspace export --format reuleaux` file with h5py and checks it against
the map's own CSV export and `dexspace query` answers (called by tests/external/reuleaux.rs).

Expected values come from outside the exporter: the CSV (x,y,z,D per cube), the
paper's Z-Y-X Euler grid rebuilt here from its formula, and the reached attitude
indices that `dexspace query --json` reports for a few cubes.

usage: reuleaux_check.py H5 CSV STEP_DEG VOXEL SPOT_JSON
       reuleaux_check.py tables H5 SPHERES POSES RESOLUTION

The `tables` form checks a file of synthetic tables (tests/external/reuleaux.rs writes
them through the library): sphere row s is 4s + (0.5, 1.5, 2.5, 3.5), pose row r is
10r + (0, ..., 9), so every value is known here without the writer.
"""
import json
import math
import sys
import zlib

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


CHUNK_ROWS = 4096
DEFLATE_LEVEL = 4


def check_layout(f, voxel):
    """The layout Reuleaux's ROS tools read: names, dtypes, shapes, the attribute, and
    the poses' chunking, maximum shape and filters; returns (spheres, poses) arrays."""
    spheres_ds = f["/Spheres/sphere_dataset"]
    poses_ds = f["/Poses/poses_dataset"]
    assert sorted(f.keys()) == ["Poses", "Spheres"], list(f.keys())
    assert spheres_ds.dtype == np.float64, spheres_ds.dtype
    assert spheres_ds.ndim == 2 and spheres_ds.shape[1] == 4, spheres_ds.shape
    assert spheres_ds.maxshape == spheres_ds.shape, spheres_ds.maxshape
    assert spheres_ds.chunks is None and spheres_ds.compression is None
    assert list(spheres_ds.attrs.keys()) == ["Resolution"], list(spheres_ds.attrs.keys())
    res = spheres_ds.attrs["Resolution"]
    assert res.dtype == np.float32 and res.shape == (1,), (res.dtype, res.shape)
    assert abs(float(res[0]) - voxel) < 1e-6, res
    assert poses_ds.dtype == np.float32, poses_ds.dtype
    assert poses_ds.ndim == 2 and poses_ds.shape[1] == 10, poses_ds.shape
    assert poses_ds.chunks == (CHUNK_ROWS, 10), poses_ds.chunks
    assert poses_ds.maxshape == (None, 10), poses_ds.maxshape
    assert poses_ds.compression == "gzip", poses_ds.compression
    assert poses_ds.compression_opts == DEFLATE_LEVEL, poses_ds.compression_opts
    assert poses_ds.shuffle, "poses are not shuffled"
    assert poses_ds.fillvalue == 0, poses_ds.fillvalue
    filters = poses_ds.id.get_create_plist()
    assert [filters.get_filter(i)[0] for i in range(filters.get_nfilters())] == [
        h5py.h5z.FILTER_SHUFFLE,
        h5py.h5z.FILTER_DEFLATE,
    ], "filter order is not shuffle, deflate"
    check_chunks(poses_ds)
    return spheres_ds[()], poses_ds[()]


def check_chunks(ds):
    """Every chunk is indexed at its offset with every filter applied, and the first
    and last decode by hand (zlib, then un-shuffling 4-byte elements) to their rows."""
    n = ds.shape[0]
    count = math.ceil(n / CHUNK_ROWS)
    assert ds.id.get_num_chunks() == count, (ds.id.get_num_chunks(), count)
    for i in range(count):
        info = ds.id.get_chunk_info(i)
        assert info.chunk_offset == (i * CHUNK_ROWS, 0), (i, info.chunk_offset)
        assert info.filter_mask == 0, (i, info.filter_mask)
    for i in sorted({0, count - 1}) if count else []:
        mask, raw = ds.id.read_direct_chunk((i * CHUNK_ROWS, 0))
        plain = np.frombuffer(zlib.decompress(raw), dtype=np.uint8)
        values = plain.reshape(4, -1).T.copy().view("<f4").reshape(CHUNK_ROWS, 10)
        rows = ds[i * CHUNK_ROWS : (i + 1) * CHUNK_ROWS]
        assert np.array_equal(values[: len(rows)], rows), ("chunk", i)
        assert not values[len(rows) :].any(), ("chunk padding", i)


def check_tables(h5_path, spheres, poses, voxel):
    """A file of synthetic tables: every value against its formula."""
    want_spheres = np.arange(spheres * 4, dtype=np.float64).reshape(spheres, 4) + 0.5
    want_poses = np.arange(poses * 10, dtype=np.float64).reshape(poses, 10).astype(np.float32)
    with h5py.File(h5_path, "r") as f:
        got_spheres, got_poses = check_layout(f, voxel)
    assert got_spheres.shape == (spheres, 4), got_spheres.shape
    assert got_poses.shape == (poses, 10), got_poses.shape
    assert np.array_equal(got_spheres, want_spheres), "sphere values differ"
    assert np.array_equal(got_poses, want_poses), "pose values differ"
    chunks = math.ceil(poses / CHUNK_ROWS)
    print(f"ok: {spheres} spheres, {poses} poses in {chunks} chunks")


def main():
    if sys.argv[1] == "tables":
        h5_path, spheres, poses, voxel = sys.argv[2:6]
        check_tables(h5_path, int(spheres), int(poses), float(voxel))
        return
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
        spheres, poses = check_layout(f, voxel)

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
