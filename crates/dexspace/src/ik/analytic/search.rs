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
use super::search_certify::Certificate;
use super::subproblems::{Turn, rot, rotate, sp1, sp2, sp3_squared};
use crate::kinematics::sincos::sin_cos;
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
/// For a receiver that only asks whether a solution exists ([`Pruning::skip`](super::chain::Pruning)),
/// Newton stops once the pose error is below this fraction of the smaller
/// tolerance: the FK check then accepts the candidate as surely as a fully
/// polished one (read from the tool the position error grows by at most the
/// orientation error times the reach).
const REACH_ACCURACY: Real = 1e-4;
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
    /// The θ1-independent parts of the branch errors ([`Search::sample`]).
    fast: Fast,
    /// The certificate of no solution, where the chain has its structure (boxed:
    /// the solver enums that hold a search stay within clippy's size ratio).
    pub(super) certificate: Option<Box<Certificate>>,
}

/// Constants of the branch-error evaluation: everything that depends on neither
/// θ1 nor the target, so a sample costs one `(cos, sin)` and no matrix.
#[derive(Debug, Clone)]
struct Fast {
    /// Subproblem 3 for θ4 as subproblem 4 `hᵀR(h4, θ4)p = d` (`h = -p34`,
    /// `p = p45`; [`sp4`](super::subproblems::sp4)'s algebra): `hk·kp`, `|p|² + |h|²`,
    /// the sinusoid's `A`, `B`, `A² + B²`, `√(A² + B²)` and whether it is degenerate.
    hk_kp: Real,
    sq_sum: Real,
    a4: Real,
    b4: Real,
    rho2: Real,
    /// `1 / (A² + B²)`.
    inv_rho2: Real,
    rho: Real,
    flat4: bool,
    /// `u(θ4) = p34 + R4 p45 = ua + cos θ4 uc + sin θ4 us`.
    u: [Vector3<Real>; 3],
    /// `R4 h5 = va + cos θ4 vc + sin θ4 vs`.
    v: [Vector3<Real>; 3],
    /// Subproblem 2 about `h2`, `h3`: `h2ᵀh3`, `h2 × h3`, `|h2 × h3|²` and its inverse.
    c23: Real,
    n23: Vector3<Real>,
    n2: Real,
    inv_n2: Real,
}

/// Relative amplitude below which subproblem 4's sinusoid is degenerate (as in
/// [`sp4`](super::subproblems::sp4)).
const DEGENERATE: Real = 1e-13;

impl Fast {
    fn new(h: &[Vector3<Real>; 6], p: &[Vector3<Real>; 7]) -> Fast {
        let (hq, pp, k) = (-p[3], p[4], h[3]);
        let hk = hq.dot(&k);
        let kp = k.dot(&pp);
        let a4 = hq.dot(&pp) - hk * kp;
        let b4 = hq.dot(&k.cross(&pp));
        let rho2 = a4 * a4 + b4 * b4;
        let flat4 = rho2 <= DEGENERATE * DEGENERATE * hq.norm_squared() * pp.norm_squared() || rho2 == 0.0;
        let split = |x: &Vector3<Real>| {
            let par = k * k.dot(x);
            [par, x - par, k.cross(x)]
        };
        let [ua, uc, us] = split(&pp);
        let n23 = h[1].cross(&h[2]);
        Fast {
            hk_kp: hk * kp,
            sq_sum: pp.norm_squared() + hq.norm_squared(),
            a4,
            b4,
            rho2,
            inv_rho2: 1.0 / rho2,
            rho: rho2.sqrt(),
            flat4,
            u: [ua + p[3], uc, us],
            v: split(&h[4]),
            c23: h[1].dot(&h[2]),
            n2: n23.norm_squared(),
            inv_n2: 1.0 / n23.norm_squared(),
            n23,
        }
    }

    /// Both θ4 roots of subproblem 3 for `|y|² = d2` (the least-squares one twice
    /// when it has no exact solution).
    #[inline]
    fn theta4(&self, d2: Real) -> [Turn; 2] {
        if self.flat4 {
            return [Turn::ZERO; 2];
        }
        let e = 0.5 * (self.sq_sum - d2) - self.hk_kp;
        let disc = self.rho2 - e * e;
        if disc < 0.0 {
            let sign = if e >= 0.0 { 1.0 } else { -1.0 };
            let t = Turn {
                c: sign * self.a4 / self.rho,
                s: sign * self.b4 / self.rho,
            };
            return [t; 2];
        }
        let root = disc.sqrt();
        let inv = self.inv_rho2;
        [
            Turn {
                c: (self.a4 * e - self.b4 * root) * inv,
                s: (self.b4 * e + self.a4 * root) * inv,
            },
            Turn {
                c: (self.a4 * e + self.b4 * root) * inv,
                s: (self.b4 * e - self.a4 * root) * inv,
            },
        ]
    }
}

/// The θ1-dependent vectors of one evaluation up to the discriminants (see [`Search::at`]).
struct AtTheta1 {
    y: Vector3<Real>,
    y_sq: Real,
    /// `h2ᵀy`.
    h2y: Real,
    t4: [Turn; 2],
}

/// The θ1-dependent vectors only the branch errors need ([`Search::orient`]):
/// computed only where a discriminant allows an exact subproblem 2.
struct Orient {
    /// `h2 × y`.
    h2xy: Vector3<Real>,
    /// `z = R1ᵀ R06 h6` split about `h2`: `(h2ᵀz) h2`, its normal part, `h2 × z`.
    z: [Vector3<Real>; 3],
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
    pub(super) w: Vector3<Real>,
    /// `R06 h6`.
    pub(super) r06h6: Vector3<Real>,
    /// `y(θ1) = R1ᵀw - p12 = y[0] + cos θ1 y[1] + sin θ1 y[2]`.
    yv: [Vector3<Real>; 3],
    /// `R1ᵀ R06 h6 = z[0] + cos θ1 z[1] + sin θ1 z[2]`.
    zv: [Vector3<Real>; 3],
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

/// `θ` as a [`Turn`] ([`sin_cos`]: within a few ulp of the C library's and
/// several times cheaper).
#[inline]
pub(super) fn turn(theta: Real) -> Turn {
    let (s, c) = sin_cos(theta);
    Turn { c, s }
}

/// `3u² - 2u³`: flat at both ends, so that `√(θ1 - end)` is smooth in `u`.
#[inline]
pub(super) fn smoothstep(u: Real) -> Real {
    u * u * (3.0 - 2.0 * u)
}

/// Subproblem 2 of one θ4 root at one θ1, up to its discriminant ([`Search::sp2_setup`]).
#[derive(Clone, Copy)]
struct Sp2 {
    t4: Turn,
    /// `u = p34 + R4 p45` and `h3ᵀu`.
    u: Vector3<Real>,
    a2: Real,
    /// The roots' common part `x0` and `|x0|²`, `|u|²`.
    x0: Vector3<Real>,
    x0_sq: Real,
    u_sq: Real,
    disc: Real,
}

/// The four branch errors at one θ1 and each θ4 root's subproblem-2 discriminant.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Sample {
    /// Branch `b`'s error, computed only where `disc[b >> 1] ≥ 0` (else 0).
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
            fast: Fast::new(h, p),
            certificate: Certificate::new(&k).map(Box::new),
            k,
        })
    }

    /// The query data of `(R_0T, p_0T)`, `None` for non-finite input.
    pub(super) fn query(&self, r0t: &Matrix3<Real>, p0t: &Vector3<Real>) -> Option<Query> {
        let (h, p) = (&self.k.h, &self.k.p);
        let r06 = r0t * self.k.r6t.transpose();
        let w = p0t - p[0] - r06 * p[6];
        let r06h6 = r06 * h[5];
        // R(h1, -θ1) x = (h1ᵀx) h1 + cos θ1 (x - (h1ᵀx) h1) - sin θ1 (h1 × x).
        let split = |x: &Vector3<Real>| {
            let par = h[0] * h[0].dot(x);
            [par, x - par, -h[0].cross(x)]
        };
        let mut yv = split(&w);
        yv[0] -= p[1];
        let q = Query {
            r0t: *r0t,
            p0t: *p0t,
            w,
            r06h6,
            yv,
            zv: split(&r06h6),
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
        self.sp2_setup(&self.at(q, t1), i4).disc
    }

    /// The θ1-dependent part of every discriminant at `t1`.
    #[inline]
    fn at(&self, q: &Query, t1: Turn) -> AtTheta1 {
        let h2 = &self.k.h[1];
        let y = q.yv[0] + q.yv[1] * t1.c + q.yv[2] * t1.s;
        let y_sq = y.norm_squared();
        AtTheta1 {
            y,
            y_sq,
            h2y: h2.dot(&y),
            t4: self.fast.theta4(y_sq),
        }
    }

    /// The rest of every branch error's θ1-dependent part at `t1` (`y` from [`Search::at`]).
    #[inline]
    fn orient(&self, q: &Query, t1: Turn, y: &Vector3<Real>) -> Orient {
        let h2 = &self.k.h[1];
        let z = q.zv[0] + q.zv[1] * t1.c + q.zv[2] * t1.s;
        let zp = h2 * h2.dot(&z);
        Orient {
            h2xy: h2.cross(y),
            z: [zp, z - zp, h2.cross(&z)],
        }
    }

    /// Subproblem 2 `R(h2, -θ2) y = R(h3, θ3) u` of θ4 root `i4` up to its
    /// discriminant (negative: no exact `(θ2, θ3)`).
    #[inline]
    fn sp2_setup(&self, at: &AtTheta1, i4: usize) -> Sp2 {
        let f = &self.fast;
        let t4 = at.t4[i4];
        let u = f.u[0] + f.u[1] * t4.c + f.u[2] * t4.s;
        let (a1, a2) = (at.h2y, self.k.h[2].dot(&u));
        let alpha = (a1 - f.c23 * a2) * f.inv_n2;
        let beta = (a2 - f.c23 * a1) * f.inv_n2;
        let x0 = self.k.h[1] * alpha + self.k.h[2] * beta;
        let x0_sq = x0.norm_squared();
        let u_sq = u.norm_squared();
        let disc = (0.5 * (at.y_sq + u_sq) - x0_sq) * f.inv_n2;
        Sp2 {
            t4,
            u,
            a2,
            x0,
            x0_sq,
            u_sq,
            disc,
        }
    }

    /// The branch errors `(R3 R4 h5)ᵀ(R2ᵀ z) - h5ᵀh6` of both subproblem-2 roots
    /// of `sp` (only root `only` unless `BOTH`; the least-squares root twice where
    /// the discriminant is negative).
    #[inline]
    fn sp2_errors<const BOTH: bool>(&self, (at, o): (&AtTheta1, &Orient), sp: &Sp2, only: usize) -> [Real; 2] {
        let (f, h) = (&self.fast, &self.k.h);
        let (u, a1, a2) = (sp.u, at.h2y, sp.a2);
        let v = f.v[0] + f.v[1] * sp.t4.c + f.v[2] * sp.t4.s;
        let g = if sp.disc < 0.0 { 0.0 } else { sp.disc.sqrt() };
        // Both roots x = x0 ± g (h2 × h3) have |x|² = |x0|² + g²|h2 × h3|², h3ᵀx = h3ᵀu
        // and h2ᵀx = h2ᵀy, so subproblem 1's normalisers |u⊥||x⊥| (about h3) and
        // |y⊥||x⊥| (about h2) are shared by the two roots.
        let x_sq = sp.x0_sq + g * g * f.n2;
        let inv = |a: Real, b: Real| {
            let n = (a.max(0.0) * b.max(0.0)).sqrt();
            if n > 0.0 { 1.0 / n } else { 0.0 }
        };
        let m3 = inv(sp.u_sq - a2 * a2, x_sq - a2 * a2);
        let m2 = inv(at.y_sq - a1 * a1, x_sq - a1 * a1);
        // R3 v split about h3; R2ᵀ z = R(h2, a) z with R(h2, a) y = x.
        let h3v = h[2].dot(&v);
        let vp = h[2] * h3v;
        let (vn, h3xv) = (v - vp, h[2].cross(&v));
        let h3xu = h[2].cross(&u);
        let mut e = [0.0; 2];
        for (i2, sign) in [1.0, -1.0].into_iter().enumerate() {
            if !BOTH && i2 != only {
                continue;
            }
            let x = sp.x0 + f.n23 * (sign * g);
            // Subproblem 1's (cos, sin), the zero angle where it is degenerate.
            let (c3, s3) = if m3 > 0.0 {
                ((u.dot(&x) - a2 * h[2].dot(&x)) * m3, h3xu.dot(&x) * m3)
            } else {
                (1.0, 0.0)
            };
            let (c2, s2) = if m2 > 0.0 {
                ((at.y.dot(&x) - a1 * h[1].dot(&x)) * m2, o.h2xy.dot(&x) * m2)
            } else {
                (1.0, 0.0)
            };
            let r3v = vp + vn * c3 + h3xv * s3;
            let r2z = o.z[0] + o.z[1] * c2 + o.z[2] * s2;
            e[i2] = r3v.dot(&r2z) - self.h56;
        }
        e
    }

    /// Both discriminants at `t1`, and the branch errors of each θ4 root whose
    /// discriminant is not negative (else 0: the scan reads a branch's error only
    /// where its subproblem 2 is exact, [`Sample::e`]).
    #[inline]
    pub(super) fn sample(&self, q: &Query, t1: Turn) -> Sample {
        let at = self.at(q, t1);
        let sp = [self.sp2_setup(&at, 0), self.sp2_setup(&at, 1)];
        let mut s = Sample {
            disc: [sp[0].disc, sp[1].disc],
            ..Sample::default()
        };
        if s.disc.iter().all(|&d| d < 0.0) {
            return s;
        }
        let o = self.orient(q, t1, &at.y);
        for (i4, sp) in sp.iter().enumerate() {
            if sp.disc >= 0.0 {
                let e = self.sp2_errors::<true>((&at, &o), sp, 0);
                s.e[2 * i4] = e[0];
                s.e[2 * i4 + 1] = e[1];
            }
        }
        s
    }

    /// Branch `b`'s error at `t1` (the same evaluation as [`Search::sample`]).
    #[inline]
    pub(super) fn error(&self, q: &Query, t1: Turn, b: usize) -> Real {
        let at = self.at(q, t1);
        let sp = self.sp2_setup(&at, b >> 1);
        let o = self.orient(q, t1, &at.y);
        self.sp2_errors::<false>((&at, &o), &sp, b & 1)[b & 1]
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
        // A receiver that only asks whether a solution exists needs no more
        // accuracy than far inside its tolerances.
        let enough = out
            .pruning()
            .filter(|p| p.skip)
            .map_or(0.0, |p| REACH_ACCURACY * p.position.min(p.orientation));
        let theta = self.finish(q, t1, b, enough);
        if Search::repeats(&seen.thetas[..seen.count], &theta) {
            return ControlFlow::Continue(());
        }
        if seen.count < seen.thetas.len() {
            seen.thetas[seen.count] = theta;
            seen.count += 1;
        }
        out.emit(&theta, false)
    }

    /// θ5, θ6 for θ1–θ4 of branch `b` at `t1`, polished until the pose error
    /// (m + rad) is below `enough` (or [`POLISH_TOLERANCE`]).
    fn finish(&self, q: &Query, t1: Real, b: usize, enough: Real) -> [Real; 6] {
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
        self.polish(q, &mut theta, enough);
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
    /// the tool point) until the error is below `enough` or [`POLISH_TOLERANCE`];
    /// keeps the last step only if it lowered the error.
    fn polish(&self, q: &Query, theta: &mut [Real; 6], enough: Real) {
        let (mut err, mut jac) = self.pose_error(q, theta);
        let mut best = err.norm();
        for _ in 0..MAX_POLISH {
            if best < POLISH_TOLERANCE.max(enough) {
                break;
            }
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
            let (e, j) = self.pose_error(q, &trial);
            if e.norm() >= best {
                return;
            }
            *theta = trial;
            (err, jac, best) = (e, j, e.norm());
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
            r *= rot(&h[i], turn(theta[i]));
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
