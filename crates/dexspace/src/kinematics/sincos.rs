//! `sin` and `cos` of one angle together, inlined: Cody–Waite reduction by π/2 and
//! fdlibm's minimax kernels on `[-π/4, π/4]` (`__kernel_sin` `S1..S6`,
//! `__kernel_cos` `C1..C6`, without the tail correction of a reduced argument's
//! low part). Within a few ulp of the libm values for `|x|` up to [`FAST_RANGE`];
//! beyond it, and for non-finite input, the libm call. FK of the solvers and the
//! 1-D IK search share it.

use crate::math::Real;

/// Largest `|x|` (rad) reduced here: `k = round(x·2/π)` stays far below 2²⁰, so
/// `k·PIO2_HI` is exact.
pub const FAST_RANGE: Real = 1.0e5;

/// π/2 in two parts (fdlibm's `pio2_1`, 33 bits, and `pio2_1t`): `k·PIO2_HI` is
/// exact for `|k|` below 2²⁰.
const PIO2_HI: Real = 1.570_796_326_734_125_6;
const PIO2_LO: Real = 6.077_100_506_506_192e-11;

/// 1.5·2⁵²: adding and subtracting it rounds a double below 2⁵¹ to the nearest
/// integer (ties to even) without a library call.
const ROUND_MAGIC: Real = 6_755_399_441_055_744.0;

const SIN: [Real; 6] = [
    -1.666_666_666_666_663_2e-1,
    8.333_333_333_322_49e-3,
    -1.984_126_982_985_795e-4,
    2.755_731_370_707_006_8e-6,
    -2.505_076_025_340_686_3e-8,
    1.589_690_995_211_55e-10,
];
const COS: [Real; 6] = [
    4.166_666_666_666_66e-2,
    -1.388_888_888_887_411e-3,
    2.480_158_728_947_673e-5,
    -2.755_731_435_139_066_3e-7,
    2.087_572_321_298_175e-9,
    -1.135_964_755_778_819_5e-11,
];

/// `(sin x, cos x)`.
#[inline(always)]
pub fn sin_cos(x: Real) -> (Real, Real) {
    // Also takes NaN to libm (the comparison is false for it).
    if x.abs() > FAST_RANGE || x.is_nan() {
        return x.sin_cos();
    }
    let shifted = x * std::f64::consts::FRAC_2_PI + ROUND_MAGIC;
    let k = shifted - ROUND_MAGIC;
    // The last mantissa bits of `shifted` (ulp 1) are `k` in two's complement.
    let quadrant = shifted.to_bits();
    let r = (x - k * PIO2_HI) - k * PIO2_LO;
    let z = r * r;
    let ps = SIN[1] + z * (SIN[2] + z * (SIN[3] + z * (SIN[4] + z * SIN[5])));
    let s = r + r * z * (SIN[0] + z * ps);
    let pc = z * (COS[0] + z * (COS[1] + z * (COS[2] + z * (COS[3] + z * (COS[4] + z * COS[5])))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c = w + (((1.0 - w) - hz) + z * pc);
    // Quadrant k mod 4 without a (badly predicted) jump: odd k swaps sine and
    // cosine, then k mod 4 in {2, 3} negates the sine and k mod 4 in {1, 2} the cosine.
    let swap = 0u64.wrapping_sub(quadrant & 1);
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let sin_bits = (sb & !swap) | (cb & swap);
    let cos_bits = (cb & !swap) | (sb & swap);
    let sign_sin = (quadrant & 2) << 62;
    let sign_cos = (quadrant.wrapping_add(1) & 2) << 62;
    (
        Real::from_bits(sin_bits ^ sign_sin),
        Real::from_bits(cos_bits ^ sign_cos),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Against libm: within 3e-16 absolute on joint-sized angles, and at the
    /// quadrant boundaries, zero, and beyond the fast range.
    #[test]
    fn sin_cos_matches_libm() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let pi = std::f64::consts::PI;
        let mut xs: Vec<Real> = vec![
            0.0,
            -0.0,
            1e-300,
            pi / 4.0,
            pi / 2.0,
            pi,
            -pi,
            1.5 * pi,
            2.0 * pi,
            100.0,
            -1234.5,
        ];
        for k in -8..=8 {
            let b = k as Real * pi / 4.0;
            xs.extend([b, b + 1e-12, b - 1e-12, b.next_up(), b.next_down()]);
        }
        xs.extend((0..100_000).map(|_| 40.0 * (rng.random::<Real>() - 0.5)));
        for x in xs {
            let (s, c) = sin_cos(x);
            let (rs, rc) = x.sin_cos();
            let tol = 3e-16 * (1.0 + x.abs() / 64.0);
            assert!(
                (s - rs).abs() <= tol && (c - rc).abs() <= tol,
                "x {x}: ({s}, {c}) vs ({rs}, {rc})"
            );
        }
        for x in [2e5, -3e7, Real::INFINITY, Real::NAN] {
            let (s, c) = sin_cos(x);
            let (rs, rc) = x.sin_cos();
            assert_eq!((s.to_bits(), c.to_bits()), (rs.to_bits(), rc.to_bits()), "x {x}");
        }
    }
}
