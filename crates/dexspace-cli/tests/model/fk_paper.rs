//! FK of the paper's arm against values derived independently of this code.
use crate::common;

use common::deg;
use dexspace::kinematics::{tool_pose, tool_pose_reference};
use dexspace::model::builtin::paper_7r;
use nalgebra::{Matrix3, Vector3};

#[test]
fn initial_configuration_is_straight_up() {
    // docs/conventions.md §1 check value: a straight vertical arm, tool at (1.5, 0, 11.2) m, identity rotation.
    let m = paper_7r();
    let p = tool_pose(&m, m.configuration("initial").unwrap());
    assert!(
        (p.translation.vector - Vector3::new(1.5, 0.0, 11.2)).norm() < 1e-12,
        "{}",
        p.translation.vector
    );
    assert!((p.rotation.matrix() - Matrix3::identity()).norm() < 1e-12);
}

#[test]
fn published_check_configuration() {
    // Issue #2 check value for theta = (10,110,30,40,50,150,70) deg.
    let m = paper_7r();
    let p = tool_pose(&m, &deg(&[10.0, 110.0, 30.0, 40.0, 50.0, 150.0, 70.0]));
    let expected = Vector3::new(1.164517, -8.129561, 7.232651);
    assert!(
        (p.translation.vector - expected).norm() < 2e-6,
        "{}",
        p.translation.vector
    );
}

#[test]
fn fast_fk_equals_homogeneous_matrix_product() {
    let m = paper_7r();
    let q = deg(&[-33.0, 12.0, 170.0, -95.0, 44.0, 3.0, -120.0]);
    let a = tool_pose(&m, &q);
    let b = tool_pose_reference(&m, &q);
    assert!((a.to_homogeneous() - b.to_homogeneous()).norm() < 1e-12);
}
