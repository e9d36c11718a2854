//! Model validation against physically absurd values, and joint references
//! (`#K`, `name:N`, bare) including the ambiguous case.

use dexspace::fault;
use dexspace::model::file::parse_toml;
use dexspace::model::urdf::parse_urdf;
use dexspace::model::{JointRef, JointRefError, MAX_LENGTH, Model, ModelError};
use std::path::Path;

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

/// A one-joint TOML robot with `a` and `d` as given (text, so 1e308 stays exact).
fn dh_robot(a: &str, d: &str) -> String {
    format!(
        "name = \"r\"\nconvention = \"modified-dh\"\n[[joints]]\nname = \"j1\"\na = {a}\nalpha = 0.0\nd = {d}\ntheta = 0.0\n"
    )
}

fn invalid_message(result: Result<Model, ModelError>) -> (String, String) {
    match result {
        Err(ModelError::Invalid { field, message, .. }) => (field, message),
        Err(other) => panic!("expected ModelError::Invalid, got {other}"),
        Ok(_) => panic!("expected an error, got a model"),
    }
}

#[test]
fn absurd_dh_lengths_are_rejected_naming_field_and_value() {
    let (field, message) = invalid_message(parse_toml(&dh_robot("1e308", "0.5"), "arm.toml"));
    assert_eq!(field, "joint[1].a");
    assert!(message.contains("1e308") && message.contains("1e6 m"), "{message}");
    let err = parse_toml(&dh_robot("0.0", "-2e6"), "arm.toml")
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("arm.toml: field `joint[1].d`"), "{err}");
    // The bound itself is accepted: it is physically absurd only beyond.
    assert!(parse_toml(&dh_robot(&format!("{MAX_LENGTH:e}"), "0.5"), "arm.toml").is_ok());
    // TOML has inf and nan literals.
    let (field, message) = invalid_message(parse_toml(&dh_robot("inf", "0.5"), "arm.toml"));
    assert_eq!(field, "joint[1].a");
    assert!(message.contains("not finite"), "{message}");
}

#[test]
fn absurd_frames_and_limits_are_rejected() {
    let tool = format!("{}[tool]\nxyz = [0, 0, 5e6]\n", dh_robot("0.1", "0.5"));
    let (field, message) = invalid_message(parse_toml(&tool, "arm.toml"));
    assert_eq!(field, "tool");
    assert!(message.contains("5e6"), "{message}");
    let prismatic = "name = \"p\"\nconvention = \"modified-dh\"\n[[joints]]\ntype = \"prismatic\"\na = 0.0\nalpha = 0.0\nd = 0.0\ntheta = 0.0\nlimits = [0, 1e9]\n";
    let (field, message) = invalid_message(parse_toml(prismatic, "p.toml"));
    assert_eq!(field, "joint[1].limits");
    assert!(message.contains("1e9") && message.contains(" m"), "{message}");
    let urdf = r#"<robot name="u"><link name="a"/><link name="b"/>
        <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="1e300 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let err = parse_urdf(urdf, "u.urdf", None, None).unwrap_err().to_string();
    assert!(
        err.contains("u.urdf") && err.contains("joint[1].origin") && err.contains("1e300"),
        "{err}"
    );
    assert!(err.len() < 300, "no 300-digit number in: {err}");
}

#[test]
fn joint_reference_forms_parse() {
    assert_eq!("#3".parse::<JointRef>(), Ok(JointRef::Index(3)));
    assert_eq!(" name:7 ".parse::<JointRef>(), Ok(JointRef::Name("7".into())));
    assert_eq!("j2".parse::<JointRef>(), Ok(JointRef::Bare("j2".into())));
    for bad in ["", "#", "#0", "#x", "#-1", "name:", "#99999999999999999999999"] {
        assert!(
            matches!(bad.parse::<JointRef>(), Err(JointRefError::Malformed { .. })),
            "`{bad}` parsed"
        );
    }
    // Display gives back a form that parses to the same reference.
    for r in [
        JointRef::Index(4),
        JointRef::Name("1".into()),
        JointRef::Bare("j1".into()),
    ] {
        assert_eq!(r.to_string().parse::<JointRef>(), Ok(r));
    }
}

#[test]
fn digit_names_need_the_unambiguous_form() {
    let m = Model::load(&fixture("digit_names.toml")).unwrap();
    // The file lists joints named 2, 1, 3 (indices 1, 2, 3).
    let err = m.resolve_joint("1").unwrap_err();
    assert_eq!(
        err,
        JointRefError::Ambiguous {
            text: "1".into(),
            by_index: "2".into(),
            named_index: 2
        }
    );
    let msg = err.to_string();
    assert!(msg.contains("#1") && msg.contains("name:1"), "{msg}");
    assert_eq!(m.resolve_joint("#1"), Ok(0));
    assert_eq!(m.resolve_joint("name:1"), Ok(1));
    assert_eq!(m.resolve_joint("name:2"), Ok(0));
    // "3" is joint #3 and the joint named 3: the same joint, not ambiguous.
    assert_eq!(m.resolve_joint("3"), Ok(2));
    assert!(matches!(m.resolve_joint("#4"), Err(JointRefError::Unknown { .. })));
    assert!(matches!(m.resolve_joint("name:4"), Err(JointRefError::Unknown { .. })));
}

#[test]
fn indices_count_the_robot_as_first_loaded() {
    let arm = Model::load("paper-7r").unwrap();
    assert_eq!(arm.resolve_joint("6"), Ok(5));
    assert_eq!(arm.resolve_joint("j6"), Ok(5));
    assert_eq!(arm.resolve_joint("#6"), Ok(5));
    let msg = arm.resolve_joint("j9").unwrap_err().to_string();
    assert!(msg.contains("unknown joint `j9`") && msg.contains("j1, j2"), "{msg}");
    // After joint 2 is locked, #6 is still joint 6 (now the 5th free joint) and #2 is locked.
    let locked = fault::lock_one(&arm, 1, 0.3).unwrap();
    assert_eq!(locked.resolve_joint("#6"), Ok(4));
    assert_eq!(locked.joints()[4].name, "j6");
    let err = locked.resolve_joint("#2").unwrap_err();
    assert!(matches!(err, JointRefError::Locked { index: 2, .. }), "{err}");
    assert!(matches!(locked.resolve_joint("j2"), Err(JointRefError::Locked { .. })));
}
