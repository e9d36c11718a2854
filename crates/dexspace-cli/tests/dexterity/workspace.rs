//! Monte Carlo workspace sampling (docs/conventions.md §3) and its rasterisation into occupied cubes.
use crate::common;

use common::in_pool;
use dexspace::fault::lock_one;
use dexspace::grid::{Bounds, VoxelGrid};
use dexspace::kinematics::tool_pose_reference;
use dexspace::model::Model;
use dexspace::model::builtin::paper_7r;
use dexspace::workspace::{
    CHUNK_SIZE, SEEDS_PER_VOXEL, WorkspaceError, WorkspaceSamples, occupied_voxels, occupied_voxels_with_seeds, sample,
    sample_with_progress,
};
use nalgebra::Vector3;
use std::collections::HashMap;
use std::f64::consts::PI;
use std::sync::atomic::{AtomicU64, Ordering};

const L1: f64 = 1.0;
const L2: f64 = 0.6;

/// A planar 2R arm in modified DH: joint 1 at the origin, joint 2 at distance L1,
/// the tool L2 beyond joint 2. Its workspace is the annulus |L1-L2| ≤ r ≤ L1+L2 in z = 0.
fn planar_2r() -> Model {
    common::planar_2r(L1, L2, [[-180.0, 180.0], [-180.0, 180.0]])
}

#[test]
fn same_seed_same_output_whatever_the_thread_count() {
    let arm = paper_7r();
    // Several chunks plus a partial one.
    let n = 3 * CHUNK_SIZE + 17;
    let one = in_pool(1, || sample(&arm, n, 42).unwrap());
    let two = in_pool(2, || sample(&arm, n, 42).unwrap());
    let four = in_pool(4, || sample(&arm, n, 42).unwrap());
    assert_eq!(one.len(), n);
    assert_eq!(one, two);
    assert_eq!(one, four);
    // Bit-identical, not just close.
    assert!(
        one.positions
            .iter()
            .zip(&two.positions)
            .all(|(a, b)| a.iter().zip(b.iter()).all(|(x, y)| x.to_bits() == y.to_bits()))
    );
    let other = sample(&arm, n, 43).unwrap();
    assert_ne!(one.configurations, other.configurations);
    // A shorter run with the same seed is a prefix of the longer one (chunks are seeded by index).
    let short = sample(&arm, CHUNK_SIZE + 5, 42).unwrap();
    assert_eq!(short.positions[..], one.positions[..CHUNK_SIZE + 5]);
}

#[test]
fn zero_samples_is_an_error() {
    let err = sample(&paper_7r(), 0, 1).unwrap_err();
    assert_eq!(err, WorkspaceError::NoSamples);
    assert!(err.to_string().contains('0'));
}

#[test]
fn samples_are_fk_of_configurations_within_limits_and_reach() {
    let arm = paper_7r();
    let s = sample(&arm, 20_000, 7).unwrap();
    assert_eq!(s.dof, 7);
    assert_eq!(s.configurations.len(), 7 * s.len());
    // Reach bound by hand: each modified-DH link moves the next frame by a_{i-1}
    // along x and d_i along the (perpendicular) z, so by sqrt(a² + d²); the base is
    // the world origin and the tool sits on the last frame. Triangle inequality:
    // |p| ≤ 0.6 + 0.5 + 0.5 + 2·sqrt(5² + 0.5²) + 0.5 + 0.6.
    let reach = 2.7 + 2.0 * (25.25f64).sqrt();
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for i in 0..s.len() {
        let q = s.configuration(i).unwrap();
        assert!(q.iter().all(|v| (-PI..=PI).contains(v)), "{q:?}");
        let p = s.positions[i];
        assert!(p.norm() <= reach + 1e-9, "sample {i} at {p} beyond reach {reach}");
        let fk = tool_pose_reference(&arm, q).translation.vector;
        assert!((fk - p).norm() < 1e-9);
        lo = lo.inf(&p);
        hi = hi.sup(&p);
    }
    assert_eq!(s.bounds, Bounds::new(lo, hi));
    assert!(s.configuration(s.len()).is_none());
    // The arm folds back on itself and stretches out: samples reach well beyond 10 m
    // and come close to the base (loose, distribution-free checks).
    assert!(s.positions.iter().any(|p| p.norm() > 10.0));
    assert!(s.positions.iter().any(|p| p.norm() < 3.0));
}

#[test]
fn joint_values_are_uniform_within_limits() {
    let arm = paper_7r();
    let n = 40_000;
    let s = sample(&arm, n, 11).unwrap();
    // U(-π, π): mean 0, variance π²/3. Check each joint's mean within 4 standard errors
    // and its variance within 5 %.
    for j in 0..7 {
        let values: Vec<f64> = (0..n).map(|i| s.configuration(i).unwrap()[j]).collect();
        let mean = values.iter().sum::<f64>() / n as f64;
        let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64;
        let se = (PI * PI / 3.0 / n as f64).sqrt();
        assert!(mean.abs() < 4.0 * se, "joint {j}: mean {mean}");
        assert!((var / (PI * PI / 3.0) - 1.0).abs() < 0.05, "joint {j}: variance {var}");
    }
}

#[test]
fn progress_increments_sum_to_the_sample_count() {
    let arm = planar_2r();
    let n = 2 * CHUNK_SIZE + 1;
    let done = AtomicU64::new(0);
    let calls = AtomicU64::new(0);
    let hook = |k: u64| {
        done.fetch_add(k, Ordering::Relaxed);
        calls.fetch_add(1, Ordering::Relaxed);
    };
    let with = sample_with_progress(&arm, n, 5, &hook).unwrap();
    assert_eq!(done.load(Ordering::Relaxed), n as u64);
    assert_eq!(calls.load(Ordering::Relaxed), 3);
    assert_eq!(with, sample(&arm, n, 5).unwrap());
}

#[test]
fn locked_joint_stays_at_its_lock_value() {
    let arm = paper_7r();
    let lock_value = 75f64.to_radians();
    let locked = lock_one(&arm, 3, lock_value).unwrap();
    let s = sample(&locked, 5_000, 3).unwrap();
    assert_eq!(s.dof, 6);
    for i in 0..s.len() {
        let q = s.configuration(i).unwrap();
        // Full 7-joint vector with joint 4 (index 3) at 75°.
        let full = [q[0], q[1], q[2], lock_value, q[3], q[4], q[5]];
        let p = tool_pose_reference(&arm, &full).translation.vector;
        assert!((p - s.positions[i]).norm() < 1e-9, "sample {i}");
    }
}

/// Nearest and farthest distance from the z axis of the square [cx ± h] × [cy ± h].
fn square_radii(cx: f64, cy: f64, h: f64) -> (f64, f64) {
    let near = |c: f64| {
        if c - h > 0.0 {
            c - h
        } else if c + h < 0.0 {
            -(c + h)
        } else {
            0.0
        }
    };
    let (nx, ny) = (near(cx), near(cy));
    let (fx, fy) = (cx.abs() + h, cy.abs() + h);
    ((nx * nx + ny * ny).sqrt(), (fx * fx + fy * fy).sqrt())
}

#[test]
fn planar_2r_workspace_is_the_annulus() {
    let arm = planar_2r();
    let n = 200_000;
    let s = sample(&arm, n, 2024).unwrap();
    let (r_in, r_out) = ((L1 - L2).abs(), L1 + L2);
    for p in &s.positions {
        let r = (p.x * p.x + p.y * p.y).sqrt();
        assert!(p.z.abs() < 1e-12);
        assert!(r >= r_in - 1e-12 && r <= r_out + 1e-12, "{p}");
    }
    // Rasterise on a fine grid. Every cube lying wholly inside the annulus must be
    // occupied (its sample density is at least 2/(4π²·L1·L2) per m², i.e. ≥ 169
    // expected samples per 0.01 m² cube at this N), and every occupied cube must
    // meet the annulus.
    let l = 0.1;
    let grid = VoxelGrid::new(
        &Bounds::new(Vector3::new(-1.7, -1.7, 0.0), Vector3::new(1.7, 1.7, 0.0)),
        l,
    )
    .unwrap();
    assert_eq!(grid.dims()[2], 1);
    let occupancy = occupied_voxels(&s, &grid);
    assert_eq!(occupancy.outside, 0);
    assert_eq!(occupancy.voxels.iter().map(|v| v.count).sum::<usize>(), n);
    let occupied: std::collections::HashSet<_> = occupancy.voxels.iter().map(|v| v.key).collect();
    let (mut inside, mut meeting) = (0usize, 0usize);
    for key in grid.keys() {
        let c = grid.centre(key);
        let (near, far) = square_radii(c.x, c.y, l / 2.0);
        let wholly_inside = near >= r_in + 1e-9 && far <= r_out - 1e-9;
        let meets = near <= r_out + 1e-9 && far >= r_in - 1e-9;
        if wholly_inside {
            inside += 1;
            assert!(
                occupied.contains(&key),
                "cube {key} lies inside the annulus but got no sample"
            );
        }
        if meets {
            meeting += 1;
        } else {
            assert!(
                !occupied.contains(&key),
                "cube {key} lies outside the annulus but got samples"
            );
        }
    }
    assert!(inside <= occupied.len() && occupied.len() <= meeting);
    // Area 4π·L1·L2; the cubes that cross a boundary circle of radius r lie within
    // l/√2 of it, so the occupied area differs by at most 2√2·π·l·(r_in + r_out).
    let area = 4.0 * PI * L1 * L2;
    let occupied_area = occupied.len() as f64 * l * l;
    let band = 2.0 * 2f64.sqrt() * PI * l * (r_in + r_out);
    assert!(
        (occupied_area - area).abs() <= band,
        "{occupied_area} vs {area} ± {band}"
    );
}

/// A slow second implementation of the occupancy: a hash map over keys.
fn occupancy_by_hash_map(s: &WorkspaceSamples, grid: &VoxelGrid) -> HashMap<usize, Vec<usize>> {
    let mut map: HashMap<usize, Vec<usize>> = HashMap::new();
    for (i, p) in s.positions.iter().enumerate() {
        if let Some(index) = grid.index_of_point(p) {
            map.entry(index).or_default().push(i);
        }
    }
    map
}

#[test]
fn occupied_voxels_match_a_slow_count_and_seeds_are_nearest() {
    let arm = paper_7r();
    let s = sample(&arm, 30_000, 99).unwrap();
    // A grid covering only part of the workspace, so some samples fall outside.
    let grid = VoxelGrid::new(&Bounds::new(Vector3::repeat(-6.0), Vector3::repeat(6.0)), 1.0).unwrap();
    let occupancy = occupied_voxels(&s, &grid);
    let slow = occupancy_by_hash_map(&s, &grid);
    assert_eq!(occupancy.voxels.len(), slow.len());
    assert_eq!(occupancy.outside, s.len() - slow.values().map(Vec::len).sum::<usize>());
    assert!(occupancy.outside > 0);
    assert!(occupancy.voxels.windows(2).all(|w| w[0].index < w[1].index));
    for v in &occupancy.voxels {
        let members = &slow[&v.index];
        assert_eq!(v.count, members.len());
        assert_eq!(grid.index_of(v.key), Some(v.index));
        assert_eq!(v.seeds.len(), members.len().min(SEEDS_PER_VOXEL));
        let centre = grid.centre(v.key);
        let dist = |i: usize| (s.positions[i] - centre).norm();
        // The seeds are the nearest members, in order.
        let mut sorted = members.clone();
        sorted.sort_by(|a, b| dist(*a).total_cmp(&dist(*b)).then(a.cmp(b)));
        assert_eq!(v.seeds[..], sorted[..v.seeds.len()]);
        assert_eq!(occupancy.get(&grid, v.key), Some(v));
    }
    // Zero seeds requested still counts.
    let counts_only = occupied_voxels_with_seeds(&s, &grid, 0);
    assert!(counts_only.voxels.iter().all(|v| v.seeds.is_empty()));
    assert_eq!(counts_only.voxels.len(), occupancy.voxels.len());
    // Deterministic across thread counts.
    let one = in_pool(1, || occupied_voxels(&s, &grid));
    let two = in_pool(2, || occupied_voxels(&s, &grid));
    assert_eq!(one, two);
}

// ---- The workspace fill (`WorkspaceMode::Filled`) ----

use dexspace::attitude::AttitudeSet;
use dexspace::dexterity::{self, DexterityMap, MapEffort, MapSettings, NoProgress, WorkspaceMode, interior_holes};
use dexspace::grid::{GridKey, VoxelSize};
use std::collections::BTreeSet;

/// Cube side of the planar fill tests (m): no cube centre lies within 1e-4 m (a
/// hundred IK tolerances) of the annulus' circles (checked in the test).
const FILL_VOXEL: f64 = 0.25;

fn fill_settings(voxel: f64, samples: usize, workspace: WorkspaceMode) -> MapSettings {
    MapSettings {
        voxel: VoxelSize::new(voxel).unwrap(),
        attitudes: AttitudeSet::parse("uniform:1").unwrap(),
        samples,
        workspace,
        seed: 5,
        effort: MapEffort::Fast,
        ik: MapSettings::default_ik(),
        method: dexspace::ik::IkMethod::Numeric,
        collision: None,
    }
}

fn keys(map: &DexterityMap) -> BTreeSet<GridKey> {
    map.cells().iter().map(|c| c.key).collect()
}

#[test]
fn filled_planar_workspace_is_the_sampled_cubes_plus_every_cube_whose_centre_lies_in_the_annulus() {
    let arm = planar_2r();
    let sampled = dexterity::build(
        &arm,
        &fill_settings(FILL_VOXEL, 400, WorkspaceMode::Sampled),
        &NoProgress,
    )
    .unwrap();
    let filled = dexterity::build(
        &arm,
        &fill_settings(FILL_VOXEL, 400, WorkspaceMode::Filled),
        &NoProgress,
    )
    .unwrap();
    let (s, f) = (keys(&sampled), keys(&filled));
    // Hand derivation: the centre (i·l, j·l, k·l) is reachable iff k = 0 and
    // |L1 - L2| ≤ r ≤ L1 + L2, r = l·√(i² + j²).
    let (r_in, r_out) = ((L1 - L2).abs(), L1 + L2);
    let mut reachable = BTreeSet::new();
    for i in -8..=8 {
        for j in -8..=8 {
            let r = FILL_VOXEL * ((i * i + j * j) as f64).sqrt();
            assert!(
                (r - r_in).abs() > 1e-4 && (r - r_out).abs() > 1e-4,
                "centre ({i}, {j}) is borderline"
            );
            if r >= r_in && r <= r_out {
                reachable.insert(GridKey::new(i, j, 0));
            }
        }
    }
    let expected: BTreeSet<GridKey> = s.union(&reachable).copied().collect();
    assert!(s.is_subset(&f), "sampled ⊆ filled");
    assert!(
        s.len() < expected.len(),
        "400 samples must miss cubes, or the test shows nothing"
    );
    assert_eq!(f, expected);
    let counts = filled.workspace_counts();
    assert_eq!((counts.sampled, counts.added), (s.len(), f.len() - s.len()));
    assert_eq!(sampled.workspace_counts().added, 0);
    // Added cubes are exactly the cubes without samples.
    for c in filled.cells() {
        assert_eq!(c.samples == 0, !s.contains(&c.key), "cube {}", c.key);
    }
}

#[test]
fn the_fill_is_identical_for_any_thread_count() {
    let arm = planar_2r();
    let build = || {
        dexterity::build(
            &arm,
            &fill_settings(FILL_VOXEL, 300, WorkspaceMode::Filled),
            &NoProgress,
        )
        .unwrap()
    };
    let one = in_pool(1, build);
    let two = in_pool(2, build);
    assert_eq!(one.header(), two.header());
    assert_eq!(keys(&one), keys(&two));
    assert_eq!(one.stats(), two.stats());
}

#[test]
fn interior_holes_count_enclosed_empty_cubes_only() {
    // A 3×3×3 block has no hole; without its centre it has one; with a tunnel from
    // the centre to a face the centre is connected to the outside again.
    let mut block: Vec<GridKey> = (0..27).map(|n| GridKey::new(n % 3, n / 3 % 3, n / 9)).collect();
    assert_eq!(interior_holes(&block), 0);
    block.retain(|k| *k != GridKey::new(1, 1, 1));
    assert_eq!(interior_holes(&block), 1);
    block.retain(|k| *k != GridKey::new(1, 1, 0));
    assert_eq!(interior_holes(&block), 0);
    // Two enclosed cubes in a 4×3×3 block, and a diagonal gap does not connect.
    let mut long: Vec<GridKey> = (0..36).map(|n| GridKey::new(n % 4, n / 4 % 3, n / 12)).collect();
    long.retain(|k| *k != GridKey::new(1, 1, 1) && *k != GridKey::new(2, 1, 1));
    assert_eq!(interior_holes(&long), 2);
    assert_eq!(interior_holes(&[]), 0);
}
