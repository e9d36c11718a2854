//! 6R chains with a spherical wrist: axes 4, 5, 6 meet in the wrist centre `c`.
//!
//! With every wrist point at `c` (`p45 = p56 = 0`) the wrist centre
//! `w = p_0T - p01 - R06 p6T = R1 p12 + R1R2 p23 + R1R2R3 p34` depends on θ1–θ3
//! only (the position problem); `R4 R5 R6 = (R1R2R3)ᵀ R06` then gives θ4, θ5 by
//! subproblem 2 (on `h6`, which `R6` fixes) and θ6 by subproblem 1.

use super::chain::{Emit, Kin, Pruning, exceeds};
use super::classify::{ChainGeometry, PositionCase, perpendicular};
use super::subproblems::{Turn, rotate, sp1, sp1_angle, sp2, sp3_squared, sp4};
use crate::math::{Matrix3, Real, Vector3};
use std::ops::ControlFlow;

/// Precomputed constants of one spherical-wrist chain.
#[derive(Debug, Clone)]
pub(super) struct Spherical {
    k: Kin,
    case: PositionCase,
    /// `h2ᵀ(p12 + p23 + p34)` for [`PositionCase::LastTwoParallel`].
    d1: Real,
    /// A unit vector normal to `h6`.
    u6: Vector3<Real>,
    /// `|p6T|` (m), for the wrist bound of [`Pruning`].
    p6t_norm: Real,
    /// `|p12| + |p23| + |p34|` (m), at least 1: the length scale of the position problem.
    reach: Real,
}

impl Spherical {
    /// `None` if the geometry lacks the intersections `case` needs.
    pub fn new(g: &ChainGeometry, case: PositionCase) -> Option<Spherical> {
        let mut point = g.point;
        let c = g.concurrent(3, 4, 5)?;
        point[3] = c;
        point[4] = c;
        point[5] = c;
        match case {
            PositionCase::FirstTwoIntersect => {
                let x = g.intersection(0, 1)?;
                point[0] = x;
                point[1] = x;
            }
            PositionCase::LastTwoIntersect => {
                let x = g.intersection(1, 2)?;
                point[1] = x;
                point[2] = x;
            }
            PositionCase::LastTwoParallel => {}
        }
        let k = Kin::new(g, &point);
        let d1 = k.h[1].dot(&(k.p[1] + k.p[2] + k.p[3]));
        let u6 = perpendicular(&k.h[5]);
        let reach = (1..4).map(|i| k.p[i].norm()).sum::<Real>().max(1.0);
        Some(Spherical {
            d1,
            u6,
            p6t_norm: k.p[6].norm(),
            reach,
            case,
            k,
        })
    }

    /// Every candidate for `(R_0T, p_0T)`.
    ///
    /// With [`Emit::pruning`], a position branch is skipped when its subproblem
    /// residual exceeds what the tolerances allow ([`Pruning`]; `B` the wrist
    /// bound, by which the wrist centre `w` moves between target and FK pose):
    /// - subproblem 4 on `h2ᵀR1ᵀw = d1`: residual at most `B`;
    /// - subproblem 3 on a distance `|x| = |y(θ)|` that holds at the FK pose, with
    ///   `x` moving by at most `B`: residual `½ ||y|² - |x|²|` at most `½ B (2|x| + B)`
    ///   (`x` is `w`, `R1ᵀw - p12`, or for `R(h1, -θ1) w - p12` the fixed `|p34|`).
    pub fn solve(&self, r0t: &Matrix3<Real>, p0t: &Vector3<Real>, out: &mut impl Emit) -> ControlFlow<()> {
        let (h, p) = (&self.k.h, &self.k.p);
        let prune = out.pruning();
        let skip = prune.is_some_and(|b| b.skip);
        let r06 = r0t * self.k.r6t.transpose();
        let w = p0t - p[0] - r06 * p[6];
        let bound = prune.map_or(Real::INFINITY, |b: Pruning| b.wrist(self.p6t_norm));
        let scale2 = (self.reach + w.norm()).powi(2);
        // Whether a subproblem-3 residual on the distance `x` is hopeless.
        let sp3_hopeless = |residual: Real, x: Real| exceeds(residual, 0.5 * bound * (2.0 * x + bound), scale2);
        let wrist = Wrist {
            h,
            bh6: r06 * h[5],
            bu: r06 * self.u6,
            u6: &self.u6,
        };
        match self.case {
            PositionCase::FirstTwoIntersect => {
                // w = R1 R2 (p23 + R3 p34): |w| fixes θ3.
                let t3s = sp3_squared(&p[3], &(-p[2]), &h[2], w.norm_squared());
                let hopeless = !t3s.exact && sp3_hopeless(t3s.residual, w.norm());
                if hopeless && skip {
                    return ControlFlow::Continue(());
                }
                for &t3 in t3s.as_slice() {
                    let u = p[2] + rotate(&h[2], t3, &p[3]);
                    // R(h1, -θ1) w = R(h2, θ2) u.
                    let pairs = sp2(&w, &u, &h[0], &h[1]);
                    for &(a, t2) in pairs.as_slice() {
                        wrist.solve([a.negated(), t2, t3], t3s.exact && pairs.exact, hopeless, out)?;
                    }
                }
            }
            PositionCase::LastTwoIntersect => {
                // R1ᵀ w - p12 = R2 R3 p34: its length fixes θ1.
                let t1s = sp3_squared(&w, &p[1], &h[0], p[3].norm_squared());
                let hopeless = !t1s.exact && sp3_hopeless(t1s.residual, p[3].norm());
                if hopeless && skip {
                    return ControlFlow::Continue(());
                }
                for &a in t1s.as_slice() {
                    let y = rotate(&h[0], a, &w) - p[1];
                    // R(h2, -θ2) y = R(h3, θ3) p34.
                    let pairs = sp2(&y, &p[3], &h[1], &h[2]);
                    for &(b, t3) in pairs.as_slice() {
                        let exact = t1s.exact && pairs.exact;
                        wrist.solve([a.negated(), b.negated(), t3], exact, hopeless, out)?;
                    }
                }
            }
            PositionCase::LastTwoParallel => {
                // h2ᵀ R1ᵀ w = h2ᵀ (p12 + p23 + p34), as R2, R3 turn about h2.
                let t1s = sp4(&w, &h[1], &h[0], self.d1);
                let hopeless1 = !t1s.exact && exceeds(t1s.residual, bound, self.reach);
                if hopeless1 && skip {
                    return ControlFlow::Continue(());
                }
                for &t1 in t1s.as_slice() {
                    let v = rotate(&h[0], t1.negated(), &w) - p[1];
                    // v = R2 (p23 + R3 p34).
                    let t3s = sp3_squared(&p[3], &(-p[2]), &h[2], v.norm_squared());
                    // Holds for the candidates sharing θ1 only.
                    let conditional = prune.is_some_and(|b| b.conditional);
                    let hopeless = hopeless1 || (conditional && !t3s.exact && sp3_hopeless(t3s.residual, v.norm()));
                    if hopeless && skip {
                        continue;
                    }
                    for &t3 in t3s.as_slice() {
                        let u = p[2] + rotate(&h[2], t3, &p[3]);
                        let t2 = sp1(&u, &v, &h[1]);
                        wrist.solve([t1, t2, t3], t1s.exact && t3s.exact, hopeless, out)?;
                    }
                }
            }
        }
        ControlFlow::Continue(())
    }
}

/// The wrist problem of one query: `R06 h6` and `R06 u6`.
struct Wrist<'a> {
    h: &'a [Vector3<Real>; 6],
    bh6: Vector3<Real>,
    bu: Vector3<Real>,
    u6: &'a Vector3<Real>,
}

impl Wrist<'_> {
    /// θ4–θ6 from `R4 R5 R6 = B = (R1 R2 R3)ᵀ R06`, applied to vectors.
    #[inline]
    fn solve(&self, arm: [Turn; 3], exact: bool, hopeless: bool, out: &mut impl Emit) -> ControlFlow<()> {
        let h = self.h;
        let back = |x: &Vector3<Real>| {
            let x = rotate(&h[0], arm[0].negated(), x);
            let x = rotate(&h[1], arm[1].negated(), &x);
            rotate(&h[2], arm[2].negated(), &x)
        };
        let (bh6, bu) = (back(&self.bh6), back(&self.bu));
        // R(h4, -θ4) B h6 = R(h5, θ5) h6.
        let pairs = sp2(&bh6, &h[5], &h[3], &h[4]);
        let mut arm_angles: Option<[Real; 3]> = None;
        for &(a, t5) in pairs.as_slice() {
            out.emit_lazy(
                || {
                    // R6 u6 = R5ᵀ R4ᵀ B u6.
                    let q = rotate(&h[4], t5.negated(), &rotate(&h[3], a, &bu));
                    let a6 = sp1_angle(self.u6, &q, &h[5]);
                    let [a1, a2, a3] = *arm_angles.get_or_insert_with(|| arm.map(Turn::angle));
                    [a1, a2, a3, a.negated().angle(), t5.angle(), a6]
                },
                exact && pairs.exact,
                hopeless,
            )?;
        }
        ControlFlow::Continue(())
    }
}
