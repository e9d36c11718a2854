//! A dexterity map in the HDF5 layout of Reuleaux's reachability maps (ROS), written
//! by dexspace's own HDF5 writer, [`crate::formats::hdf5`] (no HDF5 C library).
//!
//! Layout (Reuleaux `map_creator`, `hdf5_dataset`):
//! - `/Spheres/sphere_dataset`: float64, shape (M, 4), one row per cube with D > 0:
//!   the cube centre `x, y, z` (m, world frame) and its D in percent (`100 · D`). It has
//!   the attribute `Resolution`, float32\[1\]: the cube side (m).
//! - `/Poses/poses_dataset`: float32, shape (N, 10), chunked with maximum shape
//!   (unlimited, 10), shuffled and deflated: one row per reached pose, `sphere x, y, z`,
//!   `pose x, y, z`, `qx, qy, qz, qw`. A dexspace map tests every attitude at the cube
//!   centre, so the pose position is the centre; the quaternion is the attitude
//!   (`world_from_tool`), with `qw ≥ 0`. Rows follow the spheres' order, and within a
//!   sphere the attitude order of the map's set.
//!
//! Cubes with D = 0 are left out: in a Reuleaux map every sphere holds at least one
//! reached pose.

use crate::dexterity::DexterityMap;
use crate::formats::hdf5::{self, Attribute, Chunking, Dataset, Float, Group, Hdf5Error};
use crate::io::policy::Sink;
use crate::io::{IoError, file_error};
use crate::math::Real;
use nalgebra::UnitQuaternion;
use std::path::Path;

/// Columns of a pose row.
pub const POSE_COLUMNS: usize = 10;
/// Rows per chunk of the poses dataset (at 40 bytes a row, 160 KB chunks).
pub const POSE_CHUNK_ROWS: u64 = 4096;
/// zlib level of the poses (with the shuffle filter): both are filters every HDF5
/// build reads, and they shrink the poses about tenfold (rows repeat centres and quaternions).
pub const POSE_DEFLATE_LEVEL: u8 = 4;

/// The counts of an export.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct ReuleauxCounts {
    /// Rows of `/Spheres/sphere_dataset` (cubes with D > 0).
    pub spheres: usize,
    /// Rows of `/Poses/poses_dataset` (reached poses).
    pub poses: usize,
}

/// The two tables of the layout: sphere rows (x, y, z, D %) and pose rows.
/// `rotations` is the map's attitude set in order.
pub fn reuleaux_tables(
    map: &DexterityMap,
    rotations: &[crate::math::Rotation3<Real>],
) -> (Vec<[f64; 4]>, Vec<[f32; POSE_COLUMNS]>) {
    let quaternions: Vec<[f32; 4]> = rotations
        .iter()
        .map(|r| {
            let q = UnitQuaternion::from_rotation_matrix(r);
            // q and -q are the same rotation; qw ≥ 0 makes the row unique.
            let c = if q.w < 0.0 { -q.coords } else { q.coords };
            [c.x as f32, c.y as f32, c.z as f32, c.w as f32]
        })
        .collect();
    let mut spheres = Vec::new();
    let mut poses = Vec::new();
    for (n, (centre, d)) in map.points().enumerate() {
        if d <= 0.0 {
            continue;
        }
        spheres.push([centre[0], centre[1], centre[2], 100.0 * d]);
        let bits = map.cell_bits(n);
        let c = centre.map(|v| v as f32);
        for (a, q) in quaternions.iter().enumerate() {
            if bits[a / 64] >> (a % 64) & 1 == 1 {
                poses.push([c[0], c[1], c[2], c[0], c[1], c[2], q[0], q[1], q[2], q[3]]);
            }
        }
    }
    (spheres, poses)
}

/// The file of Reuleaux's layout (see the module docs) for `spheres` (x, y, z, D %)
/// and `poses` rows, with the cube side `resolution` (m). Public for tests that write
/// tables of chosen sizes (none, one chunk, a multi-level chunk index).
pub fn reuleaux_bytes(
    spheres: &[[f64; 4]],
    poses: &[[f32; POSE_COLUMNS]],
    resolution: f32,
) -> Result<Vec<u8>, Hdf5Error> {
    let flat: Vec<f64> = spheres.iter().flatten().copied().collect();
    let mut sphere_dataset = Dataset::f64("sphere_dataset", &[spheres.len() as u64, 4], &flat);
    sphere_dataset.attributes.push(Attribute {
        name: "Resolution".into(),
        float: Float::F32,
        values: vec![f64::from(resolution)],
    });
    let flat: Vec<f32> = poses.iter().flatten().copied().collect();
    let mut poses_dataset = Dataset::f32("poses_dataset", &[poses.len() as u64, POSE_COLUMNS as u64], &flat);
    poses_dataset.chunking = Some(Chunking {
        chunk: vec![POSE_CHUNK_ROWS, POSE_COLUMNS as u64],
        max: vec![None, Some(POSE_COLUMNS as u64)],
        shuffle: true,
        deflate: Some(POSE_DEFLATE_LEVEL),
    });
    hdf5::encode(&[
        Group {
            name: "Spheres".into(),
            datasets: vec![sphere_dataset],
        },
        Group {
            name: "Poses".into(),
            datasets: vec![poses_dataset],
        },
    ])
}

/// Writes `map` to `path` in Reuleaux's layout (see the module docs), atomically.
/// `rotations` is the map's attitude set in order (e.g. from
/// [`crate::dexterity::DexterityMap::attitudes`]); its length must be the map's attitude count.
pub fn write_reuleaux(
    path: &Path,
    map: &DexterityMap,
    rotations: &[crate::math::Rotation3<Real>],
    out: &impl Sink,
) -> Result<ReuleauxCounts, IoError> {
    if rotations.len() != map.attitude_count() {
        return Err(file_error(
            path,
            format!(
                "{} rotations for a map of {} attitudes",
                rotations.len(),
                map.attitude_count()
            ),
        ));
    }
    let (spheres, poses) = reuleaux_tables(map, rotations);
    let bytes = reuleaux_bytes(&spheres, &poses, map.voxel() as f32)
        .map_err(|e| file_error(path, format!("cannot encode HDF5: {e}")))?;
    out.write_atomic(path, |w| w.write_all(&bytes))?;
    Ok(ReuleauxCounts {
        spheres: spheres.len(),
        poses: poses.len(),
    })
}

#[cfg(all(test, feature = "viewer"))]
mod tests {
    use super::*;

    #[test]
    fn tables_hold_reached_cubes_and_their_attitude_quaternions() {
        // The tiny map: cube (1,0,0) reaches attitudes 0, 5, 26 of the 120° grid,
        // (0,2,-1) none, (-3,0,4) all 27.
        let map = crate::view::tests::tiny_map();
        let set = map.attitudes();
        let (spheres, poses) = reuleaux_tables(&map, set.rotations());
        assert_eq!(spheres.len(), 2, "the D = 0 cube is left out");
        assert_eq!(poses.len(), 3 + 27);
        let first = spheres.iter().position(|s| s[0] == 0.5).unwrap();
        assert_eq!(spheres[first], [0.5, 0.0, 0.0, 100.0 * 3.0 / 27.0]);
        let other = 1 - first;
        assert_eq!(spheres[other], [-1.5, 0.0, 2.0, 100.0]);
        let rows: Vec<_> = poses.iter().filter(|p| p[0] == 0.5).collect();
        assert_eq!(rows.len(), 3);
        for r in &rows {
            assert_eq!(&r[..6], &[0.5, 0.0, 0.0, 0.5, 0.0, 0.0]);
        }
        // Attitude 0 is the identity: q = (0, 0, 0, 1).
        assert_eq!(&rows[0][6..], &[0.0, 0.0, 0.0, 1.0]);
        // Attitude 26 is (240°, 240°, 240°); attitude 9 (alpha = 120°, a rotation about z)
        // of the full cube is (0, 0, sin 60°, cos 60°).
        let full: Vec<_> = poses.iter().filter(|p| p[0] == -1.5).collect();
        let (s, c) = (60f32.to_radians().sin(), 60f32.to_radians().cos());
        for (got, want) in full[9][6..].iter().zip([0.0, 0.0, s, c]) {
            assert!((got - want).abs() < 1e-6, "{:?}", &full[9][6..]);
        }
        // Every quaternion has unit norm and qw ≥ 0.
        for p in &poses {
            let n: f32 = p[6..].iter().map(|v| v * v).sum();
            assert!((n - 1.0).abs() < 1e-6 && p[9] >= 0.0);
        }
    }

    #[test]
    fn writes_an_hdf5_file_and_refuses_a_wrong_attitude_count() {
        let map = crate::view::tests::tiny_map();
        let set = map.attitudes();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.h5");
        let outputs = crate::io::policy::Outputs::default();
        let counts = write_reuleaux(&path, &map, set.rotations(), &outputs).unwrap();
        assert_eq!(counts, ReuleauxCounts { spheres: 2, poses: 30 });
        // The HDF5 signature (HDF5 File Format Specification, superblock).
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89HDF\r\n\x1a\n");
        let err = write_reuleaux(&dir.path().join("x.h5"), &map, &set.rotations()[..3], &outputs).unwrap_err();
        assert!(
            err.to_string().contains("3 rotations for a map of 27 attitudes"),
            "{err}"
        );
        assert!(!dir.path().join("x.h5").exists());
    }
}
