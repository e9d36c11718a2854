//! Denavit–Hartenberg tables, modified (Craig) and standard conventions.
//!
//! Modified (Craig): `T(i-1,i) = Rx(alpha_{i-1}) · Tx(a_{i-1}) · Rz(theta_i) · Tz(d_i)`;
//! row `i` holds `(a_{i-1}, alpha_{i-1}, d_i, theta_i)`.
//! Standard: `T(i-1,i) = Rz(theta_i) · Tz(d_i) · Tx(a_i) · Rx(alpha_i)`; row `i`
//! holds `(a_i, alpha_i, d_i, theta_i)`.
//! For a revolute joint `theta_i = q_i + theta` (the row's theta is the offset);
//! for a prismatic joint `d_i = q_i + d`. Lengths in metres, angles in radians.

use super::{
    Joint, JointKind, JointLimits, MAX_ANGLE, MAX_LENGTH, Model, ModelError, ModelSource, ModelSpec,
    NamedConfiguration, fmt_value,
};
use crate::math::{Pose, Real, Translation3, Vector3, rot_x, rot_z};
use std::fmt;

/// Which DH convention a table uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DhConvention {
    /// Modified (Craig) DH.
    Modified,
    /// Standard (distal) DH.
    Standard,
}

impl fmt::Display for DhConvention {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            DhConvention::Modified => "modified (Craig)",
            DhConvention::Standard => "standard",
        })
    }
}

/// One row of a DH table (metres, radians).
#[derive(Debug, Clone, PartialEq)]
pub struct DhRow {
    /// Joint name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Link length `a` (m).
    pub a: Real,
    /// Link twist `alpha` (rad).
    pub alpha: Real,
    /// Link offset `d` (m); the offset added to `q` for a prismatic joint.
    pub d: Real,
    /// Joint angle `theta` (rad); the offset added to `q` for a revolute joint.
    pub theta: Real,
    /// Joint limits (rad or m).
    pub limits: JointLimits,
    /// Largest speed (rad/s or m/s), `None` when the file gives none.
    pub max_velocity: Option<Real>,
    /// Largest acceleration (rad/s² or m/s²), `None` when the file gives none.
    pub max_acceleration: Option<Real>,
}

fn tx(a: Real) -> Pose {
    Pose::from_parts(Translation3::new(a, 0.0, 0.0), crate::math::Rotation3::identity())
}
fn tz(d: Real) -> Pose {
    Pose::from_parts(Translation3::new(0.0, 0.0, d), crate::math::Rotation3::identity())
}
fn rx(alpha: Real) -> Pose {
    Pose::from_parts(Translation3::identity(), rot_x(alpha))
}
fn rz(theta: Real) -> Pose {
    Pose::from_parts(Translation3::identity(), rot_z(theta))
}

/// Builds a model from a DH table. `tool` is `flange_from_tool` (the frame after
/// the last DH transform to the tool centre point); `base` is `world_from_base`.
pub fn model_from_dh(
    name: &str,
    convention: DhConvention,
    rows: &[DhRow],
    base: Pose,
    tool: Pose,
    configurations: Vec<NamedConfiguration>,
    source_name: &str,
) -> Result<Model, ModelError> {
    for (i, r) in rows.iter().enumerate() {
        let fields = [
            ("a", r.a, MAX_LENGTH, "m"),
            ("alpha", r.alpha, MAX_ANGLE, "rad"),
            ("d", r.d, MAX_LENGTH, "m"),
            ("theta", r.theta, MAX_ANGLE, "rad"),
        ];
        for (field, v, bound, unit) in fields {
            if !v.is_finite() || v.abs() > bound {
                let why = if v.is_finite() {
                    format!("beyond the {} {unit} bound", fmt_value(bound))
                } else {
                    "not finite".to_string()
                };
                return Err(ModelError::Invalid {
                    source_name: source_name.to_string(),
                    field: format!("joint[{}].{field}", i + 1),
                    message: format!("joint `{}`: value {} {unit} is {why}", r.name, fmt_value(v)),
                });
            }
        }
    }
    let mut joints = Vec::with_capacity(rows.len());
    // Standard DH: the fixed part after joint i's motion goes into joint i+1's origin.
    let mut pending = Pose::identity();
    for (i, r) in rows.iter().enumerate() {
        let (origin, offset) = match (convention, r.kind) {
            (DhConvention::Modified, JointKind::Revolute) => (rx(r.alpha) * tx(r.a) * tz(r.d), r.theta),
            (DhConvention::Modified, JointKind::Prismatic) => (rx(r.alpha) * tx(r.a) * rz(r.theta), r.d),
            (DhConvention::Standard, JointKind::Revolute) => {
                let o = pending;
                pending = tz(r.d) * tx(r.a) * rx(r.alpha);
                (o, r.theta)
            }
            (DhConvention::Standard, JointKind::Prismatic) => {
                let o = pending;
                pending = rz(r.theta) * tx(r.a) * rx(r.alpha);
                (o, r.d)
            }
        };
        joints.push(Joint {
            name: r.name.clone(),
            kind: r.kind,
            origin,
            axis: Vector3::z_axis(),
            offset,
            limits: r.limits,
            source_index: i,
            max_velocity: r.max_velocity,
            max_acceleration: r.max_acceleration,
        });
    }
    let spec = ModelSpec {
        name: name.to_string(),
        source: ModelSource::Dh(convention),
        base,
        joints,
        tool: pending * tool,
        configurations,
    };
    Model::new(spec, source_name)
}
