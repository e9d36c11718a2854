//! Certificates for unreachable (cube, attitude) pairs: necessary conditions on a
//! target tool pose, from the link geometry alone, that every reachable pose meets.
//! A pair that fails one is unreachable and needs no IK search. Joint limits are
//! ignored, so the conditions are outer bounds (sound, not tight).
//!
//! Free joints `1..n` (revolute, after the locks) with axis lines `L_k`
//! (point `c_k`, unit direction `u_k`); the locked joints are fixed transforms
//! inside the links. Two facts do all the work:
//! - a point on `L_k` does not move when joint `k` turns, and neither do the
//!   axial coordinate and the distance from `L_k` of anything beyond it;
//! - `L_k` and `L_{k+1}` are both fixed in link `k`, so the distance
//!   `ℓ_k = |c_{k+1} - c_k|` and the angle `α_k = ∠(u_k, u_{k+1})` are constants.
//!
//! **Wrist-centre reach.** The wrist point `w` is a point of the last axis `L_n`
//! (the one nearest `L_{n-1}`: the wrist centre of a spherical wrist). It is fixed in
//! the tool frame and in link `n-1`, so a target `T` puts it at `W = T·w`. Its
//! distance `d_k = |W - c_k|` does not depend on joints `1..k`, and
//! `W - c_k = (W - c_{k+1}) + (c_{k+1} - c_k)` gives, by the triangle inequality,
//! `d_k ∈ [max(0, lo - ℓ_k, ℓ_k - hi), hi + ℓ_k]` when `d_{k+1} ∈ [lo, hi]`,
//! starting from `d_n = 0`. Joint 1 turns `c_2` on a circle about `L_1` (axial
//! coordinate `h_2`, radius `r_2`), and the distances from `W` (axial `h`, radial
//! `r`) to that circle span `[√((h-h_2)² + (r-r_2)²), √((h-h_2)² + (r+r_2)²)]`:
//! that span must meet the interval of `d_2`.
//!
//! **Axis cone.** The last axis direction `a = R·u_n` (fixed in the tool frame)
//! makes the angle `θ_k = ∠(u_k, a)` with `u_k`, which does not depend on joints
//! `1..k`; the spherical triangle inequality gives
//! `θ_k ∈ [max(0, lo - α_k, α_k - hi), min(π, hi + α_k, 2π - α_k - lo)]` from
//! `θ_{k+1} ∈ [lo, hi]`, starting from `θ_n = 0`. `∠(u_1, a)` must lie in the
//! interval of `θ_1`: the cone of tool-axis directions about the first free
//! axis. A lock fixes the twist between its neighbours, which is what narrows the
//! cone on a locked arm (with parallel neighbours, `α = 0` adds nothing).
//!
//! A converged IK solution meets the target only to the IK tolerances, so the
//! tests allow that much: `W` moves by at most `position_tolerance +
//! orientation_tolerance·|w|` and `a` by `orientation_tolerance` rad, plus
//! [`ROUNDING_SLACK`] (relative to the chain's length scale) for rounding.

use crate::math::{Pose, Real, Vector3};
use crate::model::{JointKind, Model};
use std::f64::consts::{PI, TAU};

/// Rounding allowance of the tests: this times the chain's length scale (m), or
/// this many radians.
pub const ROUNDING_SLACK: Real = 1e-9;
/// Axes whose directions' cross product is shorter than this count as parallel.
const PARALLEL: Real = 1e-12;

/// The unreachability certificate of one model (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate {
    /// The wrist point `w` in the tool frame (m).
    wrist: Vector3<Real>,
    /// The last free axis direction in the tool frame.
    last_axis: Vector3<Real>,
    /// A point of the first free axis and its direction, world frame.
    base_point: Vector3<Real>,
    base_axis: Vector3<Real>,
    /// Axial coordinate and radius of the circle `c_2` runs on about `L_1` (m).
    circle: (Real, Real),
    /// The interval of `|W - c_2|` (m).
    reach: (Real, Real),
    /// The interval of `∠(u_1, a)` (rad).
    cone: (Real, Real),
    /// Length scale (m): sum of the distances between consecutive axis points, ≥ 1.
    scale: Real,
}

/// The point of line `(p, u)` nearest line `(q, v)`, or `None` if they are parallel.
fn nearest_on(p: &Vector3<Real>, u: &Vector3<Real>, q: &Vector3<Real>, v: &Vector3<Real>) -> Option<Vector3<Real>> {
    let b = u.dot(v);
    let denom = 1.0 - b * b;
    if u.cross(v).norm() < PARALLEL || denom <= 0.0 {
        return None;
    }
    let w0 = p - q;
    let s = (b * v.dot(&w0) - u.dot(&w0)) / denom;
    Some(p + u * s)
}

/// The foot of the perpendicular from `x` to line `(p, u)`.
fn project(x: &Vector3<Real>, p: &Vector3<Real>, u: &Vector3<Real>) -> Vector3<Real> {
    p + u * u.dot(&(x - p))
}

/// `∠(u, v)` of unit vectors (rad), accurate at 0 and π.
fn angle(u: &Vector3<Real>, v: &Vector3<Real>) -> Real {
    u.cross(v).norm().atan2(u.dot(v))
}

impl Certificate {
    /// The certificate of `model`, or `None` when it has none: fewer than two free
    /// joints, or a prismatic one.
    pub fn new(model: &Model) -> Option<Certificate> {
        let n = model.dof();
        if n < 2 || model.joints().iter().any(|j| j.kind != JointKind::Revolute) {
            return None;
        }
        // Axis lines at the zero motion (any configuration gives the same constants).
        let mut frame = *model.base();
        let mut points = Vec::with_capacity(n);
        let mut axes = Vec::with_capacity(n);
        for j in model.joints() {
            frame *= j.origin;
            axes.push((frame.rotation * j.axis.into_inner()).normalize());
            points.push(frame.translation.vector);
        }
        let tool = frame * model.tool();
        // c_1 on L_1; c_k (k ≥ 2) the point of L_k nearest L_{k-1}, or for parallel
        // axes the foot of the perpendicular from c_{k-1}.
        let mut c = Vec::with_capacity(n);
        c.push(points[0]);
        for k in 1..n {
            let ck = nearest_on(&points[k], &axes[k], &points[k - 1], &axes[k - 1])
                .unwrap_or_else(|| project(&c[k - 1], &points[k], &axes[k]));
            c.push(ck);
        }
        let mut reach = (0.0, 0.0);
        let mut cone = (0.0, 0.0);
        for k in (1..n - 1).rev() {
            let l = c[k + 1].metric_distance(&c[k]);
            reach = ((reach.0 - l).max(l - reach.1).max(0.0), reach.1 + l);
        }
        for k in (0..n - 1).rev() {
            let a = angle(&axes[k], &axes[k + 1]);
            cone = (
                (cone.0 - a).max(a - cone.1).max(0.0),
                (cone.1 + a).min(PI).min(TAU - a - cone.0),
            );
        }
        let (base_point, base_axis) = (points[0], axes[0]);
        let rel = c[1] - base_point;
        let h2 = rel.dot(&base_axis);
        let r2 = (rel - base_axis * h2).norm();
        let inv = tool.inverse();
        let scale = c.windows(2).map(|w| w[1].metric_distance(&w[0])).sum::<Real>()
            + tool.translation.vector.metric_distance(&c[n - 1])
            + c[0].norm();
        Some(Certificate {
            wrist: inv.rotation * c[n - 1] + inv.translation.vector,
            last_axis: inv.rotation * axes[n - 1],
            base_point,
            base_axis,
            circle: (h2, r2),
            reach,
            cone,
            scale: scale.max(1.0),
        })
    }

    /// The interval of the wrist point's distance from `c_2` (m).
    pub fn reach_interval(&self) -> (Real, Real) {
        self.reach
    }

    /// The interval of the angle between the first free axis and the last (rad).
    pub fn cone_interval(&self) -> (Real, Real) {
        self.cone
    }

    /// Whether `target` (`world_from_tool`) passes both tests, allowing the IK
    /// tolerances (m, rad): `false` proves that no configuration reaches it.
    #[inline]
    pub fn admits(&self, target: &Pose, position_tolerance: Real, orientation_tolerance: Real) -> bool {
        let r = target.rotation;
        // Axis cone.
        let a = r * self.last_axis;
        let theta = angle(&self.base_axis, &a);
        let slack = orientation_tolerance + ROUNDING_SLACK;
        if theta < self.cone.0 - slack || theta > self.cone.1 + slack {
            return false;
        }
        // Wrist-centre reach.
        let w = target.translation.vector + r * self.wrist;
        let rel = w - self.base_point;
        let h = rel.dot(&self.base_axis);
        let radial = (rel - self.base_axis * h).norm();
        let (h2, r2) = self.circle;
        let dh = h - h2;
        let near = (dh * dh + (radial - r2) * (radial - r2)).sqrt();
        let far = (dh * dh + (radial + r2) * (radial + r2)).sqrt();
        let slack = position_tolerance + orientation_tolerance * self.wrist.norm() + ROUNDING_SLACK * self.scale;
        near <= self.reach.1 + slack && far >= self.reach.0 - slack
    }
}
