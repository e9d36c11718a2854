//! A robot's collision geometry: shapes fixed to the frames of its chain, validated
//! once into [`RobotGeometry`], and the per-thread [`Scratch`] that places them at a
//! configuration without allocating.
//!
//! Frames: frame 0 is the robot's base (`world_from_base`, after `[base]`), frame
//! `i + 1` is joint `i`'s frame after its motion (the frame the URDF link below
//! joint `i` is drawn in, and the DH frame of link `i + 1`), frame `dof + 1` is
//! the tool. Joints are those of the robot as first loaded: a locked model is
//! placed through [`Scratch::place`], which puts its locks' values back.

use super::shape::Shape;
use crate::math::{Pose, Real, Vector3};
use crate::model::Model;
use nalgebra::Point3;

/// One shape fixed to a link: `frame_from_shape`.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The shape in its own frame.
    pub shape: Shape,
    /// `link_frame_from_shape`.
    pub pose: Pose,
}

/// A link (rigid body) of the robot with its shapes, as given to [`RobotGeometry::new`].
#[derive(Debug, Clone)]
pub struct LinkSpec {
    /// The link's name (a URDF link, or `link N` for DH files).
    pub name: String,
    /// The frame it moves with (see the module docs).
    pub frame: usize,
    /// Its shapes in that frame (empty for a geometry-less link).
    pub bodies: Vec<Body>,
    /// The link it hangs from (index into the same list), `None` for the root.
    pub parent: Option<usize>,
}

/// Why a geometry was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A link names a frame the model does not have.
    #[error("link `{link}`: frame {frame} is not a frame of the robot (it has {frames})")]
    Frame {
        /// The link.
        link: String,
        /// The frame asked for.
        frame: usize,
        /// Number of frames (dof + 2).
        frames: usize,
    },
    /// A parent index out of range or not before its child.
    #[error("link `{0}`: its parent must be listed before it")]
    Parent(String),
    /// A half-space on a robot link.
    #[error("link `{0}`: a half-space cannot be part of a robot")]
    HalfSpace(String),
    /// The model is locked: geometry is built on the robot as first loaded.
    #[error("collision geometry is built on the robot as loaded, not a locked model")]
    Locked,
}

/// A link that has shapes.
#[derive(Debug, Clone)]
pub struct Link {
    name: String,
    frame: usize,
    bodies: Vec<Body>,
    /// Broad-phase sphere: centre in the link frame, radius (m).
    center: Vector3<Real>,
    radius: Real,
}

impl Link {
    /// The link's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The frame it moves with.
    pub fn frame(&self) -> usize {
        self.frame
    }
    /// Its shapes.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// Its bounding sphere (centre in the link frame, radius in m).
    pub fn bound(&self) -> (Vector3<Real>, Real) {
        (self.center, self.radius)
    }
}

/// The immutable collision geometry of one robot: links with shapes, and which
/// pairs of them are adjacent (joined directly or through geometry-less links).
#[derive(Debug, Clone)]
pub struct RobotGeometry {
    model: Model,
    links: Vec<Link>,
    adjacent: Vec<(usize, usize)>,
    /// Offset of each link's first body in [`Scratch`]'s flat pose list.
    body_start: Vec<usize>,
}

/// A sphere holding every body of a link (centre in the link frame).
fn link_bound(bodies: &[Body]) -> (Vector3<Real>, Real) {
    let spheres: Vec<(Vector3<Real>, Real)> = bodies
        .iter()
        .map(|b| {
            let (c, r) = b.shape.bounding_sphere();
            ((b.pose * Point3::from(c)).coords, r)
        })
        .collect();
    let (mut lo, mut hi) = (spheres[0].0, spheres[0].0);
    for (c, _) in &spheres {
        lo = lo.inf(c);
        hi = hi.sup(c);
    }
    let center = (lo + hi) / 2.0;
    let radius = spheres
        .iter()
        .map(|(c, r)| (c - center).norm() + r)
        .fold(0.0, Real::max);
    (center, radius)
}

impl RobotGeometry {
    /// Validates `links` against `model` (the robot as loaded, unlocked) and keeps
    /// the links that have shapes.
    pub fn new(model: &Model, links: Vec<LinkSpec>) -> Result<RobotGeometry, GeometryError> {
        if !model.locks().is_empty() {
            return Err(GeometryError::Locked);
        }
        let frames = model.dof() + 2;
        for (i, l) in links.iter().enumerate() {
            if l.frame >= frames {
                return Err(GeometryError::Frame {
                    link: l.name.clone(),
                    frame: l.frame,
                    frames,
                });
            }
            if l.parent.is_some_and(|p| p >= i) {
                return Err(GeometryError::Parent(l.name.clone()));
            }
            if l.bodies.iter().any(|b| matches!(b.shape, Shape::HalfSpace)) {
                return Err(GeometryError::HalfSpace(l.name.clone()));
            }
        }
        let adjacent_all = adjacency(&links);
        let mut index = vec![usize::MAX; links.len()];
        let mut kept = Vec::new();
        for (i, l) in links.into_iter().enumerate() {
            if !l.bodies.is_empty() {
                index[i] = kept.len();
                let (center, radius) = link_bound(&l.bodies);
                kept.push(Link {
                    name: l.name,
                    frame: l.frame,
                    bodies: l.bodies,
                    center,
                    radius,
                });
            }
        }
        let adjacent = adjacent_all.into_iter().map(|(a, b)| (index[a], index[b])).collect();
        let mut body_start = Vec::with_capacity(kept.len() + 1);
        let mut total = 0;
        for l in &kept {
            body_start.push(total);
            total += l.bodies.len();
        }
        body_start.push(total);
        Ok(RobotGeometry {
            model: model.clone(),
            links: kept,
            adjacent,
            body_start,
        })
    }

    /// The robot as loaded that the frames refer to.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// The links with shapes.
    pub fn links(&self) -> &[Link] {
        &self.links
    }
    /// Pairs of links (indices into [`RobotGeometry::links`], `a < b`) joined by a
    /// joint directly or through links without geometry.
    pub fn adjacent(&self) -> &[(usize, usize)] {
        &self.adjacent
    }
    /// The bodies of every link, flat, with the start of each link's.
    fn body_range(&self, link: usize) -> std::ops::Range<usize> {
        self.body_start[link]..self.body_start[link + 1]
    }
}

/// Pairs (a < b) of geometry-carrying links joined by a path whose inner links
/// carry no geometry (MoveIt's adjacency).
fn adjacency(links: &[LinkSpec]) -> Vec<(usize, usize)> {
    let n = links.len();
    let mut neighbours = vec![Vec::new(); n];
    for (i, l) in links.iter().enumerate() {
        if let Some(p) = l.parent {
            neighbours[i].push(p);
            neighbours[p].push(i);
        }
    }
    let mut pairs = Vec::new();
    for start in (0..n).filter(|&i| !links[i].bodies.is_empty()) {
        let mut seen = vec![false; n];
        seen[start] = true;
        let mut stack = neighbours[start].clone();
        while let Some(v) = stack.pop() {
            if std::mem::replace(&mut seen[v], true) {
                continue;
            }
            if links[v].bodies.is_empty() {
                stack.extend(neighbours[v].iter().copied().filter(|&w| !seen[w]));
            } else if start < v {
                pairs.push((start, v));
            }
        }
    }
    pairs.sort_unstable();
    pairs
}

/// Per-thread scratch: the robot's frames, every body's world pose and every link's
/// world bounding sphere at the last [`Scratch::place`].
#[derive(Debug, Clone)]
pub struct Scratch {
    q: Vec<Real>,
    kinematics: crate::kinematics::Data,
    frames: Vec<Pose>,
    poses: Vec<Pose>,
    spheres: Vec<(Vector3<Real>, Real)>,
    /// Lazy placement ([`Scratch::begin`]): `frames[..frames_ok]` hold `q`'s frames.
    frames_ok: usize,
    /// Per link: its sphere, its body poses are those of `q`.
    sphere_ok: Vec<bool>,
    bodies_ok: Vec<bool>,
    /// Per pair of bodies (`a · bodies + b`), the separating direction GJK last
    /// found, in body `a`'s frame (zero: none yet): [`Scratch::links_touch`] tries
    /// it first. Empty above [`MAX_CACHED_BODIES`] bodies.
    separating: Vec<Vector3<Real>>,
}

/// Most bodies for which [`Scratch`] keeps a separating direction per body pair
/// (64² directions, 96 KiB).
const MAX_CACHED_BODIES: usize = 64;

/// The number of body pairs [`Scratch`] keeps a separating direction for.
fn cached_pairs(geometry: &RobotGeometry) -> usize {
    let bodies = *geometry.body_start.last().unwrap_or(&0);
    if bodies <= MAX_CACHED_BODIES {
        bodies * bodies
    } else {
        0
    }
}

impl Scratch {
    /// Scratch sized for `geometry`.
    pub fn new(geometry: &RobotGeometry) -> Scratch {
        Scratch {
            q: vec![0.0; geometry.model.dof()],
            kinematics: crate::kinematics::Data::new(&geometry.model),
            frames: vec![Pose::identity(); geometry.model.dof() + 2],
            poses: vec![Pose::identity(); *geometry.body_start.last().unwrap_or(&0)],
            spheres: vec![(Vector3::zeros(), 0.0); geometry.links.len()],
            frames_ok: 0,
            sphere_ok: vec![false; geometry.links.len()],
            bodies_ok: vec![false; geometry.links.len()],
            separating: vec![Vector3::zeros(); cached_pairs(geometry)],
        }
    }

    /// Starts a lazy placement at `q` (a configuration of `model`, as in
    /// [`Scratch::place`]): nothing is computed until asked for
    /// ([`Scratch::place_sphere`], [`Scratch::place_bodies`]), and the frames of a
    /// leading run of joints whose values are bit for bit those of the last
    /// placement are kept. Frames come from the same joint steps as
    /// [`Scratch::place`]'s FK, so every value is bit-identical to its.
    pub(super) fn begin(&mut self, geometry: &RobotGeometry, model: &Model, q: &[Real]) {
        assert_eq!(q.len(), model.dof(), "joint vector length");
        let mut ok = self.frames_ok;
        let mut set = |i: usize, v: Real, ok: &mut usize| {
            if self.q[i].to_bits() != v.to_bits() {
                self.q[i] = v;
                // Frame i + 1 is the first to depend on joint i.
                *ok = (*ok).min(i + 1);
            }
        };
        for (j, &v) in model.joints().iter().zip(q) {
            set(j.source_index, v, &mut ok);
        }
        for lock in model.locks() {
            set(lock.source_index(), lock.value(), &mut ok);
        }
        self.frames_ok = ok;
        let n = geometry.links.len();
        for li in 0..n {
            let fresh = geometry.links[li].frame < ok;
            self.sphere_ok[li] &= fresh;
            self.bodies_ok[li] &= fresh;
        }
    }

    /// Computes frames up to `frame` (inclusive) of the lazy placement.
    #[inline]
    fn frame_upto(&mut self, geometry: &RobotGeometry, frame: usize) {
        let source = &geometry.model;
        let dof = source.dof();
        while self.frames_ok <= frame {
            let f = self.frames_ok;
            self.frames[f] = if f == 0 {
                *source.base()
            } else if f <= dof {
                let mut x = self.frames[f - 1];
                crate::kinematics::joint_step(&mut x, &source.joints()[f - 1], self.q[f - 1]);
                x
            } else {
                self.frames[dof] * source.tool()
            };
            self.frames_ok += 1;
        }
    }

    /// Link `li`'s world bounding sphere in the lazy placement (see [`Scratch::sphere`]).
    #[inline]
    pub(super) fn place_sphere(&mut self, geometry: &RobotGeometry, li: usize) {
        if self.sphere_ok[li] {
            return;
        }
        let link = &geometry.links[li];
        self.frame_upto(geometry, link.frame);
        let f = &self.frames[link.frame];
        self.spheres[li] = ((f * Point3::from(link.center)).coords, link.radius);
        self.sphere_ok[li] = true;
    }

    /// Link `li`'s body poses in the lazy placement (see [`Scratch::body_pose`]).
    #[inline]
    pub(super) fn place_bodies(&mut self, geometry: &RobotGeometry, li: usize) {
        if self.bodies_ok[li] {
            return;
        }
        let link = &geometry.links[li];
        self.frame_upto(geometry, link.frame);
        let f = self.frames[link.frame];
        for (slot, body) in self.poses[geometry.body_range(li)].iter_mut().zip(&link.bodies) {
            *slot = f * body.pose;
        }
        self.bodies_ok[li] = true;
    }

    /// Places the geometry at `q`, a configuration of `model`: the robot as loaded or
    /// a locked model of it (its locks supply the missing joints).
    ///
    /// # Panics
    /// If `q.len() != model.dof()` or `model` is not `geometry`'s robot (locked or not).
    pub fn place(&mut self, geometry: &RobotGeometry, model: &Model, q: &[Real]) {
        assert_eq!(q.len(), model.dof(), "joint vector length");
        for (j, &v) in model.joints().iter().zip(q) {
            self.q[j.source_index] = v;
        }
        for lock in model.locks() {
            self.q[lock.source_index()] = lock.value();
        }
        let source = &geometry.model;
        let tool = crate::kinematics::forward_kinematics(source, &mut self.kinematics, &self.q);
        self.frames[0] = *source.base();
        self.frames[1..=source.dof()].copy_from_slice(&self.kinematics.joint_frames);
        self.frames[source.dof() + 1] = tool;
        for (li, link) in geometry.links.iter().enumerate() {
            let f = self.frames[link.frame];
            for (slot, body) in self.poses[geometry.body_range(li)].iter_mut().zip(&link.bodies) {
                *slot = f * body.pose;
            }
            self.spheres[li] = ((f * Point3::from(link.center)).coords, link.radius);
        }
        self.frames_ok = self.frames.len();
        self.sphere_ok.fill(true);
        self.bodies_ok.fill(true);
    }

    /// The world pose of body `body` of link `link` at the last [`Scratch::place`].
    pub fn body_pose(&self, geometry: &RobotGeometry, link: usize, body: usize) -> &Pose {
        &self.poses[geometry.body_range(link).start + body]
    }

    /// `link`'s bodies with their world poses at the last [`Scratch::place`].
    pub(super) fn placed_bodies<'s>(
        &'s self,
        geometry: &'s RobotGeometry,
        link: usize,
    ) -> impl Iterator<Item = (&'s Body, &'s Pose)> {
        geometry.links[link]
            .bodies
            .iter()
            .zip(&self.poses[geometry.body_range(link)])
    }

    /// World bounding sphere of `link` at the last place: centre, radius (m).
    pub fn sphere(&self, link: usize) -> (Vector3<Real>, Real) {
        self.spheres[link]
    }

    /// World frames at the last place (see the module docs for the numbering).
    pub fn frames(&self) -> &[Pose] {
        &self.frames
    }

    /// The smallest gap (m) between the bodies of links `a` and `b` at the last
    /// place: their distance, ≤ 0 when they touch (see [`super::signed_gap`]).
    pub fn link_gap(&self, geometry: &RobotGeometry, a: usize, b: usize) -> Real {
        self.link_gap_until(geometry, a, b, Real::INFINITY)
    }

    /// [`Scratch::link_gap`], exact up to `stop_above` (above it a lower bound that
    /// exceeds it): enough for a yes/no test (`stop_above = 0`) or a running minimum.
    pub fn link_gap_until(&self, geometry: &RobotGeometry, a: usize, b: usize, stop_above: Real) -> Real {
        let mut best = Real::INFINITY;
        let (la, lb) = (&geometry.links[a], &geometry.links[b]);
        for (ba, pa) in la.bodies.iter().zip(&self.poses[geometry.body_range(a)]) {
            for (bb, pb) in lb.bodies.iter().zip(&self.poses[geometry.body_range(b)]) {
                best = best.min(super::distance::gap_until(
                    &ba.shape,
                    pa,
                    &bb.shape,
                    pb,
                    best.min(stop_above),
                ));
            }
        }
        best
    }

    /// Whether links `a` and `b` (their bodies placed) touch: the same answer as
    /// `link_gap_until(geometry, a, b, 0.0) <= 0.0`, with less work. A GJK pair is
    /// first tried along the separating direction found for it last time (it
    /// mostly still separates the next IK branch or attitude); only when that
    /// direction proves nothing does GJK run, from its usual start, and its new
    /// direction is kept.
    pub fn links_touch(&mut self, geometry: &RobotGeometry, a: usize, b: usize) -> bool {
        let (ra, rb) = (geometry.body_range(a), geometry.body_range(b));
        let bodies = *geometry.body_start.last().unwrap_or(&0);
        let (la, lb) = (&geometry.links[a], &geometry.links[b]);
        for (ia, ba) in ra.clone().zip(&la.bodies) {
            for (ib, bb) in rb.clone().zip(&lb.bodies) {
                let (pa, pb) = (self.poses[ia], self.poses[ib]);
                let slot = ia * bodies + ib;
                if slot >= self.separating.len() || !super::distance::by_gjk(&ba.shape, &bb.shape) {
                    if super::distance::gap_until(&ba.shape, &pa, &bb.shape, &pb, 0.0) <= 0.0 {
                        return true;
                    }
                    continue;
                }
                // As `gap_until` asks GJK: the cores' distance against the radii.
                let radii = ba.shape.radius() + bb.shape.radius();
                let n = pa.rotation * self.separating[slot];
                if super::gjk::apart_along(&ba.shape, &pa, &bb.shape, &pb, &n, radii) {
                    continue;
                }
                let (d, v) = super::gjk::core_distance_dir(&ba.shape, &pa, &bb.shape, &pb, radii);
                if d - radii <= 0.0 {
                    return true;
                }
                self.separating[slot] = pa.rotation.inverse() * v;
            }
        }
        false
    }

    /// The gap between the bounding spheres of links `a` and `b`: a lower bound of
    /// [`Scratch::link_gap`] when positive.
    #[inline]
    pub fn sphere_gap(&self, a: usize, b: usize) -> Real {
        let (ca, ra) = self.spheres[a];
        let (cb, rb) = self.spheres[b];
        (ca - cb).norm() - ra - rb
    }
}
