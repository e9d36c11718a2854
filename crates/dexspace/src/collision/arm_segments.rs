//! [`super::ArmCheck`]'s test on the capsules' segment ends in each obstacle's
//! frame, for arms whose links of frames 2 and 3 are capsules and whose scene is
//! boxes and half-spaces (ur5-collision in its cell or over a floor).
//!
//! The posed test builds frames 2 and 3, each link's bounding sphere and body
//! poses, then moves each capsule into the obstacle's frame (about 1 300
//! instructions a test in the cell). Here the part fixed by θ1,
//! `obstacle_from_world · first · R(h1, θ1) · origin₂`, is one pose per obstacle,
//! kept while θ1's turn repeats (the candidates of a θ1 branch come together),
//! and a candidate only turns its capsules' ends (constant in the link frames) by
//! θ2 (and θ3) and applies that pose: the same placement as the posed test's up to
//! rounding, tested against the same shrunk margins.

use super::scene::Obstacle;
use super::shape::Shape;
use super::shortcut::{DECIDED_BAND, segment_box_squared, segment_meets_box};
use crate::kinematics::turn_frame;
use crate::math::{Pose, Real, Vector3};
use nalgebra::Point3;

/// Obstacles the segment test takes at most (its per-thread poses are an array).
pub(crate) const MAX_SEGMENT_OBSTACLES: usize = 8;

/// An obstacle as the segment test sees it: its kind and its margin (shrunk).
#[derive(Debug, Clone, Copy)]
enum Solid {
    /// A box `|x_i| ≤ half_i` in its frame.
    Cuboid { half: Vector3<Real>, margin: Real },
    /// The half-space below its frame's `z = 0`.
    HalfSpace { margin: Real },
}

/// One capsule of a link of frame 2 or 3: its segment's ends in the link frame.
#[derive(Debug, Clone)]
struct Segment {
    /// The link's frame is 3 (else 2).
    forearm: bool,
    ends: [Vector3<Real>; 2],
    radius: Real,
    /// The obstacles it is checked against (indices into the scene).
    obstacles: Vec<usize>,
}

/// The capsules of frames 2 and 3 and the scene, prepared for the segment test.
#[derive(Debug, Clone)]
pub(crate) struct Segments {
    /// Per obstacle, `obstacle_from_world · first`.
    pre: Vec<Pose>,
    solids: Vec<Solid>,
    segments: Vec<Segment>,
}

/// The per-thread part: the θ1-fixed poses of the last θ1 turn.
#[derive(Debug, Clone, Copy)]
pub struct SegmentScratch {
    /// The bits of `[cos θ1, sin θ1]` the poses are for (`None`: none yet).
    key: Option<[u64; 2]>,
    local: [Pose; MAX_SEGMENT_OBSTACLES],
}

impl Default for SegmentScratch {
    fn default() -> SegmentScratch {
        SegmentScratch {
            key: None,
            local: [Pose::identity(); MAX_SEGMENT_OBSTACLES],
        }
    }
}

/// The links the arm test checks: (link, its frame: 2 or 3, obstacles checked).
pub(crate) type ArmLinks = [(usize, usize, Vec<usize>)];

impl Segments {
    /// The segment test for `links` of `checker`'s geometry, frame 1 before joint
    /// 1's motion at `first`, against `obstacles` (the scene's, margins shrunk);
    /// `None` unless every body of those links is a capsule and there are at most
    /// [`MAX_SEGMENT_OBSTACLES`] obstacles, each a box or a half-space.
    pub(crate) fn new(
        checker: &super::Checker,
        links: &ArmLinks,
        first: &Pose,
        obstacles: &[Obstacle],
    ) -> Option<Segments> {
        if obstacles.len() > MAX_SEGMENT_OBSTACLES {
            return None;
        }
        let solids = obstacles
            .iter()
            .map(|o| match o.shape {
                Shape::Cuboid { half } => Some(Solid::Cuboid { half, margin: o.margin }),
                Shape::HalfSpace => Some(Solid::HalfSpace { margin: o.margin }),
                _ => None,
            })
            .collect::<Option<Vec<Solid>>>()?;
        let g = checker.geometry().links();
        let mut segments = Vec::new();
        for (li, frame, checked) in links {
            for body in g[*li].bodies() {
                let Shape::Capsule { radius, half_length } = body.shape else {
                    return None;
                };
                let end = |z: Real| (body.pose * Point3::new(0.0, 0.0, z)).coords;
                segments.push(Segment {
                    forearm: *frame == 3,
                    ends: [end(half_length), end(-half_length)],
                    radius,
                    obstacles: checked.clone(),
                });
            }
        }
        let pre = obstacles.iter().map(|o| o.pose.inverse() * first).collect();
        Some(Segments { pre, solids, segments })
    }

    /// Whether a capsule touches an obstacle (its margin shrunk), frame 1 after
    /// `origin₂` being `F · R(h1, θ1) · origin₂` and the turns `cs` as in
    /// [`super::ArmCheck::blocks`]; `axes` and `origin3` are the arm test's.
    #[inline]
    pub(crate) fn blocks(
        &self,
        scratch: &mut SegmentScratch,
        (axes, origin2, origin3): (&[Vector3<Real>; 3], &Pose, &Pose),
        cs: [[Real; 2]; 3],
    ) -> bool {
        let [c1, s1] = cs[0];
        let key = [c1.to_bits(), s1.to_bits()];
        if scratch.key != Some(key) {
            for (slot, pre) in scratch.local.iter_mut().zip(&self.pre) {
                let mut f = *pre;
                turn_frame(&mut f, &axes[0], s1, c1);
                *slot = f * origin2;
            }
            scratch.key = Some(key);
        }
        let [[c2, s2], [c3, s3]] = [cs[1], cs[2]];
        // Frame 2's capsules come first (`links` lists them first), as the posed
        // test orders its links.
        for seg in &self.segments {
            let end = |e: &Vector3<Real>| shoulder_point(seg.forearm, (axes, origin3), [c2, s2, c3, s3], e);
            let ends = [end(&seg.ends[0]), end(&seg.ends[1])];
            if seg
                .obstacles
                .iter()
                .any(|&oi| self.touches(seg, &scratch.local[oi], oi, &ends))
            {
                return true;
            }
        }
        false
    }

    /// Whether `seg` with `ends` (in the frame after origin₂) touches obstacle `oi`
    /// whose pose from that frame is `local`; `false` where the shortcut leaves it
    /// to the exact distance (not testing only forgoes a skip).
    #[inline(always)]
    fn touches(&self, seg: &Segment, local: &Pose, oi: usize, ends: &[Vector3<Real>; 2]) -> bool {
        let a = (local * Point3::from(ends[0])).coords;
        let b = (local * Point3::from(ends[1])).coords;
        match self.solids[oi] {
            Solid::Cuboid { half, margin } => segment_meets_reach(&a, &b, &half, seg.radius + margin),
            Solid::HalfSpace { margin } => a.z.min(b.z) - seg.radius - margin < -DECIDED_BAND,
        }
    }
}

/// Whether segment `a b` comes within `reach` of the box `|x_i| ≤ half_i` (all in
/// the box's frame), decided as [`super::shortcut::capsule_box_contact`] decides a
/// contact (an end within reach, the segment through the box, the exact distance
/// below the reach by more than [`DECIDED_BAND`]), `false` elsewhere; a segment
/// beyond reach of one of the box's slabs is apart, tested first (cheap, and most
/// pairs the arm test meets are apart there or blocked at an end). Scalar, without
/// NaN-aware `min`/`max` (the ends are finite).
#[inline(always)]
fn segment_meets_reach(a: &Vector3<Real>, b: &Vector3<Real>, half: &Vector3<Real>, reach: Real) -> bool {
    for i in 0..3 {
        let (lo, hi) = if a[i] < b[i] { (a[i], b[i]) } else { (b[i], a[i]) };
        if lo - half[i] > reach || -half[i] - hi > reach {
            return false;
        }
    }
    let outside = |x: Real, h: Real| {
        let e = x.abs() - h;
        if e > 0.0 { e * e } else { 0.0 }
    };
    let to_box2 = |p: &Vector3<Real>| outside(p.x, half.x) + outside(p.y, half.y) + outside(p.z, half.z);
    let r2 = reach * reach;
    if to_box2(a) <= r2 || to_box2(b) <= r2 {
        return true;
    }
    if reach <= 2.0 * DECIDED_BAND {
        return false;
    }
    segment_meets_box(a, b, half) || segment_box_squared(a, b, half) <= (reach - DECIDED_BAND).powi(2)
}

/// A capsule's end `e` (in its link frame: 3 if `forearm`, else 2) in the frame
/// after origin₂, the obstacles' poses taking it on: `R(h2, θ2) · e`, or
/// `R(h2, θ2) · origin₃ · R(h3, θ3) · e`.
#[inline(always)]
fn shoulder_point(
    forearm: bool,
    (axes, origin3): (&[Vector3<Real>; 3], &Pose),
    [c2, s2, c3, s3]: [Real; 4],
    e: &Vector3<Real>,
) -> Vector3<Real> {
    let e = if forearm {
        (origin3 * Point3::from(turn_vector(&axes[2], c3, s3, e))).coords
    } else {
        *e
    };
    turn_vector(&axes[1], c2, s2, &e)
}

/// `R(axis, θ) · v` for `(cos θ, sin θ) = (c, s)` and a unit `axis`: the rotation
/// [`turn_frame`] applies, on a vector.
#[inline(always)]
fn turn_vector(axis: &Vector3<Real>, c: Real, s: Real, v: &Vector3<Real>) -> Vector3<Real> {
    if axis.x == 0.0 && axis.y == 0.0 && axis.z == 1.0 {
        Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
    } else {
        v * c + axis.cross(v) * s + axis * (axis.dot(v) * (1.0 - c))
    }
}
