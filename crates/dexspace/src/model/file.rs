//! The TOML robot file format (a DH table). Lengths in metres, angles in degrees.
//!
//! ```toml
//! name = "paper-7r"
//! convention = "modified-dh"      # or "standard-dh"
//! [[joints]]
//! name = "j1"                     # optional, default "j<i>"
//! type = "revolute"               # optional: "revolute" (default) or "prismatic"
//! a = 0.0                         # m   (a_{i-1} in modified DH, a_i in standard DH)
//! alpha = 0.0                     # deg
//! d = 0.6                         # m   (offset added to q for a prismatic joint)
//! theta = 0.0                     # deg (offset added to q for a revolute joint)
//! limits = [-180, 180]            # deg (revolute) or m (prismatic); default ±180°
//! max_velocity = 180              # optional: deg/s (revolute) or m/s (prismatic)
//! max_acceleration = 360          # optional: deg/s² or m/s² (timing only, as URDF's)
//! [tool]                          # optional flange_from_tool
//! xyz = [0, 0, 0]                 # m
//! rpy = [0, 0, 0]                 # deg, R = Rz(yaw)·Ry(pitch)·Rx(roll) as in URDF
//! [base]                          # optional world_from_base, same fields
//! [configurations]
//! initial = [0, 90, 0, 0, 0, 90, 0]   # one value per joint, deg or m
//! [[links]]                       # optional collision capsules, one per joint row
//! radius = 0.06                   # m (docs/collision.md)
//! [tool_shape]                    # optional collision shape in the tool frame
//! ```

use super::dh::{DhConvention, DhRow, model_from_dh};
use super::{JointKind, JointLimits, Model, ModelError, NamedConfiguration};
use crate::math::{Pose, Real, Translation3, rpy};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    name: Option<String>,
    #[allow(dead_code)]
    description: Option<String>,
    convention: String,
    joints: Vec<JointEntry>,
    base: Option<FrameEntry>,
    tool: Option<FrameEntry>,
    #[serde(default)]
    configurations: BTreeMap<String, Vec<Real>>,
    /// Collision geometry, read by the collision module (not kinematics).
    #[allow(dead_code)]
    links: Option<toml::Value>,
    /// The tool's collision shape, read there too.
    #[allow(dead_code)]
    tool_shape: Option<toml::Value>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointEntry {
    name: Option<String>,
    #[serde(rename = "type")]
    kind: Option<String>,
    a: Real,
    alpha: Real,
    d: Real,
    theta: Real,
    limits: Option<[Real; 2]>,
    max_velocity: Option<Real>,
    max_acceleration: Option<Real>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FrameEntry {
    #[serde(default)]
    xyz: [Real; 3],
    #[serde(default)]
    rpy: [Real; 3],
}

fn frame_pose(f: &FrameEntry, field: &str, src: &str) -> Result<Pose, ModelError> {
    if let Some(v) = f.xyz.iter().chain(f.rpy.iter()).find(|v| !v.is_finite()) {
        return Err(ModelError::Invalid {
            source_name: src.into(),
            field: field.into(),
            message: format!("value {} is not finite", super::fmt_value(*v)),
        });
    }
    Ok(Pose::from_parts(
        Translation3::new(f.xyz[0], f.xyz[1], f.xyz[2]),
        rpy(f.rpy[0].to_radians(), f.rpy[1].to_radians(), f.rpy[2].to_radians()),
    ))
}

/// Reads a TOML robot file by the input policy ([`crate::io::input`]: at most
/// 1 MiB, FIFOs and devices bounded). A caller that writes outputs too protects
/// `path` ([`crate::io::policy::Outputs::protect`]).
pub fn load_toml(path: &Path) -> Result<Model, ModelError> {
    let shown = path.display().to_string();
    let text = crate::io::input::read_to_string(path, crate::io::input::InputKind::RobotToml)?;
    parse_toml(&text, &shown)
}

fn one_line_toml_error(text: &str, err: &toml::de::Error) -> String {
    let msg = err.message().trim().replace('\n', " ");
    match err.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let col = before.rsplit('\n').next().map_or(0, |s| s.chars().count()) + 1;
            format!("line {line}, column {col}: {msg}")
        }
        None => msg,
    }
}

/// Parses the text of a TOML robot file; `source_name` names it in errors.
pub fn parse_toml(text: &str, source_name: &str) -> Result<Model, ModelError> {
    let file: RobotFile = toml::from_str(text).map_err(|e| ModelError::Toml {
        path: source_name.to_string(),
        message: one_line_toml_error(text, &e),
    })?;
    let invalid = |field: String, message: String| ModelError::Invalid {
        source_name: source_name.to_string(),
        field,
        message,
    };
    let convention = match file.convention.as_str() {
        "modified-dh" | "modified" | "craig" => DhConvention::Modified,
        "standard-dh" | "standard" => DhConvention::Standard,
        other => {
            return Err(invalid(
                "convention".into(),
                format!("unknown convention `{other}` (expected `modified-dh` or `standard-dh`)"),
            ));
        }
    };
    let rows = file
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| dh_row(j, i, &invalid))
        .collect::<Result<Vec<_>, _>>()?;
    let configurations = configurations(&file.configurations, &rows, &invalid)?;
    let base = match &file.base {
        Some(f) => frame_pose(f, "base", source_name)?,
        None => Pose::identity(),
    };
    let tool = match &file.tool {
        Some(f) => frame_pose(f, "tool", source_name)?,
        None => Pose::identity(),
    };
    let name = file.name.clone().unwrap_or_else(|| {
        Path::new(source_name)
            .file_stem()
            .map_or_else(|| "robot".to_string(), |s| s.to_string_lossy().into_owned())
    });
    model_from_dh(&name, convention, &rows, base, tool, configurations, source_name)
}

/// The DH row of the `index`-th (0-based) `[[joints]]` entry, in rad and m: its type,
/// and its limits (degrees or metres in the file; ±180° or ±1 m when absent).
fn dh_row(j: &JointEntry, index: usize, invalid: &impl Fn(String, String) -> ModelError) -> Result<DhRow, ModelError> {
    let kind = match j.kind.as_deref().unwrap_or("revolute") {
        "revolute" => JointKind::Revolute,
        "prismatic" => JointKind::Prismatic,
        other => {
            return Err(invalid(
                format!("joints[{}].type", index + 1),
                format!("unknown joint type `{other}` (expected `revolute` or `prismatic`)"),
            ));
        }
    };
    let [lo, hi] = j.limits.unwrap_or(match kind {
        JointKind::Revolute => [-180.0, 180.0],
        JointKind::Prismatic => [-1.0, 1.0],
    });
    if !lo.is_finite() || !hi.is_finite() {
        return Err(invalid(
            format!("joints[{}].limits", index + 1),
            format!("[{}, {}] is not finite", super::fmt_value(lo), super::fmt_value(hi)),
        ));
    }
    if lo > hi {
        return Err(invalid(
            format!("joints[{}].limits", index + 1),
            format!("min {} > max {}", super::fmt_value(lo), super::fmt_value(hi)),
        ));
    }
    let to_internal = |v: Real| if kind == JointKind::Revolute { v.to_radians() } else { v };
    let mut rates = [None; 2];
    for (rate, (what, v)) in rates.iter_mut().zip([
        ("max_velocity", j.max_velocity),
        ("max_acceleration", j.max_acceleration),
    ]) {
        if let Some(v) = v {
            if !(v > 0.0 && v.is_finite()) {
                return Err(invalid(
                    format!("joints[{}].{what}", index + 1),
                    format!("{} must be finite and > 0", super::fmt_value(v)),
                ));
            }
            *rate = Some(to_internal(v));
        }
    }
    let [max_velocity, max_acceleration] = rates;
    Ok(DhRow {
        name: j.name.clone().unwrap_or_else(|| format!("j{}", index + 1)),
        kind,
        a: j.a,
        alpha: j.alpha.to_radians(),
        d: j.d,
        theta: j.theta.to_radians(),
        limits: JointLimits {
            lower: to_internal(lo),
            upper: to_internal(hi),
        },
        max_velocity,
        max_acceleration,
    })
}

/// The `[configurations]` table in rad and m: one value per joint, degrees for
/// revolute joints in the file.
fn configurations(
    table: &BTreeMap<String, Vec<Real>>,
    rows: &[DhRow],
    invalid: &impl Fn(String, String) -> ModelError,
) -> Result<Vec<NamedConfiguration>, ModelError> {
    let mut configurations = Vec::new();
    for (name, values) in table {
        if values.len() != rows.len() {
            return Err(invalid(
                format!("configurations.{name}"),
                format!("has {} values, the robot has {} joints", values.len(), rows.len()),
            ));
        }
        let q = values
            .iter()
            .zip(rows)
            .map(|(v, r)| {
                if r.kind == JointKind::Revolute {
                    v.to_radians()
                } else {
                    *v
                }
            })
            .collect();
        configurations.push(NamedConfiguration { name: name.clone(), q });
    }
    Ok(configurations)
}
