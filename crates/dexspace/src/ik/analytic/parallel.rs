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

use super::chain::{Emit, Kin, Pruning, exceeds, wrap_pi};
use super::classify::{ChainGeometry, perpendicular};
use super::subproblems::{Rotor, Sp4Axis, Sp4Fixed, Turn, rotate, sp1_angle, sp1_sin_cos};
use crate::math::{Matrix3, Real, Vector3, fast_atan2};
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
    /// `|p6T|` (m), for the wrist bound of [`super::chain::Pruning`].
    p6t_norm: Real,
    /// Length scale (m) of the wrist point: `|p12| + ⋯ + |p45|`, at least 1.
    reach: Real,
    /// `|p23| + |p34|` (m): the elbow's reach.
    elbow: Real,
    /// The subproblems' and rotations' constant parts (bit-identical to the
    /// plain [`super::subproblems`] calls): θ1 from `wᵀR(h1, θ1)h2 = d1`, θ5,
    /// θ3, and `R1 h2`, `R1 u2`, `R1 (h2 × u2)`, `R5ᵀ u2`, `R(h2, φ) p45`, `R3 p34`
    /// (`u2` a unit vector normal to `h2`).
    sp4_t1: Sp4Axis,
    sp4_t5: Sp4Fixed,
    sp3_t3: Sp4Fixed,
    r1h2: Rotor,
    r1u2: Rotor,
    r1v2: Rotor,
    r5u2: Rotor,
    /// `R5ᵀ h2 = q0 + cos θ5 q1 + sin θ5 q2`.
    r5h2: [Vector3<Real>; 3],
    r2p45: Rotor,
    r3p34: Rotor,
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
        let (h, p) = (&k.h, &k.p);
        let u2 = perpendicular(&h2);
        Some(ThreeParallel {
            sp4_t1: Sp4Axis::new(&h[1], &h[0]),
            sp4_t5: Sp4Fixed::new(&h[1], &h[5], &h[4]),
            sp3_t3: Sp4Fixed::sp3(&p[3], &(-p[2]), &h[2]),
            r1h2: Rotor::new(&h[0], &h[1]),
            r1u2: Rotor::new(&h[0], &u2),
            r1v2: Rotor::new(&h[0], &h2.cross(&u2)),
            r5h2: {
                let kp = h[4].dot(&h[1]);
                [h[4] * kp, h[1] - h[4] * kp, -h[4].cross(&h[1])]
            },
            r5u2: Rotor::new(&h[4], &u2),
            r2p45: Rotor::new(&h[1], &p[4]),
            r3p34: Rotor::new(&h[2], &p[3]),
            d1,
            s3,
            s4,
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
    ///
    /// An [`Emit::EAGER`] receiver gets the candidates as one [`Batch`].
    #[inline]
    pub fn solve<O: Emit>(&self, r0t: &Matrix3<Real>, p0t: &Vector3<Real>, out: &mut O) -> ControlFlow<()> {
        self.solve_with(&self.rotation_terms(r0t), p0t, out)
    }

    /// The terms of [`ThreeParallel::solve`] that depend on `R_0T` alone, for
    /// queries sharing a target rotation (a map's attitude at every cube).
    pub fn rotation_terms(&self, r0t: &Matrix3<Real>) -> RotationTerms {
        let r06 = r0t * self.k.r6t.transpose();
        RotationTerms {
            r06,
            r06p6: r06 * self.k.p[6],
            r06h6: Rotor::new(&self.k.h[0], &(r06 * self.k.h[5])),
        }
    }

    /// [`ThreeParallel::solve`] with the rotation's terms computed beforehand
    /// (the same operations, so the same candidates to the bit).
    pub fn solve_with<O: Emit>(&self, terms: &RotationTerms, p0t: &Vector3<Real>, out: &mut O) -> ControlFlow<()> {
        let (h, p) = (&self.k.h, &self.k.p);
        let Bounds {
            skip,
            wrist_bound,
            conditional,
            orientation_bound,
        } = Bounds::new(out.pruning(), self.p6t_norm);
        let RotationTerms { r06, r06p6, r06h6 } = *terms;
        let w = p0t - p[0] - r06p6;
        // wᵀ R1 h2 = d1.
        let t1s = self.sp4_t1.solve(&w, self.d1);
        let hopeless1 = !t1s.exact && exceeds(t1s.residual, wrist_bound, self.reach);
        if hopeless1 && skip {
            return ControlFlow::Continue(());
        }
        let r1w_of = Rotor::new(&h[0], &w);
        let mut batch = Batch::new(t1s.distinct());
        for &t1 in t1s.as_slice() {
            // Angles shared by a branch's candidates, computed once when first needed.
            let mut a1: Option<Real> = None;
            // The batch serves eager receivers only (dead code for the others).
            if O::EAGER {
                batch.push_t1(t1);
            }
            // A = R1ᵀ R06 = R2 R3 R4 R5 R6.
            let t5s = self.sp4_t5.solve(h[1].dot(&r06h6.apply(t1.negated())));
            let hopeless5 = hopeless1 || (!t5s.exact && exceeds(t5s.residual, orientation_bound, 1.0));
            if hopeless5 && skip {
                continue;
            }
            if O::EAGER {
                batch.distinct &= t5s.distinct();
            }
            let r1w = r1w_of.apply(t1.negated());
            let ([c6, s6], [phi_c, phi_s]) = self.wrist_terms(&r06, t1);
            for &t5 in t5s.as_slice() {
                let mut a56phi: Option<[Real; 3]> = None;
                let (t6, phi, v) = self.elbow_target(&r1w, [&c6, &s6], [&phi_c, &phi_s], t5);
                let v2 = v.norm_squared();
                let t3s = self.sp3_t3.solve_sp3(v2);
                let exact = t1s.exact && t5s.exact && t3s.exact;
                let hopeless3 = conditional && !t3s.exact && self.elbow_hopeless(t3s.residual, v2, wrist_bound);
                if (hopeless3 && skip)
                    || (!O::EAGER
                        && !t3s.as_slice().is_empty()
                        && out.skip_wrist(|| wrist_angles(&mut a56phi, [t5, t6, phi])))
                {
                    continue;
                }
                if O::EAGER {
                    batch.distinct &= t3s.distinct();
                    batch.push_t5([t5, t6, phi]);
                }
                let hopeless = hopeless5 || hopeless3;
                for &t3 in t3s.as_slice() {
                    if O::EAGER {
                        let u = p[2] + self.r3p34.apply(t3);
                        batch.push_t3(t3, sp1_sin_cos(&u, &v, &h[1]), exact, hopeless);
                        continue;
                    }
                    let u = p[2] + self.r3p34.apply(t3);
                    if !hopeless && self.skip_arm(out, [t1, t3], [&u, &v], exact) {
                        continue;
                    }
                    out.emit_lazy(
                        || {
                            let a1 = *a1.get_or_insert_with(|| t1.angle());
                            let [a5, a6, a_phi] = wrist_angles(&mut a56phi, [t5, t6, phi]);
                            let a2 = sp1_angle(&u, &v, &h[1]);
                            self.candidate(a1, a2, t3.angle(), [a5, a6, a_phi])
                        },
                        exact,
                        hopeless,
                    )?;
                }
            }
        }
        if O::EAGER {
            batch.emit(self, out)
        } else {
            ControlFlow::Continue(())
        }
    }

    /// [`ThreeParallel::solve_with`] for a receiver that skips hopeless branches,
    /// applies the conditional bounds and takes every exact candidate (limits
    /// spanning full turns): `Some(true)` at the first exact candidate,
    /// `Some(false)` when every branch is hopeless, `None` when a candidate would
    /// need the receiver's FK check (then `solve_with` decides). The same
    /// operations on every value a decision reads, so the same answer; no angle,
    /// no θ3 root and no candidate batch is formed.
    #[inline]
    pub fn reaches_exactly(&self, terms: &RotationTerms, p0t: &Vector3<Real>, prune: Pruning) -> Option<bool> {
        if !(prune.skip && prune.conditional) {
            return None;
        }
        let (h, p) = (&self.k.h, &self.k.p);
        let bounds = Bounds::new(Some(prune), self.p6t_norm);
        let RotationTerms { r06, r06p6, r06h6 } = *terms;
        let w = p0t - p[0] - r06p6;
        let t1s = self.sp4_t1.solve(&w, self.d1);
        if !t1s.exact {
            // Every candidate would be inexact: hopeless, or FK-checked.
            return exceeds(t1s.residual, bounds.wrist_bound, self.reach).then_some(false);
        }
        let r1w_of = Rotor::new(&h[0], &w);
        for &t1 in t1s.as_slice() {
            let t5s = self.sp4_t5.solve(h[1].dot(&r06h6.apply(t1.negated())));
            if !t5s.exact {
                if exceeds(t5s.residual, bounds.orientation_bound, 1.0) {
                    continue;
                }
                return None;
            }
            let r1w = r1w_of.apply(t1.negated());
            let ([c6, s6], [phi_c, phi_s]) = self.wrist_terms(&r06, t1);
            for &t5 in t5s.as_slice() {
                let (_, _, v) = self.elbow_target(&r1w, [&c6, &s6], [&phi_c, &phi_s], t5);
                let v2 = v.norm_squared();
                if self.sp3_t3.sp3_exact(v2) {
                    return Some(true);
                }
                let residual = self.sp3_t3.solve_sp3(v2).residual;
                if !self.elbow_hopeless(residual, v2, bounds.wrist_bound) {
                    return None;
                }
            }
        }
        Some(false)
    }

    /// [`Emit::skip_arm`] for the candidate of turns θ1, θ3 whose θ2 is
    /// subproblem 1's from `u` to `v` (the turns of its angles).
    #[inline(always)]
    fn skip_arm<O: Emit>(&self, out: &mut O, [t1, t3]: [Turn; 2], [u, v]: [&Vector3<Real>; 2], exact: bool) -> bool {
        let arm = || {
            let (s2, c2) = sp1_sin_cos(u, v, &self.k.h[1]);
            let t2 = Turn::normalised(c2, s2);
            [[t1.c, t1.s], [t2.c, t2.s], [t3.c, t3.s]]
        };
        out.skip_arm(arm, exact)
    }

    /// The θ1 branch's linear forms in `(1, cos θ5, sin θ5)` of θ6's cosine and
    /// sine, and the vectors whose dot products with `y = R6ᵀR5ᵀ u2` are φ's.
    #[inline(always)]
    fn wrist_terms(&self, r06: &Matrix3<Real>, t1: Turn) -> ([[Real; 3]; 2], [Vector3<Real>; 2]) {
        let h6 = &self.k.h[5];
        // Aᵀ h2 = R06ᵀ R1 h2; θ6 = sp1(Aᵀh2, R5ᵀh2, h6), whose cosine
        // `Pᵀ R5ᵀh2` and sine `Qᵀ R5ᵀh2` are linear in (cos θ5, sin θ5).
        let ath2 = r06.tr_mul(&self.r1h2.apply(t1));
        let pp = ath2 - h6 * h6.dot(&ath2);
        let qq = h6.cross(&ath2);
        let c6 = self.r5h2.map(|x| pp.dot(&x));
        let s6 = self.r5h2.map(|x| qq.dot(&x));
        // φ = sp1(u2, A R6ᵀR5ᵀ u2, h2): cosine and sine are (R06ᵀR1 u2)ᵀy and
        // (R06ᵀR1 (h2 × u2))ᵀy with y = R6ᵀR5ᵀ u2 (u2 ⊥ h2).
        let phi_c = r06.tr_mul(&self.r1u2.apply(t1));
        let phi_s = r06.tr_mul(&self.r1v2.apply(t1));
        ([c6, s6], [phi_c, phi_s])
    }

    /// θ6 and φ of one θ5 root of the θ1 branch whose wrist point is `r1w` (with
    /// [`ThreeParallel::wrist_terms`]' forms), and the vector v = R2 (p23 + R3 p34)
    /// whose length θ3's subproblem 3 takes. One function, so that
    /// [`ThreeParallel::solve_with`] and [`ThreeParallel::reaches_exactly`] decide
    /// on the same bits.
    #[inline(always)]
    fn elbow_target(
        &self,
        r1w: &Vector3<Real>,
        [c6, s6]: [&[Real; 3]; 2],
        [phi_c, phi_s]: [&Vector3<Real>; 2],
        t5: Turn,
    ) -> (Turn, Turn, Vector3<Real>) {
        let (c5, s5) = (t5.c, t5.s);
        let t6 = Turn::normalised(c6[0] + c5 * c6[1] + s5 * c6[2], s6[0] + c5 * s6[1] + s5 * s6[2]);
        let y = rotate(&self.k.h[5], t6.negated(), &self.r5u2.apply(t5.negated()));
        let phi = Turn::normalised(phi_c.dot(&y), phi_s.dot(&y));
        let v = r1w - self.k.p[1] - self.r2p45.apply(phi);
        (t6, phi, v)
    }

    /// Whether θ3's subproblem-3 residual on `|v|² = v2` is hopeless (see [`ThreeParallel::solve`]).
    #[inline(always)]
    fn elbow_hopeless(&self, residual: Real, v2: Real, wrist_bound: Real) -> bool {
        let bound = 0.5 * wrist_bound * (2.0 * v2.sqrt() + wrist_bound);
        let scale = (self.elbow + v2.sqrt()).powi(2).max(1.0);
        exceeds(residual, bound, scale)
    }

    /// The angles of one candidate; `φ = θ2 + s3 θ3 + s4 θ4` gives θ4.
    #[inline(always)]
    fn candidate(&self, a1: Real, a2: Real, a3: Real, [a5, a6, a_phi]: [Real; 3]) -> [Real; 6] {
        let a4 = wrap_pi(self.s4 * (a_phi - a2 - self.s3 * a3));
        [a1, a2, a3, a4, a5, a6]
    }
}

/// θ5, θ6 and φ of a wrist group's turns, computed at the first call.
#[inline(always)]
fn wrist_angles(cache: &mut Option<[Real; 3]>, turns: [Turn; 3]) -> [Real; 3] {
    *cache.get_or_insert_with(|| turns.map(|t| t.angle()))
}

/// The terms of [`ThreeParallel::solve`] fixed by the target rotation `R_0T`:
/// `R06 = R_0T R_6Tᵀ`, `R06 p6T` and the rotor of `R06 h6` about `h1`.
#[derive(Debug, Clone, Copy)]
pub(super) struct RotationTerms {
    r06: Matrix3<Real>,
    r06p6: Vector3<Real>,
    r06h6: Rotor,
}

/// One query's pruning bounds ([`super::chain::Pruning`]; infinite without one).
struct Bounds {
    skip: bool,
    /// The wrist point's move (m).
    wrist_bound: Real,
    /// Bounds on θ5 and θ3 hold for the candidates sharing θ1 (and φ) only.
    conditional: bool,
    /// The orientation tolerance (rad) when `conditional`.
    orientation_bound: Real,
}

impl Bounds {
    #[inline(always)]
    fn new(prune: Option<Pruning>, p6t_norm: Real) -> Bounds {
        let conditional = prune.is_some_and(|b| b.conditional);
        Bounds {
            skip: prune.is_some_and(|b| b.skip),
            wrist_bound: prune.map_or(Real::INFINITY, |b| b.wrist(p6t_norm)),
            conditional,
            orientation_bound: if conditional {
                prune.map_or(Real::INFINITY, |b| b.orientation)
            } else {
                Real::INFINITY
            },
        }
    }
}

/// One candidate of a [`Batch`]: θ3, `(sin, cos)` of θ2 (scaled), whether it
/// is exact and hopeless, and the index of its θ5.
#[derive(Debug, Clone, Copy)]
struct Leaf {
    t3: Turn,
    sc2: (Real, Real),
    exact: bool,
    hopeless: bool,
    i5: usize,
}

/// One query's candidates as turns (at most 2 θ1 × 2 θ5 × 2 θ3), their angles
/// computed together at the end.
struct Batch {
    t1: [Turn; 2],
    n1: usize,
    /// `[θ5, θ6, φ]` and the index of its θ1.
    t5: [([Turn; 3], usize); 4],
    n5: usize,
    t3: [Leaf; 8],
    n3: usize,
    /// Every split so far had distinct roots.
    distinct: bool,
}

impl Batch {
    #[inline(always)]
    fn new(distinct: bool) -> Batch {
        let z = Turn::ZERO;
        Batch {
            t1: [z; 2],
            n1: 0,
            t5: [([z; 3], 0); 4],
            n5: 0,
            t3: [Leaf {
                t3: z,
                sc2: (0.0, 0.0),
                exact: false,
                hopeless: false,
                i5: 0,
            }; 8],
            n3: 0,
            distinct,
        }
    }

    #[inline(always)]
    fn push_t1(&mut self, t1: Turn) {
        self.t1[self.n1] = t1;
        self.n1 += 1;
    }

    #[inline(always)]
    fn push_t5(&mut self, t: [Turn; 3]) {
        self.t5[self.n5] = (t, self.n1 - 1);
        self.n5 += 1;
    }

    #[inline(always)]
    fn push_t3(&mut self, t3: Turn, sc2: (Real, Real), exact: bool, hopeless: bool) {
        self.t3[self.n3] = Leaf {
            t3,
            sc2,
            exact,
            hopeless,
            i5: self.n5 - 1,
        };
        self.n3 += 1;
    }

    /// Every angle (independent `atan2`s, overlapped), then the candidates in order.
    #[inline(always)]
    fn emit(&self, s: &ThreeParallel, out: &mut impl Emit) -> ControlFlow<()> {
        let mut a1 = [0.0; 2];
        for (a, t) in a1.iter_mut().zip(&self.t1[..self.n1]) {
            *a = t.angle();
        }
        let mut a5 = [[0.0; 3]; 4];
        for (a, (t, _)) in a5.iter_mut().zip(&self.t5[..self.n5]) {
            *a = [t[0].angle(), t[1].angle(), t[2].angle()];
        }
        let mut a3 = [[0.0; 2]; 8];
        for (a, l) in a3.iter_mut().zip(&self.t3[..self.n3]) {
            *a = [fast_atan2(l.sc2.0, l.sc2.1), l.t3.angle()];
        }
        out.distinct(self.distinct);
        let mut flow = ControlFlow::Continue(());
        for (l, &[a2, a3]) in self.t3[..self.n3].iter().zip(&a3) {
            let theta = s.candidate(a1[self.t5[l.i5].1], a2, a3, a5[l.i5]);
            flow = out.emit_lazy(|| theta, l.exact, l.hopeless);
            if flow.is_break() {
                break;
            }
        }
        out.distinct(false);
        flow
    }
}
