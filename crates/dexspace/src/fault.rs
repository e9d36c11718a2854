//! Locked-joint failures as a model transformation (paper §2.1).
//!
//! Locking joint `i` at `v` folds `origin_i · motion_i(v)` into the next joint's
//! origin (or the tool), merging links `i-1` and `i`. The result is an ordinary
//! [`Model`] with fewer joints; nothing downstream checks a flag.

use crate::math::{Pose, Real};
use crate::model::{Model, NamedConfiguration};

pub use crate::model::{LockError, LockedJoint};

/// Returns a new model in which the given joints are held at their values. Each
/// lock names its joint by its index in the robot as first loaded
/// ([`LockedJoint::source_index`]), so locking an already locked model names joints
/// as the healthy robot does. Each lock is checked against `model` (it may have
/// been made for another model, or read from a map header).
pub fn lock(model: &Model, locks: &[LockedJoint]) -> Result<Model, LockError> {
    let n = model.dof();
    let mut lock_of: Vec<Option<&LockedJoint>> = vec![None; n];
    for l in locks {
        let position = l.position_in(model)?;
        if lock_of[position].is_some() {
            return Err(LockError::Duplicate(l.name().to_string()));
        }
        lock_of[position] = Some(l);
    }
    if lock_of.iter().all(Option::is_some) {
        return Err(LockError::NothingFree(model.name().to_string()));
    }
    let mut joints = Vec::with_capacity(n);
    let mut pending = Pose::identity();
    let mut applied = model.locks().to_vec();
    for (j, held) in model.joints().iter().zip(&lock_of) {
        match held {
            Some(l) => {
                pending = pending * j.origin * j.motion(l.value());
                applied.push((*l).clone());
            }
            None => {
                let mut free = j.clone();
                free.origin = pending * j.origin;
                pending = Pose::identity();
                joints.push(free);
            }
        }
    }
    applied.sort_by_key(LockedJoint::source_index);
    let tool = pending * model.tool();
    let configurations = model
        .configurations()
        .iter()
        .map(|c| NamedConfiguration {
            name: c.name.clone(),
            q: c.q
                .iter()
                .zip(&lock_of)
                .filter(|(_, v)| v.is_none())
                .map(|(q, _)| *q)
                .collect(),
        })
        .collect();
    Ok(model.derived(joints, tool, configurations, applied))
}

/// Locks one joint: joint `source_index` (0-based, in the robot as first loaded) of
/// `model` held at `value` (rad or m); [`lock`] of one [`LockedJoint::new`].
pub fn lock_one(model: &Model, source_index: usize, value: Real) -> Result<Model, LockError> {
    lock(model, &[LockedJoint::new(model, source_index, value)?])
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{JointKind, builtin};

    #[test]
    fn locks_name_joints_by_their_index_in_the_robot_as_first_loaded() {
        let arm = builtin::paper_7r();
        let first = lock(&arm, &[LockedJoint::new(&arm, 1, 0.3).unwrap()]).unwrap();
        // Source index 3 is `j4`, the 3rd free joint of `first`.
        let l = LockedJoint::new(&first, 3, -1.1).unwrap();
        assert_eq!((l.number(), l.name(), l.kind()), (4, "j4", JointKind::Revolute));
        let second = lock(&first, &[l]).unwrap();
        let names: Vec<&str> = second.locks().iter().map(LockedJoint::name).collect();
        assert_eq!(names, ["j2", "j4"]);
        assert_eq!(
            LockedJoint::new(&first, 1, 0.0),
            Err(LockError::AlreadyLocked("j2".into()))
        );
        let err = LockedJoint::new(&arm, 7, 0.0).unwrap_err();
        assert_eq!(err, LockError::NoSuchJoint { index: 7, dof: 7 });
        assert!(err.to_string().contains("no joint 8"), "{err}");
    }

    #[test]
    fn a_lock_made_for_another_robot_is_refused() {
        let ur5 = builtin::ur5();
        let panda = builtin::panda();
        let err = lock(&panda, &[LockedJoint::new(&ur5, 0, 0.0).unwrap()]).unwrap_err();
        assert!(matches!(err, LockError::OtherModel { number: 1, .. }), "{err}");
    }
}
