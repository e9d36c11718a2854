//! Singular spherical wrists: axes 4 and 6 collinear (θ5 = 0 or π).
//!
//! There `R(h4, θ4) R5 R(h6, θ6)` depends on `θ4 + s θ6` only (`s = ±1`, the sign of
//! `h4ᵀ h6` at the pose), so the solution set is a continuum
//! `(θ4 + t, θ6 - s t)`. [`AnalyticIk::solve_all_near`] returns its representative
//! nearest a seed (q = 0 without one), within the joint limits, and merges the
//! copies that then coincide.

use super::subproblems::{Turn, rotate};
use super::{AnalyticIk, DUPLICATE_TOLERANCE, SolutionSet, Solver};
use crate::math::{Pose, Real, Vector3, wrap_angle};
use std::f64::consts::TAU;

/// `|h4 × h6|` (the sine of the angle between wrist axes 4 and 6) at or below which
/// a wrist is singular. Above the ~2e-8 rad by which subproblem 2 returns θ5 at an
/// exactly singular target (`acos` of a cosine rounded near 1: √(2ε) ≈ 2.1e-8), and
/// small enough that a turn `|t| ≤ π` along the continuum moves the attitude by at
/// most 3.2e-7 rad, within the default tolerance (1e-6); a shifted candidate is
/// re-checked by FK all the same.
pub const SINGULAR_TOLERANCE: Real = 1e-7;

impl AnalyticIk<'_> {
    /// The model indices of wrist joints 4, 5 and 6 of the solved chain, and its
    /// axes `h4, h5, h6` at the zero motion, for a spherical-wrist decomposition.
    fn wrist(&self) -> Option<([usize; 3], &[Vector3<Real>; 6])> {
        let Solver::Spherical(sp) = &self.solver else {
            return None;
        };
        let m = if self.classification.reversed {
            [2, 1, 0]
        } else {
            [3, 4, 5]
        };
        Some((m, &sp.k.h))
    }

    /// Whether `q` (rad, model joint order) puts a spherical wrist at its singularity
    /// ([`SINGULAR_TOLERANCE`]); always false for the other decompositions.
    pub fn wrist_singular(&self, q: &[Real; 6]) -> bool {
        self.wrist_sign(q).is_some()
    }

    /// `Some(s)`, the sign of `h4ᵀ R5 h6`, when the wrist is singular at `q`: θ4
    /// turns h4 and `R5 h6` alike, so θ5 alone decides.
    fn wrist_sign(&self, q: &[Real; 6]) -> Option<Real> {
        let ([_, m5, _], h) = self.wrist()?;
        let t5 = Turn::from_angle(q[m5] + self.offset[m5]);
        let h6 = rotate(&h[4], t5, &h[5]);
        (h[3].cross(&h6).norm() <= SINGULAR_TOLERANCE).then(|| h[3].dot(&h6).signum())
    }

    /// [`AnalyticIk::solve_all`], with every singular wrist's continuum reduced to
    /// its representative nearest `seed` (rad, model joint order; q = 0 for `None`)
    /// within the limits, and the solutions that then repeat one another merged
    /// ([`DUPLICATE_TOLERANCE`], every joint, not modulo 2π).
    pub fn solve_all_near(&self, target: &Pose, seed: Option<&[Real; 6]>, out: &mut SolutionSet) {
        self.solve_all(target, out);
        if self.wrist().is_none() {
            return;
        }
        let seed = seed.copied().unwrap_or([0.0; 6]);
        if self.move_along_continua(target, &seed, &mut out.solutions) {
            merge_repeats(&mut out.solutions, false);
        }
        if self.move_along_continua(target, &seed, &mut out.branches) {
            merge_repeats(&mut out.branches, true);
        }
    }

    /// Moves each singular solution of `solutions` to its continuum's point nearest
    /// `seed`; whether any moved.
    fn move_along_continua(&self, target: &Pose, seed: &[Real; 6], solutions: &mut [[Real; 6]]) -> bool {
        let Some(([a, _, c], _)) = self.wrist() else {
            return false;
        };
        let mut moved = false;
        for q in solutions.iter_mut() {
            let Some(s) = self.wrist_sign(q) else {
                continue;
            };
            // min over t of (q_a + t - seed_a)² + (q_c - s t - seed_c)².
            let (da, dc) = (wrap_angle(seed[a] - q[a]), wrap_angle(seed[c] - q[c]));
            let (lo, hi) = self.continuum_range(q, a, c, s);
            let t = (0.5 * (da - s * dc)).clamp(lo, hi);
            let mut shifted = *q;
            shifted[a] = self.clamp(a, q[a] + t);
            shifted[c] = self.clamp(c, q[c] - s * t);
            if self.meets(&self.error(target, &shifted)) {
                *q = shifted;
                moved = true;
            }
        }
        moved
    }

    /// The turns `t` that keep `q_a + t` and `q_c - s t` within their limits (an
    /// interval holding 0, as `q` is within them).
    fn continuum_range(&self, q: &[Real; 6], a: usize, c: usize, s: Real) -> (Real, Real) {
        let (lo_a, hi_a) = (self.lower[a] - q[a], self.upper[a] - q[a]);
        let (lo_c, hi_c) = if s > 0.0 {
            (q[c] - self.upper[c], q[c] - self.lower[c])
        } else {
            (self.lower[c] - q[c], self.upper[c] - q[c])
        };
        (lo_a.max(lo_c).min(0.0), hi_a.min(hi_c).max(0.0))
    }
}

/// Drops every solution within [`DUPLICATE_TOLERANCE`] (every joint, modulo 2π
/// when `turns`) of an earlier one.
fn merge_repeats(solutions: &mut Vec<[Real; 6]>, turns: bool) {
    let close = |x: Real, y: Real| {
        let d = (x - y).abs();
        d <= DUPLICATE_TOLERANCE || (turns && (d % TAU).min(TAU - d % TAU) <= DUPLICATE_TOLERANCE)
    };
    let mut kept: Vec<[Real; 6]> = Vec::with_capacity(solutions.len());
    for q in solutions.drain(..) {
        let repeat = kept.iter().any(|k| k.iter().zip(&q).all(|(x, y)| close(*x, *y)));
        if !repeat {
            kept.push(q);
        }
    }
    *solutions = kept;
}
