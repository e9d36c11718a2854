//! Distances between placed shapes (world frame, metres).
//!
//! Closed forms where they are exact and fast: sphere and capsule pairs through
//! segment–segment closest points (Ericson, *Real-Time Collision Detection*, §5.1.9),
//! sphere–box through the box's closest point, anything–half-space through the
//! shape's lowest point along the plane's normal (its support point). Every other
//! pair goes through [`super::gjk`] on the shapes' cores.

use super::gjk::core_distance;
use super::shape::Shape;
use crate::math::{Pose, Real, Vector3};

/// Parallel-segment threshold of the segment–segment closest points (squared
/// length times sine², relative), below which the segments are treated as parallel.
const PARALLEL: Real = 1e-18;

/// The distance (m) between `a` placed at `pa` and `b` at `pb` (world from shape):
/// the length of the shortest segment between them, 0 when they touch or overlap.
pub fn distance(a: &Shape, pa: &Pose, b: &Shape, pb: &Pose) -> Real {
    signed_gap(a, pa, b, pb).max(0.0)
}

/// `true` when the two placed shapes touch or overlap. GJK pairs stop as soon as
/// they are known apart.
pub fn intersects(a: &Shape, pa: &Pose, b: &Shape, pb: &Pose) -> bool {
    gap_until(a, pa, b, pb, 0.0) <= 0.0
}

/// The gap between the shapes: their distance when apart; when they overlap some
/// value ≤ 0 (a penetration depth for sphere, capsule and half-space pairs).
pub fn signed_gap(a: &Shape, pa: &Pose, b: &Shape, pb: &Pose) -> Real {
    gap_until(a, pa, b, pb, Real::INFINITY)
}

/// [`signed_gap`], exact up to `stop_above`; above it possibly only a lower bound
/// that exceeds `stop_above` (GJK pairs end early).
pub fn gap_until(a: &Shape, pa: &Pose, b: &Shape, pb: &Pose, stop_above: Real) -> Real {
    use Shape::{Capsule, Cuboid, HalfSpace, Sphere};
    match (a, b) {
        (HalfSpace, HalfSpace) => half_space_pair(pa, pb),
        (HalfSpace, _) => above_plane(b, pb, pa),
        (_, HalfSpace) => above_plane(a, pa, pb),
        (Sphere { .. } | Capsule { .. }, Sphere { .. } | Capsule { .. }) => {
            let (p0, p1) = segment(a, pa);
            let (q0, q1) = segment(b, pb);
            segment_segment_squared(&p0, &p1, &q0, &q1).sqrt() - a.radius() - b.radius()
        }
        (Sphere { radius }, Cuboid { half }) => point_box(&pa.translation.vector, pb, half) - radius,
        (Cuboid { half }, Sphere { radius }) => point_box(&pb.translation.vector, pa, half) - radius,
        _ => {
            let radii = a.radius() + b.radius();
            core_distance(a, pa, b, pb, stop_above + radii) - radii
        }
    }
}

/// Whether [`gap_until`] takes a pair of these shapes to GJK (no closed form).
#[inline]
pub(super) fn by_gjk(a: &Shape, b: &Shape) -> bool {
    use Shape::{Capsule, Cuboid, HalfSpace, Sphere};
    !matches!(
        (a, b),
        (HalfSpace, _)
            | (_, HalfSpace)
            | (Sphere { .. } | Capsule { .. }, Sphere { .. } | Capsule { .. })
            | (Sphere { .. }, Cuboid { .. })
            | (Cuboid { .. }, Sphere { .. })
    )
}

/// A sphere's centre or a capsule's axis in the world frame.
#[inline]
fn segment(s: &Shape, p: &Pose) -> (Vector3<Real>, Vector3<Real>) {
    let c = p.translation.vector;
    match s {
        Shape::Capsule { half_length, .. } => {
            let u = p.rotation.matrix().column(2) * *half_length;
            (c - u, c + u)
        }
        _ => (c, c),
    }
}

/// The distance from `point` (world) to the box of half extents `half` at `pose`.
#[inline]
fn point_box(point: &Vector3<Real>, pose: &Pose, half: &Vector3<Real>) -> Real {
    let local = pose.rotation.inverse() * (point - pose.translation.vector);
    let outside = Vector3::new(
        (local.x.abs() - half.x).max(0.0),
        (local.y.abs() - half.y).max(0.0),
        (local.z.abs() - half.z).max(0.0),
    );
    let out = outside.norm();
    if out > 0.0 {
        out
    } else {
        // Inside: minus the depth to the nearest face.
        -(half - local.abs()).min()
    }
}

/// The height of `s` at `ps` above the boundary plane of the half-space at `ph`
/// (negative: the depth of its lowest point below the plane).
#[inline]
fn above_plane(s: &Shape, ps: &Pose, ph: &Pose) -> Real {
    let n = ph.rotation.matrix().column(2).into_owned();
    let low = ps * nalgebra::Point3::from(s.core_support(&(ps.rotation.inverse() * -n)));
    n.dot(&(low.coords - ph.translation.vector)) - s.radius()
}

/// Two half-spaces are apart only when their normals are opposite and their planes
/// face away from each other.
fn half_space_pair(pa: &Pose, pb: &Pose) -> Real {
    let na = pa.rotation.matrix().column(2).into_owned();
    let nb = pb.rotation.matrix().column(2).into_owned();
    if (na + nb).norm_squared() > PARALLEL {
        return 0.0;
    }
    // b's points satisfy nb·(p − ob) ≤ 0, i.e. na·p ≥ na·ob: a gap from na·oa to na·ob.
    na.dot(&(pb.translation.vector - pa.translation.vector)).max(0.0)
}

/// The squared distance between segments `p0 p1` and `q0 q1` (either may be a point).
pub fn segment_segment_squared(p0: &Vector3<Real>, p1: &Vector3<Real>, q0: &Vector3<Real>, q1: &Vector3<Real>) -> Real {
    let (c1, c2) = segment_closest_points(p0, p1, q0, q1);
    (c1 - c2).norm_squared()
}

/// The closest points of segments `p0 p1` and `q0 q1` (Ericson §5.1.9).
pub fn segment_closest_points(
    p0: &Vector3<Real>,
    p1: &Vector3<Real>,
    q0: &Vector3<Real>,
    q1: &Vector3<Real>,
) -> (Vector3<Real>, Vector3<Real>) {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    if a == 0.0 && e == 0.0 {
        return (*p0, *q0);
    }
    let (s, t) = if a == 0.0 {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e == 0.0 {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > PARALLEL * a * e {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    (p0 + d1 * s, q0 + d2 * t)
}
