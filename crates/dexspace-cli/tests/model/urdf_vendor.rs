//! URDF files as vendors ship them (ROS-Industrial `base`/`flange`/`tool0` frames,
//! UR's `base_link_inertia` and `ft_frame`, prefixed multi-robot cells): the default
//! chain, the default tip, the tie error, and FK of the shipped ABB IRB 120 and the
//! vendor-structured fixtures. Expected poses are derived by hand from the link
//! dimensions printed in the vendors' data, or come from UR's published DH table
//! (the built-in `ur5`), never from the URDF loader under test.
use crate::common;

use common::{deg, fixture, random_q};
use dexspace::kinematics::tool_pose;
use dexspace::math::{Pose, Real, Rotation3, Translation3, Vector3};
use dexspace::model::urdf::{load_urdf, parse_urdf};
use dexspace::model::{Model, ModelError, ModelSource, builtin};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::path::{Path, PathBuf};

/// Position tolerance (m) for poses derived by hand from exact file values.
const EXACT: Real = 1e-12;
/// Half a millimetre: datasheets print reaches rounded to the millimetre (or 0.5 mm).
const DATASHEET_MM: Real = 0.5e-3;

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("robots").join(name)
}

fn joint_names(m: &Model) -> Vec<&str> {
    m.joints().iter().map(|j| j.name.as_str()).collect()
}

fn chain_ends(m: &Model) -> (&str, &str) {
    match m.source() {
        ModelSource::Urdf { base_link, tip_link } => (base_link.as_str(), tip_link.as_str()),
        other => panic!("expected a URDF source, got {other:?}"),
    }
}

/// The message of a `ModelError::Urdf`, or a panic naming what came instead.
fn urdf_message(result: Result<Model, ModelError>) -> String {
    match result {
        Err(ModelError::Urdf { message, .. }) => message,
        Err(other) => panic!("expected ModelError::Urdf, got {other:?}"),
        Ok(m) => panic!("expected an error, got a chain {:?}", m.source()),
    }
}

fn tool_z(p: &Pose) -> Vector3<Real> {
    p.rotation * Vector3::z()
}

fn assert_close(actual: Vector3<Real>, expected: Vector3<Real>, tol: Real, what: &str) {
    assert!(
        (actual - expected).norm() < tol,
        "{what}: {actual} != expected {expected}"
    );
}

// ---------------------------------------------------------------- ABB IRB 120

/// IRB 120 link dimensions (m), as in ABB's product specification drawing and the
/// ROS-Industrial file: base to axis 2, axis 2 to 3, axis 3 to the forearm axis,
/// axis 3 to the wrist centre along the forearm, wrist centre to the flange.
const IRB120_BASE: Real = 0.290;
const IRB120_UPPER_ARM: Real = 0.270;
const IRB120_ELBOW_OFFSET: Real = 0.070;
const IRB120_FOREARM: Real = 0.302;
const IRB120_WRIST_TO_FLANGE: Real = 0.072;
/// Published reach of the IRB 120-3/0.58 (m): the wrist centre's largest distance
/// from axis 1.
const IRB120_REACH: Real = 0.580;

/// The wrist centre from a tool0 pose: 0.072 m back along the flange axis (tool0 z).
fn irb120_wrist_centre(p: &Pose) -> Vector3<Real> {
    p.translation.vector - IRB120_WRIST_TO_FLANGE * tool_z(p)
}

/// Angle of joint 3 that puts the wrist centre in line with the upper arm: the
/// forearm vector (0.302, 0, 0.070) in link 3 turned onto link 2's z axis.
fn irb120_stretched_q3() -> Real {
    -IRB120_FOREARM.atan2(IRB120_ELBOW_OFFSET)
}

#[test]
fn irb120_is_built_in_and_its_ros_i_file_loads_without_a_tip_link() {
    let by_name = Model::load("abb-irb120").unwrap();
    let by_file = load_urdf(&shipped("abb_irb120.urdf"), None, None).unwrap();
    for m in [&by_name, &by_file, &builtin::abb_irb120()] {
        assert_eq!(m.dof(), 6);
        assert_eq!(
            joint_names(m),
            ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6"]
        );
        assert_eq!(chain_ends(m), ("base_link", "tool0"));
        assert_eq!(m.name(), "abb-irb120");
    }
    assert!(builtin::NAMES.contains(&"abb-irb120"));
}

#[test]
fn irb120_limits_are_the_datasheet_axis_ranges() {
    // IRB 120 axis working ranges (deg); the ROS-I file rounds their radians to 1e-5.
    let ranges: [(Real, Real); 6] = [
        (-165.0, 165.0),
        (-110.0, 110.0),
        (-110.0, 70.0),
        (-160.0, 160.0),
        (-120.0, 120.0),
        (-400.0, 400.0),
    ];
    let m = builtin::abb_irb120();
    for (j, (lo, hi)) in m.joints().iter().zip(ranges) {
        assert!((j.limits.lower - lo.to_radians()).abs() < 1e-5, "{}", j.name);
        assert!((j.limits.upper - hi.to_radians()).abs() < 1e-5, "{}", j.name);
    }
}

#[test]
fn irb120_zero_pose_from_the_link_dimensions() {
    // q = 0: upper arm up, forearm forward along x. Wrist centre at
    // (0.302, 0, 0.29 + 0.27 + 0.07) = (0.302, 0, 0.63); the flange 0.072 further
    // along x; tool0 = flange turned +90° about y, so tool0 z points along +x.
    let m = builtin::abb_irb120();
    let p = tool_pose(&m, &[0.0; 6]);
    let height = IRB120_BASE + IRB120_UPPER_ARM + IRB120_ELBOW_OFFSET;
    let flange_x = IRB120_FOREARM + IRB120_WRIST_TO_FLANGE;
    assert_close(
        p.translation.vector,
        Vector3::new(flange_x, 0.0, height),
        EXACT,
        "tool0",
    );
    let r = Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2);
    assert!((p.rotation.matrix() - r.matrix()).norm() < EXACT);
    assert_close(
        irb120_wrist_centre(&p),
        Vector3::new(0.302, 0.0, 0.63),
        EXACT,
        "wrist centre",
    );
}

#[test]
fn irb120_wrist_bent_down_by_joint_5() {
    // q5 = 90° turns the flange axis from +x to -z about the wrist centre.
    let m = builtin::abb_irb120();
    let p = tool_pose(&m, &deg(&[0.0, 0.0, 0.0, 0.0, 90.0, 0.0]));
    assert_close(
        p.translation.vector,
        Vector3::new(0.302, 0.0, 0.63 - 0.072),
        EXACT,
        "tool0",
    );
    assert_close(tool_z(&p), -Vector3::z(), EXACT, "flange axis");
}

#[test]
fn irb120_stretched_arm_reaches_the_published_580_mm() {
    let m = builtin::abb_irb120();
    let q3 = irb120_stretched_q3();
    // Stretched line from axis 2: 0.27 + |(0.302, 0.07)| = 0.580007 m.
    let line = IRB120_UPPER_ARM + IRB120_FOREARM.hypot(IRB120_ELBOW_OFFSET);
    assert!((line - IRB120_REACH).abs() < DATASHEET_MM, "stretched length {line}");

    // Stretched straight up: the wrist centre above axis 1 at 0.29 + line.
    let up = tool_pose(&m, &[0.0, 0.0, q3, 0.0, 0.0, 0.0]);
    assert_close(
        irb120_wrist_centre(&up),
        Vector3::new(0.0, 0.0, IRB120_BASE + line),
        EXACT,
        "upright wrist centre",
    );
    // Stretched forward (q2 = 90°) with axis 1 at 30°: horizontal distance = reach.
    let a1: Real = 30f64.to_radians();
    let forward = tool_pose(&m, &[a1, 90f64.to_radians(), q3, 0.0, 0.0, 0.0]);
    let wc = irb120_wrist_centre(&forward);
    assert_close(
        wc,
        Vector3::new(line * a1.cos(), line * a1.sin(), IRB120_BASE),
        EXACT,
        "forward wrist centre",
    );
    assert!((wc.xy().norm() - IRB120_REACH).abs() < DATASHEET_MM);
}

#[test]
fn irb120_has_a_spherical_wrist() {
    // Joints 4-6 turn about the wrist centre: it depends on q1..q3 only.
    let m = builtin::abb_irb120();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(120);
    for _ in 0..50 {
        let mut q = random_q(&m, &mut rng);
        let wc = irb120_wrist_centre(&tool_pose(&m, &q));
        for (joint, value) in m.joints()[3..6].iter().zip(&mut q[3..6]) {
            *value = rng.random_range(joint.limits.lower..=joint.limits.upper);
        }
        assert_close(irb120_wrist_centre(&tool_pose(&m, &q)), wc, 1e-12, "wrist centre");
    }
}

#[test]
fn irb120_explicit_links_keep_working() {
    let path = shipped("abb_irb120.urdf");
    let flange = load_urdf(&path, None, Some("flange")).unwrap();
    assert_eq!(chain_ends(&flange), ("base_link", "flange"));
    let p = tool_pose(&flange, &[0.0; 6]);
    assert_close(p.translation.vector, Vector3::new(0.374, 0.0, 0.63), EXACT, "flange");
    assert_close(tool_z(&p), Vector3::z(), EXACT, "flange frame z");
    let sub = load_urdf(&path, Some("link_3"), Some("link_6")).unwrap();
    assert_eq!(joint_names(&sub), ["joint_4", "joint_5", "joint_6"]);
    // The ROS-I `base` frame is a leaf: nothing hangs below it.
    let msg = urdf_message(load_urdf(&path, Some("base"), None));
    assert!(msg.contains("`base`") && msg.contains("no joints below"), "{msg}");
}

// ------------------------------------------------ other vendors' structures

#[test]
fn ur_description_structure_gives_ur5_dh_frame_6_at_tool0() {
    // ur_description: base_link_inertia (the DH base) is base_link turned by π about
    // z, and tool0 is the DH flange frame 6. So world_from_tool0 = Rz(π)·DH(q),
    // with DH from UR's published table (the built-in ur5).
    let urdf = load_urdf(&fixture("ur5_ros_i.urdf"), None, None).unwrap();
    assert_eq!(chain_ends(&urdf), ("world", "tool0"));
    assert_eq!(
        joint_names(&urdf),
        [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint"
        ]
    );
    let dh = builtin::ur5();
    let turn = Pose::from_parts(
        Translation3::identity(),
        Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI),
    );
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    for _ in 0..200 {
        let q: Vec<Real> = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
        let a = tool_pose(&urdf, &q).to_homogeneous();
        let b = (turn * tool_pose(&dh, &q)).to_homogeneous();
        // The file's rpy values are π/2 to 1e-9 rad.
        assert!((a - b).norm() < 1e-8, "q = {q:?}: differs by {}", (a - b).norm());
    }
}

#[test]
fn fanuc_lr_mate_200id_tool0_off_link_6_and_published_reach() {
    let m = load_urdf(&fixture("fanuc_lrmate200id.urdf"), None, None).unwrap();
    assert_eq!(chain_ends(&m), ("base_link", "tool0"));
    assert_eq!(m.dof(), 6);
    // q = 0: J1 at 0.33, J2 0.05 forward, upper arm 0.33 up, 0.035 to the forearm,
    // forearm 0.335 and flange 0.08 forward: (0.465, 0, 0.695), tool0 z along +x.
    let p = tool_pose(&m, &[0.0; 6]);
    assert_close(p.translation.vector, Vector3::new(0.465, 0.0, 0.695), EXACT, "zero");
    assert_close(tool_z(&p), Vector3::x(), EXACT, "zero tool z");
    // J3 = 90° about -y swings the forearm from +x to +z:
    // (0.05 - 0.035, 0, 0.33 + 0.33 + 0.335 + 0.08) = (0.015, 0, 1.075).
    let p = tool_pose(&m, &deg(&[0.0, 0.0, 90.0, 0.0, 0.0, 0.0]));
    assert_close(p.translation.vector, Vector3::new(0.015, 0.0, 1.075), EXACT, "J3 = 90°");
    assert_close(tool_z(&p), Vector3::z(), EXACT, "J3 = 90° tool z");
    // Published reach 717 mm: 0.05 + 0.33 + |(0.335, 0.035)|.
    let reach: Real = 0.05 + 0.33 + 0.335f64.hypot(0.035);
    assert!((reach - 0.717).abs() < DATASHEET_MM, "{reach}");
}

#[test]
fn kuka_kr6_r900_negative_axes_and_published_reach() {
    let m = load_urdf(&fixture("kuka_kr6r900sixx.urdf"), None, None).unwrap();
    assert_eq!(chain_ends(&m), ("base_link", "tool0"));
    assert_eq!(m.dof(), 6);
    // q = 0: arm stretched forward, (0.025 + 0.455 + 0.42 + 0.08, 0, 0.4 + 0.035).
    let p = tool_pose(&m, &[0.0; 6]);
    assert_close(p.translation.vector, Vector3::new(0.98, 0.0, 0.435), EXACT, "zero");
    assert_close(tool_z(&p), Vector3::x(), EXACT, "zero tool z");
    // A1's axis is -z: A1 = +90° turns x into -y.
    let p = tool_pose(&m, &deg(&[90.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    assert_close(p.translation.vector, Vector3::new(0.0, -0.98, 0.435), EXACT, "A1 = 90°");
    // Published maximum reach 901.5 mm: 0.025 + 0.455 + |(0.42, 0.035)|.
    let reach: Real = 0.025 + 0.455 + 0.42f64.hypot(0.035);
    assert!((reach - 0.9015).abs() < DATASHEET_MM, "{reach}");
}

#[test]
fn fixed_side_branches_and_shorter_movable_branches_never_compete() {
    let path = fixture("side_branches.urdf");
    let m = load_urdf(&path, None, None).unwrap();
    assert_eq!(chain_ends(&m), ("world", "tool0"));
    assert_eq!(joint_names(&m), ["joint_1", "joint_2", "joint_3"]);
    // Hand values from the fixture's header: (0, 0, 1.25) at q = 0; with q2 = 90°
    // the 0.75 m above joint 2 (at z = 0.5) turns onto +x.
    let p = tool_pose(&m, &[0.0; 3]);
    assert_close(p.translation.vector, Vector3::new(0.0, 0.0, 1.25), EXACT, "zero");
    assert_close(
        tool_z(&p),
        -Vector3::x(),
        EXACT,
        "tool0 z = Ry(-90°)·z = (sin -90°, 0, cos -90°)",
    );
    let p = tool_pose(&m, &deg(&[0.0, 90.0, 0.0]));
    assert_close(p.translation.vector, Vector3::new(0.75, 0.0, 0.5), EXACT, "q2 = 90°");
    // The other branches stay reachable with explicit tips.
    let ft = load_urdf(&path, None, Some("ft_frame")).unwrap();
    assert_eq!(ft.dof(), 3);
    let p = tool_pose(&ft, &[0.0; 3]);
    assert_close(p.translation.vector, Vector3::new(0.0, 0.0, 1.22), EXACT, "ft_frame");
    let ptu = load_urdf(&path, None, Some("ptu_camera")).unwrap();
    assert_eq!(joint_names(&ptu), ["ptu_pan", "ptu_tilt"]);
}

#[test]
fn two_equal_movable_branches_are_an_error_naming_both() {
    let path = fixture("dual_arm_tool0.urdf");
    let msg = urdf_message(load_urdf(&path, None, None));
    assert!(msg.contains("not a serial chain"), "{msg}");
    assert!(msg.contains("left_tool0") && msg.contains("right_tool0"), "{msg}");
    assert!(msg.contains("--tip-link"), "{msg}");
    // Neither the fixed mast nor the one-joint pan unit is a candidate.
    assert!(!msg.contains("head_camera") && !msg.contains("tilt_camera"), "{msg}");
    assert!(!msg.contains('\n'), "{msg}");

    let right = load_urdf(&path, None, Some("right_tool0")).unwrap();
    assert_eq!(joint_names(&right), ["right_joint_1", "right_joint_2", "right_joint_3"]);
    assert_eq!(chain_ends(&right), ("torso", "right_tool0"));
    // A base on one arm leaves one movable branch: the tip defaults to its tool0.
    let left = load_urdf(&path, Some("left_base_link"), None).unwrap();
    assert_eq!(chain_ends(&left), ("left_base_link", "left_tool0"));
    assert_eq!(left.dof(), 3);
}

// ------------------------------------------------ the tip rule in small trees

/// `parent`'s fixed child `child` at `z` metres.
fn fixed(parent: &str, child: &str, z: Real) -> String {
    format!(
        r#"<link name="{child}"/><joint name="{parent}-{child}" type="fixed"><parent link="{parent}"/>
        <child link="{child}"/><origin xyz="0 0 {z}"/></joint>"#
    )
}

/// A one-joint arm a -> b (revolute about z) followed by `extra` (links and joints).
fn arm(extra: &str) -> String {
    format!(
        r#"<robot name="r"><link name="a"/><link name="b"/>
        <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>{extra}</robot>"#
    )
}

fn default_tip(text: &str) -> String {
    let m = parse_urdf(text, "test.urdf", None, None).unwrap();
    chain_ends(&m).1.to_string()
}

#[test]
fn tip_follows_an_unbranched_fixed_chain_to_its_end() {
    let text = arm(&(fixed("b", "c", 0.1) + &fixed("c", "d", 0.2)));
    assert_eq!(default_tip(&text), "d");
    let m = parse_urdf(&text, "test.urdf", None, None).unwrap();
    assert!((m.tool().translation.vector - Vector3::new(0.0, 0.0, 0.3)).norm() < EXACT);
}

#[test]
fn tip_stops_where_fixed_branches_split_without_a_tool0() {
    let text = arm(&(fixed("b", "c", 0.1) + &fixed("c", "camera", 0.2) + &fixed("c", "light", 0.3)));
    assert_eq!(default_tip(&text), "c");
}

#[test]
fn tip_prefers_tool0_where_fixed_branches_split() {
    // UR-style: ft_frame beside flange -> tool0, and a user's tcp below tool0.
    let text = arm(&(fixed("b", "ft_frame", 0.0)
        + &fixed("b", "flange", 0.0)
        + &fixed("flange", "tool0", 0.0)
        + &fixed("tool0", "tcp", 0.15)));
    assert_eq!(default_tip(&text), "tool0");
    // A prefixed multi-robot name counts too.
    let text = arm(&(fixed("b", "r1_flange", 0.0) + &fixed("r1_flange", "r1_tool0", 0.0) + &fixed("b", "r1_ft", 0.0)));
    assert_eq!(default_tip(&text), "r1_tool0");
    // Two tool frames: no preference, the split link.
    let text = arm(&(fixed("b", "tool0", 0.0) + &fixed("b", "cam_tool0", 0.0)));
    assert_eq!(default_tip(&text), "b");
}

#[test]
fn only_fixed_joints_below_the_base_is_an_error() {
    let text =
        r#"<robot name="f"><link name="a"/>"#.to_string() + &fixed("a", "b", 0.1) + &fixed("a", "c", 0.1) + "</robot>";
    let msg = urdf_message(parse_urdf(&text, "test.urdf", None, None));
    assert!(msg.contains("no movable joints") && msg.contains("`a`"), "{msg}");
}

// ------------------------------------------------ xacro: the shipped UR5 and vendors' files

/// The shipped `robots/ur5.urdf.xacro` (macros over UR's DH table) is the built-in UR5
/// (`robots/ur5.toml`, the same table read as DH): the same FK at random configurations
/// and the same limits; `--xacro-arg prefix=…` renames every link.
#[test]
fn shipped_ur5_xacro_is_the_dh_ur5() {
    use dexspace::model::xacro::{XacroOptions, load_xacro};
    let path = shipped("ur5.urdf.xacro");
    let xacro = load_xacro(&path, &XacroOptions::default(), None, None).unwrap();
    let dh = builtin::ur5();
    assert_eq!(chain_ends(&xacro), ("base_link", "tool0"));
    assert_eq!(xacro.dof(), dh.dof());
    for (x, d) in xacro.joints().iter().zip(dh.joints()) {
        assert_eq!(
            (x.limits.lower, x.limits.upper),
            (d.limits.lower, d.limits.upper),
            "{}",
            x.name
        );
    }
    assert_same_fk(&xacro, &dh, "ur5.urdf.xacro vs ur5.toml");
    let mut opts = XacroOptions::default();
    opts.args.insert("prefix".into(), "left_".into());
    let left = load_xacro(&path, &opts, None, None).unwrap();
    assert_eq!(chain_ends(&left), ("left_base_link", "left_tool0"));
}

/// FK of `a` and `b` agrees to [`EXACT`] (position and rotation) at seeded random
/// configurations within `a`'s limits.
fn assert_same_fk(a: &Model, b: &Model, what: &str) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    for _ in 0..50 {
        let q = random_q(a, &mut rng);
        let (pa, pb) = (tool_pose(a, &q), tool_pose(b, &q));
        let dp = (pa.translation.vector - pb.translation.vector).norm();
        let dr = (pa.rotation.matrix() - pb.rotation.matrix()).norm();
        assert!(
            dp <= EXACT && dr <= EXACT,
            "{what}: at q = {q:?}: position {dp:e} m, rotation {dr:e} apart"
        );
    }
}

/// A vendor's xacro description as rtb-data ships it: the top file, the packages
/// `$(find)` needs (name, folder; relative to rtb-data's folder) and the chain's tip
/// where the default tip is ambiguous (grippers).
struct VendorXacro {
    what: &'static str,
    file: &'static str,
    packages: &'static [(&'static str, &'static str)],
    tip: Option<&'static str>,
    dof: usize,
}

const VENDOR_XACROS: &[VendorXacro] = &[
    VendorXacro {
        what: "KUKA KR 6 R900 sixx",
        file: "xacro/kuka_description/kuka_kr6/urdf/kr6r900sixx.xacro",
        packages: &[
            ("kuka_kr6_support", "xacro/kuka_description/kuka_kr6"),
            ("kuka_resources", "xacro/kuka_description/kuka_resources"),
        ],
        tip: None,
        dof: 6,
    },
    VendorXacro {
        what: "KUKA LBR iiwa 14 R820",
        file: "xacro/kuka_description/kuka_lbr_iiwa/urdf/lbr_iiwa_14_r820.xacro",
        packages: &[
            ("kuka_lbr_iiwa_support", "xacro/kuka_description/kuka_lbr_iiwa"),
            ("kuka_resources", "xacro/kuka_description/kuka_resources"),
        ],
        tip: None,
        dof: 7,
    },
    VendorXacro {
        what: "ABB IRB 140",
        file: "xacro/abb_irb140_description/urdf/irb140.xacro",
        packages: &[("abb_irb140", "xacro/abb_irb140_description")],
        tip: None,
        dof: 6,
    },
    VendorXacro {
        what: "Franka Emika Panda",
        file: "xacro/qut_frankie_description/robots/panda_arm.urdf.xacro",
        packages: &[("qut_frankie_description", "xacro/qut_frankie_description")],
        tip: None,
        dof: 7,
    },
    VendorXacro {
        what: "Trossen Robotics (Interbotix) WidowX 250 6DOF",
        file: "xacro/trossen_descriptions/urdf/wx250s.urdf.xacro",
        packages: &[("trossen_descriptions", "xacro/trossen_descriptions")],
        tip: Some("/ee_arm_link"),
        dof: 6,
    },
    VendorXacro {
        what: "UFACTORY xArm 6",
        file: "armer_xarm/data/xacro/robots/xarm6/xarm6.xacro",
        packages: &[],
        tip: None,
        dof: 6,
    },
    VendorXacro {
        what: "Unimation PUMA 560",
        file: "xacro/unimation_puma560_description/urdf/puma560_robot.urdf.xacro",
        packages: &[],
        tip: None,
        dof: 6,
    },
];

/// Skips the xacro oracle tests (set by `scripts/test` where it cannot install the oracle).
const SKIP_XACRO: &str = "DEXSPACE_SKIP_XACRO";

/// The test venv's Python with ROS's xacro (xacrodoc) and rtb-data, and rtb-data's
/// folder; made by `scripts/install-test-deps.sh xacro`. Missing (or [`SKIP_XACRO`]
/// set): the test fails under `CI=true` and is skipped (with a message) elsewhere.
fn xacro_oracle() -> Option<(PathBuf, PathBuf)> {
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    if std::env::var_os(SKIP_XACRO).is_some_and(|v| v == "1") {
        assert!(
            !ci,
            "{SKIP_XACRO}=1 under CI=true: CI skips nothing, the xacro oracle must be installed"
        );
        eprintln!("SKIPPED: needs the xacro oracle ({SKIP_XACRO}=1)");
        return None;
    }
    let python = crate::common::test_venv_python_path();
    let found = std::process::Command::new(&python)
        .args([
            "-c",
            "import os, xacrodoc, rtbdata; print(os.path.dirname(rtbdata.__file__))",
        ])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()));
    match found {
        Some(data) => Some((python, data)),
        None if ci => panic!(
            "{} lacks xacrodoc or rtb-data: run scripts/install-test-deps.sh xacro (the xacro oracle must run on CI)",
            python.display()
        ),
        None => {
            eprintln!(
                "SKIPPED: the xacro oracle (xacrodoc, rtb-data) is not installed in {}; run scripts/install-test-deps.sh xacro",
                python.display()
            );
            None
        }
    }
}

fn vendor_options(data: &Path, v: &VendorXacro) -> dexspace::model::xacro::XacroOptions {
    let mut opts = dexspace::model::xacro::XacroOptions::default();
    for (name, dir) in v.packages {
        opts.packages.insert((*name).to_string(), data.join(dir));
    }
    opts
}

/// ROS's xacro's expansion of a vendor file (tests/xacro_oracle.py, run from the
/// file's folder since xacrodoc resolves relative includes from there).
fn oracle_expansion(python: &Path, data: &Path, v: &VendorXacro, out: &Path) -> String {
    let file = data.join(v.file);
    let mut cmd = std::process::Command::new(python);
    cmd.arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/xacro_oracle.py"))
        .arg(file.file_name().unwrap())
        .arg(out)
        .current_dir(file.parent().unwrap());
    for (name, dir) in v.packages {
        cmd.arg(format!("--package={name}={}", data.join(dir).display()));
    }
    let run = cmd.output().unwrap();
    assert!(
        run.status.success(),
        "{}: oracle failed: {}",
        v.what,
        String::from_utf8_lossy(&run.stderr)
    );
    std::fs::read_to_string(out).unwrap()
}

/// Seven arms of six vendors as their xacro packages ship them (rtb-data: KUKA, ABB,
/// Franka, Trossen, UFACTORY, Unimation) expand to the URDF ROS's own xacro writes: the same text
/// (but for dexspace's banner line) and, read as chains, the same FK to 1e-12.
#[test]
fn vendor_xacro_files_expand_as_ros_xacro_does() {
    let Some((python, data)) = xacro_oracle() else { return };
    let dir = tempfile::tempdir().unwrap();
    for v in VENDOR_XACROS {
        let file = data.join(v.file);
        let ours = dexspace::model::xacro::expand_file(&file, &vendor_options(&data, v))
            .unwrap_or_else(|e| panic!("{}: {e}", v.what))
            .urdf;
        let theirs = oracle_expansion(&python, &data, v, &dir.path().join("oracle.urdf"));
        let without_banner: String = ours
            .lines()
            .filter(|l| !l.starts_with("<!-- expanded by dexspace"))
            .map(|l| format!("{l}\n"))
            .collect();
        assert_eq!(without_banner, theirs, "{}: the expansions differ", v.what);
        let a = parse_urdf(&ours, v.file, None, v.tip).unwrap_or_else(|e| panic!("{}: {e}", v.what));
        let b = parse_urdf(&theirs, v.file, None, v.tip).unwrap();
        assert_eq!(a.dof(), v.dof, "{}", v.what);
        assert_eq!(joint_names(&a), joint_names(&b), "{}", v.what);
        assert_same_fk(&a, &b, v.what);
    }
}

/// A vendor's xacro file goes through the whole tool: a map, a plan through it and a
/// follow of the plan on the KUKA KR 6 R900 sixx, joint 6 locked.
#[test]
fn a_vendor_xacro_maps_plans_and_follows() {
    let Some((_, data)) = xacro_oracle() else { return };
    let v = &VENDOR_XACROS[0];
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name).display().to_string();
    let (map, plan, traj) = (p("kr6.dexmap"), p("plan.csv"), p("traj.csv"));
    let file = data.join(v.file).display().to_string();
    let mut robot = vec!["--robot".to_string(), file];
    for (name, folder) in v.packages {
        robot.extend([
            "--package".to_string(),
            format!("{name}={}", data.join(folder).display()),
        ]);
    }
    let robot: Vec<&str> = robot.iter().map(String::as_str).collect();
    let run = |args: &[&str]| {
        let all: Vec<&str> = args.iter().chain(robot.iter()).copied().collect();
        common::succeeds(&all)
    };
    run(&[
        "map",
        "--lock",
        "6=0",
        "--attitudes",
        "position",
        "--voxel",
        "0.3",
        "--samples",
        "5000",
        "--quiet",
        "--out",
        &map,
    ]);
    let said = common::succeeds(&[
        "plan",
        "--map",
        &map,
        "--start",
        "0.4,0.3,0.5",
        "--goal",
        "0.4,-0.3,0.5",
        "--out",
        &plan,
    ]);
    assert!(said.contains("wrote"), "{said}");
    let followed = run(&["follow", "--map", &map, "--plan", &plan, "--out", &traj]);
    assert!(followed.contains("followed the path"), "{followed}");
    let header = std::fs::read_to_string(&traj).unwrap();
    assert!(header.starts_with("s,t,x,y,z,alpha,beta,gamma,joint_a1,"), "{header}");
}
