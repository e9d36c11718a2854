//! The support table against the full scan it narrows: the same support point bit
//! for bit on random and adversarial directions, and the same GJK distances and
//! contact decisions on random poses of synthetic hulls.

use super::distance::{distance, intersects};
use super::hull::{ConvexPoints, TABLE_MAX_POINTS, TABLE_MIN_POINTS};
use super::shape::Shape;
use crate::math::{Pose, Real, Vector3};
use nalgebra::Translation3;
use rand::{Rng, SeedableRng};

type Rng64 = rand_xoshiro::Xoshiro256PlusPlus;

/// Points of a mesh-like hull: `n` on an ellipsoid's surface (semi-axes `axes`, m),
/// as many inside it (a mesh's concave and interior vertices), off-centre by `shift`.
fn ellipsoid(rng: &mut Rng64, n: usize, axes: Vector3<Real>, shift: Vector3<Real>) -> Vec<Vector3<Real>> {
    let mut out = Vec::new();
    for k in 0..2 * n {
        let u = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        if u.norm() < 1e-3 {
            continue;
        }
        let scale = if k < n { 1.0 } else { rng.random_range(0.0..1.0) };
        out.push(u.normalize().component_mul(&axes) * scale + shift);
    }
    out
}

/// The points of a 6×6×6 grid on the surface of a box: many points tie for the
/// maximum along axis and diagonal directions (faces and edges).
fn grid_box() -> Vec<Vector3<Real>> {
    let mut out = Vec::new();
    for i in 0..6 {
        for j in 0..6 {
            for k in 0..6 {
                let p = Vector3::new(i as Real, j as Real, k as Real) * 0.02 - Vector3::new(0.05, 0.05, 0.05);
                if [i, j, k].iter().any(|&c| c == 0 || c == 5) {
                    out.push(p);
                }
            }
        }
    }
    out
}

fn hull(points: &[Vector3<Real>]) -> Shape {
    Shape::convex(points).unwrap()
}

/// The same shape with the full-scan support.
fn scanned(s: &Shape) -> Shape {
    match s {
        Shape::Convex { points } => Shape::Convex {
            points: points.without_table(),
        },
        _ => unreachable!("a convex shape"),
    }
}

fn random_pose(rng: &mut Rng64, spread: Real) -> Pose {
    let xyz = Translation3::from(Vector3::from_fn(|_, _| rng.random_range(-spread..spread)));
    let r = Vector3::from_fn(|_, _| rng.random_range(-3.2..3.2));
    Pose::from_parts(xyz, crate::math::euler_zyx(r.x, r.y, r.z))
}

#[test]
fn the_table_finds_the_full_scans_support_point() {
    let mut rng = Rng64::seed_from_u64(24);
    let shapes = [
        ellipsoid(
            &mut rng,
            700,
            Vector3::new(0.06, 0.08, 0.15),
            Vector3::new(0.0, 0.02, 0.1),
        ),
        ellipsoid(&mut rng, 40, Vector3::new(1.0, 1.0, 1.0), Vector3::new(2.0, -1.0, 0.5)),
        grid_box(),
    ];
    for points in &shapes {
        let table = ConvexPoints::new(super::hull::hull_vertices(points));
        assert!(table.has_table(), "{} points", table.len());
        let full = table.without_table();
        // Random directions of random lengths, then the cube map's edges and
        // corners (ties between faces), the axes, and zero.
        let mut dirs: Vec<Vector3<Real>> = (0..20_000)
            .map(|_| Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * rng.random_range(1e-6..1e3))
            .collect();
        for a in [-1.0, -0.5, 0.0, 0.5, 1.0] {
            for b in [-1.0, -0.125, 0.0, 0.125, 1.0] {
                for c in [-1.0, 1.0] {
                    dirs.extend([Vector3::new(c, a, b), Vector3::new(a, c, b), Vector3::new(a, b, c)]);
                }
            }
        }
        dirs.push(Vector3::zeros());
        for d in &dirs {
            let (got, want) = (table.support(d), full.support(d));
            assert_eq!(got, want, "direction {d:?}");
        }
    }
}

#[test]
fn small_and_huge_hulls_keep_the_full_scan() {
    let points: Vec<Vector3<Real>> = (0..TABLE_MIN_POINTS - 1)
        .map(|i| Vector3::new(i as Real, (i * i) as Real, 1.0))
        .collect();
    assert!(!ConvexPoints::new(points).has_table());
    let points: Vec<Vector3<Real>> = (0..=TABLE_MAX_POINTS)
        .map(|i| Vector3::new(i as Real, 0.0, 0.0))
        .collect();
    assert!(!ConvexPoints::new(points).has_table());
}

#[test]
fn gjk_through_the_table_gives_the_full_scans_distances() {
    // 20 000 random poses of two iiwa-sized hulls (≈ 700 and 300 surface points),
    // and of a hull against a capsule and a box: the same distances (to 1e-9 m; in
    // fact bit for bit) and the same contact decisions.
    let mut rng = Rng64::seed_from_u64(6);
    let a = hull(&ellipsoid(
        &mut rng,
        700,
        Vector3::new(0.06, 0.08, 0.15),
        Vector3::new(0.0, 0.02, 0.1),
    ));
    let b = hull(&ellipsoid(
        &mut rng,
        300,
        Vector3::new(0.05, 0.05, 0.09),
        Vector3::new(0.01, 0.0, 0.0),
    ));
    let others = [
        b.clone(),
        Shape::capsule(0.04, 0.2).unwrap(),
        Shape::cuboid(Vector3::new(0.1, 0.2, 0.05)).unwrap(),
        hull(&grid_box()),
    ];
    let (a_full, b_full) = (scanned(&a), scanned(&b));
    let mut touching = 0;
    for other in &others {
        let other_full = if matches!(other, Shape::Convex { .. }) {
            scanned(other)
        } else {
            other.clone()
        };
        for _ in 0..5_000 {
            let (pa, pb) = (random_pose(&mut rng, 0.2), random_pose(&mut rng, 0.2));
            let got = distance(&a, &pa, other, &pb);
            let want = distance(&a_full, &pa, &other_full, &pb);
            assert!((got - want).abs() <= 1e-9, "{got} vs {want}");
            let hit = intersects(&a, &pa, other, &pb);
            assert_eq!(hit, intersects(&a_full, &pa, &other_full, &pb));
            touching += usize::from(hit);
        }
    }
    // Both decisions occur (the poses are not all apart or all overlapping).
    assert!((1_000..19_000).contains(&touching), "{touching} of 20000 touch");
    // The two hulls' own pair, both ways round.
    let (pa, pb) = (random_pose(&mut rng, 0.3), random_pose(&mut rng, 0.3));
    assert_eq!(distance(&b, &pb, &a, &pa), distance(&b_full, &pb, &a_full, &pa));
}

#[test]
fn a_kept_separating_direction_never_claims_more_than_the_exact_distance() {
    // Random poses of two hulls: GJK's last iterate proves (almost) the whole
    // distance, and any direction, fresh or left over from the previous pose,
    // claims a gap only below the exact distance (the full scan's GJK).
    use super::gjk::{APART_BAND, apart_along, core_distance_dir};
    let mut rng = Rng64::seed_from_u64(7);
    let a = hull(&ellipsoid(
        &mut rng,
        500,
        Vector3::new(0.06, 0.08, 0.15),
        Vector3::zeros(),
    ));
    let b = hull(&ellipsoid(
        &mut rng,
        300,
        Vector3::new(0.05, 0.05, 0.09),
        Vector3::zeros(),
    ));
    let (a_full, b_full) = (scanned(&a), scanned(&b));
    let (mut kept, mut proved, mut apart) = (Vector3::zeros(), 0, 0);
    for _ in 0..20_000 {
        let (pa, pb) = (random_pose(&mut rng, 0.25), random_pose(&mut rng, 0.25));
        let exact = distance(&a_full, &pa, &b_full, &pb);
        let (d, v) = core_distance_dir(&a, &pa, &b, &pb, Real::INFINITY);
        assert!((d - exact).abs() <= 1e-12, "{d} vs {exact}");
        if exact > 4.0 * APART_BAND {
            apart += 1;
            assert!(apart_along(&a, &pa, &b, &pb, &v, exact - 2.0 * APART_BAND - 1e-12));
        }
        let fresh = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        for n in [kept, fresh, v] {
            for stop in [0.0, exact / 2.0, exact * 0.999] {
                if apart_along(&a, &pa, &b, &pb, &n, stop) {
                    assert!(exact > stop + APART_BAND * 0.5, "{n:?} claims {stop} > {exact}");
                    proved += 1;
                }
            }
        }
        kept = v;
    }
    assert!(apart > 5_000 && proved > 10_000, "{apart} apart, {proved} proved");
}
