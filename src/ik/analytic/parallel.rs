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

use super::chain::{Emit, Kin, wrap_pi};
use super::classify::{ChainGeometry, perpendicular};
use super::subproblems::{rot, rotate, sp1, sp1_angle, sp3_squared, sp4};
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
        Some(ThreeParallel {
            d1,
            s3,
            s4,
            u2: perpendicular(&h2),
            k,
        })
    }

    /// Every candidate for `(R_0T, p_0T)`.
    pub fn solve(&self, r0t: &Matrix3<Real>, p0t: &Vector3<Real>, out: &mut impl Emit) -> ControlFlow<()> {
        let (h, p) = (&self.k.h, &self.k.p);
        let r06 = r0t * self.k.r6t.transpose();
        let w = p0t - p[0] - r06 * p[6];
        // wᵀ R1 h2 = d1.
        let t1s = sp4(&w, &h[1], &h[0], self.d1);
        for &t1 in t1s.as_slice() {
            let a1 = t1.angle();
            // A = R1ᵀ R06 = R2 R3 R4 R5 R6.
            let a = rot(&h[0], t1.negated()) * r06;
            let at = a.transpose();
            let t5s = sp4(&h[1], &h[5], &h[4], h[1].dot(&(a * h[5])));
            let r1w = rotate(&h[0], t1.negated(), &w);
            let ath2 = at * h[1];
            for &t5 in t5s.as_slice() {
                let t6 = sp1(&ath2, &rotate(&h[4], t5.negated(), &h[1]), &h[5]);
                let (a5, a6) = (t5.angle(), t6.angle());
                // φ from R2R3R4 u2 = A R6ᵀ R5ᵀ u2.
                let image = a * rotate(&h[5], t6.negated(), &rotate(&h[4], t5.negated(), &self.u2));
                let phi = sp1(&self.u2, &image, &h[1]);
                let a_phi = phi.angle();
                // v = R2 (p23 + R3 p34).
                let v = r1w - p[1] - rotate(&h[1], phi, &p[4]);
                let t3s = sp3_squared(&p[3], &(-p[2]), &h[2], v.norm_squared());
                let exact = t1s.exact && t5s.exact && t3s.exact;
                for &t3 in t3s.as_slice() {
                    let u = p[2] + rotate(&h[2], t3, &p[3]);
                    let a2 = sp1_angle(&u, &v, &h[1]);
                    let a3 = t3.angle();
                    // φ = θ2 + s3 θ3 + s4 θ4.
                    let a4 = wrap_pi(self.s4 * (a_phi - a2 - self.s3 * a3));
                    out.emit(&[a1, a2, a3, a4, a5, a6], exact)?;
                }
            }
        }
        ControlFlow::Continue(())
    }
}
