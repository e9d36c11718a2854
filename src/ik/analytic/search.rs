//! 6R chains with axes 2, 3 intersecting and axes 5, 6 intersecting, and no
//! closed form (e.g. the paper arm with joint 3, 4 or 5 locked, read as given or
//! from the tool): a 1-D search over θ1 (after IK-Geo's 1-D search solvers).
//!
//! With `p23 = 0` (both points at the 2–3 intersection) and `p56 = 0` (at the
//! 5–6 intersection) the 5–6 point `w = p_0T - p01 - R06 p6T` obeys
//! `R1ᵀ w - p12 = R2 R3 (p34 + R4 p45)`. For a fixed θ1:
//! - the length fixes θ4 (subproblem 3), then `(θ2, θ3)` (subproblem 2): four
//!   branches `b = (θ4 root, subproblem-2 root)`;
//! - `R5 R6 = B = (R1R2R3R4)ᵀ R06` has a solution iff `h5ᵀ B h6 = h5ᵀ h6`, so the
//!   scalar error `e_b(θ1) = (R1R2R3R4 h5)ᵀ (R06 h6) - h5ᵀ h6` must vanish.
//!
//! Each branch's subproblems fall back to their least-squares answer where no
//! exact one exists, and the two roots of a subproblem meet where the exact ones
//! end, so every `e_b` is continuous in θ1. Its zeros are bracketed by sign
//! changes on a fixed grid of [`SEARCH_SAMPLES`] values, refined by the Illinois
//! method, and the six angles are polished by Newton steps on the full pose.
//! Every candidate is emitted as not exact, so the caller checks it by FK; a zero
//! in a least-squares stretch (no real solution) fails that check. Tangential
//! zeros (no sign change) are missed: they are non-generic poses.

use super::chain::{Emit, Kin};
use super::classify::{ChainGeometry, perpendicular};
use super::subproblems::{Turn, rot, rotate, sp1, sp2, sp3_squared};
use crate::math::{Matrix3, Matrix6, Real, Vector3, Vector6, orientation_error, wrap_angle};
use std::f64::consts::{PI, TAU};
use std::ops::ControlFlow;

/// Grid values of θ1 on which every branch error is sampled.
pub const SEARCH_SAMPLES: usize = 2048;
/// Branches per θ1: two θ4 roots × two `(θ2, θ3)` roots.
const BRANCHES: usize = 4;
/// The Illinois refinement stops when the bracket is this narrow (rad).
const BRACKET_TOLERANCE: Real = 1e-13;
/// Candidates remembered per query for [`SEARCH_DUPLICATE`] (a 6R chain has at
/// most 16 solutions; later ones are still emitted, unchecked).
const MAX_CANDIDATES: usize = 32;
/// Two candidates closer than this (rad, every joint) are one zero found twice.
const SEARCH_DUPLICATE: Real = 1e-6;
/// Bisections locating where a branch's subproblems stop being exact.
const EDGE_BISECTIONS: usize = 40;
/// Refinement iterations at most per bracket.
const MAX_REFINE: usize = 60;
/// Newton steps at most on the six angles.
const MAX_POLISH: usize = 4;
/// Largest Newton step (rad, any joint) taken; a larger one means the Jacobian
/// is near singular and the search's own angles are kept.
const MAX_POLISH_STEP: Real = 0.1;
/// Newton stops once the pose error (m + rad) is below this.
const POLISH_TOLERANCE: Real = 1e-15;

/// Precomputed constants of one two-intersecting-pairs chain.
#[derive(Debug, Clone)]
pub(super) struct Search {
    k: Kin,
    /// `h5ᵀ h6`.
    h56: Real,
    /// A unit vector normal to `h6`.
    u6: Vector3<Real>,
}

/// Candidates emitted so far in one query (on the stack).
struct Seen {
    thetas: [[Real; 6]; MAX_CANDIDATES],
    count: usize,
}

/// One query's fixed data.
struct Query {
    r0t: Matrix3<Real>,
    p0t: Vector3<Real>,
    r06: Matrix3<Real>,
    /// `w`, see the module doc.
    w: Vector3<Real>,
    /// `R06 h6`.
    r06h6: Vector3<Real>,
}

impl Search {
    /// `None` unless axes 2, 3 and axes 5, 6 intersect.
    pub fn new(g: &ChainGeometry) -> Option<Search> {
        let mut point = g.point;
        let x = g.intersection(1, 2)?;
        point[1] = x;
        point[2] = x;
        let c = g.intersection(4, 5)?;
        point[4] = c;
        point[5] = c;
        let k = Kin::new(g, &point);
        Some(Search {
            h56: k.h[4].dot(&k.h[5]),
            u6: perpendicular(&k.h[5]),
            k,
        })
    }

    /// The branch `b`'s angles θ1–θ4 at `t1` and its error `e_b`.
    #[inline]
    fn branch(&self, q: &Query, t1: Turn, b: usize) -> ([Turn; 4], Real) {
        let (h, p) = (&self.k.h, &self.k.p);
        let y = rotate(&h[0], t1.negated(), &q.w) - p[1];
        let t4s = sp3_squared(&p[4], &(-p[3]), &h[3], y.norm_squared());
        let t4 = t4s.turns[b >> 1];
        let u = p[3] + rotate(&h[3], t4, &p[4]);
        // R(h2, -θ2) y = R(h3, θ3) u.
        let pairs = sp2(&y, &u, &h[1], &h[2]);
        let (a, t3) = pairs.pairs[b & 1];
        let t2 = a.negated();
        let v = rotate(
            &h[0],
            t1,
            &rotate(&h[1], t2, &rotate(&h[2], t3, &rotate(&h[3], t4, &h[4]))),
        );
        ([t1, t2, t3, t4], v.dot(&q.r06h6) - self.h56)
    }

    /// The errors of all four branches at `t1`, and whether each branch's
    /// subproblems are exact there.
    #[inline]
    fn errors(&self, q: &Query, t1: Turn) -> ([Real; BRANCHES], [bool; BRANCHES]) {
        let (h, p) = (&self.k.h, &self.k.p);
        let y = rotate(&h[0], t1.negated(), &q.w) - p[1];
        let t4s = sp3_squared(&p[4], &(-p[3]), &h[3], y.norm_squared());
        let mut e = [0.0; BRANCHES];
        let mut exact = [false; BRANCHES];
        for (i4, t4) in t4s.turns.iter().enumerate() {
            let u = p[3] + rotate(&h[3], *t4, &p[4]);
            let h5 = rotate(&h[3], *t4, &h[4]);
            let pairs = sp2(&y, &u, &h[1], &h[2]);
            for (i2, (a, t3)) in pairs.pairs.iter().enumerate() {
                let v = rotate(&h[0], t1, &rotate(&h[1], a.negated(), &rotate(&h[2], *t3, &h5)));
                e[2 * i4 + i2] = v.dot(&q.r06h6) - self.h56;
                exact[2 * i4 + i2] = t4s.exact && pairs.exact;
            }
        }
        (e, exact)
    }

    /// Whether branch `b`'s subproblems are exact at `t1`.
    #[inline]
    fn branch_exact(&self, q: &Query, t1: Turn, b: usize) -> bool {
        let (h, p) = (&self.k.h, &self.k.p);
        let y = rotate(&h[0], t1.negated(), &q.w) - p[1];
        let t4s = sp3_squared(&p[4], &(-p[3]), &h[3], y.norm_squared());
        let u = p[3] + rotate(&h[3], t4s.turns[b >> 1], &p[4]);
        t4s.exact && sp2(&y, &u, &h[1], &h[2]).exact
    }

    /// The point in `[a, c]` where branch `b` turns from exact to least squares
    /// (or back), by bisection; `exact_a` is its state at `a`.
    fn edge(&self, q: &Query, b: usize, mut a: Real, exact_a: bool, mut c: Real) -> Real {
        for _ in 0..EDGE_BISECTIONS {
            let m = 0.5 * (a + c);
            if self.branch_exact(q, Turn::from_angle(m), b) == exact_a {
                a = m;
            } else {
                c = m;
            }
        }
        // The side that is exact.
        if exact_a { a } else { c }
    }

    /// Refines and emits a zero of branch `b` in `[a, c]` if the signs differ.
    fn bracket(
        &self,
        q: &Query,
        b: usize,
        ends: [(Real, Real); 2],
        seen: &mut Seen,
        out: &mut impl Emit,
    ) -> ControlFlow<()> {
        let [(a, ea), (c, ec)] = ends;
        if (ea < 0.0) != (ec < 0.0) || ea == 0.0 {
            let t1 = self.refine(q, b, a, ea, c, ec);
            let theta = self.finish(q, t1, b);
            if Search::repeats(&seen.thetas[..seen.count], &theta) {
                return ControlFlow::Continue(());
            }
            if seen.count < seen.thetas.len() {
                seen.thetas[seen.count] = theta;
                seen.count += 1;
            }
            out.emit(&theta, false)?;
        }
        ControlFlow::Continue(())
    }

    /// Every candidate for `(R_0T, p_0T)`.
    pub fn solve(&self, r0t: &Matrix3<Real>, p0t: &Vector3<Real>, out: &mut impl Emit) -> ControlFlow<()> {
        let (h, p) = (&self.k.h, &self.k.p);
        let r06 = r0t * self.k.r6t.transpose();
        let q = Query {
            r0t: *r0t,
            p0t: *p0t,
            w: p0t - p[0] - r06 * p[6],
            r06h6: r06 * h[5],
            r06,
        };
        if !q.w.iter().chain(q.r06h6.iter()).all(|v| v.is_finite()) {
            return ControlFlow::Continue(());
        }
        let step = TAU / SEARCH_SAMPLES as Real;
        let angle = |j: usize| -PI + step * j as Real;
        let mut seen = Seen {
            thetas: [[0.0; 6]; MAX_CANDIDATES],
            count: 0,
        };
        let first = self.errors(&q, Turn::from_angle(angle(0)));
        let mut prev = first;
        for j in 0..SEARCH_SAMPLES {
            let next = if j + 1 == SEARCH_SAMPLES {
                first
            } else {
                self.errors(&q, Turn::from_angle(angle(j + 1)))
            };
            let (a, c) = (angle(j), angle(j) + step);
            for b in 0..BRANCHES {
                let (ea, ec) = (prev.0[b], next.0[b]);
                if prev.1[b] == next.1[b] {
                    self.bracket(&q, b, [(a, ea), (c, ec)], &mut seen, out)?;
                    continue;
                }
                // The branch ends (or starts) inside the cell, where its zeros
                // crowd: split the cell at the edge so that the least-squares
                // continuation cannot hide a sign change.
                let x = self.edge(&q, b, a, prev.1[b], c);
                let ex = self.branch(&q, Turn::from_angle(x), b).1;
                self.bracket(&q, b, [(a, ea), (x, ex)], &mut seen, out)?;
                self.bracket(&q, b, [(x, ex), (c, ec)], &mut seen, out)?;
            }
            prev = next;
        }
        ControlFlow::Continue(())
    }

    /// A zero of `e_b` in `[a, c]` (signs of `ea`, `ec` differ) by the Illinois method.
    fn refine(&self, q: &Query, b: usize, mut a: Real, mut ea: Real, mut c: Real, mut ec: Real) -> Real {
        if ea == 0.0 {
            return a;
        }
        let mut side = 0i8;
        for _ in 0..MAX_REFINE {
            if (c - a).abs() < BRACKET_TOLERANCE {
                break;
            }
            let x = (a * ec - c * ea) / (ec - ea);
            let x = if x > a.min(c) && x < a.max(c) { x } else { 0.5 * (a + c) };
            let ex = self.branch(q, Turn::from_angle(x), b).1;
            if ex == 0.0 {
                return x;
            }
            if (ex < 0.0) == (ec < 0.0) {
                c = x;
                ec = ex;
                if side == -1 {
                    ea *= 0.5;
                }
                side = -1;
            } else {
                a = x;
                ea = ex;
                if side == 1 {
                    ec *= 0.5;
                }
                side = 1;
            }
        }
        if ea.abs() < ec.abs() { a } else { c }
    }

    /// θ5, θ6 for θ1–θ4 of branch `b` at `t1`, polished.
    fn finish(&self, q: &Query, t1: Real, b: usize) -> [Real; 6] {
        let h = &self.k.h;
        let (arm, _) = self.branch(q, Turn::from_angle(t1), b);
        let r04 = rot(&h[0], arm[0]) * rot(&h[1], arm[1]) * rot(&h[2], arm[2]) * rot(&h[3], arm[3]);
        let bm = r04.transpose() * q.r06;
        // R5 h6 = B h6, then R6 u6 = R5ᵀ B u6.
        let t5 = sp1(&h[5], &(bm * h[5]), &h[4]);
        let t6 = sp1(&self.u6, &rotate(&h[4], t5.negated(), &(bm * self.u6)), &h[5]);
        let mut theta = [
            arm[0].angle(),
            arm[1].angle(),
            arm[2].angle(),
            arm[3].angle(),
            t5.angle(),
            t6.angle(),
        ];
        self.polish(q, &mut theta);
        theta
    }

    /// Whether `theta` repeats an already emitted candidate (two brackets of one
    /// zero, or the cells on both sides of a branch edge).
    fn repeats(seen: &[[Real; 6]], theta: &[Real; 6]) -> bool {
        seen.iter().any(|s| {
            s.iter()
                .zip(theta)
                .all(|(a, b)| wrap_angle(a - b).abs() < SEARCH_DUPLICATE)
        })
    }

    /// Newton steps on the six angles towards the target pose (space Jacobian at
    /// the tool point); keeps the last step only if it lowered the error.
    fn polish(&self, q: &Query, theta: &mut [Real; 6]) {
        let mut best = self.pose_error(q, theta).0;
        for _ in 0..MAX_POLISH {
            if best.norm() < POLISH_TOLERANCE {
                break;
            }
            let (err, jac) = self.pose_error(q, theta);
            let Some(step) = jac.lu().solve(&err) else {
                return;
            };
            // Near a singular configuration the step is large or not finite: keep θ.
            if !step.iter().all(|s| s.abs() <= MAX_POLISH_STEP) {
                return;
            }
            let mut trial = *theta;
            for (t, s) in trial.iter_mut().zip(step.iter()) {
                *t = wrap_angle(*t + s);
            }
            let e = self.pose_error(q, &trial).0;
            if e.norm() >= best.norm() {
                return;
            }
            *theta = trial;
            best = e;
        }
    }

    /// The pose error `(target - reached position, orientation error)` at θ
    /// (world frame) and the space Jacobian of the tool point.
    fn pose_error(&self, q: &Query, theta: &[Real; 6]) -> (Vector6<Real>, Matrix6<Real>) {
        let (h, p) = (&self.k.h, &self.k.p);
        let mut r = Matrix3::identity();
        let mut o = p[0];
        let mut axes = [Vector3::zeros(); 6];
        let mut origins = [Vector3::zeros(); 6];
        for i in 0..6 {
            if i > 0 {
                o += r * p[i];
            }
            axes[i] = r * h[i];
            origins[i] = o;
            r *= rot(&h[i], Turn::from_angle(theta[i]));
        }
        let tool = o + r * p[6];
        let rt = r * self.k.r6t;
        let dp = q.p0t - tool;
        let dr = orientation_error(&q.r0t, &rt);
        let mut jac = Matrix6::zeros();
        for i in 0..6 {
            let lin = axes[i].cross(&(tool - origins[i]));
            for k in 0..3 {
                jac[(k, i)] = lin[k];
                jac[(k + 3, i)] = axes[i][k];
            }
        }
        (Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z), jac)
    }
}
