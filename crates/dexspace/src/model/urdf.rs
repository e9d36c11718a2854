//! URDF serial chains (adapter over `urdf-rs`; no `urdf_rs` type leaves this module).
//!
//! A chain runs from a base link to a tip link; every other link and joint is
//! ignored. With explicit links the chain between them is used. By default the
//! base is the tree's unique root and the tip is chosen as vendors' files expect
//! (ROS-Industrial's `base`, `flange` and `tool0` frames, UR's `ft_frame`, a hand
//! with its fingers, …). A joint with a `<mimic>` follows its master: it is not a
//! free joint, so it never counts below.
//!
//! 1. The chain's free joints are those on the path to the leaf with the most
//!    free (movable, not mimic) joints. Branches of fixed joints alone never compete.
//!    Leaves on *different* free branches with the same, largest number of
//!    free joints (a dual-arm tree) are an error naming them: pass a tip link.
//! 2. After the last free joint the tip follows the joints below it: to a link
//!    named `tool0` (or `…tool0`, for prefixed multi-robot files) when exactly one
//!    such link hangs there, the ROS-Industrial tool flange frame; otherwise down
//!    the chain while it does not branch, stopping at its end or at the link where
//!    branches split.
//! 3. A hand: where a mimic joint and its master hang on different branches below
//!    one link (a gripper's coupled fingers), that link is a hand. When the path to
//!    the leaves of rule 1 passes through a hand with at least one free joint above
//!    it, the chain ends at the first such hand (the fingers are not part of it).
//! 4. Independent fingers: when the rival leaves of rule 1 split at one link into
//!    branches that each have fewer movable joints than the free joints above that
//!    link, the chain ends there. A dual-arm tree (nothing, or less, above the
//!    split) stays an error.
//!
//! Rules 3 and 4 are reported by [`Model::chain_note`] (`dexspace robot` prints it).
//! A mimic joint on the chain itself (an explicit tip link below one, or a chain
//! that runs through one) is refused, naming the link to end the chain at: the
//! model has free joints only.
//!
//! Frames follow URDF: a joint's `<origin>` (xyz in m, rpy in rad with
//! `R = Rz(yaw)·Ry(pitch)·Rx(roll)`) is `parent_link_from_joint`, and the joint
//! moves about / along its `<axis>` expressed in the joint frame. That is exactly
//! the [`Joint`] convention, so origins map one to one. Fixed joints are folded
//! into the origin of the next movable joint, or into the tool frame after the
//! last one. The model's base frame is the base link's frame (`base` = identity).
//!
//! Limits: revolute and prismatic joints use `<limit lower upper>`; continuous
//! joints (and URDF 1.2 revolute joints without limits) get `[-π, π]`. A positive
//! `<limit velocity>` (rad/s or m/s) and URDF 1.2 `<limit acceleration>` become the
//! joint's [`Joint::max_velocity`] and [`Joint::max_acceleration`] (timing only).

use super::urdf_tree::Tree;
use super::{Joint, JointKind, JointLimits, Model, ModelError, ModelSource, ModelSpec};
use crate::math::{Pose, Real, Translation3, Unit, Vector3, rpy};
use std::f64::consts::PI;
use std::path::Path;

/// Loads the serial chain from `base_link` to `tip_link` of a URDF file (see the
/// module docs for the defaults when either is `None`).
///
/// The file is read by the input policy ([`crate::io::input`]: at most 32 MiB,
/// FIFOs and devices bounded). A caller that writes outputs too protects `path`
/// ([`crate::io::policy::Outputs::protect`]).
pub fn load_urdf(path: &Path, base_link: Option<&str>, tip_link: Option<&str>) -> Result<Model, ModelError> {
    let shown = path.display().to_string();
    let text = crate::io::input::read_to_string(path, crate::io::input::InputKind::Urdf)?;
    parse_urdf(&text, &shown, base_link, tip_link)
}

/// Parses URDF text and extracts the serial chain from `base_link` to `tip_link`;
/// `source_name` names the file in errors and gives the robot its name when the
/// `<robot>` element has none. Nesting deeper than
/// [`super::xml_scan::MAX_XML_DEPTH`] is refused before the XML parser runs.
pub fn parse_urdf(
    text: &str,
    source_name: &str,
    base_link: Option<&str>,
    tip_link: Option<&str>,
) -> Result<Model, ModelError> {
    let err = |message: String| ModelError::Urdf {
        path: source_name.to_string(),
        message,
    };
    super::xml_scan::check_depth(text, super::xml_scan::MAX_XML_DEPTH)
        .map_err(|m| err(format!("malformed URDF: {m}")))?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| err(format!("malformed URDF: {}", one_line(&e))))?;
    let tree = Tree::new(&robot).map_err(err)?;
    let ends = tree.choose_ends(&robot, base_link, tip_link).map_err(err)?;
    let (base, tip) = (ends.base, ends.tip);
    let chain = tree.chain(&robot, base, tip).map_err(err)?;
    let base_name = robot.links[base].name.clone();
    let tip_name = robot.links[tip].name.clone();

    let (joints, tool) = chain_joints(&robot, &chain).map_err(err)?;
    if joints.is_empty() {
        return Err(err(format!(
            "the chain from link `{base_name}` to link `{tip_name}` has no movable joints"
        )));
    }
    let name = if robot.name.trim().is_empty() {
        Path::new(source_name)
            .file_stem()
            .map_or_else(|| "robot".to_string(), |s| s.to_string_lossy().into_owned())
    } else {
        robot.name.clone()
    };
    let spec = ModelSpec {
        name,
        source: ModelSource::Urdf {
            base_link: base_name,
            tip_link: tip_name,
        },
        base: Pose::identity(),
        joints,
        tool,
        configurations: Vec::new(),
    };
    Ok(Model::new(spec, source_name)?.with_chain_note(ends.note))
}

/// The movable joints along `chain` (URDF joint indices, base to tip), each fixed
/// joint folded into the next joint's origin, and the fixed transform after the last
/// movable joint (the tool).
fn chain_joints(robot: &urdf_rs::Robot, chain: &[usize]) -> Result<(Vec<Joint>, Pose), String> {
    let mut joints = Vec::new();
    // Fixed transforms accumulated since the last movable joint.
    let mut pending = Pose::identity();
    for &ji in chain {
        let j = &robot.joints[ji];
        let origin = origin_pose(j)?;
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => {
                pending *= origin;
                continue;
            }
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            ref other => {
                return Err(format!(
                    "joint `{}` is {}: only revolute, continuous, prismatic and fixed joints can be part of a serial chain",
                    j.name,
                    joint_type_name(other)
                ));
            }
        };
        if let Some(m) = &j.mimic {
            return Err(format!(
                "joint `{}` mimics joint `{}`: it follows its master and is not a free joint, and a chain through it is not supported; end the chain above it (tip link `{}`)",
                j.name, m.joint, j.parent.link
            ));
        }
        let axis = unit_axis(j)?;
        let limits = joint_limits(j)?;
        joints.push(Joint {
            name: j.name.clone(),
            kind,
            origin: pending * origin,
            axis,
            offset: 0.0,
            limits,
            source_index: joints.len(),
            max_velocity: positive_limit(j.limit.velocity),
            max_acceleration: positive_limit(j.limit.acceleration),
        });
        pending = Pose::identity();
    }
    Ok((joints, pending))
}

/// The parser's error on one line (it may span several), without serde's
/// `custom: ` prefix.
fn one_line(e: &impl std::fmt::Display) -> String {
    let text = e.to_string().split_whitespace().collect::<Vec<_>>().join(" ");
    text.strip_prefix("custom: ").map(str::to_string).unwrap_or(text)
}

fn joint_type_name(t: &urdf_rs::JointType) -> &'static str {
    match t {
        urdf_rs::JointType::Revolute => "revolute",
        urdf_rs::JointType::Continuous => "continuous",
        urdf_rs::JointType::Prismatic => "prismatic",
        urdf_rs::JointType::Fixed => "fixed",
        urdf_rs::JointType::Floating => "floating",
        urdf_rs::JointType::Planar => "planar",
        urdf_rs::JointType::Spherical => "spherical",
    }
}

fn fmt_vec(v: &[Real]) -> String {
    let parts: Vec<String> = v.iter().map(|x| super::fmt_value(*x)).collect();
    format!("[{}]", parts.join(", "))
}

/// `parent_link_from_joint` of a URDF joint.
fn origin_pose(j: &urdf_rs::Joint) -> Result<Pose, String> {
    let (xyz, angles) = (j.origin.xyz.0, j.origin.rpy.0);
    if !xyz.iter().all(|v| v.is_finite()) {
        return Err(format!(
            "joint `{}`: origin xyz {} is not finite",
            j.name,
            fmt_vec(&xyz)
        ));
    }
    if !angles.iter().all(|v| v.is_finite()) {
        return Err(format!(
            "joint `{}`: origin rpy {} is not finite",
            j.name,
            fmt_vec(&angles)
        ));
    }
    Ok(Pose::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        rpy(angles[0], angles[1], angles[2]),
    ))
}

fn unit_axis(j: &urdf_rs::Joint) -> Result<Unit<Vector3<Real>>, String> {
    let a = j.axis.xyz.0;
    let v = Vector3::new(a[0], a[1], a[2]);
    if !v.iter().all(|x| x.is_finite()) {
        return Err(format!("joint `{}`: axis {} is not finite", j.name, fmt_vec(&a)));
    }
    let norm = v.norm();
    if norm < 1e-12 {
        return Err(format!("joint `{}`: axis {} has zero length", j.name, fmt_vec(&a)));
    }
    Ok(Unit::new_unchecked(v / norm))
}

/// A `<limit velocity|acceleration>` value as a limit: `None` when absent (URDF 1.2
/// reads an omitted one as infinity), zero or negative (many files write 0 for "unused").
fn positive_limit(v: Real) -> Option<Real> {
    (v > 0.0 && v.is_finite()).then_some(v)
}

fn joint_limits(j: &urdf_rs::Joint) -> Result<JointLimits, String> {
    let full_turn = JointLimits { lower: -PI, upper: PI };
    let (lower, upper) = (j.limit.lower, j.limit.upper);
    let is_revolute = match j.joint_type {
        urdf_rs::JointType::Continuous => return Ok(full_turn),
        urdf_rs::JointType::Revolute => true,
        _ => false,
    };
    // URDF 1.2 reads omitted limits as -inf / +inf: an unlimited revolute joint.
    if is_revolute && lower == Real::NEG_INFINITY && upper == Real::INFINITY {
        return Ok(full_turn);
    }
    let kind = if is_revolute { "revolute" } else { "prismatic" };
    if !lower.is_finite() || !upper.is_finite() {
        return Err(format!(
            "joint `{}`: {kind} limits [{lower}, {upper}] are not finite",
            j.name
        ));
    }
    if lower > upper {
        return Err(format!("joint `{}`: limit lower {lower} > upper {upper}", j.name));
    }
    if lower == upper {
        return Err(format!(
            "joint `{}`: {kind} limits [{lower}, {upper}] leave no motion (is <limit lower=… upper=…> missing?)",
            j.name
        ));
    }
    Ok(JointLimits { lower, upper })
}
