//! Shape distances derived by hand (issue 24 item 1): the closed forms, GJK and the
//! half-space rules on cases whose distance follows from the figures alone.
use dexspace::collision::{Shape, distance, intersects, signed_gap};
use dexspace::math::{Pose, Real, Rotation3, Translation3, Vector3, rot_x, rot_y, rot_z};
use std::f64::consts::FRAC_PI_4;

const EPS: Real = 1e-12;

fn at(x: Real, y: Real, z: Real) -> Pose {
    Pose::from_parts(Translation3::new(x, y, z), Rotation3::identity())
}

fn at_rot(x: Real, y: Real, z: Real, r: Rotation3<Real>) -> Pose {
    Pose::from_parts(Translation3::new(x, y, z), r)
}

#[test]
fn sphere_and_capsule_pairs_follow_their_axes() {
    let s = Shape::sphere(0.5).unwrap();
    // Centres 3 m apart, radii 0.5 + 0.5.
    assert!((distance(&s, &at(0.0, 0.0, 0.0), &s, &at(3.0, 0.0, 0.0)) - 2.0).abs() < EPS);
    // A capsule along z from -1 to 1 (length 2, radius 0.25) and a sphere beside its
    // middle, 2 m off the axis: 2 - 0.25 - 0.5.
    let c = Shape::capsule(0.25, 2.0).unwrap();
    assert!((distance(&c, &at(0.0, 0.0, 0.0), &s, &at(2.0, 0.0, 0.3)) - 1.25).abs() < EPS);
    // Beyond its end cap: the sphere centre 3 m above the top end (z = 1).
    assert!((distance(&c, &at(0.0, 0.0, 0.0), &s, &at(0.0, 0.0, 4.0)) - 2.25).abs() < EPS);
    // Two crossing capsules: one along z, one along x (rotated about y) 1 m away in y.
    let x_axis = at_rot(0.0, 1.0, 0.0, rot_y(std::f64::consts::FRAC_PI_2));
    assert!((distance(&c, &at(0.0, 0.0, 0.0), &c, &x_axis) - 0.5).abs() < EPS);
    // Parallel capsules side by side, 0.4 m between axes: they overlap by 0.1.
    assert!((signed_gap(&c, &at(0.0, 0.0, 0.0), &c, &at(0.4, 0.0, 0.5)) - (-0.1)).abs() < EPS);
    assert!(intersects(&c, &at(0.0, 0.0, 0.0), &c, &at(0.4, 0.0, 0.5)));
}

#[test]
fn boxes_cylinders_and_hulls_by_their_faces_edges_and_corners() {
    let b = Shape::cuboid(Vector3::new(2.0, 2.0, 2.0)).unwrap();
    let s = Shape::sphere(0.5).unwrap();
    // Face: centre at x = 3, face at x = 1.
    assert!((distance(&b, &at(0.0, 0.0, 0.0), &s, &at(3.0, 0.0, 0.0)) - 1.5).abs() < EPS);
    // Corner (1, 1, 1) to (2, 2, 2): √3.
    assert!((distance(&b, &at(0.0, 0.0, 0.0), &s, &at(2.0, 2.0, 2.0)) - (3f64.sqrt() - 0.5)).abs() < EPS);
    // Box against box, the second turned 45° about z: its edge points at the first's
    // face. Edge at x = 4 - √2, face at x = 1.
    let turned = at_rot(4.0, 0.0, 0.0, rot_z(FRAC_PI_4));
    assert!((distance(&b, &at(0.0, 0.0, 0.0), &b, &turned) - (3.0 - 2f64.sqrt())).abs() < EPS);
    // A cylinder (radius 0.5, length 2) lying along x (turned about y), above the box:
    // its side's lowest line at z = 3 - 0.5, the box's top at z = 1.
    let cyl = Shape::cylinder(0.5, 2.0).unwrap();
    let lying = at_rot(0.0, 0.0, 3.0, rot_y(std::f64::consts::FRAC_PI_2));
    assert!((distance(&b, &at(0.0, 0.0, 0.0), &cyl, &lying) - 1.5).abs() < EPS);
    // A cylinder's rim against a sphere: the sphere on the rim's diagonal, at
    // (0.5 + 1, 0, 1 + 1) from a cylinder standing at the origin: √2 - 0.5.
    let standing = at(0.0, 0.0, 0.0);
    assert!((distance(&cyl, &standing, &s, &at(1.5, 0.0, 2.0)) - (2f64.sqrt() - 0.5)).abs() < 1e-10);
    // The hull of a unit cube's corners is the cube: against the sphere by a face.
    let corners: Vec<Vector3<Real>> = (0..8)
        .map(|i| Vector3::new((i & 1) as Real, ((i >> 1) & 1) as Real, ((i >> 2) & 1) as Real))
        .collect();
    let mut with_inside = corners.clone();
    with_inside.push(Vector3::new(0.5, 0.5, 0.5));
    let hull = Shape::convex(&with_inside).unwrap();
    assert!((distance(&hull, &at(0.0, 0.0, 0.0), &s, &at(0.5, 0.5, 3.0)) - 1.5).abs() < EPS);
    assert!(intersects(&hull, &at(0.0, 0.0, 0.0), &s, &at(0.5, 0.5, 1.4)));
}

#[test]
fn half_spaces_by_the_lowest_point_and_each_other() {
    let floor = Shape::HalfSpace;
    let origin = at(0.0, 0.0, 0.0);
    // A box of half size 1 turned 45° about x: its lowest edge √2 below its centre.
    let b = Shape::cuboid(Vector3::new(2.0, 2.0, 2.0)).unwrap();
    let tilted = at_rot(0.0, 0.0, 2.0, rot_x(FRAC_PI_4));
    assert!((distance(&floor, &origin, &b, &tilted) - (2.0 - 2f64.sqrt())).abs() < EPS);
    // A capsule standing on end (length 2, radius 0.25), its centre at z = 1: it touches.
    let c = Shape::capsule(0.25, 2.0).unwrap();
    assert!((signed_gap(&c, &at(5.0, 5.0, 1.0), &floor, &origin) - (-0.25)).abs() < EPS);
    // A ceiling (the half-space turned upside down) at z = 3 against the floor: 3 m apart.
    let ceiling = at_rot(0.0, 0.0, 3.0, rot_x(std::f64::consts::PI));
    assert!((distance(&floor, &origin, &floor, &ceiling) - 3.0).abs() < EPS);
    // Half-spaces that are not opposite always meet.
    let wall = at_rot(10.0, 0.0, 0.0, rot_y(std::f64::consts::FRAC_PI_2));
    assert!(intersects(&floor, &origin, &floor, &wall));
}

#[test]
fn shapes_refuse_bad_dimensions() {
    assert!(
        Shape::sphere(-1.0)
            .unwrap_err()
            .to_string()
            .contains("-1 must be positive")
    );
    assert!(
        Shape::sphere(Real::NAN)
            .unwrap_err()
            .to_string()
            .contains("NaN is not finite")
    );
    assert!(
        Shape::cuboid(Vector3::new(1.0, 0.0, 1.0))
            .unwrap_err()
            .to_string()
            .contains("size y 0")
    );
    assert!(Shape::cylinder(1.0, 1e9).unwrap_err().to_string().contains("beyond"));
    assert!(Shape::convex(&[]).is_err());
    // A capsule of zero length is a sphere.
    let c = Shape::capsule(0.5, 0.0).unwrap();
    assert!((distance(&c, &at(0.0, 0.0, 0.0), &c, &at(0.0, 2.0, 0.0)) - 1.0).abs() < EPS);
}
