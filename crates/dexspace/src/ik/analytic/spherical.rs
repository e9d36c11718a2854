//! 6R chains with a spherical wrist: axes 4, 5, 6 meet in the wrist centre `c`.
//!
//! With every wrist point at `c` (`p45 = p56 = 0`) the wrist centre
//! `w = p_0T - p01 - R06 p6T = R1 p12 + R1R2 p23 + R1R2R3 p34` depends on θ1–θ3
//! only (the position problem); `R4 R5 R6 = (R1R2R3)ᵀ R06` then gives θ4, θ5 by
//! subproblem 2 (on `h6`, which `R6` fixes) and θ6 by subproblem 1.

use super::chain::{Emit, Kin, Pruning, exceeds};
use super::classify::{ChainGeometry, PositionCase, perpendicular};
use super::subproblems::{Rotor, Sp4Axis, Sp4Fixed, Turn, rotate, sp1, sp1_angle, sp1_sin_cos, sp2, sp3_squared};
use crate::math::{Matrix3, Real, Vector3, fast_atan2};
use std::ops::ControlFlow;

/// Precomputed constants of one spherical-wrist chain.
#[derive(Debug, Clone)]
pub(super) struct Spherical {
    pub(super) k: Kin,
    case: PositionCase,
    /// `h2ᵀ(p12 + p23 + p34)` for [`PositionCase::LastTwoParallel`].
    d1: Real,
    /// A unit vector normal to `h6`.
    u6: Vector3<Real>,
    /// `|p6T|` (m), for the wrist bound of [`Pruning`].
    p6t_norm: Real,
    /// `|p12| + |p23| + |p34|` (m), at least 1: the length scale of the position problem.
    reach: Real,
    /// Constant parts (bit-identical to the plain [`super::subproblems`] calls):
    /// θ1 from `h2ᵀR1ᵀw = d1`, θ3 from `|p23 + R3 p34|`, and `R3 p34`.
    sp4_t1: Sp4Axis,
    sp3_t3: Sp4Fixed,
    r3p34: Rotor,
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
            sp4_t1: Sp4Axis::new(&k.h[1], &k.h[0]),
            sp3_t3: Sp4Fixed::sp3(&k.p[3], &(-k.p[2]), &k.h[2]),
            r3p34: Rotor::new(&k.h[2], &k.p[3]),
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
    ///
    /// An [`Emit::EAGER`] receiver gets the candidates as one [`WristBatch`].
    pub fn solve<O: Emit>(&self, r0t: &Matrix3<Real>, p0t: &Vector3<Real>, out: &mut O) -> ControlFlow<()> {
        let (h, p) = (&self.k.h, &self.k.p);
        let prune = out.pruning();
        let r06 = r0t * self.k.r6t.transpose();
        let w = p0t - p[0] - r06 * p[6];
        let q = Query {
            w,
            skip: prune.is_some_and(|b| b.skip),
            bound: prune.map_or(Real::INFINITY, |b: Pruning| b.wrist(self.p6t_norm)),
            scale2: (self.reach + w.norm()).powi(2),
            conditional: prune.is_some_and(|b| b.conditional),
            wrist: Wrist {
                h,
                bh6: r06 * h[5],
                bu: r06 * self.u6,
                u6: &self.u6,
            },
        };
        let mut batch = WristBatch::new();
        match self.case {
            PositionCase::FirstTwoIntersect => self.first_two_intersect(&q, out, &mut batch)?,
            PositionCase::LastTwoIntersect => self.last_two_intersect(&q, out, &mut batch)?,
            PositionCase::LastTwoParallel => self.last_two_parallel(&q, out, &mut batch)?,
        }
        if O::EAGER {
            batch.emit(out)
        } else {
            ControlFlow::Continue(())
        }
    }

    /// Axes 1, 2 intersect: `w = R1 R2 (p23 + R3 p34)`, so `|w|` fixes θ3.
    #[inline(always)]
    fn first_two_intersect<O: Emit>(&self, q: &Query, out: &mut O, batch: &mut WristBatch) -> ControlFlow<()> {
        let (h, p, w) = (&self.k.h, &self.k.p, &q.w);
        let t3s = self.sp3_t3.solve_sp3(w.norm_squared());
        let hopeless = !t3s.exact && q.sp3_hopeless(t3s.residual, w.norm());
        if hopeless && q.skip {
            return ControlFlow::Continue(());
        }
        batch.distinct &= t3s.distinct();
        for &t3 in t3s.as_slice() {
            let u = p[2] + self.r3p34.apply(t3);
            // R(h1, -θ1) w = R(h2, θ2) u.
            let pairs = sp2(w, &u, &h[0], &h[1]);
            batch.distinct &= pairs.distinct();
            for &(a, t2) in pairs.as_slice() {
                let arm = [a.negated(), t2, t3];
                q.wrist.solve(arm, t3s.exact && pairs.exact, hopeless, out, batch)?;
            }
        }
        ControlFlow::Continue(())
    }

    /// Axes 2, 3 intersect: `R1ᵀ w - p12 = R2 R3 p34`, whose length fixes θ1.
    #[inline(always)]
    fn last_two_intersect<O: Emit>(&self, q: &Query, out: &mut O, batch: &mut WristBatch) -> ControlFlow<()> {
        let (h, p, w) = (&self.k.h, &self.k.p, &q.w);
        let t1s = sp3_squared(w, &p[1], &h[0], p[3].norm_squared());
        let hopeless = !t1s.exact && q.sp3_hopeless(t1s.residual, p[3].norm());
        if hopeless && q.skip {
            return ControlFlow::Continue(());
        }
        batch.distinct &= t1s.distinct();
        let r1w = Rotor::new(&h[0], w);
        for &a in t1s.as_slice() {
            let y = r1w.apply(a) - p[1];
            // R(h2, -θ2) y = R(h3, θ3) p34.
            let pairs = sp2(&y, &p[3], &h[1], &h[2]);
            batch.distinct &= pairs.distinct();
            for &(b, t3) in pairs.as_slice() {
                let exact = t1s.exact && pairs.exact;
                q.wrist
                    .solve([a.negated(), b.negated(), t3], exact, hopeless, out, batch)?;
            }
        }
        ControlFlow::Continue(())
    }

    /// Axes 2, 3 parallel: `h2ᵀ R1ᵀ w = h2ᵀ (p12 + p23 + p34)`, as R2, R3 turn about h2.
    #[inline(always)]
    fn last_two_parallel<O: Emit>(&self, q: &Query, out: &mut O, batch: &mut WristBatch) -> ControlFlow<()> {
        let (h, p, w) = (&self.k.h, &self.k.p, &q.w);
        let t1s = self.sp4_t1.solve(w, self.d1);
        let hopeless1 = !t1s.exact && exceeds(t1s.residual, q.bound, self.reach);
        if hopeless1 && q.skip {
            return ControlFlow::Continue(());
        }
        batch.distinct &= t1s.distinct();
        let r1w = Rotor::new(&h[0], w);
        for &t1 in t1s.as_slice() {
            let v = r1w.apply(t1.negated()) - p[1];
            // v = R2 (p23 + R3 p34).
            let t3s = self.sp3_t3.solve_sp3(v.norm_squared());
            // Holds for the candidates sharing θ1 only.
            let hopeless = hopeless1 || (q.conditional && !t3s.exact && q.sp3_hopeless(t3s.residual, v.norm()));
            if hopeless && q.skip {
                continue;
            }
            batch.distinct &= t3s.distinct();
            for &t3 in t3s.as_slice() {
                let u = p[2] + self.r3p34.apply(t3);
                let t2 = sp1(&u, &v, &h[1]);
                q.wrist
                    .solve([t1, t2, t3], t1s.exact && t3s.exact, hopeless, out, batch)?;
            }
        }
        ControlFlow::Continue(())
    }
}

/// The position problem of one query: the wrist centre `w` (m) and the pruning
/// bounds ([`Pruning`]; infinite without one).
struct Query<'a> {
    w: Vector3<Real>,
    skip: bool,
    /// The wrist bound `B` (m).
    bound: Real,
    /// The squared length scale (m²) of the subproblem-3 residuals.
    scale2: Real,
    /// Bounds that hold only among the candidates sharing θ1 apply.
    conditional: bool,
    wrist: Wrist<'a>,
}

impl Query<'_> {
    /// Whether a subproblem-3 residual on the distance `x` (m) is hopeless.
    #[inline(always)]
    fn sp3_hopeless(&self, residual: Real, x: Real) -> bool {
        exceeds(residual, 0.5 * self.bound * (2.0 * x + self.bound), self.scale2)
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
    /// θ4–θ6 from `R4 R5 R6 = B = (R1 R2 R3)ᵀ R06`, applied to vectors; into
    /// `batch` for an [`Emit::EAGER`] receiver.
    #[inline(always)]
    fn solve<O: Emit>(
        &self,
        arm: [Turn; 3],
        exact: bool,
        hopeless: bool,
        out: &mut O,
        batch: &mut WristBatch,
    ) -> ControlFlow<()> {
        let h = self.h;
        let back = |x: &Vector3<Real>| {
            let x = rotate(&h[0], arm[0].negated(), x);
            let x = rotate(&h[1], arm[1].negated(), &x);
            rotate(&h[2], arm[2].negated(), &x)
        };
        let (bh6, bu) = (back(&self.bh6), back(&self.bu));
        // R(h4, -θ4) B h6 = R(h5, θ5) h6.
        let pairs = sp2(&bh6, &h[5], &h[3], &h[4]);
        if O::EAGER {
            batch.distinct &= pairs.distinct();
            batch.arms[batch.n_arms] = arm;
            batch.n_arms += 1;
            for &(a, t5) in pairs.as_slice() {
                let q = rotate(&h[4], t5.negated(), &rotate(&h[3], a, &bu));
                let leaf = WristLeaf {
                    arm: batch.n_arms - 1,
                    a,
                    t5,
                    sc6: sp1_sin_cos(self.u6, &q, &h[5]),
                    exact: exact && pairs.exact,
                    hopeless,
                };
                batch.leaves[batch.n] = leaf;
                batch.n += 1;
            }
            return ControlFlow::Continue(());
        }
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

/// One wrist candidate of a [`WristBatch`]: `(θ4, θ5)` by subproblem 2, θ6's
/// `(sin, cos)` (scaled), and the index of its arm `(θ1, θ2, θ3)`.
#[derive(Debug, Clone, Copy)]
struct WristLeaf {
    arm: usize,
    a: Turn,
    t5: Turn,
    sc6: (Real, Real),
    exact: bool,
    hopeless: bool,
}

/// One query's candidates as turns (at most 4 arms × 2 wrists), their angles
/// computed together at the end.
struct WristBatch {
    arms: [[Turn; 3]; 4],
    n_arms: usize,
    leaves: [WristLeaf; 8],
    n: usize,
    /// Every split so far had distinct roots.
    distinct: bool,
}

impl WristBatch {
    #[inline(always)]
    fn new() -> WristBatch {
        let z = Turn::ZERO;
        let leaf = WristLeaf {
            arm: 0,
            a: z,
            t5: z,
            sc6: (0.0, 0.0),
            exact: false,
            hopeless: false,
        };
        WristBatch {
            arms: [[z; 3]; 4],
            n_arms: 0,
            leaves: [leaf; 8],
            n: 0,
            distinct: true,
        }
    }

    /// Every angle (independent `atan2`s, overlapped), then the candidates in order.
    #[inline(always)]
    fn emit(&self, out: &mut impl Emit) -> ControlFlow<()> {
        let mut arm = [[0.0; 3]; 4];
        for (a, t) in arm.iter_mut().zip(&self.arms[..self.n_arms]) {
            *a = t.map(Turn::angle);
        }
        let mut wrist = [[0.0; 3]; 8];
        for (a, l) in wrist.iter_mut().zip(&self.leaves[..self.n]) {
            *a = [l.a.negated().angle(), l.t5.angle(), fast_atan2(l.sc6.0, l.sc6.1)];
        }
        out.distinct(self.distinct);
        let mut flow = ControlFlow::Continue(());
        for (l, &[a4, a5, a6]) in self.leaves[..self.n].iter().zip(&wrist) {
            let [a1, a2, a3] = arm[l.arm];
            flow = out.emit_lazy(|| [a1, a2, a3, a4, a5, a6], l.exact, l.hopeless);
            if flow.is_break() {
                break;
            }
        }
        out.distinct(false);
        flow
    }
}
