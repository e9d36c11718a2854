//! The closed-form existence test that also says by how much a target is missed,
//! for callers that refine a continuous parameter of the target (the 1-D search
//! over a 7R arm's end joint, [`crate::ik::redundant`]).
//!
//! The solver is built with loose tolerances, so its pruning skips only branches
//! that provably miss those; every other candidate is checked by FK against the
//! strict tolerances the caller passes (the same acceptance as
//! [`AnalyticIk::reachable`] at those tolerances: pruning is sound, so looser
//! pruning skips a subset of what stricter pruning skips and finds the same
//! solutions), and its miss measured against the loose ones.

use super::chain::{self, Emit};
use super::{AnalyticIk, Residual};
use crate::math::{Pose, Real};
use std::f64::consts::TAU;
use std::ops::ControlFlow;

/// The answer of [`AnalyticIk::reachable_or_near`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearMiss {
    /// A candidate within the limits meets the strict tolerances.
    pub reached: bool,
    /// When not reached: the smallest miss of a candidate, the largest of its
    /// position error over the solver's position tolerance, its orientation error
    /// over the orientation tolerance and its joint-limit excess over the
    /// orientation tolerance; +∞ when every branch provably misses the solver's
    /// tolerances. Below 1: within the (loose) tolerances.
    pub miss: Real,
}

impl AnalyticIk<'_> {
    /// Whether `target` has a solution within the limits at the strict tolerances
    /// `strict` (m, rad), and if not how near a candidate comes (see [`NearMiss`]).
    pub fn reachable_or_near(&self, target: &Pose, strict: (Real, Real), excess: Real) -> NearMiss {
        let mut near = Near {
            ik: self,
            target,
            pruning: self.pruning(target, true),
            strict,
            excess,
            miss: Real::INFINITY,
            all_full_turn: self.full_turn.iter().all(|&f| f),
        };
        let reached = self.enumerate(target, &mut near).is_break();
        NearMiss {
            reached,
            miss: if reached { 0.0 } else { near.miss },
        }
    }

    /// How far (rad) joint values `q` lie outside the limits, the largest over the
    /// joints (each taken at its nearest 2π copy); 0 within them.
    fn limit_excess(&self, q: &[Real; 6]) -> Real {
        (0..6)
            .map(|i| {
                let first = self.first_in_turn(i, q[i]);
                if first <= self.upper_slack[i] {
                    0.0
                } else {
                    (first - self.upper_slack[i]).min(self.turn_lo[i] + TAU - first)
                }
            })
            .fold(0.0, Real::max)
    }
}

/// The receiver of [`AnalyticIk::reachable_or_near`].
struct Near<'a, 'm> {
    ik: &'a AnalyticIk<'m>,
    target: &'a Pose,
    pruning: chain::Pruning,
    strict: (Real, Real),
    excess: Real,
    miss: Real,
    all_full_turn: bool,
}

impl Emit for Near<'_, '_> {
    #[inline]
    fn emit(&mut self, theta: &[Real; 6], exact: bool) -> ControlFlow<()> {
        let q = self.ik.joint_values(theta);
        let excess = self.ik.limit_excess(&q);
        let r = if exact {
            Residual {
                position: 0.0,
                orientation: 0.0,
            }
        } else {
            self.ik.error(self.target, &q)
        };
        if excess == 0.0 && r.position <= self.strict.0 && r.orientation <= self.strict.1 {
            return ControlFlow::Break(());
        }
        let (p, o) = (self.ik.position_tolerance, self.ik.orientation_tolerance);
        let miss = (r.position / p).max(r.orientation / o).max(excess / self.excess);
        self.miss = self.miss.min(miss);
        ControlFlow::Continue(())
    }

    #[inline]
    fn emit_lazy(&mut self, theta: impl FnOnce() -> [Real; 6], exact: bool, hopeless: bool) -> ControlFlow<()> {
        chain::emit_reach_lazy(self, theta, exact, hopeless, self.all_full_turn)
    }

    #[inline]
    fn pruning(&self) -> Option<chain::Pruning> {
        Some(self.pruning)
    }
}
