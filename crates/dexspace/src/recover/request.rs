//! [`RecoverRequest`]: a recovery as a user asks for it (`dexspace recover`, `bench
//! recover`, `dexspace tolerance`).

use crate::attitude::{AttitudeSet, Task};
use crate::dexterity::{DEFAULT_ATTITUDES, DEFAULT_VOXEL};
use crate::grid::VoxelSize;
use crate::ik::{self, IkMethod, SolverUse, TaskMask};
use crate::math::Real;
use crate::model::Model;
use crate::planner::PlanRequest;
use crate::request::RequestError;
use crate::trajectory::{FollowOptions, FollowRequest, JointRateLimits};

/// The settings of a recovery: the lazy space's cubes and attitudes (as for `map`), the
/// planner's settings (as for `plan`; `k auto` by default), the follower's (as for
/// `follow`) and the rate limits of the timing.
#[derive(Debug, Clone)]
pub struct RecoverRequest {
    /// Cube side `l` of the lazy space (default 1 m, the paper's).
    pub voxel: VoxelSize,
    /// The attitudes tested at each cube centre (default `euler:72`); the pose task only.
    pub attitudes: AttitudeSet,
    /// The solver deciding the cubes (default `auto`: analytic where the locked chain
    /// decomposes).
    pub ik: IkMethod,
    /// Seed of the numeric pairs' streams.
    pub seed: u64,
    /// Planner settings; `k` unset means `auto`.
    pub plan: PlanRequest,
    /// Follower settings (step, joint jump, seed, tracking solver).
    pub follow: FollowRequest,
    /// Speed limit of every free joint (rad/s or m/s); `None`: the robot file's, else
    /// the timing's default.
    pub max_joint_speed: Option<Real>,
    /// Acceleration limit of every free joint (rad/s² or m/s²); `None` as above.
    pub max_joint_accel: Option<Real>,
    /// The collision checker of the robot as loaded (docs/collision.md): the follower's
    /// samples and the motions between them must be free; `None`: no checks.
    pub checker: Option<std::sync::Arc<crate::collision::Checker>>,
}

impl Default for RecoverRequest {
    /// 1 m cubes, `euler:72`, `auto` solvers, seed 1, the planner's and follower's
    /// defaults, no collision checks.
    fn default() -> RecoverRequest {
        RecoverRequest {
            voxel: VoxelSize::new(DEFAULT_VOXEL).expect("1 m is a valid cube side"),
            attitudes: AttitudeSet::parse(DEFAULT_ATTITUDES).expect("the default attitude set parses"),
            ik: IkMethod::Auto,
            seed: 1,
            plan: PlanRequest::default(),
            follow: FollowRequest::default(),
            max_joint_speed: None,
            max_joint_accel: None,
            checker: None,
        }
    }
}

impl RecoverRequest {
    /// Checks the request against the locked arm `failed`: the pose task, the deciding
    /// and tracking solvers available, the planner's parameters in range. Returns the
    /// follower's options.
    pub fn check(&self, failed: &Model) -> Result<FollowOptions, RequestError> {
        if self.attitudes.task() != Task::Pose {
            return Err(RequestError::new(
                "attitudes",
                self.attitudes.spec_string(),
                "recover plans the pose task: give `euler:DEG` or `uniform:N`",
            ));
        }
        let options = crate::ik::IkOptions {
            mask: TaskMask::Full,
            ..crate::dexterity::MapSettings::default_ik()
        };
        ik::choose(failed, self.ik, &options, SolverUse::Queries)
            .map_err(|e| RequestError::new("ik", self.ik, e.to_string()).or_use(&["auto", "numeric"]))?;
        let k = self.plan.k.map_or(crate::planner::DEFAULT_K, |k| match k {
            crate::planner::Threshold::Fixed(k) => k,
            crate::planner::Threshold::Auto => crate::planner::DEFAULT_K,
        });
        self.plan
            .options_with_k(k)
            .map_err(|e| RequestError::new("k", k, e.to_string()))?;
        self.follow.options_for(failed, Task::Pose)
    }

    /// The rate limits of `failed`'s free joints.
    pub fn rate_limits(&self, failed: &Model) -> JointRateLimits {
        JointRateLimits::of_model(failed, self.max_joint_speed, self.max_joint_accel)
    }
}
