//! Unit tests of the numerical solver's private pieces.

use super::*;
use crate::kinematics::Jacobian;
use crate::math::{Matrix6, Rotation3, Unit};

#[test]
fn the_loop_orientation_error_equals_the_reference_formula() {
    let axis = Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8));
    let current = Rotation3::from_axis_angle(&Vector3::y_axis(), 0.7);
    for angle in [0.0, 1e-12, 1e-7, 1e-3, 0.03, 0.0499, 0.0501, 0.4, 2.0, 3.1] {
        let target = Rotation3::from_axis_angle(&axis, angle) * current;
        let fast = loop_orientation_error(target.matrix(), current.matrix());
        let reference = orientation_error(target.matrix(), current.matrix());
        assert!(
            (fast - reference).norm() <= 4.0 * Real::EPSILON * (1.0 + angle),
            "angle {angle}: {fast} vs {reference}"
        );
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
        let largest = damped_step(&j, &e, lambda, mask, skip, &mut dq).unwrap();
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
    assert!(damped_step(&Jacobian::zeros(7), &e, -1.0, TaskMask::Full, 0, &mut dq).is_none());
}
