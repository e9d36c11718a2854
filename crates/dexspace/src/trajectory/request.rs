//! [`FollowRequest`]: following a path as a user asks for it (`dexspace follow`,
//! Python's `follow`), and [`AttitudeChoice`], the attitude they name.

use super::{AttitudePolicy, DEFAULT_STEP, FollowOptions, TrajectoryError, task_mask};
use crate::attitude::Task;
use crate::dexterity::DexterityMap;
use crate::ik::{self, IkMethod, SolverUse};
use crate::math::{Real, Rotation3, euler_zyx};
use crate::model::Model;
use crate::request::{self, RequestError};

/// The tool attitude along a path as a user names it: `best` (per waypoint, an
/// attitude the map reached there) or `alpha,beta,gamma` (deg, Z-Y-X Euler,
/// `R = Rz(alpha)·Ry(beta)·Rx(gamma)`) held along the whole path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AttitudeChoice {
    /// [`AttitudePolicy::Best`] from the map.
    Best,
    /// One `world_from_tool` rotation held at every sample.
    Fixed(Rotation3<Real>),
}

impl std::str::FromStr for AttitudeChoice {
    type Err = RequestError;
    fn from_str(text: &str) -> Result<AttitudeChoice, RequestError> {
        if text.trim().eq_ignore_ascii_case("best") {
            return Ok(AttitudeChoice::Best);
        }
        let fail = |message: String| RequestError::new("attitude", text.trim(), message);
        if request::split_list(text).len() != 3 {
            return Err(fail(
                "expected `best` or three angles alpha,beta,gamma in degrees".into(),
            ));
        }
        let [a, b, g] = request::numbers::<3>(text).map_err(fail)?;
        Ok(AttitudeChoice::Fixed(euler_zyx(
            a.to_radians(),
            b.to_radians(),
            g.to_radians(),
        )))
    }
}

impl AttitudeChoice {
    /// The policy along `waypoints` over `map`.
    pub fn policy(&self, map: &DexterityMap, waypoints: &[[Real; 3]]) -> Result<AttitudePolicy, TrajectoryError> {
        match self {
            AttitudeChoice::Best => AttitudePolicy::best_on_map(map, waypoints),
            AttitudeChoice::Fixed(r) => Ok(AttitudePolicy::Fixed(*r)),
        }
    }
}

/// A follow request: what the user chooses; [`FollowRequest::options_for`] adds the
/// map's task and checks the solver against the model.
#[derive(Debug, Clone, PartialEq)]
pub struct FollowRequest {
    /// Largest distance between samples (m), finite and `> 0` ([`request::positive`]).
    pub step: Real,
    /// Largest joint change between samples (rad; m for prismatic joints), finite and
    /// `> 0`; `None`: [`super::DEFAULT_MAX_JOINT_JUMP`].
    pub max_joint_jump: Option<Real>,
    /// Seed of every random draw.
    pub seed: u64,
    /// The solver tracking the samples ([`SolverUse::Tracking`]).
    pub ik: IkMethod,
}

impl Default for FollowRequest {
    /// [`DEFAULT_STEP`], the default jump, seed 1, `auto`.
    fn default() -> FollowRequest {
        FollowRequest {
            step: DEFAULT_STEP,
            max_joint_jump: None,
            seed: 1,
            ik: IkMethod::Auto,
        }
    }
}

impl FollowRequest {
    /// The options of following a path with `model` over a map of `task`: the task's
    /// IK mask (the axis task leaves the roll free), the step and jump checked, and
    /// `ik analytic` only where it tracks (an error naming the field otherwise).
    pub fn options_for(&self, model: &Model, task: Task) -> Result<FollowOptions, RequestError> {
        let mut options = FollowOptions {
            step: request::positive("step", self.step, "m")?,
            seed: self.seed,
            method: self.ik,
            ..FollowOptions::default()
        };
        if let Some(jump) = self.max_joint_jump {
            options.max_joint_jump = request::positive("max_jump", jump, "rad")?;
        }
        options.ik.mask = task_mask(task);
        ik::choose(model, self.ik, &options.ik, SolverUse::Tracking)
            .map_err(|e| RequestError::new("ik", self.ik, e.to_string()).or_use(&["auto", "numeric"]))?;
        Ok(options)
    }
}
