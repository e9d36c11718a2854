//! The damped least-squares step of the LM iteration: `J Jᵀ` (cached while steps
//! are rejected), its `L D Lᵀ` factorisation in fixed-size arrays, and `Jᵀ y`.

use super::TaskMask;
use crate::kinematics::Jacobian;
use crate::math::{Real, Vector6};

/// The lower triangle of `J Jᵀ` (rows of the mask) for the Jacobian it was last
/// built from with no joint skipped: a rejected step keeps the Jacobian, so the
/// next (more damped) step only refactors `J Jᵀ + λ I`.
#[derive(Debug, Clone, Default)]
pub(super) struct Normal {
    a: [[Real; 6]; 6],
    /// Whether `a` holds `J Jᵀ` of the current Jacobian with no skipped joint; the
    /// solver clears it whenever the Jacobian changes.
    pub(super) valid: bool,
    /// `(J Jᵀ + λ I)⁻¹ e` of the last step (rows past the mask's are 0).
    y: [Real; 6],
}

impl Normal {
    /// The damped least-squares step `dq = Jᵀ (J Jᵀ + λ I)⁻¹ e` over the joints not
    /// in `skip` (bit k = joint k; skipped joints get 0). Only the mask's rows of `j`
    /// and `e` are solved: all 6 for [`TaskMask::Full`], the position block and the
    /// two projected rows for [`TaskMask::Axis`], the 3×3 position block for
    /// [`TaskMask::Position`]. With `skip` 0 it uses the cached `J Jᵀ` (building it
    /// once when not [`Normal::valid`]): bit-identical to building it again, the
    /// same sums in the same order. Returns the largest `|dq_k|`, or `None` if the
    /// system is not positive definite.
    #[inline]
    pub(super) fn step(
        &mut self,
        j: &Jacobian,
        e: &Vector6<Real>,
        lambda: Real,
        mask: TaskMask,
        skip: u64,
        dq: &mut [Real],
    ) -> Option<Real> {
        match mask {
            TaskMask::Full => self.step_rows::<6>(j, e, lambda, skip, dq),
            TaskMask::Axis => self.step_rows::<5>(j, e, lambda, skip, dq),
            TaskMask::Position => self.step_rows::<3>(j, e, lambda, skip, dq),
        }
    }

    #[inline]
    fn step_rows<const M: usize>(
        &mut self,
        j: &Jacobian,
        e: &Vector6<Real>,
        lambda: Real,
        skip: u64,
        dq: &mut [Real],
    ) -> Option<Real> {
        let rhs: [Real; M] = std::array::from_fn(|r| e[r]);
        let y = if skip == 0 {
            if !self.valid {
                normal_matrix::<M>(j, 0, &mut self.a);
                self.valid = true;
            }
            ldl_solve::<M>(&self.a, lambda, &rhs)?
        } else {
            let mut a = [[0.0; 6]; 6];
            normal_matrix::<M>(j, skip, &mut a);
            ldl_solve::<M>(&a, lambda, &rhs)?
        };
        self.y = [0.0; 6];
        self.y[..M].copy_from_slice(&y);
        Some(transpose_times::<M>(j, &y, skip, dq))
    }

    /// The decrease of `½|e|²` the linear model predicts for the last step scaled by
    /// `s`: with `J dq = e − λ y`, the model residual is `(1 − s) e + s λ y`.
    pub(super) fn predicted_decrease(&self, e: &Vector6<Real>, lambda: Real, s: Real) -> Real {
        let mut rest = 0.0;
        let mut full = 0.0;
        for r in 0..6 {
            let m = (1.0 - s) * e[r] + s * lambda * self.y[r];
            rest += m * m;
            full += e[r] * e[r];
        }
        0.5 * (full - rest)
    }
}

/// Whether joint `k` is in the skip mask.
#[inline(always)]
fn skipped(skip: u64, k: usize) -> bool {
    k < 64 && skip & (1 << k) != 0
}

/// The lower triangle (rows and columns below `M`) of `J Jᵀ` over the joints not in
/// `skip` into `a`, each entry summed over the joints in order. The sums are kept
/// in registers as the six 2×2 blocks on and below the diagonal of the 6×6 matrix
/// (pairs of rows: two lanes of one SSE2 register); blocks wholly past row `M`
/// are left out, a row past `M` sharing a block with row `M − 1` is summed, not written.
#[inline]
fn normal_matrix<const M: usize>(j: &Jacobian, skip: u64, a: &mut [[Real; 6]; 6]) {
    // `blocks[b][cc][rr]`: row `2i + rr`, column `2jj + cc` of block `b` = (i, jj), jj ≤ i.
    let mut blocks = [[[0.0 as Real; 2]; 2]; 6];
    for (k, col) in j.as_slice().chunks_exact(6).enumerate() {
        if skip != 0 && skipped(skip, k) {
            continue;
        }
        let v = [[col[0], col[1]], [col[2], col[3]], [col[4], col[5]]];
        let mut b = 0;
        for i in 0..M.div_ceil(2) {
            for jj in 0..=i {
                for cc in 0..2 {
                    let s = v[jj][cc];
                    for rr in 0..2 {
                        blocks[b][cc][rr] += v[i][rr] * s;
                    }
                }
                b += 1;
            }
        }
    }
    #[allow(clippy::needless_range_loop)]
    for r in 0..M {
        for c in 0..=r {
            a[r][c] = blocks[(r / 2) * (r / 2 + 1) / 2 + c / 2][c % 2][r % 2];
        }
    }
}

/// Solves `(A + λ I) y = rhs` for symmetric `A` given by its lower triangle (the
/// first `M` rows of `a`), factored as `L D Lᵀ` in fixed-size arrays: no square
/// root, no closure, no allocation. `None` if a pivot is not positive (or NaN).
#[inline]
pub(super) fn ldl_solve<const M: usize>(a: &[[Real; 6]; 6], lambda: Real, rhs: &[Real; M]) -> Option<[Real; M]> {
    // `l[r][c]` (c < r) below the unit diagonal, `u[r][c] = l[r][c]·D_c`, `inv_d[r] = 1/D_r`.
    let mut l = [[0.0 as Real; M]; M];
    let mut u = [[0.0 as Real; M]; M];
    let mut inv_d = [0.0 as Real; M];
    for r in 0..M {
        for c in 0..r {
            let mut v = a[r][c];
            for k in 0..c {
                v -= u[r][k] * l[c][k];
            }
            u[r][c] = v;
            l[r][c] = v * inv_d[c];
        }
        let mut d = a[r][r] + lambda;
        for k in 0..r {
            d -= u[r][k] * l[r][k];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        inv_d[r] = 1.0 / d;
    }
    // Solve L z = rhs, D w = z, Lᵀ y = w.
    let mut y = *rhs;
    for r in 0..M {
        let mut v = y[r];
        for k in 0..r {
            v -= l[r][k] * y[k];
        }
        y[r] = v;
    }
    for r in 0..M {
        y[r] *= inv_d[r];
    }
    for r in (0..M).rev() {
        let mut v = y[r];
        for k in r + 1..M {
            v -= l[k][r] * y[k];
        }
        y[r] = v;
    }
    Some(y)
}

/// `dq = Jᵀ y` over the first `M` rows, 0 for the joints in `skip`; returns the
/// largest `|dq_k|`.
#[inline]
fn transpose_times<const M: usize>(j: &Jacobian, y: &[Real; M], skip: u64, dq: &mut [Real]) -> Real {
    let mut largest: Real = 0.0;
    for (k, (d, col)) in dq.iter_mut().zip(j.as_slice().chunks_exact(6)).enumerate() {
        let mut s = 0.0;
        if skip == 0 || !skipped(skip, k) {
            for r in 0..M {
                s += col[r] * y[r];
            }
        }
        *d = s;
        largest = largest.max(s.abs());
    }
    largest
}
