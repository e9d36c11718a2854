//! Voxel grid conventions (docs/conventions.md §5): centres on multiples of l, half-open cubes,
//! linear indices, 26-neighbourhoods, and refusal of absurd grids.
use dexspace::grid::{Bounds, GridError, GridKey, MAX_CUBES, NEIGHBOUR_OFFSETS, VoxelGrid, VoxelSize};
use nalgebra::Vector3;
use std::collections::HashSet;

fn grid(voxel: f64, min: [f64; 3], max: [f64; 3]) -> VoxelGrid {
    VoxelGrid::new(&Bounds::new(Vector3::from(min), Vector3::from(max)), voxel).unwrap()
}

#[test]
fn origin_is_a_cube_centre() {
    let g = grid(0.3, [-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]);
    assert_eq!(g.key_at_point(&Vector3::zeros()), GridKey::new(0, 0, 0));
    assert_eq!(g.centre(GridKey::new(0, 0, 0)), Vector3::zeros());
    // Paper scenario: l = 1 m, centres on integer coordinates.
    let g1 = grid(1.0, [-12.0, -12.0, -12.0], [12.0, 12.0, 12.0]);
    let start = GridKey::new(0, 6, -3);
    assert_eq!(g1.centre(start), Vector3::new(0.0, 6.0, -3.0));
    assert_eq!(g1.key_at_point(&Vector3::new(0.0, 6.0, -3.0)), start);
    assert_eq!(g1.key_at_point(&Vector3::new(0.49, 5.51, -3.49)), start);
}

#[test]
fn key_centre_round_trip_and_half_widths() {
    let l = 0.25;
    let g = grid(l, [-2.0, -1.0, -3.0], [2.0, 1.5, 0.5]);
    for key in g.keys() {
        assert_eq!(g.key_at_point(&g.centre(key)), key);
        let c = g.centre(key);
        assert_eq!(c, Vector3::new(key.i as f64 * l, key.j as f64 * l, key.k as f64 * l));
    }
    // Every point is within l/2 of its cube centre on each axis.
    let mut x = 0.123_456_789_f64;
    for _ in 0..1000 {
        // A simple deterministic sequence of points (fractional parts of multiples of an irrational).
        x = (x + std::f64::consts::SQRT_2).fract();
        let p = Vector3::new(
            4.0 * x - 2.0,
            (7.0 * x).fract() * 2.5 - 1.0,
            (13.0 * x).fract() * 3.5 - 3.0,
        );
        let d = p - g.centre(g.key_at_point(&p));
        assert!(d.iter().all(|v| v.abs() <= l / 2.0 + 1e-15), "{p} -> {d}");
        assert!(
            g.index_of_point(&p).is_some(),
            "{p} is in the bounds, so its cube is in the grid"
        );
    }
}

#[test]
fn points_on_faces_go_to_the_positive_side() {
    let g = grid(0.5, [-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]);
    // Cube 0 spans [-0.25, 0.25): its lower face belongs to it, its upper face to cube 1.
    assert_eq!(g.key_at_point(&Vector3::new(0.25, 0.0, 0.0)).i, 1);
    assert_eq!(g.key_at_point(&Vector3::new(-0.25, 0.0, 0.0)).i, 0);
    assert_eq!(g.key_at_point(&Vector3::new(0.0, 0.75, 0.0)).j, 2);
    assert_eq!(g.key_at_point(&Vector3::new(0.0, 0.0, -0.75)).k, -1);
    assert_eq!(g.key_at_point(&Vector3::new(0.0, 0.0, -0.7500001)).k, -2);
    assert_eq!(
        g.key_at_point(&Vector3::new(0.2499999, -0.2499999, 0.0)),
        GridKey::new(0, 0, 0)
    );
}

#[test]
fn grid_covers_its_bounds() {
    let g = grid(0.5, [-1.1, 0.3, 2.0], [0.9, 0.3, 3.74]);
    // x: keys floor(-2.2+0.5) = -2 ..= floor(1.8+0.5) = 2; y: 1 ..= 1; z: 4 ..= floor(7.98) = 7.
    assert_eq!(g.min_key(), GridKey::new(-2, 1, 4));
    assert_eq!(g.max_key(), GridKey::new(2, 1, 7));
    assert_eq!(g.dims(), [5, 1, 4]);
    assert_eq!(g.len(), 20);
    let b = g.bounds();
    assert!((b.min - Vector3::new(-1.25, 0.25, 1.75)).norm() < 1e-12);
    assert!((b.max - Vector3::new(1.25, 0.75, 3.75)).norm() < 1e-12);
}

#[test]
fn linear_index_round_trip() {
    let g = grid(1.0, [-2.0, -1.0, 0.0], [1.0, 1.0, 3.0]);
    assert_eq!(g.dims(), [4, 3, 4]);
    let mut seen = HashSet::new();
    for index in 0..g.len() {
        let key = g.key_of(index).unwrap();
        assert_eq!(g.index_of(key), Some(index));
        assert!(seen.insert(key));
    }
    assert_eq!(g.key_of(g.len()), None);
    // i fastest, then j, then k.
    assert_eq!(g.key_of(0), Some(g.min_key()));
    assert_eq!(g.key_of(1), Some(GridKey::new(-1, -1, 0)));
    assert_eq!(g.key_of(4), Some(GridKey::new(-2, 0, 0)));
    assert_eq!(g.key_of(12), Some(GridKey::new(-2, -1, 1)));
    assert_eq!(g.key_of(g.len() - 1), Some(g.max_key()));
    assert_eq!(g.index_of(GridKey::new(2, 0, 0)), None);
    assert_eq!(g.index_of(GridKey::new(0, 0, -1)), None);
    assert_eq!(g.index_of_point(&Vector3::new(f64::NAN, 0.0, 0.0)), None);
    assert_eq!(g.keys().count(), g.len());
}

#[test]
fn neighbours26_count_and_lengths() {
    assert_eq!(NEIGHBOUR_OFFSETS.len(), 26);
    let l = 0.4;
    let g = grid(l, [0.0; 3], [1.0; 3]);
    let key = GridKey::new(1, 1, 1);
    let neighbours: Vec<(GridKey, f64)> = g.neighbours26(key).collect();
    assert_eq!(neighbours.len(), 26);
    let distinct: HashSet<GridKey> = neighbours.iter().map(|(k, _)| *k).collect();
    assert_eq!(distinct.len(), 26);
    assert!(!distinct.contains(&key));
    let (mut face, mut edge, mut corner) = (0, 0, 0);
    for (n, length) in &neighbours {
        let d = g.centre(*n) - g.centre(key);
        assert!((d.norm() - length).abs() < 1e-12);
        assert!([n.i - key.i, n.j - key.j, n.k - key.k].iter().all(|v| v.abs() <= 1));
        if (length - l).abs() < 1e-12 {
            face += 1;
        } else if (length - l * 2f64.sqrt()).abs() < 1e-12 {
            edge += 1;
        } else if (length - l * 3f64.sqrt()).abs() < 1e-12 {
            corner += 1;
        }
    }
    assert_eq!((face, edge, corner), (6, 12, 8));
    // At the i32 edge, overflowing neighbours are skipped rather than wrapping.
    let edge_key = GridKey::new(i32::MAX, 0, 0);
    assert_eq!(g.neighbours26(edge_key).count(), 17);
}

#[test]
fn bounds_from_points_grow_contains() {
    let pts = [
        Vector3::new(1.0, -2.0, 0.5),
        Vector3::new(-1.0, 3.0, 0.0),
        Vector3::new(0.0, 0.0, 2.0),
    ];
    let b = Bounds::from_points(&pts).unwrap();
    assert_eq!(b.min, Vector3::new(-1.0, -2.0, 0.0));
    assert_eq!(b.max, Vector3::new(1.0, 3.0, 2.0));
    assert!(pts.iter().all(|p| b.contains(p)));
    assert!(b.contains(&Vector3::new(1.0, 3.0, 2.0)));
    assert!(!b.contains(&Vector3::new(1.0001, 0.0, 0.0)));
    let mut g = b;
    g.grow(&Vector3::new(5.0, 0.0, 0.0));
    assert_eq!(g.max.x, 5.0);
    assert!(Bounds::from_points(&[] as &[Vector3<f64>]).is_none());
    assert_eq!(b.padded(1.0).min, Vector3::new(-2.0, -3.0, -1.0));
}

#[test]
fn bad_voxel_sizes_and_bounds_are_refused() {
    let b = Bounds::new(Vector3::zeros(), Vector3::repeat(1.0));
    for v in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let err = VoxelGrid::new(&b, v).unwrap_err();
        assert!(matches!(err, GridError::InvalidVoxel(_)), "{err}");
    }
    let inverted = Bounds::new(Vector3::repeat(1.0), Vector3::zeros());
    assert!(matches!(
        VoxelGrid::new(&inverted, 0.1),
        Err(GridError::InvalidBounds { .. })
    ));
    let far = Bounds::new(Vector3::repeat(1e12), Vector3::repeat(1e12));
    assert!(matches!(VoxelGrid::new(&far, 1e-3), Err(GridError::OutOfRange { .. })));
}

#[test]
fn too_large_grid_names_cube_count_and_memory() {
    // Keys 0 ..= 400 on each axis: 401³ = 64,481,201 cubes > 50 M; at 8 bytes per
    // cube 515,849,608 bytes = 491.95 MiB, shown as 492.0 MiB.
    let b = Bounds::new(Vector3::zeros(), Vector3::repeat(400.0));
    let err = VoxelGrid::new(&b, 1.0).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, GridError::TooLarge { cubes: 64_481_201, .. }), "{msg}");
    assert!(msg.contains("64481201"), "{msg}");
    assert!(msg.contains("492.0 MiB"), "{msg}");
    assert!(msg.contains(&MAX_CUBES.to_string()), "{msg}");
    // A grid just under the limit is accepted without allocating anything.
    let ok = VoxelGrid::new(&Bounds::new(Vector3::zeros(), Vector3::repeat(367.0)), 1.0).unwrap();
    assert_eq!(ok.len(), 368 * 368 * 368);
    let huge = VoxelGrid::new(&Bounds::new(Vector3::repeat(-1000.0), Vector3::repeat(1000.0)), 0.001).unwrap_err();
    assert!(
        huge.to_string().contains("PiB") || huge.to_string().contains("EiB"),
        "{huge}"
    );
}

#[test]
fn voxel_size_carries_the_one_lattice_rule() {
    // The grid's point/key/centre/neighbour answers are the voxel size's, for any key,
    // inside the grid or not.
    let size = VoxelSize::new(0.25).unwrap();
    let g = VoxelGrid::from_size_keys(size, GridKey::new(-1, -1, -1), GridKey::new(1, 1, 1)).unwrap();
    assert_eq!(g.voxel_size(), size);
    assert_eq!(g.voxel(), 0.25);
    for p in [[0.125, -0.125, 0.3], [100.0, -7.3, 0.0], [-0.126, 0.124, 1e6]] {
        let p = Vector3::from(p);
        assert_eq!(g.key_at_point(&p), size.key_at_point(&p));
    }
    // Hand values: 0.125 / 0.25 + ½ = 1 → key 1 (the + side); -0.125 → 0; 0.3 → floor(1.7) = 1.
    assert_eq!(
        size.key_at_point(&Vector3::new(0.125, -0.125, 0.3)),
        GridKey::new(1, 0, 1)
    );
    let far = GridKey::new(1000, -3, 7);
    assert_eq!(size.centre(far), Vector3::new(250.0, -0.75, 1.75));
    assert_eq!(g.centre(far), size.centre(far));
    assert!(g.neighbours26(far).eq(size.neighbours26(far)));
    // Distance between centres: 0.25 · |(3, -4, 12)| = 0.25 · 13.
    assert_eq!(size.distance(GridKey::new(0, 0, 0), GridKey::new(3, -4, 12)), 3.25);
    // Far apart keys do not overflow: 0.25 · √3 · (2³¹ − 1).
    let (lo, hi) = (GridKey::new(i32::MIN, i32::MIN, i32::MIN), GridKey::new(-1, -1, -1));
    let expected = 0.25 * 3f64.sqrt() * f64::from(i32::MAX);
    assert!((size.distance(lo, hi) - expected).abs() <= 1e-6 * expected);
    // The same validation for every constructor.
    assert_eq!(
        VoxelGrid::from_keys(0.0, GridKey::new(0, 0, 0), GridKey::new(0, 0, 0)),
        Err(GridError::InvalidVoxel(0.0))
    );
}
