//! The Paden–Kahan subproblems 1–4, in the form used by subproblem decomposition
//! (IK-Geo, Elias & Wen): rotations `R(k, θ)` about unit axes `k` through the
//! origin, right-handed, angles as unit complex numbers `(cos θ, sin θ)` so that
//! no subproblem calls a trigonometric function (only square roots).
//!
//! Every subproblem with a possibly empty solution set reports whether its
//! answer is exact; when it is not, the answer is the least-squares one (the
//! angle that minimises the subproblem's own residual), as IK-Geo does.

use crate::math::{Matrix3, Real, Vector3, fast_atan2, rodrigues};

/// An angle as `(cos θ, sin θ)` with `cos² + sin² = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turn {
    /// cos θ.
    pub c: Real,
    /// sin θ.
    pub s: Real,
}

impl Turn {
    /// The zero angle.
    pub const ZERO: Turn = Turn { c: 1.0, s: 0.0 };

    /// From an angle (rad).
    #[inline(always)]
    pub fn from_angle(theta: Real) -> Turn {
        let (s, c) = theta.sin_cos();
        Turn { c, s }
    }

    /// The angle in `(-π, π]` (rad).
    #[inline(always)]
    pub fn angle(self) -> Real {
        fast_atan2(self.s, self.c)
    }

    /// `-θ`.
    #[inline(always)]
    pub fn negated(self) -> Turn {
        Turn { c: self.c, s: -self.s }
    }

    /// Normalises `(c, s)` (not both zero); the zero angle for a zero vector.
    #[inline(always)]
    pub fn normalised(c: Real, s: Real) -> Turn {
        let n = (c * c + s * s).sqrt();
        if n > 0.0 {
            Turn { c: c / n, s: s / n }
        } else {
            Turn::ZERO
        }
    }
}

/// `R(k, θ)` by Rodrigues' formula; `k` a unit vector.
#[inline(always)]
pub fn rot(k: &Vector3<Real>, t: Turn) -> Matrix3<Real> {
    rodrigues(k, t.s, t.c)
}

/// `R(k, θ) · p` without forming the matrix.
#[inline(always)]
pub fn rotate(k: &Vector3<Real>, t: Turn, p: &Vector3<Real>) -> Vector3<Real> {
    let kp = k.dot(p);
    let kxp = k.cross(p);
    p * t.c + kxp * t.s + k * (kp * (1.0 - t.c))
}

/// Up to two angles and whether they are exact.
#[derive(Debug, Clone, Copy)]
pub struct Turns {
    /// The solutions; only the first `count` are set.
    pub turns: [Turn; 2],
    /// 1 or 2.
    pub count: usize,
    /// False when no exact solution exists and `turns[0]` is the least-squares one
    /// (or, for a degenerate subproblem, an arbitrary member of a continuum).
    pub exact: bool,
    /// A lower bound on the subproblem's residual over every angle (0 when
    /// exact): for subproblem 4, `min_θ |hᵀR(k, θ)p - d| ≥ residual`.
    pub residual: Real,
}

impl Turns {
    /// The solutions as a slice.
    #[inline(always)]
    pub fn as_slice(&self) -> &[Turn] {
        &self.turns[..self.count]
    }
}

/// Subproblem 1: θ with `R(k, θ) p = q` (least squares: the angle between the
/// projections of `p` and `q` onto the plane normal to `k`).
#[inline(always)]
pub fn sp1(p: &Vector3<Real>, q: &Vector3<Real>, k: &Vector3<Real>) -> Turn {
    let kp = k.dot(p);
    let kq = k.dot(q);
    // cos ∝ p⊥·q⊥, sin ∝ k·(p⊥ × q⊥) = k·(p × q).
    let c = p.dot(q) - kp * kq;
    let s = k.dot(&p.cross(q));
    Turn::normalised(c, s)
}

/// [`sp1`]'s angle (rad, `(-π, π]`) without forming the unit turn.
#[inline(always)]
pub fn sp1_angle(p: &Vector3<Real>, q: &Vector3<Real>, k: &Vector3<Real>) -> Real {
    let (s, c) = sp1_sin_cos(p, q, k);
    fast_atan2(s, c)
}

/// [`sp1_angle`]'s `(sin, cos)` of its angle, both scaled by the same positive
/// factor (`fast_atan2` of them is the angle).
#[inline(always)]
pub fn sp1_sin_cos(p: &Vector3<Real>, q: &Vector3<Real>, k: &Vector3<Real>) -> (Real, Real) {
    let c = p.dot(q) - k.dot(p) * k.dot(q);
    let s = k.dot(&p.cross(q));
    (s, c)
}

/// Relative size below which a sinusoid's amplitude counts as zero: the
/// subproblem then does not determine its angle.
const DEGENERATE: Real = 1e-13;

/// Subproblem 4: θ with `hᵀ R(k, θ) p = d` (`h` need not be unit).
#[inline(always)]
pub fn sp4(h: &Vector3<Real>, p: &Vector3<Real>, k: &Vector3<Real>, d: Real) -> Turns {
    // hᵀR(k,θ)p = A cos θ + B sin θ + C.
    let hk = h.dot(k);
    let kp = k.dot(p);
    let a = h.dot(p) - hk * kp;
    let b = h.dot(&k.cross(p));
    let e = d - hk * kp;
    let rho2 = a * a + b * b;
    let degenerate = rho2 <= DEGENERATE * DEGENERATE * h.norm_squared() * p.norm_squared() || rho2 == 0.0;
    sp4_roots(a, b, e, rho2, degenerate)
}

/// The roots of `A cos θ + B sin θ = e` (`ρ² = A² + B²`), or the least-squares
/// answer; `degenerate` when the amplitude counts as zero.
#[inline(always)]
fn sp4_roots(a: Real, b: Real, e: Real, rho2: Real, degenerate: bool) -> Turns {
    if degenerate {
        // |A cos θ + B sin θ + C - d| ≥ |e| - ρ.
        return Turns {
            turns: [Turn::ZERO; 2],
            count: 1,
            exact: false,
            residual: (e.abs() - rho2.sqrt()).max(0.0),
        };
    }
    let disc = rho2 - e * e;
    if disc < 0.0 {
        // The sinusoid's extreme nearest e: θ along ±(A, B).
        let rho = rho2.sqrt();
        let sign = if e >= 0.0 { 1.0 } else { -1.0 };
        let t = Turn {
            c: sign * a / rho,
            s: sign * b / rho,
        };
        return Turns {
            turns: [t; 2],
            count: 1,
            exact: false,
            residual: (e.abs() - rho).max(0.0),
        };
    }
    // |(a e ∓ b r, b e ± a r)| = ρ², so one division normalises both.
    let root = disc.sqrt();
    let inv = 1.0 / rho2;
    let t1 = Turn {
        c: (a * e - b * root) * inv,
        s: (b * e + a * root) * inv,
    };
    let t2 = Turn {
        c: (a * e + b * root) * inv,
        s: (b * e - a * root) * inv,
    };
    Turns {
        turns: [t1, t2],
        count: 2,
        exact: true,
        residual: 0.0,
    }
}

/// [`sp4`] with `h`, `p` and `k` fixed, precomputed: only `d` changes between
/// queries (the same arithmetic, so the same roots to the bit).
#[derive(Debug, Clone, Copy)]
pub struct Sp4Fixed {
    a: Real,
    b: Real,
    hkkp: Real,
    rho2: Real,
    degenerate: bool,
    /// `|p|² + |q|²` of [`Sp4Fixed::sp3`] (0 for [`Sp4Fixed::new`]).
    sum2: Real,
}

impl Sp4Fixed {
    /// For `hᵀ R(k, θ) p = d`.
    pub fn new(h: &Vector3<Real>, p: &Vector3<Real>, k: &Vector3<Real>) -> Sp4Fixed {
        let hk = h.dot(k);
        let kp = k.dot(p);
        let a = h.dot(p) - hk * kp;
        let b = h.dot(&k.cross(p));
        let rho2 = a * a + b * b;
        Sp4Fixed {
            a,
            b,
            hkkp: hk * kp,
            rho2,
            degenerate: rho2 <= DEGENERATE * DEGENERATE * h.norm_squared() * p.norm_squared() || rho2 == 0.0,
            sum2: 0.0,
        }
    }

    /// For subproblem 3, `|R(k, θ) p - q|² = d2` ([`Sp4Fixed::solve_sp3`]).
    pub fn sp3(p: &Vector3<Real>, q: &Vector3<Real>, k: &Vector3<Real>) -> Sp4Fixed {
        Sp4Fixed {
            sum2: p.norm_squared() + q.norm_squared(),
            ..Sp4Fixed::new(q, p, k)
        }
    }

    /// The roots for `d`, as [`sp4`].
    #[inline(always)]
    pub fn solve(&self, d: Real) -> Turns {
        sp4_roots(self.a, self.b, d - self.hkkp, self.rho2, self.degenerate)
    }

    /// Whether [`Sp4Fixed::solve_sp3`] of `d2` is exact (the same operations,
    /// without the roots).
    #[inline(always)]
    pub fn sp3_exact(&self, d2: Real) -> bool {
        let e = 0.5 * (self.sum2 - d2) - self.hkkp;
        let disc = self.rho2 - e * e;
        // `sp4_roots` takes a NaN discriminant as exact (it tests `disc < 0`).
        !self.degenerate && (disc >= 0.0 || disc.is_nan())
    }

    /// The roots of subproblem 3 for the squared distance `d2`, as [`sp3_squared`].
    #[inline(always)]
    pub fn solve_sp3(&self, d2: Real) -> Turns {
        self.solve(0.5 * (self.sum2 - d2))
    }
}

/// [`sp4`] with `p` and `k` fixed, precomputed (`h` changes): the same roots to the bit.
#[derive(Debug, Clone, Copy)]
pub struct Sp4Axis {
    p: Vector3<Real>,
    k: Vector3<Real>,
    kp: Real,
    kxp: Vector3<Real>,
    pn2: Real,
}

impl Sp4Axis {
    /// For `hᵀ R(k, θ) p = d` with these `p`, `k`.
    pub fn new(p: &Vector3<Real>, k: &Vector3<Real>) -> Sp4Axis {
        Sp4Axis {
            p: *p,
            k: *k,
            kp: k.dot(p),
            kxp: k.cross(p),
            pn2: p.norm_squared(),
        }
    }

    /// The roots for `h`, `d`, as [`sp4`].
    #[inline(always)]
    pub fn solve(&self, h: &Vector3<Real>, d: Real) -> Turns {
        let hk = h.dot(&self.k);
        let a = h.dot(&self.p) - hk * self.kp;
        let b = h.dot(&self.kxp);
        let e = d - hk * self.kp;
        let rho2 = a * a + b * b;
        let degenerate = rho2 <= DEGENERATE * DEGENERATE * h.norm_squared() * self.pn2 || rho2 == 0.0;
        sp4_roots(a, b, e, rho2, degenerate)
    }
}

/// `R(k, θ) p` for a fixed `k`, `p` ([`rotate`] with `kᵀp` and `k × p` precomputed;
/// the same result to the bit).
#[derive(Debug, Clone, Copy)]
pub struct Rotor {
    k: Vector3<Real>,
    p: Vector3<Real>,
    kp: Real,
    kxp: Vector3<Real>,
}

impl Rotor {
    /// For `R(k, ·) p`.
    #[inline(always)]
    pub fn new(k: &Vector3<Real>, p: &Vector3<Real>) -> Rotor {
        Rotor {
            k: *k,
            p: *p,
            kp: k.dot(p),
            kxp: k.cross(p),
        }
    }

    /// `R(k, θ) p`.
    #[inline(always)]
    pub fn apply(&self, t: Turn) -> Vector3<Real> {
        self.p * t.c + self.kxp * t.s + self.k * (self.kp * (1.0 - t.c))
    }
}

/// `1 - cos Δ` above which two roots of one subproblem are distinct solutions
/// for certain: `Δ > 1.41e-6` rad, above [`super::DUPLICATE_TOLERANCE`] (1e-6)
/// by far more than the roots' rounding (~1e-16).
const DISTINCT_ROOTS: Real = 1e-12;

impl Turns {
    /// Whether the roots are one, or two whose angles differ by more than
    /// [`super::DUPLICATE_TOLERANCE`] modulo 2π (whatever the rounding).
    #[inline(always)]
    pub fn distinct(&self) -> bool {
        let [t, u] = self.turns;
        self.count < 2 || separated(t, u)
    }
}

/// Whether two unit turns are different angles for certain ([`DISTINCT_ROOTS`]).
#[inline(always)]
fn separated(t: Turn, u: Turn) -> bool {
    1.0 - (t.c * u.c + t.s * u.s) > DISTINCT_ROOTS
}

/// Subproblem 3: θ with `|R(k, θ) p - q| = d`.
#[inline(always)]
pub fn sp3(p: &Vector3<Real>, q: &Vector3<Real>, k: &Vector3<Real>, d: Real) -> Turns {
    sp3_squared(p, q, k, d * d)
}

/// Subproblem 3 given the squared distance `d2 = d²`.
#[inline(always)]
pub fn sp3_squared(p: &Vector3<Real>, q: &Vector3<Real>, k: &Vector3<Real>, d2: Real) -> Turns {
    // |Rp - q|² = |p|² + |q|² - 2 qᵀRp.
    sp4(q, p, k, 0.5 * (p.norm_squared() + q.norm_squared() - d2))
}

/// Up to two angle pairs `(θ1, θ2)` and whether they are exact.
#[derive(Debug, Clone, Copy)]
pub struct TurnPairs {
    /// The solutions; only the first `count` are set.
    pub pairs: [(Turn, Turn); 2],
    /// 1 or 2.
    pub count: usize,
    /// False for a least-squares answer.
    pub exact: bool,
}

impl TurnPairs {
    /// Whether the pairs are one, or two that differ in one angle by more than
    /// [`super::DUPLICATE_TOLERANCE`] modulo 2π (see [`Turns::distinct`]).
    #[inline(always)]
    pub fn distinct(&self) -> bool {
        let [(a, b), (c, d)] = self.pairs;
        self.count < 2 || separated(a, c) || separated(b, d)
    }

    /// The solutions as a slice.
    #[inline(always)]
    pub fn as_slice(&self) -> &[(Turn, Turn)] {
        &self.pairs[..self.count]
    }
}

/// Subproblem 2: `(θ1, θ2)` with `R(k1, θ1) p1 = R(k2, θ2) p2`; `k1`, `k2` unit
/// and not parallel. The common image `x` has `k1ᵀx = k1ᵀp1`, `k2ᵀx = k2ᵀp2`
/// and `|x| = |p1|`; least squares drops the out-of-plane part when no such `x`
/// exists.
#[inline(always)]
pub fn sp2(p1: &Vector3<Real>, p2: &Vector3<Real>, k1: &Vector3<Real>, k2: &Vector3<Real>) -> TurnPairs {
    let a1 = k1.dot(p1);
    let a2 = k2.dot(p2);
    let c = k1.dot(k2);
    let n = k1.cross(k2);
    let n2 = n.norm_squared();
    let alpha = (a1 - c * a2) / n2;
    let beta = (a2 - c * a1) / n2;
    let x0 = k1 * alpha + k2 * beta;
    // |x|² = |p|²; the two lengths agree for a consistent problem.
    let target = 0.5 * (p1.norm_squared() + p2.norm_squared());
    let g2 = (target - x0.norm_squared()) / n2;
    if g2 < 0.0 {
        let pair = (sp1(p1, &x0, k1), sp1(p2, &x0, k2));
        return TurnPairs {
            pairs: [pair; 2],
            count: 1,
            exact: false,
        };
    }
    let g = g2.sqrt();
    let xa = x0 + n * g;
    let xb = x0 - n * g;
    TurnPairs {
        pairs: [
            (sp1(p1, &xa, k1), sp1(p2, &xa, k2)),
            (sp1(p1, &xb, k1), sp1(p2, &xb, k2)),
        ],
        count: 2,
        exact: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rotation3;
    use nalgebra::Unit;

    fn axis_rot(k: &Vector3<Real>, theta: Real) -> Matrix3<Real> {
        *Rotation3::from_axis_angle(&Unit::new_normalize(*k), theta).matrix()
    }

    fn close(a: Real, b: Real) -> bool {
        (crate::math::wrap_angle(a - b)).abs() < 1e-10
    }

    #[test]
    fn rodrigues_matches_nalgebra() {
        let k = Vector3::new(0.3, -0.4, 0.5).normalize();
        for theta in [0.0, 0.7, -2.5, 3.1] {
            let t = Turn::from_angle(theta);
            assert!((rot(&k, t) - axis_rot(&k, theta)).norm() < 1e-14);
            let p = Vector3::new(1.0, 2.0, -0.5);
            assert!((rotate(&k, t, &p) - axis_rot(&k, theta) * p).norm() < 1e-14);
        }
    }

    #[test]
    fn subproblem_1_recovers_the_angle() {
        let k = Vector3::new(1.0, 1.0, 0.2).normalize();
        let p = Vector3::new(0.5, -1.0, 2.0);
        for theta in [0.0, 1.0, -3.0, 3.1] {
            let q = axis_rot(&k, theta) * p;
            assert!(close(sp1(&p, &q, &k).angle(), theta));
        }
    }

    #[test]
    fn subproblem_4_and_3_have_both_roots_or_the_least_squares_one() {
        let k = Vector3::new(0.2, 0.9, -0.3).normalize();
        let h = Vector3::new(1.0, 0.5, 0.1);
        let p = Vector3::new(-0.4, 0.3, 1.2);
        for theta in [0.3, -1.9, 2.8] {
            let d = h.dot(&(axis_rot(&k, theta) * p));
            let r = sp4(&h, &p, &k, d);
            assert!(r.exact && r.count == 2);
            assert!(r.as_slice().iter().any(|t| close(t.angle(), theta)));
            for t in r.as_slice() {
                assert!((h.dot(&(axis_rot(&k, t.angle()) * p)) - d).abs() < 1e-12);
            }
            let q = Vector3::new(0.7, -0.2, 0.4);
            let dist = (axis_rot(&k, theta) * p - q).norm();
            let r = sp3(&p, &q, &k, dist);
            assert!(r.exact && r.as_slice().iter().any(|t| close(t.angle(), theta)));
        }
        // Beyond the sinusoid's amplitude: the maximiser, flagged.
        let r = sp4(&h, &p, &k, 100.0);
        assert!(!r.exact && r.count == 1);
        let best = h.dot(&(axis_rot(&k, r.turns[0].angle()) * p));
        let mut nearest = Real::INFINITY;
        for i in 0..3600 {
            let v = h.dot(&(axis_rot(&k, (i as Real / 10.0).to_radians()) * p));
            assert!(v <= best + 1e-12);
            nearest = nearest.min((v - 100.0).abs());
        }
        // The residual bound: never above the sampled minimum, and close to it.
        assert!(
            r.residual <= nearest && r.residual > nearest - 1e-4,
            "{} vs {nearest}",
            r.residual
        );
        assert_eq!(sp4(&h, &p, &k, h.dot(&p)).residual, 0.0);
    }

    #[test]
    fn precomputed_subproblems_and_rotations_equal_the_plain_ones_to_the_bit() {
        let k = Vector3::new(0.2, 0.9, -0.3).normalize();
        let h = Vector3::new(1.0, 0.5, 0.1);
        let p = Vector3::new(-0.4, 0.3, 1.2);
        let q = Vector3::new(0.7, -0.2, 0.4);
        let same = |a: &Turns, b: &Turns| {
            a.count == b.count && a.exact == b.exact && a.residual == b.residual && a.as_slice() == b.as_slice()
        };
        // Two roots, the least-squares extreme, and both sides of the reach.
        for d in [-3.0, -0.9, -0.2, 0.0, 0.35, 0.8, 2.5] {
            assert!(
                same(&Sp4Fixed::new(&h, &p, &k).solve(d), &sp4(&h, &p, &k, d)),
                "d = {d}"
            );
            assert!(same(&Sp4Axis::new(&p, &k).solve(&h, d), &sp4(&h, &p, &k, d)), "d = {d}");
            let d2 = d * d;
            assert!(same(
                &Sp4Fixed::sp3(&p, &q, &k).solve_sp3(d2),
                &sp3_squared(&p, &q, &k, d2)
            ));
        }
        for theta in [0.0, 0.7, -2.5, 3.1] {
            let t = Turn::from_angle(theta);
            assert_eq!(Rotor::new(&k, &p).apply(t), rotate(&k, t, &p));
        }
    }

    #[test]
    fn roots_count_as_distinct_only_when_far_apart() {
        let k = Vector3::new(0.0, 0.0, 1.0);
        let h = Vector3::new(1.0, 0.0, 0.0);
        let p = Vector3::new(1.0, 0.0, 0.0);
        // hᵀR(k, θ)p = cos θ = d: the roots ±acos d, apart by 2 acos d.
        assert!(sp4(&h, &p, &k, 0.5).distinct());
        assert!(sp4(&h, &p, &k, -0.999_999).distinct());
        // acos(1 - 1e-14) ≈ 1.4e-7: separated by 2.8e-7 rad, 1 - cos = 4e-14 ≤ 1e-12.
        let close = sp4(&h, &p, &k, 1.0 - 1e-14);
        assert!(close.exact && close.count == 2 && !close.distinct());
        assert!(!sp4(&h, &p, &k, 1.0).distinct() || sp4(&h, &p, &k, 1.0).count < 2);
        // One (least-squares) root is trivially distinct.
        assert!(sp4(&h, &p, &k, 2.0).distinct());
    }

    #[test]
    fn subproblem_2_finds_both_pairs() {
        let k1 = Vector3::new(0.0, 0.0, 1.0);
        let k2 = Vector3::new(1.0, 0.2, 0.1).normalize();
        let p2 = Vector3::new(0.3, 1.0, -0.7);
        let (t1, t2) = (0.8, -2.2);
        // R(k1,t1) p1 = R(k2,t2) p2 with p1 = R(k1,-t1) R(k2,t2) p2.
        let p1 = axis_rot(&k1, -t1) * axis_rot(&k2, t2) * p2;
        let r = sp2(&p1, &p2, &k1, &k2);
        assert!(r.exact && r.count == 2);
        assert!(
            r.as_slice()
                .iter()
                .any(|(a, b)| close(a.angle(), t1) && close(b.angle(), t2))
        );
        for (a, b) in r.as_slice() {
            let lhs = axis_rot(&k1, a.angle()) * p1;
            let rhs = axis_rot(&k2, b.angle()) * p2;
            assert!((lhs - rhs).norm() < 1e-12);
        }
    }
}
