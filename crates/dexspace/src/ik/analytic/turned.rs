//! A family of targets turned about one line, `T(c) = A · R(k, -c) · B`, for
//! callers that try many angles `c` of one pose (the 1-D search over a 7R arm's
//! end joint, [`crate::ik::redundant`]).
//!
//! `R(k, -c) = kkᵀ + cos c (I - kkᵀ) - sin c [k]×`, so `T(c)`'s rotation and
//! translation are `x₀ + cos c · x₁ + sin c · x₂`, and so is the inverse
//! `T(c)⁻¹ = B⁻¹ · R(k, c) · A⁻¹` a chain read from the tool solves; the
//! three-parallel closed form's rotation terms are linear in the rotation, so
//! they are such forms too. An angle's target then costs a few multiply-adds:
//! no sine, no pose product, no inverse.

use super::parallel::{RotationTerms, ThreeParallel};
use super::{AnalyticIk, Solver};
use crate::math::{Matrix3, Pose, Real, Rotation3, Translation3, Vector3};

/// `x₀ + cos c · x₁ + sin c · x₂`.
#[inline(always)]
fn at<T>(x: &[T; 3], cos: Real, sin: Real) -> T
where
    for<'a> &'a T: std::ops::Mul<Real, Output = T>,
    T: std::ops::Add<Output = T> + Copy,
{
    x[0] + &x[1] * cos + &x[2] * sin
}

/// The forms of `A · R(k, sign · c) · B` (rotation, translation): with `a = Ra k`,
/// `b = Rbᵀ k`, `M = Ra Rb`, `Ra kkᵀ Rb = a bᵀ` and `Ra [k]× Rb = [a]× M`
/// (`R [k]× Rᵀ = [Rk]×`), likewise for `tb`.
fn forms(a: &Pose, k: &Vector3<Real>, b: &Pose, sign: Real) -> ([Matrix3<Real>; 3], [Vector3<Real>; 3]) {
    let (ra, rb) = (a.rotation.matrix(), b.rotation.matrix());
    let tb = b.translation.vector;
    let (ak, bk, m) = (ra * k, rb.tr_mul(k), ra * rb);
    let along = ak * bk.transpose();
    let ra_tb = ra * tb;
    let t_along = ak * k.dot(&tb);
    (
        [along, m - along, ak.cross_matrix() * m * sign],
        [t_along + a.translation.vector, ra_tb - t_along, ak.cross(&ra_tb) * sign],
    )
}

/// The targets `A · R(k, -c) · B` of one pose over `c` (see the module docs).
#[derive(Debug, Clone)]
pub struct Turned {
    rotation: [Matrix3<Real>; 3],
    translation: [Vector3<Real>; 3],
    /// The three-parallel closed form's terms in its solved frame, when it is the solver.
    parallel: Option<ParallelForms>,
}

/// `R06`, `p_0T`, `R06 p6T` and `R06 h6` of [`super::parallel::ThreeParallel`] as forms.
#[derive(Debug, Clone)]
struct ParallelForms {
    r06: [Matrix3<Real>; 3],
    p0t: [Vector3<Real>; 3],
    r06p6: [Vector3<Real>; 3],
    r06h6: [Vector3<Real>; 3],
}

impl Turned {
    /// The target at the angle of cosine `cos` and sine `sin`.
    #[inline]
    pub fn at(&self, cos: Real, sin: Real) -> Pose {
        Pose::from_parts(
            Translation3::from(at(&self.translation, cos, sin)),
            Rotation3::from_matrix_unchecked(at(&self.rotation, cos, sin)),
        )
    }

    /// The target's translation at the angle.
    #[inline]
    pub fn translation_at(&self, cos: Real, sin: Real) -> Vector3<Real> {
        at(&self.translation, cos, sin)
    }

    /// The circle `k + cos c · u + sin c · v` (as `[k, u, v]`) of the point `x` of
    /// the target's frame.
    pub fn circle_of(&self, x: &Vector3<Real>) -> [Vector3<Real>; 3] {
        std::array::from_fn(|i| self.rotation[i] * x + self.translation[i])
    }

    /// The three-parallel closed form's rotation terms and `p_0T` at the angle.
    #[inline]
    pub(super) fn parallel_at(
        &self,
        s: &ThreeParallel,
        cos: Real,
        sin: Real,
    ) -> Option<(RotationTerms, Vector3<Real>)> {
        let f = self.parallel.as_ref()?;
        let terms = s.terms_from(at(&f.r06, cos, sin), at(&f.r06p6, cos, sin), &at(&f.r06h6, cos, sin));
        Some((terms, at(&f.p0t, cos, sin)))
    }
}

impl AnalyticIk<'_> {
    /// The targets `A · R(k, -c) · B` over `c` (`k` a unit vector).
    pub fn turned(&self, a: &Pose, k: &Vector3<Real>, b: &Pose) -> Turned {
        let (rotation, translation) = forms(a, k, b, -1.0);
        let parallel = match &self.solver {
            Solver::ThreeParallel(s) => {
                // The solved frame's targets: T(c) itself, or read from the tool
                // T(c)⁻¹ = B⁻¹ R(k, c) A⁻¹.
                let (r0t, p0t) = if self.classification.reversed {
                    forms(&b.inverse(), k, &a.inverse(), 1.0)
                } else {
                    (rotation, translation)
                };
                let (r6t, p6, h6) = s.rotation_constants();
                let r06 = r0t.map(|r| r * r6t.transpose());
                Some(ParallelForms {
                    r06p6: r06.map(|r| r * p6),
                    r06h6: r06.map(|r| r * h6),
                    r06,
                    p0t,
                })
            }
            _ => None,
        };
        Turned {
            rotation,
            translation,
            parallel,
        }
    }
}
