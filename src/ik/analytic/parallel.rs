//! 6R chains with three parallel axes 2, 3, 4 and intersecting axes 5, 6
//! (UR-type arms; the paper arm with joint 6 or 7 locked, read from the tool).
//!
//! With `p56 = 0` (both wrist points at the 5–6 intersection) and
//! `w = p_0T - p01 - R06 p6T = R1 (p12 + R2 p23 + R2R3 p34 + R2R3R4 p45)`, the
//! rotations about the common direction `h2` leave `h2ᵀ` unchanged:
//! - `h2ᵀ R1ᵀ w = h2ᵀ (p12 + p23 + p34 + p45)` fixes θ1 (subproblem 4);
//! - `h2ᵀ R1ᵀ R06 h6 = h2ᵀ R5 h6` fixes θ5 (subproblem 4);
//! - `R6 (R1ᵀR06)ᵀ h2 = R5ᵀ h2` fixes θ6 (subproblem 1);
//! - the sum `φ` of the three parallel turns follows from `R2R3R4 = R1ᵀ R06 R6ᵀ R5ᵀ`,
//!   and the planar 3R problem is left: θ3 by subproblem 3, θ2 by 1, θ4 = φ - θ2 - θ3.

use super::chain::{Emit, Kin, exceeds, wrap_pi};
use super::classify::{ChainGeometry, perpendicular};
use super::subproblems::{rotate, sp1, sp1_angle, sp3_squared, sp4};
use crate::math::{Matrix3, Real, Vector3};
use std::ops::ControlFlow;

/// Precomputed constants of one three-parallel chain.
#[derive(Debug, Clone)]
pub(super) struct ThreeParallel {
    k: Kin,
    /// `h2ᵀ (p12 + p23 + p34 + p45)`.
    d1: Real,
    /// `h3 = s3 h2`, `h4 = s4 h2` (±1: antiparallel axes turn the other way).
    s3: Real,
    s4: Real,
    /// A unit vector normal to `h2`.
    u2: Vector3<Real>,
    /// `|p6T|` (m), for the wrist bound of [`super::chain::Pruning`].
    p6t_norm: Real,
    /// Length scale (m) of the wrist point: `|p12| + ⋯ + |p45|`, at least 1.
    reach: Real,
    /// `|p23| + |p34|` (m): the elbow's reach.
    elbow: Real,
}

impl ThreeParallel {
    /// `None` if axes 5 and 6 do not intersect.
    pub fn new(g: &ChainGeometry) -> Option<ThreeParallel> {
        let mut point = g.point;
        let x = g.intersection(4, 5)?;
        point[4] = x;
        point[5] = x;
        let k = Kin::new(g, &point);
        let h2 = k.h[1];
        let d1 = h2.dot(&(k.p[1] + k.p[2] + k.p[3] + k.p[4]));
        let sign = |v: &Vector3<Real>| if v.dot(&h2) >= 0.0 { 1.0 } else { -1.0 };
        let (s3, s4) = (sign(&k.h[2]), sign(&k.h[3]));
        let reach = (1..5).map(|i| k.p[i].norm()).sum::<Real>().max(1.0);
        Some(ThreeParallel {
            d1,
            s3,
            s4,
            u2: perpendicular(&h2),
            p6t_norm: k.p[6].norm(),
            reach,
            elbow: k.p[2].norm() + k.p[3].norm(),
            k,
        })
    }

    /// Every candidate for `(R_0T, p_0T)`.
    ///
    /// With [`Emit::pruning`], a branch is skipped when one of its subproblem
    /// residuals exceeds what the tolerances allow (see [`super::chain::Pruning`]),
    /// `B` the wrist bound:
    /// - θ1: `wᵀR1h2 = d1` holds at the candidate's FK pose and `w` moves by at
    ///   most `B`, so the target's residual is at most `B`;
    /// - θ5: `h2ᵀR1ᵀR06h6 = h2ᵀR5h6` holds at the FK pose, and `R06 h6` moves by at
    ///   most the orientation tolerance;
    /// - θ3: at the FK pose (same θ1 and φ) `|v| = |p23 + R3 p34|`, and `v` moves
    ///   by at most `B`, so `½ ||p23 + R3p34|² - |v|²| ≤ ½ B (2|v| + B)`.
    pub fn solve(&self, r0t: &Matrix3<Real>, p0t: &Vector3<Real>, out: &mut impl Emit) -> ControlFlow<()> {
        let (h, p) = (&self.k.h, &self.k.p);
        let prune = out.pruning();
        let skip = prune.is_some_and(|b| b.skip);
        let r06 = r0t * self.k.r6t.transpose();
        let w = p0t - p[0] - r06 * p[6];
        let wrist_bound = prune.map_or(Real::INFINITY, |b| b.wrist(self.p6t_norm));
        // Bounds on θ5 and θ3 hold for the candidates sharing θ1 (and φ) only.
        let conditional = prune.is_some_and(|b| b.conditional);
        let orientation_bound = if conditional {
            prune.map_or(Real::INFINITY, |b| b.orientation)
        } else {
            Real::INFINITY
        };
        // wᵀ R1 h2 = d1.
        let t1s = sp4(&w, &h[1], &h[0], self.d1);
        let hopeless1 = !t1s.exact && exceeds(t1s.residual, wrist_bound, self.reach);
        if hopeless1 && skip {
            return ControlFlow::Continue(());
        }
        let r06h6 = r06 * h[5];
        for &t1 in t1s.as_slice() {
            // Angles shared by a branch's candidates, computed once when first needed.
            let mut a1: Option<Real> = None;
            // A = R1ᵀ R06 = R2 R3 R4 R5 R6.
            let t5s = sp4(&h[1], &h[5], &h[4], h[1].dot(&rotate(&h[0], t1.negated(), &r06h6)));
            let hopeless5 = hopeless1 || (!t5s.exact && exceeds(t5s.residual, orientation_bound, 1.0));
            if hopeless5 && skip {
                continue;
            }
            let r1w = rotate(&h[0], t1.negated(), &w);
            // Aᵀ h2 = R06ᵀ R1 h2.
            let ath2 = r06.tr_mul(&rotate(&h[0], t1, &h[1]));
            for &t5 in t5s.as_slice() {
                let mut a56phi: Option<[Real; 3]> = None;
                let t6 = sp1(&ath2, &rotate(&h[4], t5.negated(), &h[1]), &h[5]);
                // φ from R2R3R4 u2 = A R6ᵀ R5ᵀ u2.
                let image = rotate(
                    &h[0],
                    t1.negated(),
                    &(r06 * rotate(&h[5], t6.negated(), &rotate(&h[4], t5.negated(), &self.u2))),
                );
                let phi = sp1(&self.u2, &image, &h[1]);
                // v = R2 (p23 + R3 p34).
                let v = r1w - p[1] - rotate(&h[1], phi, &p[4]);
                let v2 = v.norm_squared();
                let t3s = sp3_squared(&p[3], &(-p[2]), &h[2], v2);
                let exact = t1s.exact && t5s.exact && t3s.exact;
                let hopeless3 = conditional && !t3s.exact && {
                    let bound = 0.5 * wrist_bound * (2.0 * v2.sqrt() + wrist_bound);
                    let scale = (self.elbow + v2.sqrt()).powi(2).max(1.0);
                    exceeds(t3s.residual, bound, scale)
                };
                if hopeless3 && skip {
                    continue;
                }
                let hopeless = hopeless5 || hopeless3;
                for &t3 in t3s.as_slice() {
                    out.emit_lazy(
                        || {
                            let a1 = *a1.get_or_insert_with(|| t1.angle());
                            let [a5, a6, a_phi] = *a56phi.get_or_insert_with(|| [t5.angle(), t6.angle(), phi.angle()]);
                            let u = p[2] + rotate(&h[2], t3, &p[3]);
                            let a2 = sp1_angle(&u, &v, &h[1]);
                            let a3 = t3.angle();
                            // φ = θ2 + s3 θ3 + s4 θ4.
                            let a4 = wrap_pi(self.s4 * (a_phi - a2 - self.s3 * a3));
                            [a1, a2, a3, a4, a5, a6]
                        },
                        exact,
                        hopeless,
                    )?;
                }
            }
        }
        ControlFlow::Continue(())
    }
}
