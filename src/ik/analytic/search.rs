//! 6R chains with axes 2, 3 intersecting and axes 5, 6 intersecting, and no
//! closed form (e.g. the paper arm with joint 3, 4 or 5 locked, read as given or
//! from the tool): a 1-D search over θ1 (after IK-Geo's 1-D search solvers).
//!
//! With `p23 = 0` (both points at the 2–3 intersection) and `p56 = 0` (at the
//! 5–6 intersection) the 5–6 point `w = p_0T - p01 - R06 p6T` obeys
//! `y(θ1) = R1ᵀ w - p12 = R2 R3 (p34 + R4 p45)`. For a fixed θ1:
//! - the length `|y|` fixes θ4 (subproblem 3), then `(θ2, θ3)` (subproblem 2):
//!   four branches `b = (θ4 root, subproblem-2 root)`;
//! - `R5 R6 = B = (R1R2R3R4)ᵀ R06` has a solution iff `h5ᵀ B h6 = h5ᵀ h6`, so the
//!   scalar error `e_b(θ1) = (R1R2R3R4 h5)ᵀ (R06 h6) - h5ᵀ h6` must vanish.
//!
//! `|y|²` is a sinusoid in θ1 and `|p34 + R4 p45|` spans a fixed interval, so the
//! θ1 where subproblem 3 is exact form at most two arcs, found in closed form
//! (none: the 5–6 point is out of reach and the query ends before any sampling).
//! The two θ4 roots meet at an arc's ends like `±√(θ1 - end)`; each arc is
//! sampled uniformly in a parameter `u` with `θ1 - end ∝ u²` there
//! ([`smoothstep`]), so every branch error is smooth in `u` up to the ends. The
//! scan ([`scan`](super::search_scan)) finds every zero of every `e_b` on the
//! part of an arc where its subproblem 2 is exact: sign changes between samples,
//! and local minima of `|e_b|` whose curvature allows a zero (tangential zeros
//! and zero pairs inside one cell), refined by golden section; where subproblem 2
//! stops being exact, its discriminant's root is located and added as a sample.
//! The six angles of every zero are polished by Newton steps on the full pose;
//! every candidate is emitted as not exact, so the caller checks it by FK.

use super::chain::{Emit, Kin};
use super::classify::{ChainGeometry, perpendicular};
use super::subproblems::{Turn, rot, rotate, sp1, sp2, sp3_squared};
use crate::math::{Matrix3, Matrix6, Real, Vector3, Vector6, orientation_error, wrap_angle};
use std::ops::ControlFlow;

/// Grid values of θ1 per full turn on which every branch error is sampled (an arc
/// gets its share, at least [`MIN_ARC_SAMPLES`]).
pub const SEARCH_SAMPLES: usize = 64;
/// Fewest sample cells of one arc.
pub(super) const MIN_ARC_SAMPLES: usize = 8;
/// Branches per θ1: two θ4 roots × two `(θ2, θ3)` roots.
pub(super) const BRANCHES: usize = 4;
/// Candidates remembered per query for [`SEARCH_DUPLICATE`] (a 6R chain has at
/// most 16 solutions; later ones are still emitted, unchecked).
const MAX_CANDIDATES: usize = 32;
/// Two candidates closer than this (rad, every joint) are one zero found twice.
const SEARCH_DUPLICATE: Real = 1e-6;
/// Newton steps at most on the six angles.
const MAX_POLISH: usize = 4;
/// Largest Newton step (rad, any joint) taken; a larger one means the Jacobian
/// is near singular and the search's own angles are kept.
const MAX_POLISH_STEP: Real = 0.1;
/// Newton stops once the pose error (m + rad) is below this.
const POLISH_TOLERANCE: Real = 1e-15;
/// How far (m) beyond the exact reach of the 5–6 point the arcs extend, so that a
/// pose out of reach by less than the IK tolerances still gets its least-squares
/// candidate (checked by FK).
const REACH_SLACK: Real = 1e-6;
/// Relative size below which `|y|²` counts as constant in θ1 (the 5–6 point on axis 1).
const FLAT: Real = 1e-14;

/// Precomputed constants of one two-intersecting-pairs chain.
#[derive(Debug, Clone)]
pub(super) struct Search {
    pub(super) k: Kin,
    /// `h5ᵀ h6`.
    h56: Real,
    /// A unit vector normal to `h6`.
    u6: Vector3<Real>,
    /// `|p12|²` and `h1ᵀ p12`.
    p12_sq: Real,
    h1p12: Real,
    /// `h1 × p12`.
    h1xp12: Vector3<Real>,
    /// The interval of `|p34 + R4 p45|²` over θ4 (m²).
    r2: (Real, Real),
}

/// Candidates emitted so far in one query (on the stack).
pub(super) struct Seen {
    thetas: [[Real; 6]; MAX_CANDIDATES],
    count: usize,
}

impl Seen {
    pub(super) fn new() -> Seen {
        Seen {
            thetas: [[0.0; 6]; MAX_CANDIDATES],
            count: 0,
        }
    }
}

/// One query's fixed data.
pub(super) struct Query {
    r0t: Matrix3<Real>,
    p0t: Vector3<Real>,
    r06: Matrix3<Real>,
    /// `w`, see the module doc.
    w: Vector3<Real>,
    /// `R06 h6`.
    r06h6: Vector3<Real>,
}

/// An arc of θ1 where subproblem 3 is exact: `θ1(u) = start + len·smoothstep(u)`, `u ∈ [0, 1]`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Arc {
    pub start: Real,
    pub len: Real,
}

impl Arc {
    /// θ1 (rad) at parameter `u`.
    #[inline]
    pub fn theta(&self, u: Real) -> Real {
        self.start + self.len * smoothstep(u)
    }
}

/// `3u² - 2u³`: flat at both ends, so that `√(θ1 - end)` is smooth in `u`.
#[inline]
pub(super) fn smoothstep(u: Real) -> Real {
    u * u * (3.0 - 2.0 * u)
}

/// Subproblem 2's discriminant for `R(k1, -θ1) p1 = R(k2, θ2) p2` (the same
/// algebra as [`sp2`]): non-negative exactly where it has an exact solution.
#[inline]
fn sp2_discriminant(p1: &Vector3<Real>, p2: &Vector3<Real>, k1: &Vector3<Real>, k2: &Vector3<Real>) -> Real {
    let a1 = k1.dot(p1);
    let a2 = k2.dot(p2);
    let c = k1.dot(k2);
    let n2 = k1.cross(k2).norm_squared();
    let alpha = (a1 - c * a2) / n2;
    let beta = (a2 - c * a1) / n2;
    let x0 = k1 * alpha + k2 * beta;
    (0.5 * (p1.norm_squared() + p2.norm_squared()) - x0.norm_squared()) / n2
}

/// The four branch errors at one θ1 and each θ4 root's subproblem-2 discriminant.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Sample {
    pub e: [Real; BRANCHES],
    pub disc: [Real; 2],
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
        let (h, p) = (&k.h, &k.p);
        // |p34 + R4 p45|² = K + 2(A cos θ4 + B sin θ4 + C).
        let (h4p34, h4p45) = (h[3].dot(&p[3]), h[3].dot(&p[4]));
        let a = p[3].dot(&p[4]) - h4p34 * h4p45;
        let b = p[3].dot(&h[3].cross(&p[4]));
        let base = p[3].norm_squared() + p[4].norm_squared() + 2.0 * h4p34 * h4p45;
        let rho = a.hypot(b);
        Some(Search {
            h56: h[4].dot(&h[5]),
            u6: perpendicular(&h[5]),
            p12_sq: p[1].norm_squared(),
            h1p12: h[0].dot(&p[1]),
            h1xp12: h[0].cross(&p[1]),
            r2: ((base - 2.0 * rho).max(0.0), base + 2.0 * rho),
            k,
        })
    }

    /// The query data of `(R_0T, p_0T)`, `None` for non-finite input.
    pub(super) fn query(&self, r0t: &Matrix3<Real>, p0t: &Vector3<Real>) -> Option<Query> {
        let (h, p) = (&self.k.h, &self.k.p);
        let r06 = r0t * self.k.r6t.transpose();
        let q = Query {
            r0t: *r0t,
            p0t: *p0t,
            w: p0t - p[0] - r06 * p[6],
            r06h6: r06 * h[5],
            r06,
        };
        q.w.iter().chain(q.r06h6.iter()).all(|v| v.is_finite()).then_some(q)
    }

    /// The (at most two) arcs of θ1 where `|y(θ1)|²` lies within the reach of
    /// θ4, widened by [`REACH_SLACK`]; the count is 0 when the 5–6 point is out of
    /// reach for every θ1 (an exact certificate: no solution).
    pub(super) fn arcs(&self, q: &Query) -> ([Arc; 2], usize) {
        use std::f64::consts::PI;
        let h1 = &self.k.h[0];
        // |y|² = |w|² + |p12|² - 2 wᵀR1 p12, wᵀR1 p12 = A cos θ1 + B sin θ1 + C.
        let hw = h1.dot(&q.w);
        let a = q.w.dot(&self.k.p[1]) - hw * self.h1p12;
        let b = q.w.dot(&self.h1xp12);
        let c = hw * self.h1p12;
        let k = q.w.norm_squared() + self.p12_sq;
        let slack = 2.0 * REACH_SLACK * self.r2.1.sqrt() + REACH_SLACK * REACH_SLACK;
        // A cos + B sin ∈ [lo, hi].
        let lo = 0.5 * (k - self.r2.1 - slack) - c;
        let hi = 0.5 * (k - (self.r2.0 - slack).max(0.0)) - c;
        let rho = a.hypot(b);
        let none = [Arc { start: 0.0, len: 0.0 }; 2];
        if rho <= FLAT * k.max(1.0) {
            if lo <= 0.0 && hi >= 0.0 {
                return ([Arc { start: -PI, len: PI }, Arc { start: 0.0, len: PI }], 2);
            }
            return (none, 0);
        }
        let (cl, ch) = (lo / rho, hi / rho);
        if cl > 1.0 || ch < -1.0 {
            return (none, 0);
        }
        let alpha = ch.min(1.0).acos();
        let beta = cl.max(-1.0).acos();
        let phi0 = b.atan2(a);
        let len = beta - alpha;
        (
            [
                Arc {
                    start: phi0 + alpha,
                    len,
                },
                Arc {
                    start: phi0 - beta,
                    len,
                },
            ],
            2,
        )
    }

    /// `y(θ1)`.
    #[inline]
    pub(super) fn y(&self, q: &Query, t1: Turn) -> Vector3<Real> {
        rotate(&self.k.h[0], t1.negated(), &q.w) - self.k.p[1]
    }

    /// The branch `b`'s angles θ1–θ4 at `t1` and its error `e_b`.
    #[inline]
    pub(super) fn branch(&self, q: &Query, t1: Turn, b: usize) -> ([Turn; 4], Real) {
        let (h, p) = (&self.k.h, &self.k.p);
        let y = self.y(q, t1);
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

    /// The subproblem-2 discriminant of θ4 root `i4` at `t1`.
    #[inline]
    pub(super) fn discriminant(&self, q: &Query, t1: Turn, i4: usize) -> Real {
        let (h, p) = (&self.k.h, &self.k.p);
        let y = self.y(q, t1);
        let t4 = sp3_squared(&p[4], &(-p[3]), &h[3], y.norm_squared()).turns[i4];
        let u = p[3] + rotate(&h[3], t4, &p[4]);
        sp2_discriminant(&y, &u, &h[1], &h[2])
    }

    /// All four branch errors and both discriminants at `t1`.
    #[inline]
    pub(super) fn sample(&self, q: &Query, t1: Turn) -> Sample {
        let (h, p) = (&self.k.h, &self.k.p);
        let y = self.y(q, t1);
        let t4s = sp3_squared(&p[4], &(-p[3]), &h[3], y.norm_squared());
        // Branch errors as (R2 R3 R4 h5)ᵀ (R1ᵀ R06 h6): one rotation by θ1 per sample.
        let z = rotate(&h[0], t1.negated(), &q.r06h6);
        let mut s = Sample::default();
        for (i4, t4) in t4s.turns.iter().enumerate() {
            let u = p[3] + rotate(&h[3], *t4, &p[4]);
            s.disc[i4] = sp2_discriminant(&y, &u, &h[1], &h[2]);
            let h5 = rotate(&h[3], *t4, &h[4]);
            let pairs = sp2(&y, &u, &h[1], &h[2]);
            for (i2, (a, t3)) in pairs.pairs.iter().enumerate() {
                let v = rotate(&h[1], a.negated(), &rotate(&h[2], *t3, &h5));
                s.e[2 * i4 + i2] = v.dot(&z) - self.h56;
            }
        }
        s
    }

    /// Finishes the zero of branch `b` at θ1 = `t1` and emits it unless it repeats one.
    pub(super) fn candidate(
        &self,
        q: &Query,
        t1: Real,
        b: usize,
        seen: &mut Seen,
        out: &mut impl Emit,
    ) -> ControlFlow<()> {
        let theta = self.finish(q, t1, b);
        if Search::repeats(&seen.thetas[..seen.count], &theta) {
            return ControlFlow::Continue(());
        }
        if seen.count < seen.thetas.len() {
            seen.thetas[seen.count] = theta;
            seen.count += 1;
        }
        out.emit(&theta, false)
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
