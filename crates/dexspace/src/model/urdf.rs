//! URDF serial chains (adapter over `urdf-rs`; no `urdf_rs` type leaves this module).
//!
//! A chain runs from a base link to a tip link; every other link and joint is
//! ignored. With explicit links the chain between them is used. By default the
//! base is the tree's unique root and the tip is chosen as vendors' files expect
//! (ROS-Industrial's `base`, `flange` and `tool0` frames, UR's `ft_frame`, …):
//!
//! 1. The chain's movable joints are those on the path to the leaf with the most
//!    movable (non-fixed) joints. Branches of fixed joints alone never compete.
//!    Leaves on *different* movable branches with the same, largest number of
//!    movable joints (a dual-arm tree) are an error naming them: pass a tip link.
//! 2. After the last movable joint the tip follows the fixed joints below it: to
//!    a link named `tool0` (or `…tool0`, for prefixed multi-robot files) when
//!    exactly one such link hangs there, the ROS-Industrial tool flange frame;
//!    otherwise down the fixed chain while it does not branch, stopping at its end
//!    or at the link where fixed branches split.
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

use super::{Joint, JointKind, JointLimits, Model, ModelError, ModelSource, ModelSpec};
use crate::math::{Pose, Real, Translation3, Unit, Vector3, rpy};
use std::collections::{HashMap, HashSet};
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
    let (base, tip) = tree.choose_ends(&robot, base_link, tip_link).map_err(err)?;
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
    Model::new(spec, source_name)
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
                "joint `{}` mimics joint `{}`: mimic joints are not supported in the chain",
                j.name, m.joint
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

/// The link tree, by index into `robot.links` / `robot.joints`.
struct Tree {
    link_index: HashMap<String, usize>,
    /// `parent_joint[link]`: the joint whose child is `link`.
    parent_joint: Vec<Option<usize>>,
    /// `child_joints[link]`: joints whose parent is `link`, in file order.
    child_joints: Vec<Vec<usize>>,
    /// `joint_parent[joint]`, `joint_child[joint]`: link indices.
    joint_parent: Vec<usize>,
    joint_child: Vec<usize>,
}

impl Tree {
    fn new(robot: &urdf_rs::Robot) -> Result<Tree, String> {
        if robot.links.is_empty() {
            return Err("the robot has no links".into());
        }
        let mut link_index = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link_index.insert(l.name.clone(), i).is_some() {
                return Err(format!("link `{}` is defined twice", l.name));
            }
        }
        let mut seen_joints = HashSet::new();
        let n = robot.links.len();
        let mut parent_joint = vec![None; n];
        let mut child_joints = vec![Vec::new(); n];
        let mut joint_parent = Vec::with_capacity(robot.joints.len());
        let mut joint_child = Vec::with_capacity(robot.joints.len());
        for (ji, j) in robot.joints.iter().enumerate() {
            if !seen_joints.insert(j.name.as_str()) {
                return Err(format!("joint `{}` is defined twice", j.name));
            }
            let find = |role: &str, link: &str| {
                link_index
                    .get(link)
                    .copied()
                    .ok_or_else(|| format!("joint `{}`: {role} link `{link}` is not defined", j.name))
            };
            let parent = find("parent", &j.parent.link)?;
            let child = find("child", &j.child.link)?;
            if parent == child {
                return Err(format!("joint `{}`: link `{}` is its own parent", j.name, j.child.link));
            }
            if let Some(other) = parent_joint[child] {
                let other: &urdf_rs::Joint = &robot.joints[other];
                return Err(format!(
                    "link `{}` is the child of two joints, `{}` and `{}`: not a tree",
                    j.child.link, other.name, j.name
                ));
            }
            parent_joint[child] = Some(ji);
            child_joints[parent].push(ji);
            joint_parent.push(parent);
            joint_child.push(child);
        }
        Ok(Tree {
            link_index,
            parent_joint,
            child_joints,
            joint_parent,
            joint_child,
        })
    }

    fn link(&self, robot: &urdf_rs::Robot, role: &str, name: &str) -> Result<usize, String> {
        self.link_index.get(name).copied().ok_or_else(|| {
            let mut names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
            names.sort_unstable();
            format!(
                "{role} link `{name}` is not a link of the robot (links: {})",
                names.join(", ")
            )
        })
    }

    /// Walks from `link` towards the root; returns the root, or an error on a cycle.
    fn root_above(&self, robot: &urdf_rs::Robot, mut link: usize) -> Result<usize, String> {
        for _ in 0..=self.joint_parent.len() {
            match self.parent_joint[link] {
                Some(j) => link = self.joint_parent[j],
                None => return Ok(link),
            }
        }
        Err(format!(
            "the joints above link `{}` form a cycle",
            robot.links[link].name
        ))
    }

    /// The (base, tip) link indices, applying the defaults.
    fn choose_ends(
        &self,
        robot: &urdf_rs::Robot,
        base_link: Option<&str>,
        tip_link: Option<&str>,
    ) -> Result<(usize, usize), String> {
        let tip = tip_link.map(|t| self.link(robot, "tip", t)).transpose()?;
        let base = match (base_link, tip) {
            (Some(b), _) => self.link(robot, "base", b)?,
            (None, Some(t)) => self.root_above(robot, t)?,
            (None, None) => {
                let roots: Vec<usize> = (0..robot.links.len())
                    .filter(|&l| self.parent_joint[l].is_none())
                    .collect();
                match roots.as_slice() {
                    [] => return Err("no root link: the joints form a cycle".into()),
                    [r] => *r,
                    many => {
                        return Err(format!(
                            "robot `{}` has several root links: {}; pass a base link",
                            robot.name,
                            name_list(robot, many)
                        ));
                    }
                }
            }
        };
        let tip = match tip {
            Some(t) => t,
            None => self.default_tip(robot, base)?,
        };
        if base == tip {
            return Err(format!(
                "base and tip are the same link `{}`: there is no chain",
                robot.links[base].name
            ));
        }
        Ok((base, tip))
    }

    /// The default tip below `base` (rules 1 and 2 of the module docs).
    fn default_tip(&self, robot: &urdf_rs::Robot, base: usize) -> Result<usize, String> {
        let leaves = self.leaves_below(robot, base);
        let Some(most) = leaves.iter().map(|l| l.movable).max() else {
            return Err(format!(
                "link `{}` has no joints below it: there is no chain",
                robot.links[base].name
            ));
        };
        // One entry per movable branch that reaches `most` movable joints.
        let mut branches: Vec<Option<usize>> = Vec::new();
        for leaf in leaves.iter().filter(|l| l.movable == most) {
            if !branches.contains(&leaf.last_movable) {
                branches.push(leaf.last_movable);
            }
        }
        let fixed_tip = |last_movable: Option<usize>| match last_movable {
            Some(j) => self.fixed_tip(robot, self.joint_child[j]),
            None => self.fixed_tip(robot, base),
        };
        match branches.as_slice() {
            [one] => {
                let tip = fixed_tip(*one);
                if tip == base {
                    return Err(format!(
                        "there are no movable joints below link `{}`: there is no chain",
                        robot.links[base].name
                    ));
                }
                Ok(tip)
            }
            many => {
                let tips: Vec<usize> = many.iter().map(|&b| fixed_tip(b)).collect();
                Err(format!(
                    "robot `{}` is not a serial chain: {} branches have the most movable joints ({most}), ending at links {}; pass a tip link (--tip-link) to choose one",
                    robot.name,
                    tips.len(),
                    name_list(robot, &tips)
                ))
            }
        }
    }

    /// Leaf links in the subtree below `base` (excluding `base` itself), in file
    /// order, each with the movable joints on its path from `base`.
    fn leaves_below(&self, robot: &urdf_rs::Robot, base: usize) -> Vec<Leaf> {
        let mut leaves = Vec::new();
        let mut visited = vec![false; self.parent_joint.len()];
        let mut stack = vec![(base, 0, None)];
        visited[base] = true;
        while let Some((link, movable, last_movable)) = stack.pop() {
            if self.child_joints[link].is_empty() && link != base {
                leaves.push(Leaf {
                    link,
                    movable,
                    last_movable,
                });
            }
            for &j in self.child_joints[link].iter().rev() {
                let child = self.joint_child[j];
                if !visited[child] {
                    visited[child] = true;
                    let fixed = robot.joints[j].joint_type == urdf_rs::JointType::Fixed;
                    let below = if fixed {
                        (child, movable, last_movable)
                    } else {
                        (child, movable + 1, Some(j))
                    };
                    stack.push(below);
                }
            }
        }
        leaves.sort_unstable_by_key(|l| l.link);
        leaves
    }

    /// The tip reached from `start` along fixed joints only (rule 2 of the module
    /// docs); every joint below `start` is fixed when this is called.
    fn fixed_tip(&self, robot: &urdf_rs::Robot, start: usize) -> usize {
        let mut below = Vec::new();
        let mut stack = vec![start];
        // Bounded: the subtree has at most every link once (a cycle is reported elsewhere).
        while let Some(link) = stack.pop() {
            if below.len() > self.parent_joint.len() {
                break;
            }
            below.push(link);
            stack.extend(self.child_joints[link].iter().map(|&j| self.joint_child[j]));
        }
        let tool0: Vec<usize> = below
            .iter()
            .copied()
            .filter(|&l| robot.links[l].name.ends_with(TOOL_FRAME))
            .collect();
        if let [t] = tool0.as_slice() {
            return *t;
        }
        let mut link = start;
        for _ in 0..self.parent_joint.len() {
            match self.child_joints[link].as_slice() {
                [only] => link = self.joint_child[*only],
                _ => break,
            }
        }
        link
    }

    /// Joint indices from `base` down to `tip`.
    fn chain(&self, robot: &urdf_rs::Robot, base: usize, tip: usize) -> Result<Vec<usize>, String> {
        let mut joints = Vec::new();
        let mut link = tip;
        while link != base {
            match self.parent_joint[link] {
                Some(j) if joints.len() <= self.joint_parent.len() => {
                    joints.push(j);
                    link = self.joint_parent[j];
                }
                Some(_) => {
                    return Err(format!(
                        "the joints above link `{}` form a cycle",
                        robot.links[tip].name
                    ));
                }
                None => {
                    return Err(format!(
                        "tip link `{}` is not below base link `{}`",
                        robot.links[tip].name, robot.links[base].name
                    ));
                }
            }
        }
        joints.reverse();
        Ok(joints)
    }
}

/// The name (or name suffix, for prefixed files) of the ROS-Industrial tool frame,
/// the default tip where fixed frames branch after the last movable joint.
const TOOL_FRAME: &str = "tool0";

/// A leaf link with the movable joints on its path from the base.
struct Leaf {
    link: usize,
    /// Number of movable joints on the path.
    movable: usize,
    /// The last movable joint on the path, if any.
    last_movable: Option<usize>,
}

fn name_list(robot: &urdf_rs::Robot, links: &[usize]) -> String {
    links
        .iter()
        .map(|&l| robot.links[l].name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}
