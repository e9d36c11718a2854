//! URDF loading: chain extraction, folding of fixed joints, limits, and the errors
//! for unusable files. Expected poses come from a TOML DH twin of a fixture or from a
//! joint-by-joint composition written out here from the fixture's numbers.
use crate::common;

use common::{fixture, random_q};
use dexspace::kinematics::tool_pose;
use dexspace::math::{Pose, Real, Rotation3, Translation3, Unit, Vector3, rpy};
use dexspace::model::urdf::{load_urdf, parse_urdf};
use dexspace::model::{JointKind, Model, ModelError, ModelSource, file::load_toml};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;
use std::path::Path;

fn pose_distance(a: &Pose, b: &Pose) -> Real {
    (a.to_homogeneous() - b.to_homogeneous()).norm()
}

/// The message of a `ModelError::Urdf`, or a panic naming what came instead.
fn urdf_message(result: Result<Model, ModelError>) -> String {
    match result {
        Err(ModelError::Urdf { message, .. }) => message,
        Err(other) => panic!("expected ModelError::Urdf, got {other:?}"),
        Ok(m) => panic!("expected an error, got a model with {} joints", m.dof()),
    }
}

fn parse(text: &str) -> Result<Model, ModelError> {
    parse_urdf(text, "test.urdf", None, None)
}

/// A two-link robot with one movable joint whose `<joint>` body is `joint_body`.
fn one_joint(joint_type: &str, joint_body: &str) -> String {
    format!(
        r#"<robot name="one"><link name="a"/><link name="b"/>
        <joint name="j" type="{joint_type}"><parent link="a"/><child link="b"/>{joint_body}</joint></robot>"#
    )
}

#[test]
fn fixed_joints_at_start_middle_and_end_fold_into_the_dh_twin() {
    let urdf = load_urdf(&fixture("fixed_joints.urdf"), None, None).unwrap();
    let dh = load_toml(&fixture("fixed_joints.toml")).unwrap();
    assert_eq!(urdf.dof(), 3);
    let names: Vec<&str> = urdf.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["j1", "j2", "j3"]);
    assert_eq!(
        urdf.source(),
        &ModelSource::Urdf {
            base_link: "world".into(),
            tip_link: "tcp".into()
        }
    );
    for (a, b) in urdf.joints().iter().zip(dh.joints()) {
        assert!((a.limits.lower - b.limits.lower).abs() < 1e-12);
        assert!((a.limits.upper - b.limits.upper).abs() < 1e-12);
        assert_eq!(a.source_index, b.source_index);
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    for _ in 0..200 {
        let q = random_q(&urdf, &mut rng);
        let d = pose_distance(&tool_pose(&urdf, &q), &tool_pose(&dh, &q));
        assert!(d < 1e-12, "q = {q:?}: URDF and DH differ by {d}");
    }
}

#[test]
fn fixed_joints_fold_hand_checked_zero_pose() {
    // At q = 0: Tz(0.3) · Rx(90°) · Tx(0.05) · Tx(0.4) · Tz(0.1) · Tx(0.25) · Tz(0.05) · Ry(90°).
    // After Rx(90°) the local x stays world x and local z is world -y, so the tool sits
    // at (0.05 + 0.4 + 0.25, -(0.1 + 0.05), 0.3) = (0.7, -0.15, 0.3) with R = Rx(90°)·Ry(90°).
    let m = load_urdf(&fixture("fixed_joints.urdf"), None, None).unwrap();
    let p = tool_pose(&m, &[0.0, 0.0, 0.0]);
    assert!((p.translation.vector - Vector3::new(0.7, -0.15, 0.3)).norm() < 1e-12);
    let r = Rotation3::from_axis_angle(&Vector3::x_axis(), PI / 2.0)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), PI / 2.0);
    assert!((p.rotation.matrix() - r.matrix()).norm() < 1e-12);
}

/// `parent_from_child` of one URDF joint: `origin · motion(q)`, composed directly.
fn urdf_joint(xyz: [Real; 3], angles: [Real; 3], motion: Pose) -> Pose {
    Pose::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        rpy(angles[0], angles[1], angles[2]),
    ) * motion
}

fn turn(axis: [Real; 3], angle: Real) -> Pose {
    let a = Unit::new_normalize(Vector3::new(axis[0], axis[1], axis[2]));
    Pose::from_parts(Translation3::identity(), Rotation3::from_axis_angle(&a, angle))
}

fn slide(axis: [Real; 3], distance: Real) -> Pose {
    let a = Vector3::new(axis[0], axis[1], axis[2]).normalize();
    Pose::from_parts(Translation3::from(a * distance), Rotation3::identity())
}

/// general_axes.urdf, joint by joint with fixed joints kept as separate factors.
fn general_axes_by_hand(q: &[Real]) -> Pose {
    let fixed = Pose::identity();
    urdf_joint([0.1, -0.2, 0.3], [0.1, 0.2, 0.3], turn([0.0, 0.0, 1.0], q[0]))
        * urdf_joint([0.0, 0.15, 0.0], [0.4, -0.3, 1.2], fixed)
        * urdf_joint([0.2, 0.0, 0.05], [-0.5, 0.0, 0.25], turn([0.0, 2.0, 0.0], q[1]))
        * urdf_joint([0.3, 0.1, 0.0], [0.0, 0.7, 0.0], slide([1.0, 1.0, 0.0], q[2]))
        * urdf_joint([0.05, 0.0, 0.0], [0.0, 0.0, -0.6], fixed)
        * urdf_joint([0.0, 0.0, 0.12], [0.3, 0.3, 0.3], turn([0.6, 0.0, 0.8], q[3]))
        * urdf_joint([0.0, 0.0, 0.08], [1.0, 0.0, 0.0], fixed)
}

#[test]
fn general_chain_matches_joint_by_joint_composition() {
    let m = load_urdf(&fixture("general_axes.urdf"), None, None).unwrap();
    assert_eq!(m.dof(), 4);
    let kinds: Vec<JointKind> = m.joints().iter().map(|j| j.kind).collect();
    assert_eq!(
        kinds,
        [
            JointKind::Revolute,
            JointKind::Revolute,
            JointKind::Prismatic,
            JointKind::Revolute
        ]
    );
    // Axes are normalised: "0 2 0" -> y, "1 1 0" -> (1, 1, 0)/√2.
    assert!((m.joints()[1].axis.into_inner() - Vector3::y()).norm() < 1e-15);
    let s = 0.5f64.sqrt();
    assert!((m.joints()[2].axis.into_inner() - Vector3::new(s, s, 0.0)).norm() < 1e-15);
    // Prismatic limits in metres; the continuous joint gets [-π, π].
    assert_eq!((m.joints()[2].limits.lower, m.joints()[2].limits.upper), (-0.1, 0.4));
    assert_eq!((m.joints()[3].limits.lower, m.joints()[3].limits.upper), (-PI, PI));
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(12);
    for _ in 0..200 {
        let q = random_q(&m, &mut rng);
        let d = pose_distance(&tool_pose(&m, &q), &general_axes_by_hand(&q));
        assert!(d < 1e-12, "q = {q:?}: differs from the hand composition by {d}");
    }
}

#[test]
fn model_load_dispatches_urdf_files() {
    let path = fixture("general_axes.urdf");
    let m = Model::load(path.to_str().unwrap()).unwrap();
    assert_eq!(m.name(), "general-axes");
    assert_eq!(m.dof(), 4);
}

#[test]
fn shipped_panda_urdf_matches_published_limits_and_names() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/panda.urdf");
    let m = load_urdf(&path, None, None).unwrap();
    assert_eq!(m.dof(), 7);
    assert_eq!(
        m.source(),
        &ModelSource::Urdf {
            base_link: "panda_link0".into(),
            tip_link: "panda_link8".into()
        }
    );
    let degrees: [(Real, Real); 7] = [
        (-166.0, 166.0),
        (-101.0, 101.0),
        (-166.0, 166.0),
        (-176.0, -4.0),
        (-166.0, 166.0),
        (-1.0, 215.0),
        (-166.0, 166.0),
    ];
    for (i, (j, (lo, hi))) in m.joints().iter().zip(degrees).enumerate() {
        assert_eq!(j.name, format!("panda_joint{}", i + 1));
        assert!((j.limits.lower - lo.to_radians()).abs() < 1e-15, "{}", j.name);
        assert!((j.limits.upper - hi.to_radians()).abs() < 1e-15, "{}", j.name);
    }
    // The flange joint panda_joint8 is fixed: the tool is 0.107 m along joint 7's z.
    assert!((m.tool().translation.vector - Vector3::new(0.0, 0.0, 0.107)).norm() < 1e-15);
}

#[test]
fn explicit_base_and_tip_select_one_branch_of_a_tree() {
    let path = fixture("two_arms.urdf");
    let left = load_urdf(&path, None, Some("left_hand")).unwrap();
    let names: Vec<&str> = left.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["left_j1", "left_j2"]);
    // Hand check at q = 0: the left mount (0, 0.2, 0.5) plus the 0.3 m upper arm along x.
    let p = tool_pose(&left, &[0.0, 0.0]);
    assert!((p.translation.vector - Vector3::new(0.3, 0.2, 0.5)).norm() < 1e-15);
    // At q1 = 90° about y, x turns into -z: (0, 0.2, 0.5 - 0.3).
    let p = tool_pose(&left, &[PI / 2.0, 0.0]);
    assert!((p.translation.vector - Vector3::new(0.0, 0.2, 0.2)).norm() < 1e-12);

    let sub = load_urdf(&path, Some("left_upper"), Some("left_hand")).unwrap();
    assert_eq!(sub.dof(), 1);
    assert_eq!(sub.joints()[0].name, "left_j2");
    assert_eq!(
        sub.source(),
        &ModelSource::Urdf {
            base_link: "left_upper".into(),
            tip_link: "left_hand".into()
        }
    );
    // A base on one branch has a unique leaf below it: the tip defaults to it.
    let right = load_urdf(&path, Some("right_shoulder"), None).unwrap();
    assert_eq!(right.joints()[0].name, "right_j1");
    assert_eq!(right.dof(), 2);
}

#[test]
fn branching_tree_without_tip_names_the_leaves() {
    let msg = urdf_message(load_urdf(&fixture("two_arms.urdf"), None, None));
    assert!(msg.contains("not a serial chain"), "{msg}");
    assert!(msg.contains("left_hand") && msg.contains("right_hand"), "{msg}");
    assert!(msg.contains("pass a tip link"), "{msg}");
}

#[test]
fn tip_not_below_base_is_an_error() {
    let path = fixture("two_arms.urdf");
    let msg = urdf_message(load_urdf(&path, Some("left_upper"), Some("right_hand")));
    assert!(
        msg.contains("right_hand") && msg.contains("left_upper") && msg.contains("not below"),
        "{msg}"
    );
    // Reversed order (the tip is above the base) is refused too.
    let msg = urdf_message(load_urdf(&path, Some("left_hand"), Some("torso")));
    assert!(msg.contains("not below"), "{msg}");
}

#[test]
fn unknown_base_or_tip_link_is_named() {
    let path = fixture("two_arms.urdf");
    let msg = urdf_message(load_urdf(&path, Some("pelvis"), None));
    assert!(msg.contains("`pelvis`") && msg.contains("base link"), "{msg}");
    let msg = urdf_message(load_urdf(&path, None, Some("left_foot")));
    assert!(msg.contains("`left_foot`") && msg.contains("tip link"), "{msg}");
}

#[test]
fn zero_axis_is_an_error_naming_the_joint() {
    let text = one_joint(
        "revolute",
        r#"<axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>"#,
    );
    let msg = urdf_message(parse(&text));
    assert!(
        msg.contains("joint `j`") && msg.contains("axis") && msg.contains("zero"),
        "{msg}"
    );
}

#[test]
fn floating_and_planar_joints_are_refused() {
    for kind in ["floating", "planar"] {
        let msg = urdf_message(parse(&one_joint(kind, "")));
        assert!(msg.contains("joint `j`") && msg.contains(kind), "{msg}");
    }
}

#[test]
fn malformed_xml_is_a_one_line_urdf_error() {
    let msg = urdf_message(parse("<robot name=\"x\"><link name=\"a\"></robot>"));
    assert!(msg.contains("malformed URDF"), "{msg}");
    assert!(!msg.contains('\n'), "{msg}");
    let msg = urdf_message(parse("this is not xml"));
    assert!(msg.contains("malformed URDF"), "{msg}");
}

#[test]
fn missing_file_is_an_input_error_naming_the_path() {
    let err = load_urdf(Path::new("/nonexistent/arm.urdf"), None, None).unwrap_err();
    assert!(matches!(err, ModelError::Input(_)), "{err:?}");
    assert!(err.to_string().contains("/nonexistent/arm.urdf"));
}

#[test]
fn error_display_starts_with_the_source_name() {
    let err = parse_urdf(&one_joint("floating", ""), "robots/odd.urdf", None, None).unwrap_err();
    assert!(err.to_string().starts_with("robots/odd.urdf: "), "{err}");
}

#[test]
fn limit_problems_name_the_joint_and_values() {
    // Lower above upper.
    let text = one_joint(
        "revolute",
        r#"<axis xyz="0 0 1"/><limit lower="1" upper="-1" effort="1" velocity="1"/>"#,
    );
    let msg = urdf_message(parse(&text));
    assert!(
        msg.contains("joint `j`") && msg.contains('1') && msg.contains("-1"),
        "{msg}"
    );
    // No <limit> on a revolute joint: urdf-rs reads [0, 0].
    let msg = urdf_message(parse(&one_joint("revolute", r#"<axis xyz="0 0 1"/>"#)));
    assert!(msg.contains("joint `j`") && msg.contains("[0, 0]"), "{msg}");
    // URDF 1.2: omitted limits are infinite; fine for a revolute joint, not for a prismatic one.
    let v12 = |kind: &str| {
        format!(
            r#"<robot name="one" version="1.2"><link name="a"/><link name="b"/>
            <joint name="j" type="{kind}"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
            <limit effort="1" velocity="1"/></joint></robot>"#
        )
    };
    let m = parse(&v12("revolute")).unwrap();
    assert_eq!((m.joints()[0].limits.lower, m.joints()[0].limits.upper), (-PI, PI));
    let msg = urdf_message(parse(&v12("prismatic")));
    assert!(msg.contains("joint `j`") && msg.contains("not finite"), "{msg}");
}

#[test]
fn non_finite_origin_is_refused() {
    let text = one_joint(
        "revolute",
        r#"<origin xyz="0 nan 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>"#,
    );
    let msg = urdf_message(parse(&text));
    assert!(msg.contains("joint `j`") && msg.contains("origin"), "{msg}");
}

#[test]
fn mimic_joint_in_the_chain_is_refused() {
    let text = r#"<robot name="m"><link name="a"/><link name="b"/><link name="c"/>
        <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
          <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        <joint name="j2" type="revolute"><parent link="b"/><child link="c"/>
          <limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="j1"/></joint></robot>"#;
    let msg = urdf_message(parse(text));
    assert!(msg.contains("`j2`") && msg.contains("mimic"), "{msg}");
}

#[test]
fn chain_of_only_fixed_joints_is_refused() {
    let msg = urdf_message(parse(&one_joint("fixed", "")));
    assert!(
        msg.contains("no movable joints") && msg.contains("`a`") && msg.contains("`b`"),
        "{msg}"
    );
}

#[test]
fn structural_errors_are_named() {
    // Undefined child link.
    let text = r#"<robot name="s"><link name="a"/>
        <joint name="j" type="continuous"><parent link="a"/><child link="ghost"/></joint></robot>"#;
    let msg = urdf_message(parse(text));
    assert!(msg.contains("`ghost`") && msg.contains("joint `j`"), "{msg}");
    // A link with two parents.
    let text = r#"<robot name="s"><link name="a"/><link name="b"/><link name="c"/>
        <joint name="j1" type="continuous"><parent link="a"/><child link="c"/></joint>
        <joint name="j2" type="continuous"><parent link="b"/><child link="c"/></joint></robot>"#;
    let msg = urdf_message(parse(text));
    assert!(msg.contains("`c`") && msg.contains("two joints"), "{msg}");
    // Two roots.
    let text = r#"<robot name="s"><link name="a"/><link name="b"/><link name="c"/>
        <joint name="j1" type="continuous"><parent link="a"/><child link="b"/></joint></robot>"#;
    let msg = urdf_message(parse(text));
    assert!(msg.contains("root") && msg.contains("a, c"), "{msg}");
    // A cycle: every link has a parent.
    let text = r#"<robot name="s"><link name="a"/><link name="b"/>
        <joint name="j1" type="continuous"><parent link="a"/><child link="b"/></joint>
        <joint name="j2" type="continuous"><parent link="b"/><child link="a"/></joint></robot>"#;
    let msg = urdf_message(parse(text));
    assert!(msg.contains("cycle"), "{msg}");
    // A cycle above an explicit tip.
    let msg = urdf_message(parse_urdf(text, "test.urdf", None, Some("a")));
    assert!(msg.contains("cycle"), "{msg}");
}

#[test]
fn robot_name_falls_back_to_the_file_stem() {
    let text = r#"<robot><link name="a"/><link name="b"/>
        <joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint></robot>"#;
    let m = parse_urdf(text, "robots/my_arm.urdf", None, None).unwrap();
    assert_eq!(m.name(), "my_arm");
    // URDF's default axis is x.
    assert!((m.joints()[0].axis.into_inner() - Vector3::x()).norm() < 1e-15);
}

/// `levels` nested `<a>` elements inside a one-joint robot.
fn deeply_nested(levels: usize) -> String {
    format!(
        "<robot name=\"deep\"><link name=\"l0\"/><link name=\"l1\"/>\
         <joint name=\"j\" type=\"revolute\"><parent link=\"l0\"/><child link=\"l1\"/>\
         <axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>{}{}</robot>",
        "<a>".repeat(levels),
        "</a>".repeat(levels)
    )
}

#[test]
fn deep_nesting_is_refused_before_the_xml_parser_recurses() {
    // 20 000 levels used to overflow the stack (SIGABRT), 200 000 ran for minutes.
    for levels in [20_000, 200_000] {
        let msg = urdf_message(parse(&deeply_nested(levels)));
        assert!(msg.contains("nest more than") && msg.contains("256"), "{msg}");
    }
    // Ordinary nesting still parses.
    assert_eq!(parse(&deeply_nested(10)).unwrap().dof(), 1);
}
