//! Random configurations and poses shared by the `ik` tests (tests only).

use crate::math::{Pose, Real, Rotation3, Translation3, Vector3};
use crate::model::Model;
use rand::Rng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;

/// A configuration drawn uniformly within every joint's limits.
pub(crate) fn random_q(model: &Model, rng: &mut Xoshiro256PlusPlus) -> Vec<Real> {
    model
        .joints()
        .iter()
        .map(|j| rng.random_range(j.limits.lower..=j.limits.upper))
        .collect()
}

/// `pose` moved by up to `shift` (m) along each axis and given a random Z-Y-X attitude:
/// a target that may or may not be reachable. Draws six numbers from `rng`.
pub(crate) fn shifted_pose(pose: &Pose, shift: Real, rng: &mut Xoshiro256PlusPlus) -> Pose {
    let d = Vector3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    );
    let turn = Rotation3::from_euler_angles(
        rng.random_range(-PI..PI),
        rng.random_range(-PI..PI),
        rng.random_range(-PI..PI),
    );
    Pose::from_parts(Translation3::from(pose.translation.vector + d * shift), turn)
}
