//! A sound rejection of whole poses from the limits of the joints next to the
//! shoulder and the wrist (the KUKA iiwa's joints 2 and 6).
//!
//! **The chain.** The 6R's axes 1, 2, 3 meet at the shoulder `b`, axes 5 and 6
//! at the wrist `w` (fixed in the tool frame), axes 3, 4 and 5 at the elbow `e`,
//! and the searched (last) joint's axis passes through `w`, so its tool-frame
//! direction `t` and `w` do not move with the lock value: the rejection is per
//! pose. `L₁ = |e − b|` and `L₂ = |w − e|` are fixed (a turn about a line fixes
//! the line's points).
//!
//! **Joint 2.** Joint 1 turns about its axis `u₁` through `b` (keeps the angle
//! to `u₁`), joint 3 about the line `b e` (keeps `e`), later joints do not move
//! `e`: `cos ∠(e − b, u₁)` depends on `θ₂` alone, and it is `A + B cos θ₂ +
//! C sin θ₂` (a turn is linear in `cos`, `sin`). Its range over joint 2's limits
//! is exact (ends and critical points), an angle interval `[γ_lo, γ_hi]`.
//!
//! **Joint 6.** Joints 1–4 turn `w − e` and `t` together, joint 5 turns `t`
//! about `w − e` (keeps their angle): `cos ∠(w − e, t)` depends on `θ₆` alone,
//! a sinusoid again, giving `[κ_lo, κ_hi]`.
//!
//! **The test.** With `s = w − b`, `|s| = S`, an elbow with `|w − e| = L₂` lies
//! on the circle at angle `α₀` from `s` (`cos α₀ = (L₁² + S² − L₂²) / (2 L₁ S)`,
//! clamped), `e*(φ) − b = L₁ (cos α₀ ŝ + sin α₀ (cos φ n₁ + sin φ n₂))`. Both
//! cosines are sinusoids in `φ`; the pose is admitted iff some `φ` puts both in
//! their (widened) ranges. The feasible `φ` of each is a union of closed arcs, so
//! a non-empty intersection contains an arc end (a root of `f = bound`) or is
//! the whole circle (`φ = 0`): those candidates are tested.
//!
//! **Tolerances.** A solution's wrist `w'` is within `δ = p + r |w|` of the
//! target's and its axis within `r` rad of `t`. Its elbow `e` has `|w − e| ∈
//! [L₂ − δ, L₂ + δ]`, so its angle from `s` is within `Δα = max |α(L₂ ± δ) − α₀|`
//! of `α₀` (`α` is monotone): `e*` at the same `φ` is within `Δα` of `e` seen from
//! `b` (so `γ` widens by `Δα`) and within `L₁ Δα` in space, so `w − e*` is within
//! `δ + L₁ Δα` of `w' − e` (`|w' − e| = L₂`): `κ` widens by `r + asin((δ + L₁ Δα) /
//! L₂)`. Joints 1, 3, 5 and 7's limits are not used (a relaxation): the test is a
//! necessary condition for a solution.

use super::reach::{lines, meet, off_line};
use crate::kinematics::tool_pose;
use crate::math::{Pose, Real, Vector3};
use crate::model::Model;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Rounding allowance of the angles (rad) and lengths (times the chain's length).
const ROUNDING: Real = 1e-9;
/// Two lines closer than this times the chain's length meet.
const MEET: Real = 1e-10;

/// The shoulder and wrist cones of a 6R (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Cones {
    /// The shoulder `b` (world, m).
    base: Vector3<Real>,
    /// The wrist `w` in the 6R's tool frame (m).
    wrist: Vector3<Real>,
    /// The searched axis' direction `t` in the 6R's tool frame (unit).
    axis: Vector3<Real>,
    /// Joint 1's direction `u₁` (world, unit).
    first: Vector3<Real>,
    /// `L₁ = |e − b|`, `L₂ = |w − e|` (m).
    upper: Real,
    lower: Real,
    /// `[γ_lo, γ_hi]` and `[κ_lo, κ_hi]` (rad).
    shoulder: (Real, Real),
    elbow_to_tool: (Real, Real),
}

/// `(A, B, C)` of the sinusoid `f(x) = A + B cos x + C sin x` from three values.
fn sinusoid(f: impl Fn(Real) -> Real) -> [Real; 3] {
    let (f0, f1, f2) = (f(0.0), f(FRAC_PI_2), f(PI));
    let a = 0.5 * (f0 + f2);
    [a, 0.5 * (f0 - f2), f1 - a]
}

/// The range of `A + B cos x + C sin x` over `[lo, hi]` (rad).
fn range_over([a, b, c]: [Real; 3], lo: Real, hi: Real) -> (Real, Real) {
    let r = b.hypot(c);
    if hi - lo >= TAU {
        return (a - r, a + r);
    }
    let at = |x: Real| a + b * x.cos() + c * x.sin();
    let crit = c.atan2(b);
    let mut out = (at(lo).min(at(hi)), at(lo).max(at(hi)));
    for x in [crit, crit + PI] {
        let x = lo + (x - lo).rem_euclid(TAU);
        if x <= hi {
            out = (out.0.min(at(x)), out.1.max(at(x)));
        }
    }
    out
}

/// The angle interval (rad) of a cosine range.
fn angles((lo, hi): (Real, Real)) -> (Real, Real) {
    (hi.clamp(-1.0, 1.0).acos(), lo.clamp(-1.0, 1.0).acos())
}

impl Cones {
    /// The cones of the 6R `six` whose searched last joint has direction `axis`
    /// through `axis_point` (both in the 6R's tool frame); `None` unless the axes
    /// meet as the module docs say. `base` and `wrist` are the reach's points.
    pub fn new(
        six: &Model,
        (base, wrist): (Vector3<Real>, Vector3<Real>),
        (axis_point, axis): (Vector3<Real>, Vector3<Real>),
        scale: Real,
    ) -> Option<Cones> {
        if six.dof() != 6 {
            return None;
        }
        let tol = MEET * scale;
        let zero = [0.0; 6];
        let l = lines(six, &zero);
        let tool = tool_pose(six, &zero);
        let w0 = (tool * nalgebra::Point3::from(wrist)).coords;
        let axis = axis.try_normalize(0.0)?;
        let passes = |x: &Vector3<Real>, ls: &[usize]| ls.iter().all(|&i| off_line(x, &l[i]) <= tol);
        let on_axis = off_line(&wrist, &(axis_point, axis)) <= tol;
        let e0 = meet(&l[2], &l[3], tol)?;
        if !on_axis || !passes(&base, &[0, 1, 2]) || !passes(&w0, &[4, 5]) || !passes(&e0, &[4]) {
            return None;
        }
        let (upper, lower) = (e0.metric_distance(&base), w0.metric_distance(&e0));
        if upper <= tol || lower <= tol {
            return None;
        }
        // e is fixed in joint 4's frame (it lies on axis 4).
        let frame4 = |q: &[Real]| joint_frame(six, q, 3);
        let e_local = frame4(&zero).inverse() * nalgebra::Point3::from(e0);
        let elbow = |q: &[Real]| (frame4(q) * e_local).coords;
        let first = l[0].1;
        let at = |i: usize, x: Real| {
            let mut q = zero;
            q[i] = x;
            q
        };
        let shoulder = sinusoid(|x| first.dot(&(elbow(&at(1, x)) - base)) / upper);
        let wrist_side = sinusoid(|x| {
            let q = at(5, x);
            let t = tool_pose(six, &q);
            let w = (t * nalgebra::Point3::from(wrist)).coords;
            (t.rotation * axis).dot(&(w - elbow(&q))) / lower
        });
        let limits = |i: usize| {
            let lim = six.joints()[i].limits;
            (lim.lower, lim.upper)
        };
        let (lo1, hi1) = limits(1);
        let (lo5, hi5) = limits(5);
        Some(Cones {
            base,
            wrist,
            axis,
            first,
            upper,
            lower,
            shoulder: angles(range_over(shoulder, lo1, hi1)),
            elbow_to_tool: angles(range_over(wrist_side, lo5, hi5)),
        })
    }

    /// `[γ_lo, γ_hi]` and `[κ_lo, κ_hi]` (rad): the angles joint 2's limits allow
    /// between `e − b` and axis 1, and joint 6's between `w − e` and the tool axis.
    pub fn intervals(&self) -> [(Real, Real); 2] {
        [self.shoulder, self.elbow_to_tool]
    }

    /// Whether a 6R target (`world_from_tool`, at any lock value) may have a
    /// solution within joint 2 and 6's limits at tolerances `p` (m), `r` (rad).
    pub fn admits(&self, target: &Pose, p: Real, r: Real) -> bool {
        let w = (target * nalgebra::Point3::from(self.wrist)).coords;
        let t = target.rotation * self.axis;
        let delta = p + r * self.wrist.norm() + ROUNDING * (self.upper + self.lower);
        let s = w - self.base;
        let big_s = s.norm();
        if big_s <= delta + ROUNDING * (self.upper + self.lower) || delta >= self.lower {
            return true;
        }
        let (l1, l2) = (self.upper, self.lower);
        let alpha = |len: Real| {
            ((l1 * l1 + big_s * big_s - len * len) / (2.0 * l1 * big_s))
                .clamp(-1.0, 1.0)
                .acos()
        };
        let a0 = alpha(l2);
        let da = (alpha((l2 - delta).max(0.0)) - a0)
            .abs()
            .max((alpha(l2 + delta) - a0).abs());
        let chord = delta + l1 * da;
        if chord >= l2 {
            return true;
        }
        // |w − e*| on the circle (law of cosines, α₀ clamped).
        let m = (big_s * big_s + l1 * l1 - 2.0 * l1 * big_s * a0.cos()).max(0.0).sqrt();
        if m <= ROUNDING * (l1 + l2) {
            return true;
        }
        let sh = s / big_s;
        let n1 = sh
            .cross(&if sh.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() })
            .normalize();
        let n2 = sh.cross(&n1);
        let (ca, sa) = (a0.cos(), a0.sin());
        // f₁(φ) = u₁ · (e* − b) / L₁ and f₂(φ) = t · (w − e*) / |w − e*|.
        let f1 = [
            ca * self.first.dot(&sh),
            sa * self.first.dot(&n1),
            sa * self.first.dot(&n2),
        ];
        let f2 = [
            (t.dot(&s) - l1 * ca * t.dot(&sh)) / m,
            -l1 * sa * t.dot(&n1) / m,
            -l1 * sa * t.dot(&n2) / m,
        ];
        let widen = |(lo, hi): (Real, Real), by: Real| {
            let by = by + ROUNDING;
            ((hi + by).min(PI).cos(), (lo - by).max(0.0).cos())
        };
        let b1 = widen(self.shoulder, da);
        let b2 = widen(self.elbow_to_tool, r + (chord / l2).asin());
        feasible(f1, b1, f2, b2)
    }
}

/// Whether some `φ` puts `f₁(φ)` in `b₁` and `f₂(φ)` in `b₂` (closed intervals),
/// `f = A + B cos φ + C sin φ` (see the module docs for the candidates).
fn feasible(f1: [Real; 3], b1: (Real, Real), f2: [Real; 3], b2: (Real, Real)) -> bool {
    let at = |[a, b, c]: [Real; 3], x: Real| a + b * x.cos() + c * x.sin();
    let inside = |x: Real| {
        let (v1, v2) = (at(f1, x), at(f2, x));
        v1 >= b1.0 - ROUNDING && v1 <= b1.1 + ROUNDING && v2 >= b2.0 - ROUNDING && v2 <= b2.1 + ROUNDING
    };
    if inside(0.0) {
        return true;
    }
    // Roots of A + R cos(φ − φ₀) = v: φ₀ ± acos((v − A) / R).
    let roots = |[a, b, c]: [Real; 3], v: Real| {
        let r = b.hypot(c);
        let phase = c.atan2(b);
        let k = if r > 0.0 {
            ((v - a) / r).clamp(-1.0, 1.0).acos()
        } else {
            0.0
        };
        [phase + k, phase - k]
    };
    [(f1, b1.0), (f1, b1.1), (f2, b2.0), (f2, b2.1)]
        .into_iter()
        .flat_map(|(f, v)| roots(f, v))
        .any(inside)
}

/// The world frame of joint `i` of `model` at `q` (after its origin, before its motion).
fn joint_frame(model: &Model, q: &[Real], i: usize) -> Pose {
    let mut frame = *model.base();
    for (k, (j, &qi)) in model.joints().iter().zip(q).enumerate() {
        frame *= j.origin;
        if k == i {
            return frame;
        }
        frame *= j.motion(qi);
    }
    frame
}

#[cfg(test)]
#[path = "redundant_cones_tests.rs"]
mod tests;
