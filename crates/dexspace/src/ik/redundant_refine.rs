//! The refinement between grid values: lock intervals narrower than the grid's
//! spacing.
//!
//! A pose whose every reaching lock interval is narrower than the spacing is
//! missed by the grid alone; on the paper arm such intervals (0.1°–0.5° wide) lie
//! where the elbow is stretched (θ4 = 0): the closed form's best candidate at the
//! nearest grid value misses by 5e-5–9e-5 m, its miss growing steadily with the
//! lock value's distance from the interval. So each grid value's closed form also
//! measures how near its best candidate comes ([`AnalyticIk::reachable_or_near`]
//! at loose tolerances, [`NEAR_POSITION`], [`NEAR_EXCESS`]); when no grid
//! value reaches, the lock values within one spacing either side of the
//! [`KEPT`] nearest misses are searched by golden section on that miss (ties go
//! towards the near grid value), each step a closed-form test at the strict
//! tolerances. A value found is a solution like a grid value's, so the refinement
//! only adds pairs (the grid's answers are unchanged).

use super::{Moved, RedundantChain, RedundantIk};
use crate::ik::analytic::AnalyticIk;
use crate::math::Real;
use std::ops::ControlFlow;

/// The refinement's loose position tolerance (m per m of the chain's length
/// scale, [`super::Reach::scale`]): 1.06 mm on the paper arm, 12–23 times the
/// misses next to its sub-grid intervals (ten times looser found no more pairs
/// on its l = 1 m map and cost 7 times the closed-form tests).
pub const NEAR_POSITION: Real = 1e-4;
/// The joint-limit excess (rad) that counts as a miss of 1: a candidate within
/// the pose tolerances but this far outside a limit is as near as one at the
/// loose position tolerance. (The orientation tolerance stays the strict one:
/// looser, the closed form prunes far fewer branches, and on the three arms
/// measured the refinement found no more pairs with it.)
pub const NEAR_EXCESS: Real = 1e-2;
/// The nearest missing lock values refined per pose.
pub const KEPT: usize = 3;
/// Closed-form tests of one golden-section search (its bracket shrinks to
/// 0.618²² of the spacing, 1.7e-5°).
const GOLDEN_STEPS: usize = 24;
/// The golden ratio's inverse, `(√5 − 1) / 2`.
const GOLDEN: Real = 0.618_033_988_749_894_9;

/// The loose solver of the refinement (tolerances never below the strict ones).
pub(super) fn near_solver(
    chain: &RedundantChain,
    position_tolerance: Real,
    orientation_tolerance: Real,
) -> Option<AnalyticIk<'_>> {
    let scale = chain.reach.as_ref().map_or(1.0, |r| r.scale());
    AnalyticIk::with_tolerances(
        &chain.six,
        position_tolerance.max(NEAR_POSITION * scale),
        orientation_tolerance,
    )
}

/// The [`KEPT`] lock values (rad) whose misses were smallest, below 1 (within the
/// loose tolerances), nearest first.
#[derive(Debug, Default)]
pub(super) struct Nearest {
    kept: [(Real, Real); KEPT],
    n: usize,
}

impl Nearest {
    /// Keeps lock value `value` if its `miss` is among the smallest.
    pub(super) fn keep(&mut self, value: Real, miss: Real) {
        if miss.is_nan() || miss >= 1.0 || (self.n == KEPT && miss >= self.kept[KEPT - 1].1) {
            return;
        }
        let at = self.kept[..self.n].iter().take_while(|k| k.1 <= miss).count();
        self.n = (self.n + 1).min(KEPT);
        self.kept[at..self.n].rotate_right(1);
        self.kept[at] = (value, miss);
    }
}

impl RedundantIk<'_> {
    /// A lock value near one of `nearest` at which the target is reached (see the
    /// module docs); `admits` is the reach's test of a lock value.
    pub(super) fn refine(&self, m: &Moved, admits: &impl Fn(Real, Real) -> bool, nearest: &Nearest) -> Option<Real> {
        nearest.kept[..nearest.n].iter().find_map(|&(v, _)| {
            [-1.0, 1.0]
                .into_iter()
                .find_map(|side| self.golden(m, admits, v, side).break_value())
        })
    }

    /// Golden section on the miss over the lock values from `v` one spacing
    /// towards `side` (within the limits); breaks with a value that reaches.
    fn golden(&self, m: &Moved, admits: &impl Fn(Real, Real) -> bool, v: Real, side: Real) -> ControlFlow<Real> {
        let (lo, hi) = self.chain.limits;
        let end = (v + side * self.chain.spacing).clamp(lo, hi);
        if end == v {
            return ControlFlow::Continue(());
        }
        // The miss at `v + t (end − v)`, t in [0, 1]; breaks where reached.
        let miss = |t: Real| {
            let c = v + t * (end - v);
            let (sin, cos) = c.sin_cos();
            if !admits(cos, sin) {
                return ControlFlow::Continue(Real::INFINITY);
            }
            let near = self
                .near
                .reachable_or_near(&m.at(cos, sin), self.tolerances, NEAR_EXCESS);
            if near.reached {
                ControlFlow::Break(c)
            } else {
                ControlFlow::Continue(near.miss)
            }
        };
        let (mut a, mut b) = (0.0, 1.0);
        let (mut x1, mut x2) = (1.0 - GOLDEN, GOLDEN);
        let (mut f1, mut f2) = (miss(x1)?, miss(x2)?);
        for _ in 2..GOLDEN_STEPS {
            // Ties (both +∞) keep the part next to the near value.
            if f1 <= f2 {
                (b, x2, f2) = (x2, x1, f1);
                x1 = b - GOLDEN * (b - a);
                f1 = miss(x1)?;
            } else {
                (a, x1, f1) = (x1, x2, f2);
                x2 = a + GOLDEN * (b - a);
                f2 = miss(x2)?;
            }
        }
        ControlFlow::Continue(())
    }
}
