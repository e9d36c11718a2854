//! Joint limits as the LM iteration applies them: revolute joints wrapped by 2π
//! towards the middle of their limits, then every joint clamped.

use crate::math::Real;
use crate::model::{Joint, JointKind, Model};
use std::f64::consts::TAU;

/// Distance (rad) from the middle of a joint's limits within which [`project`]
/// wraps by zero turns without dividing: `NO_WRAP / TAU` ≈ 0.4995 < ½ even after
/// rounding.
pub(super) const NO_WRAP: Real = 0.999 * std::f64::consts::PI;

/// A joint's limits (rad or m) as [`project`] and the active set read them.
#[derive(Debug, Clone, Copy)]
pub(super) struct Bounds {
    pub(super) lower: Real,
    pub(super) upper: Real,
    /// `0.5 · (lower + upper)`.
    middle: Real,
    revolute: bool,
}

impl Bounds {
    pub(super) fn of(j: &Joint) -> Bounds {
        Bounds {
            lower: j.limits.lower,
            upper: j.limits.upper,
            middle: 0.5 * (j.limits.lower + j.limits.upper),
            revolute: j.kind == JointKind::Revolute,
        }
    }

    /// Wraps a revolute value by 2π towards the middle, then clamps.
    #[inline(always)]
    fn project(&self, v: Real) -> Real {
        let mut v = v;
        if self.revolute {
            let offset = v - self.middle;
            // `round` is a library call and the division is slow; within
            // [`NO_WRAP`] of the middle `offset / TAU` is below half a turn, its
            // rounding is ±0 with the sign of `offset`, and the result is
            // bit-identical to `TAU · round(offset / TAU)`.
            let whole = if offset.abs() < NO_WRAP {
                (0.0 as Real).copysign(offset)
            } else {
                (offset / TAU).round()
            };
            v -= TAU * whole;
        }
        v.clamp(self.lower, self.upper)
    }
}

/// Wraps revolute joints by 2π towards the middle of their limits, then clamps.
#[inline]
pub fn project(model: &Model, q: &mut [Real]) {
    for (v, j) in q.iter_mut().zip(model.joints()) {
        *v = Bounds::of(j).project(*v);
    }
}

/// [`project`] with the limits packed once.
#[inline]
pub(super) fn project_within(bounds: &[Bounds], q: &mut [Real]) {
    for (v, b) in q.iter_mut().zip(bounds) {
        *v = b.project(*v);
    }
}
