//! The one lock type: a joint held at a fixed value (docs/conventions.md §2).

use super::{Joint, JointKind, JointValue, Model};
use crate::math::Real;
use std::fmt;

/// Slack (rad or m) with which a lock value may sit outside the joint's limits
/// (rounding of a value given in degrees).
const LIMIT_SLACK: Real = 1e-12;

/// A joint held at a fixed value: the one lock type. It is both the request given
/// to [`crate::fault::lock`] and the record a locked model keeps ([`Model::locks`])
/// and a map header stores.
///
/// Numbering: [`LockedJoint::source_index`] is the joint's **0-based** index in the
/// robot as first loaded (as [`Joint::source_index`]), also when the model being
/// locked already has locked joints; people see [`LockedJoint::number`], the 1-based
/// number (`joint 6`) that `--lock 6=149` takes. The record carries the joint's name
/// and kind, so its value is always shown with its unit ([`LockedJoint::joint_value`]).
///
/// Built only by [`LockedJoint::new`], which validates the lock against a model
/// (the joint exists and is free, the value is finite and within its limits).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LockedJoint {
    source_index: usize,
    name: String,
    kind: JointKind,
    value: Real,
}

/// Why a lock was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LockError {
    /// The robot has no joint with that index.
    #[error("lock: there is no joint {} (the robot has {dof} joints)", .index + 1)]
    NoSuchJoint {
        /// The index asked for (0-based, in the robot as first loaded).
        index: usize,
        /// Number of joints of the robot as first loaded.
        dof: usize,
    },
    /// The joint is already locked in the model being locked.
    #[error("lock: joint `{0}` is already locked")]
    AlreadyLocked(String),
    /// A lock made for another model: the joint at its index has another name or kind.
    #[error("lock: joint {number} `{name}` ({kind}) is not a joint of this model")]
    OtherModel {
        /// 1-based number of the lock.
        number: usize,
        /// The lock's joint name.
        name: String,
        /// The lock's joint kind.
        kind: JointKind,
    },
    /// The same joint was locked twice.
    #[error("lock: joint `{0}` is locked twice")]
    Duplicate(String),
    /// The lock value is not finite.
    #[error("lock: value {value} for joint `{joint}` is not finite")]
    NotFinite {
        /// Joint name.
        joint: String,
        /// Value given.
        value: Real,
    },
    /// The lock value is outside the joint's limits.
    #[error("lock: angle {value} for joint `{joint}` is outside its limits [{lower}, {upper}]")]
    OutsideLimits {
        /// Joint name.
        joint: String,
        /// Value given, with its unit.
        value: JointValue,
        /// Lower limit, with its unit.
        lower: JointValue,
        /// Upper limit, with its unit.
        upper: JointValue,
    },
    /// Every joint would be locked.
    #[error("lock: cannot lock every joint of `{0}` (at least one must stay free)")]
    NothingFree(String),
}

impl LockedJoint {
    /// Joint `source_index` (0-based, in the robot as first loaded) of `model` held at
    /// `value` (rad for revolute, m for prismatic joints). The joint must be a free
    /// joint of `model` and the value finite and within its limits.
    pub fn new(model: &Model, source_index: usize, value: Real) -> Result<LockedJoint, LockError> {
        let joint = free_joint(model, source_index)?;
        if !value.is_finite() {
            return Err(LockError::NotFinite {
                joint: joint.name.clone(),
                value,
            });
        }
        if !joint.limits.contains(value, LIMIT_SLACK) {
            let with_unit = |v| JointValue::new(joint.kind, v);
            return Err(LockError::OutsideLimits {
                joint: joint.name.clone(),
                value: with_unit(value),
                lower: with_unit(joint.limits.lower),
                upper: with_unit(joint.limits.upper),
            });
        }
        Ok(LockedJoint {
            source_index,
            name: joint.name.clone(),
            kind: joint.kind,
            value,
        })
    }

    /// Checks that the lock fits `model` (made for it, or for a model with the same
    /// joint at the same index) and returns the free joint's position in `model`.
    pub(crate) fn position_in(&self, model: &Model) -> Result<usize, LockError> {
        let again = LockedJoint::new(model, self.source_index, self.value)?;
        if again.name != self.name || again.kind != self.kind {
            return Err(LockError::OtherModel {
                number: self.number(),
                name: self.name.clone(),
                kind: self.kind,
            });
        }
        Ok(model
            .joints()
            .iter()
            .position(|j| j.source_index == self.source_index)
            .expect("LockedJoint::new found the joint"))
    }

    /// The joint's 0-based index in the robot as first loaded.
    pub fn source_index(&self) -> usize {
        self.source_index
    }
    /// The joint's 1-based number in the robot as first loaded (`joint 6`).
    pub fn number(&self) -> usize {
        self.source_index + 1
    }
    /// The joint's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Revolute (value in rad) or prismatic (value in m).
    pub fn kind(&self) -> JointKind {
        self.kind
    }
    /// The value it is held at (rad or m).
    pub fn value(&self) -> Real {
        self.value
    }
    /// The lock value with its unit.
    pub fn joint_value(&self) -> JointValue {
        JointValue::new(self.kind, self.value)
    }
}

/// The free joint of `model` with index `source_index` in the robot as first loaded.
fn free_joint(model: &Model, source_index: usize) -> Result<&Joint, LockError> {
    if let Some(j) = model.joints().iter().find(|j| j.source_index == source_index) {
        return Ok(j);
    }
    match model.locks().iter().find(|l| l.source_index == source_index) {
        Some(l) => Err(LockError::AlreadyLocked(l.name.clone())),
        None => Err(LockError::NoSuchJoint {
            index: source_index,
            dof: model.source_dof(),
        }),
    }
}

impl fmt::Display for LockedJoint {
    /// `joint 6 locked at 149°`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "joint {} locked at {}", self.number(), self.joint_value())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::builtin;

    const GANTRY: &str = include_str!("../../../dexspace-cli/tests/fixtures/gantry_zyz.toml");

    #[test]
    fn a_prismatic_lock_is_shown_in_metres() {
        let arm = builtin::paper_7r();
        let elbow = LockedJoint::new(&arm, 5, 149f64.to_radians()).unwrap();
        assert_eq!(elbow.to_string(), "joint 6 locked at 149°");
        assert_eq!(elbow.joint_value().table_text(), "149.00°");
        let gantry = crate::model::file::parse_toml(GANTRY, "gantry.toml").unwrap();
        let slide = LockedJoint::new(&gantry, 0, 0.25).unwrap();
        assert_eq!(slide.to_string(), "joint 1 locked at 0.25 m");
        assert_eq!(slide.joint_value().table_text(), "0.250 m");
    }
}
