//! Unit tests of the numerical solver's private pieces.

use super::limits::NO_WRAP;
use super::step::ldl_solve;
use super::*;
use crate::kinematics::Jacobian;
use crate::math::{Matrix6, Rotation3, Unit};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::TAU;

#[test]
fn the_loop_orientation_error_is_the_half_angle_vector_of_the_exact_rotation() {
    // The reference: `orientation_error` (atan2, angle-axis θ·a); the loop's vector
    // must be 2 sin(θ/2)·a and its angle θ wherever the convergence test reads it.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(23);
    let mut angles: Vec<Real> = vec![
        0.0, 1e-12, 1e-7, 1e-6, 9.99e-4, 1.001e-3, 0.03, 0.4, 2.0, 2.8, 2.85, 3.1,
    ];
    angles.extend((0..2000).map(|_| std::f64::consts::PI * rng.random::<Real>()));
    angles.extend((0..2000).map(|_| 1e-3 * rng.random::<Real>()));
    for (i, &angle) in angles.iter().enumerate() {
        let axis = Unit::new_normalize(Vector3::new(uniform(&mut rng), uniform(&mut rng), uniform(&mut rng)));
        let current = Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.2, 1.0, -0.4)), 0.7 + i as Real);
        let target = Rotation3::from_axis_angle(&axis, angle) * current;
        let (e, theta) = loop_orientation_error(target.matrix(), current.matrix());
        let exact = orientation_error(target.matrix(), current.matrix());
        let expected = if angle == 0.0 {
            Vector3::zeros()
        } else {
            exact * (2.0 * (0.5 * exact.norm()).sin() / exact.norm())
        };
        assert!((e - expected).norm() <= 1e-14, "angle {angle}: {e} vs {expected}");
        assert!((e.norm() - 2.0 * (0.5 * angle).sin()).abs() <= 1e-14, "angle {angle}");
        if angle < 1e-3 {
            assert!(
                (theta - angle).abs() <= 1e-15 + 1e-12 * angle,
                "angle {angle}: θ {theta}"
            );
        } else {
            // Farther out the angle is the chord |e| = 2 sin(θ/2).
            assert_eq!(theta, e.norm(), "angle {angle}");
        }
    }
}

#[test]
fn the_ldl_step_matches_a_dense_solve_with_and_without_skipped_joints() {
    // A 6×7 Jacobian with arbitrary entries; the reference builds J_used J_usedᵀ + λI
    // as a dense matrix and solves it by LU.
    let mut j = Jacobian::zeros(7);
    for r in 0..6 {
        for c in 0..7 {
            j[(r, c)] = ((r * 7 + c) as Real * 0.37).sin();
        }
    }
    let e = Vector6::new(0.1, -0.2, 0.05, 0.3, -0.1, 0.2);
    for (mask, skip) in [
        (TaskMask::Full, 0u64),
        (TaskMask::Full, 0b100_0100),
        (TaskMask::Position, 0b10),
    ] {
        let lambda = 1e-3;
        let mut dq = vec![0.0; 7];
        let largest = Normal::default().step(&j, &e, lambda, mask, skip, &mut dq).unwrap();
        let mut ju = j.clone();
        for c in 0..7 {
            if skip & (1 << c) != 0 {
                ju.column_mut(c).fill(0.0);
            }
        }
        let rows = if mask == TaskMask::Full { 6 } else { 3 };
        let mut a = Matrix6::<Real>::identity();
        let jj = &ju * ju.transpose();
        for r in 0..rows {
            for c in 0..rows {
                a[(r, c)] = jj[(r, c)] + if r == c { lambda } else { 0.0 };
            }
        }
        let mut rhs = e;
        for r in rows..6 {
            rhs[r] = 0.0;
        }
        let y = a.lu().solve(&rhs).unwrap();
        let expected = ju.transpose() * y;
        for k in 0..7 {
            assert!((dq[k] - expected[k]).abs() < 1e-12, "{mask:?} {skip:b} joint {k}");
        }
        let max = expected.iter().fold(0.0 as Real, |m, v| m.max(v.abs()));
        assert!((largest - max).abs() < 1e-12);
    }
    // Not positive definite: a negative damping overwhelms J Jᵀ.
    let mut dq = vec![0.0; 7];
    assert!(
        Normal::default()
            .step(&Jacobian::zeros(7), &e, -1.0, TaskMask::Full, 0, &mut dq)
            .is_none()
    );
}

/// Random entries in [-1, 1) from `rng`.
fn uniform(rng: &mut Xoshiro256PlusPlus) -> Real {
    2.0 * rng.random::<Real>() - 1.0
}

/// `ldl_solve::<M>` against nalgebra's Cholesky solve of the same `A + λI`, on
/// random symmetric positive definite `A = B Bᵀ` (B is M×(M+2)) and damping λ from
/// 0 to 1; both must agree to rounding and `None` where Cholesky fails.
fn check_ldl_against_cholesky<const M: usize>(rng: &mut Xoshiro256PlusPlus) {
    for trial in 0..300 {
        let b = nalgebra::DMatrix::<Real>::from_fn(M, M + 2, |_, _| uniform(rng));
        let lambda = if trial % 3 == 0 {
            0.0
        } else {
            10f64.powf(-12.0 * rng.random::<Real>())
        };
        let dense = &b * b.transpose() + nalgebra::DMatrix::<Real>::identity(M, M) * lambda;
        let mut a = [[Real::NAN; 6]; 6];
        let product = &b * b.transpose();
        for r in 0..M {
            // Only the lower triangle is read; the rest stays NaN to prove it.
            for c in 0..=r {
                a[r][c] = product[(r, c)];
            }
        }
        let rhs: [Real; M] = std::array::from_fn(|_| uniform(rng));
        let y = ldl_solve::<M>(&a, lambda, &rhs).expect("positive definite");
        let reference = dense
            .cholesky()
            .expect("positive definite")
            .solve(&nalgebra::DVector::from_column_slice(&rhs));
        let scale = 1.0 + reference.norm();
        for r in 0..M {
            assert!(
                (y[r] - reference[r]).abs() <= 1e-9 * scale,
                "M {M} trial {trial} row {r}: {} vs {}",
                y[r],
                reference[r]
            );
        }
    }
    // Indefinite: a negative diagonal entry with no damping to lift it.
    let mut a = [[0.0; 6]; 6];
    for (r, row) in a.iter_mut().enumerate().take(M) {
        row[r] = if r == M - 1 { -0.5 } else { 1.0 };
    }
    let dense = nalgebra::DMatrix::<Real>::from_fn(M, M, |r, c| if r == c { a[r][r] } else { 0.0 });
    assert!(dense.cholesky().is_none());
    assert!(ldl_solve::<M>(&a, 0.0, &[1.0; M]).is_none());
    assert!(
        ldl_solve::<M>(&a, 1.0, &[1.0; M]).is_some(),
        "damping 1 lifts the pivot to 0.5"
    );
    let nan = [[Real::NAN; 6]; 6];
    assert!(ldl_solve::<M>(&nan, 0.0, &[1.0; M]).is_none());
}

#[test]
fn the_ldl_solve_matches_nalgebra_cholesky_on_random_spd_matrices() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(41);
    check_ldl_against_cholesky::<6>(&mut rng);
    check_ldl_against_cholesky::<5>(&mut rng);
    check_ldl_against_cholesky::<3>(&mut rng);
}

#[test]
fn a_cached_normal_matrix_gives_bit_identical_steps() {
    // Rejected steps reuse J Jᵀ and only change λ; a skip step in between must
    // neither use nor spoil the cache.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    for mask in [TaskMask::Full, TaskMask::Axis, TaskMask::Position] {
        for _ in 0..50 {
            let mut j = Jacobian::zeros(7);
            j.iter_mut().for_each(|v| *v = uniform(&mut rng));
            let e = Vector6::from_fn(|_, _| uniform(&mut rng));
            let mut normal = Normal::default();
            let mut cached: Vec<Real> = vec![0.0; 7];
            let mut fresh: Vec<Real> = vec![0.0; 7];
            for (lambda, skip) in [(1e-3, 0u64), (1e-2, 0), (1e-2, 0b1001), (1e-1, 0), (1e-12, 0)] {
                let a = normal.step(&j, &e, lambda, mask, skip, &mut cached);
                let b = Normal::default().step(&j, &e, lambda, mask, skip, &mut fresh);
                assert_eq!(a.map(Real::to_bits), b.map(Real::to_bits));
                for k in 0..7 {
                    assert_eq!(cached[k].to_bits(), fresh[k].to_bits(), "{mask:?} λ {lambda} joint {k}");
                }
            }
            // A new Jacobian with the cache invalidated gives the new step.
            j[(0, 0)] += 1.0;
            normal.valid = false;
            normal.step(&j, &e, 1e-3, mask, 0, &mut cached);
            Normal::default().step(&j, &e, 1e-3, mask, 0, &mut fresh);
            assert_eq!(cached, fresh);
        }
    }
}

#[test]
fn project_is_bit_identical_to_the_rounding_formula() {
    // The reference: wrap by TAU·round((v − mid)/TAU) for every value, then clamp.
    let model = crate::model::builtin::paper_7r();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(17);
    let special = [
        0.0,
        -0.0,
        std::f64::consts::PI,
        -std::f64::consts::PI,
        3.0 * std::f64::consts::PI,
        1e-300,
        -1e-300,
        20.0,
        -20.0,
    ];
    for trial in 0..5000 {
        let mut q: Vec<Real> = (0..model.dof())
            .map(|k| {
                if trial < special.len() {
                    special[(trial + k) % special.len()]
                } else {
                    let j = &model.joints()[k];
                    let mid = 0.5 * (j.limits.lower + j.limits.upper);
                    // Around the half-turn boundaries, the no-division bound and far out.
                    match trial % 4 {
                        0 => mid + std::f64::consts::PI * (1.0 + 1e-12 * uniform(&mut rng)),
                        1 => mid - std::f64::consts::PI + 1e-9 * uniform(&mut rng),
                        2 => mid + NO_WRAP.copysign(uniform(&mut rng)) * (1.0 + 1e-15 * uniform(&mut rng)),
                        _ => 30.0 * uniform(&mut rng),
                    }
                }
            })
            .collect();
        let mut expected = q.clone();
        for (v, j) in expected.iter_mut().zip(model.joints()) {
            let mid = 0.5 * (j.limits.lower + j.limits.upper);
            *v -= TAU * ((*v - mid) / TAU).round();
            *v = j.limits.clamp(*v);
        }
        project(&model, &mut q);
        for (a, b) in q.iter().zip(&expected) {
            assert_eq!(a.to_bits(), b.to_bits(), "trial {trial}: {a} vs {b}");
        }
    }
}
