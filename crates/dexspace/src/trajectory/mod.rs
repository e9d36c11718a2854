//! Following a Cartesian path in joint space, verified by FK (docs/conventions.md §8).
//!
//! A planned path is a polyline of waypoints (m, world frame), e.g. the cube centres
//! of a [`crate::planner::Plan`]. [`follow`] walks it in small samples and solves IK
//! for the tool pose `[R, p]` at each one, warm-started from the previous sample's
//! joint vector, so the joint motion stays continuous:
//!
//! - **Sampling.** Segment `k` (waypoint `k` to `k + 1`, counted from 0) is cut into
//!   `max(⌈L_k / step⌉, ⌈θ_k / max_rotation_step⌉)` equal pieces, `L_k` its length (m)
//!   and `θ_k` the angle (rad) between the attitudes at its ends. Positions are
//!   interpolated linearly and attitudes by slerp (constant angular rate about one
//!   axis, the shorter way round). A zero-length segment with no change of attitude
//!   adds no sample.
//! - **Attitude.** [`AttitudePolicy::Fixed`] holds one tool attitude throughout.
//!   [`AttitudePolicy::Best`] takes, for each waypoint, the attitudes known to be
//!   reachable there (e.g. the ones a [`crate::dexterity::DexterityMap`] reached at that
//!   cube) and chooses greedily: at the start the candidate that stays a candidate over
//!   the longest run of following waypoints; at each next waypoint the candidate
//!   nearest in angle to the current attitude (ties: the longer run ahead) whose
//!   segment can be followed continuously from the current joint vector, trying at most
//!   [`FollowOptions::max_candidates`] of them.
//! - **Continuity.** A sample is accepted when IK converges from the previous
//!   sample's `q` (then from a linear extrapolation of the last two, then from
//!   [`FollowOptions::restarts`] seeds drawn within `max_joint_jump` of it) and no
//!   joint moves more than [`FollowOptions::max_joint_jump`] (rad, or m for prismatic
//!   joints) from the previous sample. Revolute joints are shifted by whole turns
//!   towards the previous value when the limits allow it, so a wrap of the angle's
//!   representation never counts as motion. The default threshold, 0.2 rad per sample
//!   of at most 1 cm, is far above the joint motion of regular tracking (about
//!   `step / reach` rad) and far below a change of IK branch (which swings some joint by a
//!   large angle), so it separates the two; near a singularity the joint rate grows without bound and the
//!   threshold reports the sample where continuous tracking stops being possible.
//! - **Branches.** Where the chain has an analytic solver ([`FollowOptions::method`]),
//!   each sample takes every IK solution within the limits and keeps the one nearest
//!   the previous sample's `q` (largest joint change, after the whole-turn shift), so
//!   the joint path stays on one branch by construction and a branch change is seen,
//!   never taken by chance; the start configurations are the pose's distinct analytic
//!   solutions (the one nearest [`FollowOptions::initial_q`] when given). Elsewhere the
//!   numeric solver is warm-started as above.
//! - **Start.** IK from random configurations at the first pose finds up to
//!   [`FollowOptions::start_branches`] distinct start configurations (or the caller's
//!   [`FollowOptions::initial_q`] is used, as the first sample itself with
//!   [`FollowOptions::exact_start`]); the path is followed from each in turn until
//!   one gets through. If none does, the attempt that got farthest is reported.
//! - **Failure.** When no sample can be accepted, the result says where (arc length `s`
//!   in m, segment, point) and why ([`FailureReason`]): the pose has no IK solution at
//!   all (checked with random restarts), or it is reachable only by reconfiguring
//!   (a joint jump above the threshold), or the continuous solution would leave a
//!   joint's limits (found by solving the same step with the limits lifted).
//! - **Tasks.** With [`FollowOptions::ik`]'s mask [`TaskMask::Axis`] (a map of the
//!   axis task) only the tool z axis of each attitude is tracked, the roll about it
//!   free, and a sample's attitude is the commanded one turned about its own z axis
//!   to the roll reached (its z axis stays the commanded one); with
//!   [`TaskMask::Position`] the attitude is free and a sample's attitude is the one
//!   reached. Candidates are then ordered by the angle between tool z axes (axis) or
//!   by run length alone (position).
//! - **Verification.** Every accepted sample is re-checked by forward kinematics: the
//!   result reports the largest position error (m), orientation error (rad), joint jump
//!   between consecutive samples and whether every `q` is within the joint limits.
//!
//! The model is whatever arm is to move: for a failed arm, the locked model from
//! [`crate::fault::lock`] (locked joints are simply absent from `q`). Deterministic:
//! all random seeds come from [`FollowOptions::seed`].
//!
//! ```
//! use dexspace::{kinematics, model::Model, trajectory::{self, AttitudePolicy, FollowOptions}};
//! let arm = Model::load("ur5").unwrap();
//! let q0 = [0.4, -1.2, 1.4, -1.6, -1.5, 0.3];
//! let start = kinematics::tool_pose(&arm, &q0);
//! let (a, r) = (start.translation.vector, start.rotation);
//! let waypoints = [[a.x, a.y, a.z], [a.x, a.y + 0.1, a.z]];
//! let options = FollowOptions { initial_q: Some(q0.to_vec()), ..FollowOptions::default() };
//! let result = trajectory::follow(&arm, &waypoints, AttitudePolicy::Fixed(r), &options).unwrap();
//! assert!(result.followed() && result.max_position_error < 1e-6 && result.within_limits);
//! assert_eq!(result.samples.len(), 11); // the start, then 0.1 m in 1 cm samples
//! ```

mod collide;
mod diagnose;
pub mod export;
mod job;
mod path;
mod request;
pub mod timing;
pub mod tolerant;
mod trace;

pub use collide::{COLLISION_RESTARTS, TrajectoryClearance, measure};
pub use diagnose::FailureReason;
pub use request::{AttitudeChoice, FollowRequest};
pub use timing::{JointRateLimits, Timing, time_samples};

use crate::attitude::Task;
use crate::dexterity::DexterityMap;
use crate::ik::analytic::AnalyticIk;
use crate::ik::{Chosen, IkError, IkMethod, IkOptions, SolverUnavailable, SolverUse, TaskMask};
use crate::math::{Matrix3, Real, Rotation3, Vector3, euler_zyx_from_rotation};
use crate::model::Model;
use job::{Job, Tracer};
use std::f64::consts::PI;

/// Default sample spacing along a segment (m).
pub const DEFAULT_STEP: Real = 0.01;
/// Default largest change of attitude between samples (rad): 1°.
pub const DEFAULT_MAX_ROTATION_STEP: Real = PI / 180.0;
/// Default largest joint change between consecutive samples (rad or m); see the module docs.
pub const DEFAULT_MAX_JOINT_JUMP: Real = 0.2;
/// The most samples one path may need (guards memory against a tiny step on a long path).
pub const MAX_SAMPLES: usize = 10_000_000;

/// Default IK tolerance of each sample (m and rad): far below any drawing or map resolution.
const DEFAULT_IK_TOLERANCE: Real = 1e-9;
/// Default IK iterations per search (a warm start converges in a few).
const DEFAULT_IK_ITERATIONS: usize = 100;
/// Default [`FollowOptions::restarts`].
const DEFAULT_RESTARTS: usize = 4;
/// Default [`FollowOptions::start_restarts`].
const DEFAULT_START_RESTARTS: usize = 200;
/// Default [`FollowOptions::start_branches`].
const DEFAULT_START_BRANCHES: usize = 8;
/// Default [`FollowOptions::max_candidates`].
const DEFAULT_MAX_CANDIDATES: usize = 16;
/// Two candidate attitudes whose matrices differ by less than this count as the same.
const SAME_ATTITUDE: Real = 1e-9;
/// A matrix whose `RᵀR − I` and `det R − 1` are smaller than this counts as a rotation.
const ROTATION_TOLERANCE: Real = 1e-6;

/// How the tool attitude is chosen along the path.
#[derive(Debug, Clone, PartialEq)]
pub enum AttitudePolicy {
    /// One `world_from_tool` orientation held at every sample.
    Fixed(Rotation3<Real>),
    /// Choose per waypoint among reachable attitudes (see the module docs).
    Best {
        /// For each waypoint, the attitudes (`world_from_tool`) that may be used there.
        per_waypoint_candidates: Vec<Vec<Rotation3<Real>>>,
    },
}

/// Settings of [`follow`].
#[derive(Debug, Clone, PartialEq)]
pub struct FollowOptions {
    /// Largest distance between samples along a segment (m). Default [`DEFAULT_STEP`].
    pub step: Real,
    /// Largest attitude change between samples (rad). Default [`DEFAULT_MAX_ROTATION_STEP`].
    pub max_rotation_step: Real,
    /// Largest change of any joint between consecutive samples (rad for revolute, m for
    /// prismatic joints). Default [`DEFAULT_MAX_JOINT_JUMP`].
    pub max_joint_jump: Real,
    /// IK tolerances and iteration limit of each search; `random_restarts` is ignored
    /// (the restarts below are used). `mask` is the task: [`TaskMask::Full`] (the
    /// pose), [`TaskMask::Axis`] (the tool z axis of the attitudes, the roll free) or
    /// [`TaskMask::Position`]; the last two are tracked by LM, and their samples
    /// report the attitude reached (see the module docs). Default: the pose,
    /// tolerances 1e-9 m and 1e-9 rad, 100 iterations.
    pub ik: IkOptions,
    /// Extra seeds per sample, drawn uniformly within `max_joint_jump` of the previous
    /// `q`, tried when the warm start and the extrapolation fail. Default 4.
    pub restarts: usize,
    /// Random IK searches at the first pose to find start configurations, and at a
    /// failing pose to tell "unreachable" from "reachable only by reconfiguring".
    /// At least 1. Default 200.
    pub start_restarts: usize,
    /// Most distinct start configurations tried. Default 8.
    pub start_branches: usize,
    /// [`AttitudePolicy::Best`]: most candidate attitudes tried per waypoint. Default 16.
    pub max_candidates: usize,
    /// Start from this joint vector (IK at the first pose is warm-started from it) instead
    /// of searching for start configurations.
    pub initial_q: Option<Vec<Real>>,
    /// With [`FollowOptions::initial_q`]: the first sample is that joint vector itself,
    /// not the IK solution nearest it, when its tool pose is the first waypoint's with a
    /// candidate attitude (within the IK tolerances; else the nearest solution, as without
    /// it). For starting from where an arm stands (`recover`). Default `false`.
    pub exact_start: bool,
    /// Which IK solver tracks the samples. [`IkMethod::Auto`] (default): the analytic
    /// solver where the chain has a closed form, the numeric one elsewhere — also for
    /// chains only the 1-D search solves: warm-started from the previous sample, LM is
    /// about 30 times cheaper per sample than the search. [`IkMethod::Analytic`] takes
    /// the search too; a chain with no decomposition is then an error. See the module
    /// docs, "Branches".
    pub method: IkMethod,
    /// Seed of every random draw.
    pub seed: u64,
}

impl Default for FollowOptions {
    fn default() -> Self {
        FollowOptions {
            step: DEFAULT_STEP,
            max_rotation_step: DEFAULT_MAX_ROTATION_STEP,
            max_joint_jump: DEFAULT_MAX_JOINT_JUMP,
            ik: IkOptions {
                position_tolerance: DEFAULT_IK_TOLERANCE,
                orientation_tolerance: DEFAULT_IK_TOLERANCE,
                max_iterations: DEFAULT_IK_ITERATIONS,
                random_restarts: 0,
                ..IkOptions::default()
            },
            restarts: DEFAULT_RESTARTS,
            start_restarts: DEFAULT_START_RESTARTS,
            start_branches: DEFAULT_START_BRANCHES,
            max_candidates: DEFAULT_MAX_CANDIDATES,
            initial_q: None,
            exact_start: false,
            method: IkMethod::Auto,
            seed: 1,
        }
    }
}

/// Bad input to [`follow`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    /// The path has no waypoint.
    #[error("trajectory: the path has no waypoints")]
    NoWaypoints,
    /// A waypoint has a non-finite coordinate.
    #[error("trajectory: waypoint {index} {value:?} is not finite")]
    Waypoint {
        /// Which waypoint (from 0).
        index: usize,
        /// Its coordinates (m).
        value: [Real; 3],
    },
    /// An option has an invalid value.
    #[error("trajectory: option `{field}` has invalid value {value}")]
    Option {
        /// The option.
        field: &'static str,
        /// The value.
        value: String,
    },
    /// An attitude is not a finite rotation matrix.
    #[error("trajectory: {what} is not a rotation matrix")]
    Rotation {
        /// Which attitude.
        what: String,
    },
    /// [`AttitudePolicy::Best`] got a candidate list count different from the waypoint count.
    #[error("trajectory: {lists} candidate lists for {waypoints} waypoints")]
    CandidateCount {
        /// Lists given.
        lists: usize,
        /// Waypoints given.
        waypoints: usize,
    },
    /// [`FollowOptions::initial_q`] does not fit the model.
    // The cause in the text too, for readers that print only the outer error;
    // chain printers (`message::error_line`) show it once.
    #[error("trajectory: initial configuration: {0}")]
    InitialConfiguration(#[source] crate::model::ConfigurationError),
    /// The path would need more than [`MAX_SAMPLES`] samples.
    #[error("trajectory: the path needs {samples} samples, more than the limit of {limit}; use a larger step")]
    TooManySamples {
        /// Samples needed.
        samples: u128,
        /// [`MAX_SAMPLES`].
        limit: usize,
    },
    /// A waypoint is not in a workspace cube of the map.
    #[error("trajectory: waypoint {index} ({}, {}, {}) m is not in a workspace cube of the map", value[0], value[1], value[2])]
    OutsideMap {
        /// Which waypoint (from 0).
        index: usize,
        /// Its coordinates (m).
        value: [Real; 3],
    },
    /// IK rejected its input (a bug if it happens: inputs are validated first).
    #[error(transparent)]
    Ik(#[from] IkError),
}

/// One accepted sample of the trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectorySample {
    /// Arc length from the first waypoint (m).
    pub s: Real,
    /// Segment the sample lies on (from 0; the first sample is on segment 0).
    pub segment: usize,
    /// Target tool position (m, world frame).
    pub position: Vector3<Real>,
    /// Target tool attitude (`world_from_tool`).
    pub attitude: Rotation3<Real>,
    /// The joint vector (rad / m), one value per free joint of the model.
    pub q: Vec<Real>,
}

impl TrajectorySample {
    /// The attitude as Z-Y-X Euler angles `(alpha, beta, gamma)` (rad), see
    /// [`crate::math::euler_zyx_from_rotation`].
    pub fn euler_zyx(&self) -> (Real, Real, Real) {
        euler_zyx_from_rotation(&self.attitude)
    }
}

/// Whether the path was followed to its end.
#[derive(Debug, Clone, PartialEq)]
pub enum FollowOutcome {
    /// Every sample was accepted.
    Followed,
    /// The arm cannot go on past this point.
    Failed {
        /// Arc length from the first waypoint (m) of the first sample that could not be
        /// accepted.
        s: Real,
        /// Its segment (from 0; waypoint `segment` to `segment + 1`).
        segment: usize,
        /// Its target position (m).
        point: [Real; 3],
        /// Its target attitude (`None` for [`FailureReason::NoAttitude`]).
        attitude: Option<Rotation3<Real>>,
        /// Why.
        reason: FailureReason,
    },
}

/// What [`follow`] produced and measured.
#[derive(Debug, Clone, PartialEq)]
pub struct FollowResult {
    /// The accepted samples in order (up to the failure, if any).
    pub samples: Vec<TrajectorySample>,
    /// Index into `samples` of each waypoint reached, in order.
    pub waypoint_samples: Vec<usize>,
    /// Path length (m) over all waypoints.
    pub length: Real,
    /// Largest FK position error over the samples (m); 0 without samples.
    pub max_position_error: Real,
    /// Largest FK orientation error over the samples (rad); 0 without samples.
    pub max_orientation_error: Real,
    /// Largest change of any joint between consecutive samples (rad or m).
    pub max_joint_jump: Real,
    /// Every sample's `q` is within the joint limits.
    pub within_limits: bool,
    /// Segment traces tried (start configurations × candidate attitudes).
    pub attempts: usize,
    /// The solver that tracked the samples: [`IkMethod::Analytic`] or [`IkMethod::Numeric`].
    pub solver: IkMethod,
    /// Followed, or where and why not.
    pub outcome: FollowOutcome,
    /// With collision checks ([`follow_checked`]): the clearance of the samples and of
    /// the motions between them, measured after tracing; `None` without.
    pub clearance: Option<TrajectoryClearance>,
}

impl FollowResult {
    /// `true` when the whole path was followed.
    pub fn followed(&self) -> bool {
        matches!(self.outcome, FollowOutcome::Followed)
    }
}

impl FollowOptions {
    fn validate(&self, model: &Model) -> Result<(), TrajectoryError> {
        let bad = |field: &'static str, value: String| Err(TrajectoryError::Option { field, value });
        let positive = |v: Real| v > 0.0 && v.is_finite();
        if !positive(self.step) {
            return bad("step", self.step.to_string());
        }
        if !positive(self.max_rotation_step) {
            return bad("max_rotation_step", self.max_rotation_step.to_string());
        }
        if !positive(self.max_joint_jump) {
            return bad("max_joint_jump", self.max_joint_jump.to_string());
        }
        self.ik.validate()?;
        if self.start_restarts == 0 {
            return bad("start_restarts", "0".into());
        }
        if self.start_branches == 0 {
            return bad("start_branches", "0".into());
        }
        if self.max_candidates == 0 {
            return bad("max_candidates", "0".into());
        }
        if let Some(q) = &self.initial_q {
            model
                .check_configuration(q, 0.0)
                .map_err(TrajectoryError::InitialConfiguration)?;
        }
        self.chosen(model)
            .map_err(|e| TrajectoryError::Option {
                field: "method",
                value: format!("analytic ({e})"),
            })
            .map(|_| ())
    }

    /// The solver [`FollowOptions::method`] resolves to on `model` for tracking
    /// ([`crate::ik::choose`]), at the samples' IK tolerances.
    fn chosen<'m>(&self, model: &'m Model) -> Result<Chosen<'m>, SolverUnavailable> {
        crate::ik::choose(model, self.method, &self.ik, SolverUse::Tracking)
    }

    /// The analytic solver that tracks the samples on `model`, if any.
    fn analytic<'m>(&self, model: &'m Model) -> Option<AnalyticIk<'m>> {
        match self.chosen(model) {
            Ok(Chosen::Analytic(a)) => Some(a),
            _ => None,
        }
    }
}

/// The IK mask that tracks a map's task: the pose, the tool z axis (roll free) or the
/// position alone.
pub fn task_mask(task: Task) -> TaskMask {
    match task {
        Task::Pose => TaskMask::Full,
        Task::Axis => TaskMask::Axis,
        Task::Position => TaskMask::Position,
    }
}

/// Follows the polyline `waypoints` (m, world frame) with the tool of `model` (already
/// locked, for a failed arm). See the module docs for the method. Not being able to
/// follow is a result ([`FollowOutcome::Failed`]); `Err` is for bad input.
pub fn follow(
    model: &Model,
    waypoints: &[[Real; 3]],
    attitude: AttitudePolicy,
    options: &FollowOptions,
) -> Result<FollowResult, TrajectoryError> {
    follow_checked(model, waypoints, attitude, options, None)
}

/// [`follow`] with collision checks when `checker` is given (built for the robot as
/// loaded; `model` may be a locked model of it): every sample's configuration is free
/// and the motion from the previous sample is certified free by the swept bound
/// (docs/collision.md); a colliding IK solution is passed over for the next nearest
/// (analytic) or more searches ([`COLLISION_RESTARTS`], numeric). When none is left
/// the failure is [`FailureReason::Collision`]. The result's
/// [`FollowResult::clearance`] reports the trajectory's clearance.
pub fn follow_checked(
    model: &Model,
    waypoints: &[[Real; 3]],
    attitude: AttitudePolicy,
    options: &FollowOptions,
    checker: Option<&crate::collision::Checker>,
) -> Result<FollowResult, TrajectoryError> {
    options.validate(model)?;
    if waypoints.is_empty() {
        return Err(TrajectoryError::NoWaypoints);
    }
    if let Some(index) = waypoints.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(TrajectoryError::Waypoint {
            index,
            value: waypoints[index],
        });
    }
    let candidates = match attitude {
        AttitudePolicy::Fixed(r) => {
            check_rotation(&r, || "the fixed attitude".to_string())?;
            vec![vec![r]; waypoints.len()]
        }
        AttitudePolicy::Best {
            per_waypoint_candidates,
        } => {
            if per_waypoint_candidates.len() != waypoints.len() {
                return Err(TrajectoryError::CandidateCount {
                    lists: per_waypoint_candidates.len(),
                    waypoints: waypoints.len(),
                });
            }
            for (w, list) in per_waypoint_candidates.iter().enumerate() {
                for (c, r) in list.iter().enumerate() {
                    check_rotation(r, || format!("candidate attitude {c} of waypoint {w}"))?;
                }
            }
            per_waypoint_candidates
        }
    };
    let path = path::Polyline::new(waypoints, options)?;
    let runs = job::persistence(&candidates);
    let relaxed = diagnose::relaxed_model(model);
    let mut ik = options.ik.clone();
    ik.random_restarts = 0;
    let job = Job {
        model,
        options,
        ik,
        path,
        candidates,
        runs,
        checker,
    };
    let mut tracer = Tracer::new(model, relaxed.as_ref(), options.analytic(model), options.seed, checker);
    job.run(&mut tracer)
}

fn check_rotation(r: &Rotation3<Real>, what: impl Fn() -> String) -> Result<(), TrajectoryError> {
    let m = r.matrix();
    let orthonormal = (m.transpose() * m - Matrix3::identity()).norm() < ROTATION_TOLERANCE
        && (m.determinant() - 1.0).abs() < ROTATION_TOLERANCE;
    if !m.iter().all(|v| v.is_finite()) || !orthonormal {
        return Err(TrajectoryError::Rotation { what: what() });
    }
    Ok(())
}

/// Per waypoint (m, world frame), the attitudes (`world_from_tool`) `map` reached at the
/// waypoint's cube: the candidates of [`AttitudePolicy::Best`] for a path on that map.
pub fn map_candidates(
    map: &DexterityMap,
    waypoints: &[[Real; 3]],
) -> Result<Vec<Vec<Rotation3<Real>>>, TrajectoryError> {
    waypoints
        .iter()
        .enumerate()
        .map(|(index, p)| {
            let key = map.key_at_point(&Vector3::new(p[0], p[1], p[2]));
            map.reached_rotations(key)
                .ok_or(TrajectoryError::OutsideMap { index, value: *p })
        })
        .collect()
}

impl AttitudePolicy {
    /// [`AttitudePolicy::Best`] with the candidates of [`map_candidates`].
    pub fn best_on_map(map: &DexterityMap, waypoints: &[[Real; 3]]) -> Result<AttitudePolicy, TrajectoryError> {
        Ok(AttitudePolicy::Best {
            per_waypoint_candidates: map_candidates(map, waypoints)?,
        })
    }
}
