//! Joint-axis geometry of a 6R chain and its classification into a
//! decomposition the analytic solver knows.
//!
//! The chain is written in product-of-exponentials form at the zero motion
//! (every joint at `θ_i = q_i + offset_i = 0`), world frame:
//! `world_from_tool(θ) = e^{[ξ1]θ1} ⋯ e^{[ξ6]θ6} · M0`, where joint `i` turns about
//! the line through `point[i]` along the unit `axis[i]`. The relation of two
//! *consecutive* axes (parallel, intersecting, and where) is fixed by the link
//! between them, so reading it at the zero motion holds for every joint value;
//! the classifier only uses such relations (three consecutive axes are
//! concurrent when the two consecutive intersection points coincide). Axes
//! further apart, e.g. 1 and 3 of a Panda at θ2 = 0, may look parallel at the
//! zero motion and not elsewhere.

use crate::math::{Matrix3, Pose, Real, Vector3};
use crate::model::{JointKind, Model};
use std::fmt;

/// `|a × b|` below which two unit axes count as parallel.
pub const PARALLEL_TOLERANCE: Real = 1e-9;
/// Distance (m) below which two lines count as intersecting, relative to the
/// chain's size (the sum of its link lengths, at least 1 m).
pub const INTERSECT_TOLERANCE: Real = 1e-9;

/// The joint lines and the zero-motion tool pose of a 6R chain (world frame).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainGeometry {
    /// Unit joint axes at the zero motion.
    pub axis: [Vector3<Real>; 6],
    /// A point on each joint axis (m).
    pub point: [Vector3<Real>; 6],
    /// `world_from_tool` at the zero motion.
    pub tool: Pose,
    /// Length scale of the chain (m): the sum of the distances between
    /// consecutive points, at least 1.
    pub scale: Real,
}

impl ChainGeometry {
    /// The geometry of `model`, or `None` unless it has exactly six revolute joints.
    pub fn from_model(model: &Model) -> Option<ChainGeometry> {
        if model.dof() != 6 || model.joints().iter().any(|j| j.kind != JointKind::Revolute) {
            return None;
        }
        let mut frame = *model.base();
        let mut axis = [Vector3::zeros(); 6];
        let mut point = [Vector3::zeros(); 6];
        for (i, j) in model.joints().iter().enumerate() {
            frame *= j.origin;
            axis[i] = (frame.rotation * j.axis.into_inner()).normalize();
            point[i] = frame.translation.vector;
        }
        let tool = frame * model.tool();
        Some(ChainGeometry::new(axis, point, tool))
    }

    fn new(axis: [Vector3<Real>; 6], point: [Vector3<Real>; 6], tool: Pose) -> ChainGeometry {
        let mut scale: Real = tool.translation.vector.metric_distance(&point[5]) + point[0].norm();
        for i in 0..5 {
            scale += point[i + 1].metric_distance(&point[i]);
        }
        ChainGeometry {
            axis,
            point,
            tool,
            scale: scale.max(1.0),
        }
    }

    /// The same mechanism read from the tool: joint `i` of the reversed chain is
    /// joint `7 - i` here (1-based), turned by the same angle about its negated
    /// axis, with everything expressed in the zero-motion tool frame. Its forward
    /// kinematics is `world_from_tool(θ)⁻¹`, as `M(θ)⁻¹ = M0⁻¹ e^{-[ξ6]θ6} ⋯ e^{-[ξ1]θ1}`.
    pub fn reversed(&self) -> ChainGeometry {
        let inv = self.tool.inverse();
        let mut axis = [Vector3::zeros(); 6];
        let mut point = [Vector3::zeros(); 6];
        for i in 0..6 {
            axis[i] = -(inv.rotation * self.axis[5 - i]);
            point[i] = (inv * nalgebra::Point3::from(self.point[5 - i])).coords;
        }
        ChainGeometry::new(axis, point, inv)
    }

    /// Whether axes `i` and `j` (0-based) are parallel or antiparallel.
    pub fn parallel(&self, i: usize, j: usize) -> bool {
        self.axis[i].cross(&self.axis[j]).norm() < PARALLEL_TOLERANCE
    }

    /// The intersection point of axes `i` and `j`, if they are not parallel and meet.
    pub fn intersection(&self, i: usize, j: usize) -> Option<Vector3<Real>> {
        if self.parallel(i, j) {
            return None;
        }
        let x = line_closest_point(&self.point[i], &self.axis[i], &self.point[j], &self.axis[j]);
        let on_j = distance_to_line(&x, &self.point[j], &self.axis[j]);
        let on_i = distance_to_line(&x, &self.point[i], &self.axis[i]);
        (on_i.max(on_j) < INTERSECT_TOLERANCE * self.scale).then_some(x)
    }

    /// Whether consecutive axes `i`, `j`, `k` pass through one point (`i ∩ j` and
    /// `j ∩ k` coincide); returns it. Unlike `i ∥ k`, this does not depend on θj.
    pub fn concurrent(&self, i: usize, j: usize, k: usize) -> Option<Vector3<Real>> {
        let x = self.intersection(i, j)?;
        let y = self.intersection(j, k)?;
        (x.metric_distance(&y) < INTERSECT_TOLERANCE * self.scale).then_some(0.5 * (x + y))
    }

    /// The relation of axes `i` and `j`.
    pub fn relation(&self, i: usize, j: usize) -> AxisRelation {
        if self.parallel(i, j) {
            AxisRelation::Parallel
        } else if self.intersection(i, j).is_some() {
            AxisRelation::Intersecting
        } else {
            AxisRelation::Skew
        }
    }
}

/// The point on line `(a, u)` closest to line `(b, v)` (the lines not parallel),
/// averaged with its partner on `(b, v)`.
fn line_closest_point(a: &Vector3<Real>, u: &Vector3<Real>, b: &Vector3<Real>, v: &Vector3<Real>) -> Vector3<Real> {
    let w = a - b;
    let uv = u.dot(v);
    let den = 1.0 - uv * uv;
    let s = (uv * v.dot(&w) - u.dot(&w)) / den;
    let t = (v.dot(&w) - uv * u.dot(&w)) / den;
    0.5 * ((a + u * s) + (b + v * t))
}

fn distance_to_line(x: &Vector3<Real>, p: &Vector3<Real>, u: &Vector3<Real>) -> Real {
    let d = x - p;
    (d - u * u.dot(&d)).norm()
}

/// How two joint axes lie to each other.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum AxisRelation {
    /// Parallel or antiparallel.
    Parallel,
    /// Not parallel, and meeting in a point.
    Intersecting,
    /// Neither.
    Skew,
}

/// How axes 1–3 decompose once a spherical wrist fixes the wrist centre.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum PositionCase {
    /// Axes 1 and 2 intersect: θ3 by subproblem 3, then (θ1, θ2) by subproblem 2.
    FirstTwoIntersect,
    /// Axes 2 and 3 intersect: θ1 by subproblem 3, then (θ2, θ3) by subproblem 2.
    LastTwoIntersect,
    /// Axes 2 and 3 are parallel: θ1 by subproblem 4, θ3 by 3, θ2 by 1.
    LastTwoParallel,
}

/// A decomposition of a 6R chain (joints numbered 1–6 along the chain that is
/// solved, which may be the reversed one).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Structure {
    /// Axes 4, 5, 6 meet in one point; axes 1–3 as `position` says. Closed form,
    /// up to 8 solutions.
    SphericalWrist {
        /// The position sub-case.
        position: PositionCase,
    },
    /// Axes 2, 3, 4 are parallel and axes 5, 6 intersect (UR-type). Closed form,
    /// up to 8 solutions.
    ThreeParallel,
    /// Axes 2, 3 intersect and axes 5, 6 intersect, no closed form: a 1-D search
    /// over θ1 (every sign change of four branch errors on a grid).
    TwoIntersecting,
}

impl Structure {
    /// Whether the decomposition is closed form (else a 1-D search).
    pub fn closed_form(&self) -> bool {
        !matches!(self, Structure::TwoIntersecting)
    }
}

/// The decomposition the analytic solver uses for a chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Classification {
    /// The decomposition.
    pub structure: Structure,
    /// Whether it applies to the chain read from the tool (joint `i` of the
    /// decomposition is joint `7 - i` of the model).
    pub reversed: bool,
}

impl Classification {
    /// A one-line description, e.g. `three parallel axes 3–5, axes 1 and 2
    /// intersect, closed form`, with model joint `m` (0-based, along the model's
    /// free joints) shown as `number(m)`.
    pub fn describe_with(&self, number: impl Fn(usize) -> usize) -> String {
        // Decomposition joint k (1-based) is model joint k-1, or 6-k when reversed.
        let n = |k: usize| number(if self.reversed { 6 - k } else { k - 1 });
        let pair = |a: usize, b: usize| (n(a).min(n(b)), n(a).max(n(b)));
        let text = match self.structure {
            Structure::SphericalWrist { position } => {
                let mut wrist = [n(4), n(5), n(6)];
                wrist.sort_unstable();
                let (x, y) = match position {
                    PositionCase::FirstTwoIntersect => pair(1, 2),
                    PositionCase::LastTwoIntersect | PositionCase::LastTwoParallel => pair(2, 3),
                };
                let how = if position == PositionCase::LastTwoParallel {
                    "parallel"
                } else {
                    "intersect"
                };
                format!(
                    "spherical wrist (axes {}, {}, {} meet), axes {x} and {y} {how}",
                    wrist[0], wrist[1], wrist[2]
                )
            }
            Structure::ThreeParallel => {
                let mut group = [n(2), n(3), n(4)];
                group.sort_unstable();
                let (x, y) = pair(5, 6);
                format!(
                    "three parallel axes {}, {}, {}, axes {x} and {y} intersect",
                    group[0], group[1], group[2]
                )
            }
            Structure::TwoIntersecting => {
                let (a, b) = pair(2, 3);
                let (c, d) = pair(5, 6);
                format!(
                    "axes {a} and {b} intersect, axes {c} and {d} intersect, search over joint {}",
                    n(1)
                )
            }
        };
        text + if self.structure.closed_form() {
            ", closed form"
        } else {
            ", 1-D search"
        }
    }
}

impl fmt::Display for Classification {
    /// Joints numbered 1–6 along the model's free joints.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe_with(|m| m + 1))
    }
}

/// The first decomposition that fits `g` itself, if any.
fn classify_forward(g: &ChainGeometry) -> Option<Structure> {
    // A usable chain has no two consecutive parallel pairs beyond the three-parallel
    // group and non-parallel axes where a subproblem 2 or 4 needs them.
    if g.concurrent(3, 4, 5).is_some() && !g.parallel(3, 4) && !g.parallel(4, 5) {
        let position = if g.intersection(0, 1).is_some() && !g.parallel(1, 2) {
            Some(PositionCase::FirstTwoIntersect)
        } else if g.intersection(1, 2).is_some() && !g.parallel(0, 1) {
            Some(PositionCase::LastTwoIntersect)
        } else if g.parallel(1, 2) && !g.parallel(0, 1) {
            Some(PositionCase::LastTwoParallel)
        } else {
            None
        };
        if let Some(position) = position {
            return Some(Structure::SphericalWrist { position });
        }
    }
    if g.parallel(1, 2) && g.parallel(2, 3) && !g.parallel(0, 1) && !g.parallel(3, 4) && g.intersection(4, 5).is_some()
    {
        return Some(Structure::ThreeParallel);
    }
    None
}

/// Whether `g` fits [`Structure::TwoIntersecting`]: axes 2 ∩ 3 and 5 ∩ 6, and
/// both the 5–6 point and the 2–3 point off axis 4 (else subproblem 3 for θ4
/// does not depend on θ4).
fn fits_search(g: &ChainGeometry) -> bool {
    let (Some(x), Some(c)) = (g.intersection(1, 2), g.intersection(4, 5)) else {
        return false;
    };
    let off_axis_4 = |v: Vector3<Real>| {
        let d = v - g.point[3];
        (d - g.axis[3] * g.axis[3].dot(&d)).norm() > INTERSECT_TOLERANCE * g.scale
    };
    off_axis_4(x) && off_axis_4(c)
}

/// The decomposition of `g`: closed form as given, then reversed; else a 1-D
/// search as given, then reversed.
pub fn classify(g: &ChainGeometry) -> Option<Classification> {
    let reversed = g.reversed();
    let closed = |c: &ChainGeometry| classify_forward(c);
    let search = |c: &ChainGeometry| fits_search(c).then_some(Structure::TwoIntersecting);
    let found = [
        (closed(g), false),
        (closed(&reversed), true),
        (search(g), false),
        (search(&reversed), true),
    ];
    found
        .into_iter()
        .find_map(|(s, reversed)| s.map(|structure| Classification { structure, reversed }))
}

/// Relations of consecutive axes, e.g. `1∩2 2∩3 3∥4 4∥5 5·6` (`·` skew), for
/// reports; joint `i` (0-based) shown as `number(i)`.
pub fn describe_axes(g: &ChainGeometry, number: impl Fn(usize) -> usize) -> String {
    (0..5)
        .map(|i| {
            let sym = match g.relation(i, i + 1) {
                AxisRelation::Parallel => "∥",
                AxisRelation::Intersecting => "∩",
                AxisRelation::Skew => "·",
            };
            format!("{}{sym}{}", number(i), number(i + 1))
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// A unit vector perpendicular to the unit `k`.
pub fn perpendicular(k: &Vector3<Real>) -> Vector3<Real> {
    let other = if k.x.abs() < 0.6 { Vector3::x() } else { Vector3::y() };
    k.cross(&other).normalize()
}

/// The rotation part of a pose as a plain matrix.
#[inline]
pub fn rotation(p: &Pose) -> Matrix3<Real> {
    *p.rotation.matrix()
}
