//! Arm files as vendors ship them, hand and fingers included: the default chain ends
//! at the hand (the fingers' `<mimic>` joints are not free joints), and its FK matches
//! pybullet's on the vendor's file.
use crate::common;

use common::fixture;
use dexspace::kinematics::tool_pose;
use dexspace::math::{Pose, Real, Translation3, UnitQuaternion};
use dexspace::model::urdf::{load_urdf, parse_urdf};
use dexspace::model::{Model, ModelError, ModelSource};
use nalgebra::Quaternion;

/// pybullet computes in single precision: its poses agree with exact ones to ~1e-7.
const PYBULLET_TOLERANCE: Real = 2e-6;

fn chain_ends(m: &Model) -> (&str, &str) {
    match m.source() {
        ModelSource::Urdf { base_link, tip_link } => (base_link.as_str(), tip_link.as_str()),
        other => panic!("expected a URDF source, got {other:?}"),
    }
}

fn names(m: &Model) -> Vec<&str> {
    m.joints().iter().map(|j| j.name.as_str()).collect()
}

fn urdf_message(result: Result<Model, ModelError>) -> String {
    match result {
        Err(ModelError::Urdf { message, .. }) => message,
        Err(other) => panic!("expected ModelError::Urdf, got {other:?}"),
        Ok(m) => panic!("expected an error, got a model with {} joints", m.dof()),
    }
}

/// A pose from pybullet's position and (x, y, z, w) quaternion.
fn pybullet_pose(p: [Real; 3], xyzw: [Real; 4]) -> Pose {
    let q = UnitQuaternion::from_quaternion(Quaternion::new(xyzw[3], xyzw[0], xyzw[1], xyzw[2]));
    Pose::from_parts(Translation3::new(p[0], p[1], p[2]), q.to_rotation_matrix())
}

/// `(q, position, quaternion xyzw)` of the hand link relative to the root link, printed
/// by pybullet 3.2.7 on the full vendor file (fingers at 0; the script is in the test
/// that uses it).
type Reference = (&'static [Real], [Real; 3], [Real; 4]);

fn assert_matches_pybullet(m: &Model, cases: &[Reference]) {
    for (q, p, xyzw) in cases {
        let ours = tool_pose(m, q);
        let theirs = pybullet_pose(*p, *xyzw);
        let dp = (ours.translation.vector - theirs.translation.vector).norm();
        let dr = ours.rotation.angle_to(&theirs.rotation);
        assert!(
            dp < PYBULLET_TOLERANCE && dr < PYBULLET_TOLERANCE,
            "q {q:?}: Δp {dp:e} m, Δr {dr:e} rad"
        );
    }
}

// The references come from this script (pybullet 3.2.7 in a scratch venv):
//   b = p.loadURDF(pybullet_data.getDataPath() + "/franka_panda/panda.urdf", useFixedBase=True)
//   (resp. "/xarm/xarm6_with_gripper.urdf"); resetJointState of the arm's joints (and 0 on
//   the fingers), getLinkState(b, hand, computeForwardKinematics=True)[4:6], expressed in
//   the root link frame (getBasePositionAndOrientation times the inverse of
//   getDynamicsInfo(b, -1)[3:5]).
const PANDA_HAND: [Reference; 3] = [
    (
        &[0.0; 7],
        [0.087999999523, -1e-12, 0.925999999046],
        [0.923879504204, 0.382683396339, -2e-12, 5e-12],
    ),
    (
        &[0.3, -0.5, 0.7, -1.9, 0.4, 1.6, -0.8],
        [0.138284906745, 0.431142836809, 0.645127773285],
        [0.293793439865, 0.953798055649, 0.057125452906, -0.026296032593],
    ),
    (
        &[-1.2, 0.9, -0.4, -0.6, 2.1, 0.3, 1.4],
        [0.257104516029, -0.557917952538, 0.605322480202],
        [-0.695944607258, 0.18556086719, 0.079921141267, 0.689086973667],
    ),
];

const XARM6_GRIPPER_BASE: [Reference; 3] = [
    (
        &[0.0; 6],
        [0.207000002265, -5.69271e-07, 0.112000003457],
        [1.0, 0.0, 0.0, 3.673205e-06],
    ),
    (
        &[0.3, -0.5, -0.7, 1.9, 0.4, 1.6],
        [0.357653290033, 0.078712955117, 0.437638580799],
        [-0.083548672497, 0.775389075279, 0.342870086432, 0.523671329021],
    ),
    (
        &[-1.2, 0.9, -2.4, -0.6, 2.1, 0.3],
        [0.157759770751, -0.596042394638, 0.353321313858],
        [-0.622020721436, 0.671236455441, 0.379397183657, -0.136343717575],
    ),
];

#[test]
fn panda_with_hand_loads_without_tip_link_and_ends_at_the_hand() {
    let m = load_urdf(&fixture("panda_with_hand.urdf"), None, None).unwrap();
    assert_eq!(chain_ends(&m), ("panda_link0", "panda_hand"));
    let expected: Vec<String> = (1..=7).map(|i| format!("panda_joint{i}")).collect();
    assert_eq!(names(&m), expected);
    assert_eq!(
        m.chain_note(),
        Some("chain ends at panda_hand: 2 finger branches (panda_finger_joint2 mimics panda_finger_joint1)")
    );
    // By hand from the file's origins at q = 0: x = 0.0825 - 0.0825 + 0.088, z = 0.333 +
    // 0.316 + 0.384 - 0.107 (joint 7's z points down, the flange 0.107 m along it).
    let p = tool_pose(&m, &[0.0; 7]).translation.vector;
    assert!(
        (p.x - 0.088).abs() < 1e-12 && p.y.abs() < 1e-12 && (p.z - 0.926).abs() < 1e-12,
        "{p:?}"
    );
    assert_matches_pybullet(&m, &PANDA_HAND);
}

#[test]
fn xarm6_with_gripper_loads_without_tip_link_and_ends_at_the_gripper_base() {
    let m = load_urdf(&fixture("xarm6_with_gripper.urdf"), None, None).unwrap();
    assert_eq!(chain_ends(&m), ("world", "xarm_gripper_base_link"));
    assert_eq!(names(&m), ["joint1", "joint2", "joint3", "joint4", "joint5", "joint6"]);
    assert_eq!(
        m.chain_note(),
        Some(
            "chain ends at xarm_gripper_base_link: 4 finger branches (left_inner_knuckle_joint, \
             right_outer_knuckle_joint, right_finger_joint, right_inner_knuckle_joint mimic drive_joint)"
        )
    );
    // By hand at q = 0: x = 0.0535 + 0.0775 + 0.076; joint 2's and joint 5's frames turn
    // their y into -z: z = 0.267 + 0.2845 - 0.3425 - 0.097 (rpy 1.5708 is not exactly π/2,
    // hence 1e-9 here).
    let p = tool_pose(&m, &[0.0; 6]).translation.vector;
    assert!(
        (p.x - 0.207).abs() < 1e-9 && p.y.abs() < 1e-6 && (p.z - 0.112).abs() < 1e-9,
        "{p:?}"
    );
    assert_matches_pybullet(&m, &XARM6_GRIPPER_BASE);
}

#[test]
fn finger_joints_are_reached_only_through_a_tip_link() {
    let path = fixture("panda_with_hand.urdf");
    // The free finger joint is a chain joint when the tip asks for it.
    let left = load_urdf(&path, None, Some("panda_leftfinger")).unwrap();
    assert_eq!(left.dof(), 8);
    assert_eq!(left.joints()[7].name, "panda_finger_joint1");
    assert_eq!(left.chain_note(), None);
    // The mimic finger is not free: a chain through it is refused, naming the link above.
    let msg = urdf_message(load_urdf(&path, None, Some("panda_rightfinger")));
    assert!(
        msg.contains("`panda_finger_joint2` mimics joint `panda_finger_joint1`") && msg.contains("`panda_hand`"),
        "{msg}"
    );
    let grasp = load_urdf(&path, None, Some("panda_grasptarget")).unwrap();
    assert_eq!(grasp.dof(), 7);
    assert!((tool_pose(&grasp, &[0.0; 7]).translation.vector.z - (0.926 - 0.105)).abs() < 1e-12);
    // The xArm's driven finger joint is free, its followers are not.
    let xarm = fixture("xarm6_with_gripper.urdf");
    assert_eq!(load_urdf(&xarm, None, Some("left_outer_knuckle")).unwrap().dof(), 7);
    let msg = urdf_message(load_urdf(&xarm, None, Some("left_finger")));
    assert!(msg.contains("`left_finger_joint` mimics joint `drive_joint`"), "{msg}");
}

/// A 2R arm whose link `hand` carries the fingers (joints and links) `fingers`.
fn arm_with(fingers: &str) -> String {
    format!(
        r#"<robot name="g"><link name="base"/><link name="l1"/><link name="hand"/>
        <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
          <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        <joint name="j2" type="revolute"><parent link="l1"/><child link="hand"/>
          <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        {fingers}</robot>"#
    )
}

fn finger(name: &str, parent: &str, child: &str, mimic: &str) -> String {
    format!(
        r#"<link name="{child}"/><joint name="{name}" type="prismatic"><parent link="{parent}"/><child link="{child}"/>
          <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/>{mimic}</joint>"#
    )
}

#[test]
fn independent_fingers_end_the_chain_at_the_hand_and_rival_arms_stay_an_error() {
    // Two free fingers of one joint each below two free joints: a gripper (rule 4).
    let text = arm_with(&format!(
        "{}{}<link name=\"f1b\"/><joint name=\"fx\" type=\"fixed\"><parent link=\"f1\"/><child link=\"f1b\"/></joint>",
        finger("a", "hand", "f1", ""),
        finger("b", "hand", "f2", "")
    ));
    let m = parse_urdf(&text, "g.urdf", None, None).unwrap();
    assert_eq!(chain_ends(&m), ("base", "hand"));
    assert_eq!(names(&m), ["j1", "j2"]);
    assert_eq!(
        m.chain_note(),
        Some("chain ends at hand: 2 finger branches (independent joints a, b)")
    );
    // Fingers as long as the arm are rival arms: still refused.
    let text = arm_with(&format!(
        "{}{}{}{}",
        finger("a", "hand", "f1", ""),
        finger("b", "hand", "f2", ""),
        finger("a2", "f1", "f1b", ""),
        finger("b2", "f2", "f2b", "")
    ));
    let msg = urdf_message(parse_urdf(&text, "g.urdf", None, None));
    assert!(
        msg.contains("not a serial chain") && msg.contains("f1b") && msg.contains("f2b"),
        "{msg}"
    );
    // A coupled pair (rule 3) with the mimic in the second branch.
    let text = arm_with(&format!(
        "{}{}",
        finger("a", "hand", "f1", ""),
        finger("b", "hand", "f2", r#"<mimic joint="a" multiplier="-1"/>"#)
    ));
    let m = parse_urdf(&text, "g.urdf", None, None).unwrap();
    assert_eq!(chain_ends(&m).1, "hand");
    assert_eq!(
        m.chain_note(),
        Some("chain ends at hand: 2 finger branches (b mimics a)")
    );
}
