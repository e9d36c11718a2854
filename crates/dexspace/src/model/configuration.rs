//! Joint vectors as users see them: every joint of the robot file, in file order,
//! locked joints at their lock values ([`Model::full_configuration`]), and back to
//! the free joints a locked model computes with ([`Model::free_configuration`]).

use super::{JointKind, JointValue, Model};
use crate::math::Real;

/// A locked joint's entry of a full joint vector must equal its lock value to this
/// (rad or m): a vector typed in degrees with four decimals, or printed at full
/// precision, passes; a different angle does not.
pub const LOCK_VALUE_TOLERANCE: Real = 1e-6;

/// One joint of the robot file, free or locked, as results list it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SourceJoint {
    /// The joint's name in the robot file.
    pub name: String,
    /// Revolute (values in rad) or prismatic (values in m).
    pub kind: JointKind,
    /// `true` when a failure holds it at [`SourceJoint::lock_value`].
    pub locked: bool,
    /// The value it is held at (rad or m), for a locked joint.
    pub lock_value: Option<Real>,
    /// 0-based index among the model's free joints, for a free joint.
    #[serde(skip)]
    pub free_index: Option<usize>,
}

/// Why a joint vector does not fit a model ([`Model::check_configuration`] for a
/// free-joint vector, [`Model::free_configuration`] for a full one).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigurationError {
    /// A full vector with neither the free-joint count nor the robot file's joint count.
    #[error("expected {source_dof} joint values (every joint of the robot file), got {got}")]
    FullLength {
        /// Joints of the robot file.
        source_dof: usize,
        /// Values given.
        got: usize,
    },
    /// A locked joint's entry differs from its lock value.
    #[error("joint {number} `{name}` is locked at {lock}, but the vector gives {value}")]
    Locked {
        /// 1-based number in the robot file.
        number: usize,
        /// Joint name.
        name: String,
        /// The lock value, with its unit.
        lock: JointValue,
        /// The given value, with its unit.
        value: JointValue,
    },
    /// Not one value per free joint.
    #[error("expected {expected} joint values, got {got}")]
    Length {
        /// The model's free joints.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A value is NaN or infinite.
    #[error("joint `{joint}`: value {value} is not finite")]
    NotFinite {
        /// Joint name.
        joint: String,
        /// The value given (rad or m).
        value: Real,
    },
    /// A value is outside the joint's limits.
    #[error("joint `{joint}`: value {value} is outside its limits [{lower}, {upper}]")]
    OutsideLimits {
        /// Joint name.
        joint: String,
        /// The value given, with its unit.
        value: JointValue,
        /// Lower limit.
        lower: JointValue,
        /// Upper limit.
        upper: JointValue,
    },
}

impl Model {
    /// Every joint of the robot file in file order, free or locked.
    pub fn source_joints(&self) -> Vec<SourceJoint> {
        let mut out: Vec<Option<SourceJoint>> = vec![None; self.source_dof()];
        for (i, j) in self.joints().iter().enumerate() {
            out[j.source_index] = Some(SourceJoint {
                name: j.name.clone(),
                kind: j.kind,
                locked: false,
                lock_value: None,
                free_index: Some(i),
            });
        }
        for l in self.locks() {
            out[l.source_index()] = Some(SourceJoint {
                name: l.name().to_string(),
                kind: l.kind(),
                locked: true,
                lock_value: Some(l.value()),
                free_index: None,
            });
        }
        // Every source joint is either free or locked (lock() keeps that invariant).
        out.into_iter().flatten().collect()
    }

    /// The robot file's full joint vector (file order; rad / m) of the free-joint
    /// vector `q` (one value per [`Model::joints`]), locked joints at their lock values.
    pub fn full_configuration(&self, q: &[Real]) -> Vec<Real> {
        debug_assert_eq!(q.len(), self.dof(), "one value per free joint");
        let mut full = vec![0.0; self.source_dof()];
        for (j, v) in self.joints().iter().zip(q) {
            full[j.source_index] = *v;
        }
        for l in self.locks() {
            full[l.source_index()] = l.value();
        }
        full
    }

    /// The free-joint vector of a full joint vector `full` (file order; rad / m). Each
    /// locked joint's entry must equal its lock value within `tolerance` (rad or m).
    pub fn free_configuration(&self, full: &[Real], tolerance: Real) -> Result<Vec<Real>, ConfigurationError> {
        if full.len() != self.source_dof() {
            return Err(ConfigurationError::FullLength {
                source_dof: self.source_dof(),
                got: full.len(),
            });
        }
        for l in self.locks() {
            let v = full[l.source_index()];
            if v.is_nan() || (v - l.value()).abs() > tolerance {
                return Err(ConfigurationError::Locked {
                    number: l.number(),
                    name: l.name().to_string(),
                    lock: l.joint_value(),
                    value: JointValue::new(l.kind(), v),
                });
            }
        }
        Ok(self.joints().iter().map(|j| full[j.source_index]).collect())
    }
}
