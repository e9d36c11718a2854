//! Locked-joint failures as a model transformation (paper §2.1).
//!
//! Locking joint `i` at `v` folds `origin_i · motion_i(v)` into the next joint's
//! origin (or the tool), merging links `i-1` and `i`. The result is an ordinary
//! [`Model`] with fewer joints; nothing downstream checks a flag.

use crate::math::{Pose, Real};
use crate::model::{JointValue, LockedJoint, Model, NamedConfiguration};

/// A joint held at a fixed value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLock {
    /// 0-based index into the joints of the model being locked.
    pub joint: usize,
    /// The value it is held at (rad for revolute, m for prismatic joints).
    pub value: Real,
}

/// Why a lock request was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LockError {
    /// The joint index is not a joint of the model.
    #[error("lock: joint index {index} is out of range (the model has {dof} joints)")]
    NoSuchJoint {
        /// The index asked for (0-based).
        index: usize,
        /// The model's DOF.
        dof: usize,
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
        /// Value given, formatted with units.
        value: String,
        /// Lower limit, formatted.
        lower: String,
        /// Upper limit, formatted.
        upper: String,
    },
    /// Every joint would be locked.
    #[error("lock: cannot lock every joint of `{0}` (at least one must stay free)")]
    NothingFree(String),
}

/// Returns a new model in which the given joints are held at their values.
pub fn lock(model: &Model, locks: &[JointLock]) -> Result<Model, LockError> {
    let n = model.dof();
    let mut value_of: Vec<Option<Real>> = vec![None; n];
    for l in locks {
        let joint = model
            .joints()
            .get(l.joint)
            .ok_or(LockError::NoSuchJoint { index: l.joint, dof: n })?;
        if value_of[l.joint].is_some() {
            return Err(LockError::Duplicate(joint.name.clone()));
        }
        if !l.value.is_finite() {
            return Err(LockError::NotFinite {
                joint: joint.name.clone(),
                value: l.value,
            });
        }
        if !joint.limits.contains(l.value, 1e-12) {
            let f = |v| JointValue::new(joint.kind, v).to_string();
            return Err(LockError::OutsideLimits {
                joint: joint.name.clone(),
                value: f(l.value),
                lower: f(joint.limits.lower),
                upper: f(joint.limits.upper),
            });
        }
        value_of[l.joint] = Some(l.value);
    }
    if value_of.iter().all(Option::is_some) {
        return Err(LockError::NothingFree(model.name().to_string()));
    }
    let mut joints = Vec::with_capacity(n);
    let mut pending = Pose::identity();
    let mut applied = model.locks().to_vec();
    for (j, v) in model.joints().iter().zip(&value_of) {
        match v {
            Some(v) => {
                pending = pending * j.origin * j.motion(*v);
                applied.push(LockedJoint {
                    source_index: j.source_index,
                    name: j.name.clone(),
                    kind: j.kind,
                    value: *v,
                });
            }
            None => {
                let mut free = j.clone();
                free.origin = pending * j.origin;
                pending = Pose::identity();
                joints.push(free);
            }
        }
    }
    applied.sort_by_key(|l| l.source_index);
    let tool = pending * model.tool();
    let configurations = model
        .configurations()
        .iter()
        .map(|c| NamedConfiguration {
            name: c.name.clone(),
            q: c.q
                .iter()
                .zip(&value_of)
                .filter(|(_, v)| v.is_none())
                .map(|(q, _)| *q)
                .collect(),
        })
        .collect();
    Ok(model.derived(joints, tool, configurations, applied))
}

/// Expands a joint vector of a locked model to the robot's full joint vector
/// (source numbering), filling locked joints with their lock values: the same as
/// [`Model::full_configuration`].
pub fn expand_configuration(model: &Model, q: &[Real]) -> Vec<Real> {
    model.full_configuration(q)
}

/// A short description of a model's failures for titles and reports: `healthy arm`,
/// or e.g. `joint 6 locked at 149°, joint 2 locked at 0.25 m` (robot numbering).
pub fn describe_locks(model: &Model) -> String {
    describe(model.locks())
}

/// [`describe_locks`] of a list of locks (e.g. a map header's).
pub fn describe(locks: &[LockedJoint]) -> String {
    if locks.is_empty() {
        return "healthy arm".to_string();
    }
    locks.iter().map(LockedJoint::to_string).collect::<Vec<_>>().join(", ")
}
