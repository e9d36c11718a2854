//! Yes/no contact tests of a capsule against a box or a half-space obstacle
//! without GJK or the general distance: for a box the segment's ends, slabs and
//! midpoint first, then the segment–box distance in closed form; for a half-space
//! the segment's lower end. They decide only outside a band of [`DECIDED_BAND`]
//! around contact, where the exact distance answers, so every decision is the
//! exact distance's.

use super::scene::Obstacle;
use super::shape::Shape;
use crate::math::{Pose, Real, Vector3};

/// Half-width (m) of the band around contact where the shortcuts leave the
/// decision to the exact distance: far above both computations' rounding
/// (≈1e-15 m at robot scale) and GJK's tolerance (within 1e-9 m of coal, `gjk.rs`).
pub(crate) const DECIDED_BAND: Real = 1e-9;

/// Whether `shape` at `pose` (world) touches obstacle `o` (its margin included):
/// [`capsule_box_contact`] and [`capsule_half_space_contact`]; `None` for other
/// pairs and where those leave it open.
#[inline]
pub(crate) fn obstacle_contact(shape: &Shape, pose: &Pose, o: &Obstacle) -> Option<bool> {
    match o.shape {
        Shape::Cuboid { .. } => capsule_box_contact(shape, pose, o),
        Shape::HalfSpace => capsule_half_space_contact(shape, pose, o),
        _ => None,
    }
}

/// The capsule `shape` at `pose` against the half-space `o` (its boundary plane
/// through `o`'s origin, normal its z axis, the solid below): the capsule's lowest
/// point is its segment's lower end less the radius, `n·(c − o) − |n·u| − r` for
/// centre `c` and half-axis `u`. `None` for other shapes and within the band.
pub(crate) fn capsule_half_space_contact(shape: &Shape, pose: &Pose, o: &Obstacle) -> Option<bool> {
    let (Shape::Capsule { radius, half_length }, Shape::HalfSpace) = (shape, &o.shape) else {
        return None;
    };
    let n = o.pose.rotation.matrix().column(2).into_owned();
    let u = pose.rotation.matrix().column(2) * *half_length;
    let low = n.dot(&(pose.translation.vector - o.pose.translation.vector)) - n.dot(&u).abs();
    let gap = low - radius - o.margin;
    if gap > DECIDED_BAND {
        Some(false)
    } else if gap < -DECIDED_BAND {
        Some(true)
    } else {
        None
    }
}

/// `Some(true)` when the capsule `shape` at `pose` (world) touches obstacle `o`, a
/// box (its margin included), `Some(false)` when it does not, `None` when the
/// question is GJK's: other shape pairs, or a distance within [`DECIDED_BAND`] of
/// the capsule's radius plus the margin.
///
/// In order: an end of the segment within reach of the box is a contact (the
/// segment's distance is at most that end's); the segment farther than the reach
/// from one of the box's slabs, or its midpoint farther than half the segment plus
/// the reach, is apart; a segment through the box is a contact; else the exact
/// segment–box distance decides.
pub(crate) fn capsule_box_contact(shape: &Shape, pose: &Pose, o: &Obstacle) -> Option<bool> {
    let (Shape::Capsule { radius, half_length }, Shape::Cuboid { half }) = (shape, &o.shape) else {
        return None;
    };
    let reach = radius + o.margin;
    let axis = pose.rotation * Vector3::z() * *half_length;
    let centre = pose.translation.vector;
    let local = |p: Vector3<Real>| o.pose.inverse_transform_point(&nalgebra::Point3::from(p)).coords;
    let (a, b) = (local(centre + axis), local(centre - axis));
    segment_box_contact(&a, &b, half, reach, *half_length)
}

/// [`capsule_box_contact`] for the capsule's segment ends `a`, `b` in the box's
/// frame (the box `|x_i| ≤ half_i`), its half-length and `reach` = radius plus the
/// box's margin.
#[inline]
pub(crate) fn segment_box_contact(
    a: &Vector3<Real>,
    b: &Vector3<Real>,
    half: &Vector3<Real>,
    reach: Real,
    half_length: Real,
) -> Option<bool> {
    let (a, b) = (*a, *b);
    // Squared distances to the box (no square roots on this hot path).
    let to_box2 = |p: &Vector3<Real>| (p.abs() - half).sup(&Vector3::zeros()).norm_squared();
    if to_box2(&a) <= reach * reach || to_box2(&b) <= reach * reach {
        return Some(true);
    }
    // Along each of the box's axes the segment spans [lo, hi]; its distance to the
    // box is at least its distance to the slab |x_i| ≤ half_i on every axis.
    let slab = (0..3)
        .map(|i| {
            let (lo, hi) = (a[i].min(b[i]), a[i].max(b[i]));
            (lo - half[i]).max(-half[i] - hi).max(0.0)
        })
        .fold(0.0, Real::max);
    if slab > reach || to_box2(&((a + b) / 2.0)) > (half_length + reach).powi(2) {
        return Some(false);
    }
    // A segment through the box is at distance 0 (to rounding, far inside the
    // band below a reach above it: the distance would say the same).
    if reach > 2.0 * DECIDED_BAND && segment_meets_box(&a, &b, half) {
        return Some(true);
    }
    let d2 = segment_box_squared(&a, &b, half);
    if d2 > (reach + DECIDED_BAND).powi(2) {
        Some(false)
    } else if reach > DECIDED_BAND && d2 <= (reach - DECIDED_BAND).powi(2) {
        Some(true)
    } else {
        None
    }
}

/// Whether segment `a b` meets the box `|x_i| ≤ half_i` (all in the box's
/// frame): the parameters `t ∈ [0, 1]` within each axis' slab overlap.
#[inline]
pub(crate) fn segment_meets_box(a: &Vector3<Real>, b: &Vector3<Real>, half: &Vector3<Real>) -> bool {
    let d = b - a;
    let (mut t0, mut t1): (Real, Real) = (0.0, 1.0);
    for i in 0..3 {
        if d[i] == 0.0 {
            if a[i].abs() > half[i] {
                return false;
            }
            continue;
        }
        let inv = 1.0 / d[i];
        let (u, v) = ((-half[i] - a[i]) * inv, (half[i] - a[i]) * inv);
        t0 = t0.max(u.min(v));
        t1 = t1.min(u.max(v));
    }
    t0 <= t1
}

/// The squared distance (m²) from segment `a b` to the box `|x_i| ≤ half_i`, all
/// in the box's frame. The squared distance of the point `a + t (b − a)` is convex
/// and piecewise quadratic in `t`, with pieces split where the point crosses a
/// face plane (at most 6 splits): each piece's quadratic is minimised in closed
/// form over the piece, and the least of those minima is the distance.
pub(crate) fn segment_box_squared(a: &Vector3<Real>, b: &Vector3<Real>, half: &Vector3<Real>) -> Real {
    let d = b - a;
    let excess2 = |t: Real| {
        let p = a + d * t;
        (p.abs() - half).sup(&Vector3::zeros()).norm_squared()
    };
    let mut splits = [0.0; 8];
    splits[1] = 1.0;
    let mut n = 2;
    for i in 0..3 {
        if d[i] != 0.0 {
            for face in [-half[i], half[i]] {
                let t = (face - a[i]) / d[i];
                if t > 0.0 && t < 1.0 {
                    splits[n] = t;
                    n += 1;
                }
            }
        }
    }
    let splits = &mut splits[..n];
    splits.sort_unstable_by(Real::total_cmp);
    let mut best = excess2(0.0).min(excess2(1.0));
    for w in splits.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        if t1 <= t0 {
            continue;
        }
        // The faces the point lies beyond inside this piece: its quadratic is
        // Σ (a_i + t d_i − face_i)² over them.
        let mid = (t0 + t1) / 2.0;
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..3 {
            let x = a[i] + d[i] * mid;
            let face = if x > half[i] {
                half[i]
            } else if x < -half[i] {
                -half[i]
            } else {
                continue;
            };
            num += (a[i] - face) * d[i];
            den += d[i] * d[i];
        }
        if den > 0.0 {
            best = best.min(excess2((-num / den).clamp(t0, t1)));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::parse_scene;
    use crate::math::Translation3;
    use rand::{Rng, SeedableRng};

    fn scene(text: &str) -> crate::collision::Scene {
        parse_scene(text, "scene.toml", std::path::Path::new(".")).unwrap()
    }

    /// The squared point–box distance minimised over the segment by golden-section
    /// search (the function is convex): an independent reference.
    fn golden(a: &Vector3<Real>, b: &Vector3<Real>, half: &Vector3<Real>) -> Real {
        let f = |t: Real| ((a + (b - a) * t).abs() - half).sup(&Vector3::zeros()).norm_squared();
        let g = (5f64.sqrt() - 1.0) / 2.0;
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..200 {
            let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
            if f(x1) <= f(x2) {
                hi = x2;
            } else {
                lo = x1;
            }
        }
        f((lo + hi) / 2.0).min(f(0.0)).min(f(1.0))
    }

    #[test]
    fn the_segment_box_distance_is_the_minimum_along_the_segment() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        for _ in 0..20_000 {
            let half = Vector3::from_fn(|_, _| rng.random_range(0.01..0.6));
            let a = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let b = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let got = segment_box_squared(&a, &b, &half).sqrt();
            let want = golden(&a, &b, &half).sqrt();
            assert!((got - want).abs() < 1e-9, "{a:?} {b:?} {half:?}: {got} vs {want}");
        }
        // By hand, about the cube of half side 0.5: a segment along x at height 1.5
        // is 1 m from its top face.
        let half = Vector3::new(0.5, 0.5, 0.5);
        let d = segment_box_squared(&Vector3::new(-2.0, 0.0, 1.5), &Vector3::new(2.0, 0.0, 1.5), &half);
        assert!((d - 1.0).abs() < 1e-15, "{d}");
        // A segment through the box: distance 0.
        let d = segment_box_squared(&Vector3::new(-2.0, 0.1, 0.0), &Vector3::new(2.0, -0.1, 0.2), &half);
        assert_eq!(d, 0.0);
        // A diagonal past an edge: (1, 1, 0) direction offset from the edge at
        // (0.5, 0.5, z): the closest point of the line x + y = 2 to the edge is at
        // distance (2 − 1)/√2.
        let d = segment_box_squared(&Vector3::new(2.0, 0.0, 0.0), &Vector3::new(0.0, 2.0, 0.0), &half);
        assert!((d.sqrt() - 1.0 / 2f64.sqrt()).abs() < 1e-15, "{d}");
    }

    #[test]
    fn a_segment_meets_the_box_where_its_distance_is_zero() {
        // Against the golden-section distance: met means no distance, a distance
        // above rounding means not met; both cases occur often.
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(12);
        let (mut met, mut apart) = (0, 0);
        for k in 0..20_000 {
            let half = Vector3::from_fn(|_, _| rng.random_range(0.01..0.6));
            let a = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let mut b = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
            if k % 4 == 0 {
                // Parallel to a face: one coordinate shared.
                b[k % 3] = a[k % 3];
            }
            let d2 = golden(&a, &b, &half);
            if segment_meets_box(&a, &b, &half) {
                met += 1;
                assert!(d2 <= 1e-18, "{a:?} {b:?} {half:?}: met at {d2}");
            } else {
                apart += 1;
                assert!(d2 > 0.0, "{a:?} {b:?} {half:?}: not met at {d2}");
            }
        }
        assert!(met > 2000 && apart > 2000, "{met} met, {apart} apart");
        // By hand: through the unit cube's centre; past its corner.
        let half = Vector3::new(0.5, 0.5, 0.5);
        assert!(segment_meets_box(
            &Vector3::new(-2.0, 0.0, 0.0),
            &Vector3::new(2.0, 0.1, 0.1),
            &half
        ));
        assert!(!segment_meets_box(
            &Vector3::new(0.0, 2.0, 0.0),
            &Vector3::new(2.0, 0.0, 0.0),
            &half
        ));
        assert!(!segment_meets_box(
            &Vector3::new(-2.0, 0.0, 0.0),
            &Vector3::new(-0.6, 0.0, 0.0),
            &half
        ));
    }

    #[test]
    fn the_capsule_box_shortcut_agrees_with_the_exact_distance() {
        // Random capsules around a flat box (a table top) and a cube, margins 0 and
        // 2 cm: every decided case must be the exact distance's answer.
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let table = "[[obstacles]]\nkind = \"box\"\nsize = [1.2, 1.2, 0.05]\nxyz = [0.3, 0, -0.025]\n";
        let cube = "[[obstacles]]\nkind = \"box\"\nsize = [0.2, 0.3, 0.3]\nxyz = [0.45, 0.3, 0.15]\nzyx = [30, 10, 5]\nmargin = 0.02\n";
        let mut decided = 0;
        for text in [table, cube] {
            let o = scene(text).obstacles()[0].clone();
            for _ in 0..20_000 {
                let shape = Shape::capsule(rng.random_range(0.01..0.1), rng.random_range(0.0..0.5)).unwrap();
                let xyz = Translation3::new(
                    rng.random_range(-0.5..1.1),
                    rng.random_range(-0.8..0.8),
                    rng.random_range(-0.3..0.6),
                );
                let [a, b, c]: [f64; 3] = std::array::from_fn(|_| rng.random_range(-3.2..3.2));
                let pose = Pose::from_parts(xyz, crate::math::euler_zyx(a, b, c));
                let exact =
                    crate::collision::distance::gap_until(&shape, &pose, &o.shape, &o.pose, o.margin) - o.margin;
                if let Some(contact) = capsule_box_contact(&shape, &pose, &o) {
                    decided += 1;
                    assert_eq!(contact, exact <= 1e-12, "{shape:?} at {pose:?}: exact gap {exact}");
                }
            }
        }
        // The shortcut decides most cases (else it would not pay); with the closed
        // form, all but those within the band.
        assert!(decided > 30_000, "decided {decided}");
        assert!(decided >= 39_990, "decided {decided}");
    }

    #[test]
    fn near_contact_the_closed_form_leaves_the_decision_to_gjk() {
        // A capsule of radius 0.5 across the edge x = y = 0.5 of a 1 m cube, its
        // axis along (−1, 1, 0)/√2 at 0.5 m + δ from the edge: its ends, slabs and
        // midpoint cannot decide, the closed form does unless |δ| is within the band.
        let o = scene("[[obstacles]]\nkind = \"box\"\nsize = [1, 1, 1]\n").obstacles()[0].clone();
        let shape = Shape::capsule(0.5, 1.0).unwrap();
        let out = Vector3::new(1.0, 1.0, 0.0) / 2f64.sqrt();
        let along = nalgebra::Rotation3::rotation_between(&Vector3::z(), &Vector3::new(-1.0, 1.0, 0.0)).unwrap();
        let at = |dz: Real| {
            let c = Vector3::new(0.5, 0.5, 0.0) + out * (0.5 + dz);
            Pose::from_parts(Translation3::from(c), along)
        };
        assert_eq!(capsule_box_contact(&shape, &at(1e-6), &o), Some(false));
        assert_eq!(capsule_box_contact(&shape, &at(-1e-6), &o), Some(true));
        assert_eq!(capsule_box_contact(&shape, &at(1e-10), &o), None);
        assert_eq!(capsule_box_contact(&shape, &at(-1e-10), &o), None);
    }

    #[test]
    fn the_capsule_half_space_shortcut_agrees_with_the_exact_distance() {
        // Random capsules about a floor and a tilted wall with a 2 cm margin.
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
        let floor = "[[obstacles]]\nkind = \"half-space\"\n";
        let wall = "[[obstacles]]\nkind = \"half-space\"\nxyz = [0.2, 0.1, 0]\nzyx = [20, 70, 10]\nmargin = 0.02\n";
        let (mut decided, mut touching) = (0, 0);
        for text in [floor, wall] {
            let o = scene(text).obstacles()[0].clone();
            for _ in 0..20_000 {
                let shape = Shape::capsule(rng.random_range(0.01..0.1), rng.random_range(0.0..0.5)).unwrap();
                let xyz = Translation3::from(Vector3::from_fn(|_, _| rng.random_range(-0.6..0.6)));
                let [a, b, c]: [f64; 3] = std::array::from_fn(|_| rng.random_range(-3.2..3.2));
                let pose = Pose::from_parts(xyz, crate::math::euler_zyx(a, b, c));
                let exact =
                    crate::collision::distance::gap_until(&shape, &pose, &o.shape, &o.pose, o.margin) - o.margin;
                if let Some(contact) = obstacle_contact(&shape, &pose, &o) {
                    decided += 1;
                    touching += usize::from(contact);
                    assert_eq!(contact, exact <= 0.0, "{shape:?} at {pose:?}: exact gap {exact}");
                }
            }
        }
        assert!(decided >= 39_990, "decided {decided}");
        // Both answers are exercised.
        assert!(
            touching > 5_000 && decided - touching > 5_000,
            "{touching} of {decided}"
        );
        // By hand: a capsule (radius 0.05, half length 0.2) lying 0.05 m + 1 µm
        // above the floor is clear; tilted 90° to stand on its end at the same
        // height, its lower cap reaches 0.2 m below the floor.
        let o = scene(floor).obstacles()[0].clone();
        let shape = Shape::capsule(0.05, 0.2).unwrap();
        let lying = crate::math::euler_zyx(0.0, std::f64::consts::FRAC_PI_2, 0.0);
        let at = |r| Pose::from_parts(Translation3::new(0.0, 0.0, 0.050001), r);
        assert_eq!(obstacle_contact(&shape, &at(lying), &o), Some(false));
        assert_eq!(obstacle_contact(&shape, &at(Default::default()), &o), Some(true));
    }
}
