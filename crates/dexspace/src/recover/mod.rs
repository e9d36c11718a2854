//! Recovering from a joint failure where the arm stands (docs/recover.md).
//!
//! A joint locks at the value it has at the instant it fails. [`recover`] takes the
//! arm's configuration `q` at that instant (every joint of the robot file, rad / m),
//! the failed joint `J` and the goal pose, and:
//!
//! 1. locks `J` at `q[J]` ([`crate::fault::lock`]);
//! 2. checks the goal independently of any grid: the goal pose by IK of the locked arm
//!    (every analytic solution, or LM with [`GOAL_RESTARTS`] restarts), and, when that
//!    fails, the goal position with the attitude free — telling "outside the degraded
//!    workspace" from "the goal attitude is unreachable";
//! 3. plans from the tool's current position to the goal over a [`LazySpace`]: the
//!    degraded dexterity decided per cube on first use, so the search pays only for the
//!    cubes it looks at (with `k auto`, the paper's k = 0.25 is tried first by A*, and
//!    only when it cannot connect start and goal does the widest-path search run);
//! 4. follows the path in joint space from `q` itself ([`FollowOptions::exact_start`]):
//!    the waypoints are the tool's position, the centres of the cubes between and the
//!    goal; the attitudes are the tool's current one at the start, at each cube between
//!    one the lazy space reached at its centre (nearest to the last), and the goal's at
//!    the end; then times it under the joint rate limits. With
//!    [`RecoverRequest::checker`] every sample and the motion between samples must be
//!    collision-free ([`trajectory::follow_checked`]); `q` itself in collision is a
//!    [`NotRecoverable::CannotFollow`] at s = 0.
//!
//! The first sample is `q` exactly and `J` holds its value throughout (it is not a joint
//! of the locked model). A recovery that cannot be made is a [`NotRecoverable`] result,
//! not an error; errors are bad input.

mod cache;
mod lazy;
mod request;
mod table;
mod tolerance;

pub use cache::MapCache;
pub use lazy::{LazyError, LazySpace, MAX_LAZY_CUBES, NUMERIC_RESTARTS, reach_box};
pub use request::RecoverRequest;
pub use table::{MAX_TABLE_COLUMNS, MAX_TABLE_ROWS, TrajectoryTable, parse_table_row, table_row};
pub use tolerance::{
    BLOCK_CELLS, CELL_COLUMNS, DEFAULT_INSTANTS, JointTolerance, MAX_RECOVERIES, ScanStore, Tolerance, ToleranceCell,
    ToleranceEstimate, ToleranceRequest, ToleranceSummary, ToleranceTask, WORST_LISTED, tolerance,
};

use crate::dexterity::MapSettings;
use crate::fault;
use crate::ik::{self, Chosen, IkOptions, IkSolver, SolverUse, TaskMask};
use crate::kinematics::tool_pose;
use crate::math::{Real, Rotation3, Vector3, pose};
use crate::model::{ConfigurationError, JointRefError, LockError, LockedJoint, Model};
use crate::planner::{
    self, DEFAULT_K, DexteritySpace, NoPlan, ObstacleBlocked, Plan, PlanError, SearchResult, Snapping, Threshold,
    plan_between, point_text,
};
use crate::request::RequestError;
use crate::trajectory::{self, AttitudePolicy, FailureReason, FollowOutcome, FollowResult, Timing, TrajectoryError};

/// LM restarts of the goal checks where no analytic solver decides the goal pose, and of
/// the position check (attitude free) always: an unreachable goal costs about 0.5 ms.
pub const GOAL_RESTARTS: usize = 64;
/// How far (rad or m) a value of `q` may lie outside its limits and count as on them:
/// degrees written to a table and read back differ from the radians by rounding.
pub const LIMIT_TOLERANCE: Real = 1e-9;
/// Salt of the goal checks' random stream.
const GOAL_SALT: u64 = 0x676f_616c;

/// Bad input to [`recover`] (exit 2 in the CLI).
#[derive(Debug, thiserror::Error)]
pub enum RecoverError {
    /// `q` has the wrong length, a non-finite value or a value outside the limits.
    #[error("q: {0}")]
    Configuration(#[from] ConfigurationError),
    /// The failed joint does not resolve to a free joint.
    #[error("fail: {0}")]
    Joint(#[from] JointRefError),
    /// The lock cannot be applied.
    #[error("fail: {0}")]
    Lock(#[from] LockError),
    /// A setting is out of range.
    #[error("{}", .0.cli_line())]
    Request(RequestError),
    /// The goal is not finite.
    #[error("goal {0:?}: not finite")]
    Goal([Real; 3]),
    /// The lazy space cannot be made.
    #[error(transparent)]
    Space(#[from] LazyError),
    /// The planner refused its input.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The follower refused its input.
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    /// The tolerant lock ranges' scan refused its input.
    #[error(transparent)]
    LockScan(#[from] crate::ik::lock_range::LockScanError),
    /// A trajectory table cannot be read.
    #[error("{0}")]
    Input(String),
    /// A checkpoint folder cannot be used (`tolerance --checkpoint`).
    #[error(transparent)]
    Checkpoint(crate::dexterity::checkpoint::CheckpointError),
    /// A trajectory table has no column for a joint, or a bad cell.
    #[error("trajectory table `{path}`: {message}")]
    Table {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The row asked for is not in the table.
    #[error("row {row}: trajectory table `{path}` has {rows} data rows (0 to {})", .rows.saturating_sub(1))]
    Row {
        /// The row asked for (from 0).
        row: usize,
        /// Data rows of the table.
        rows: usize,
        /// The file.
        path: String,
    },
}

impl From<crate::io::IoError> for RecoverError {
    fn from(e: crate::io::IoError) -> RecoverError {
        RecoverError::Input(e.to_string())
    }
}

/// Where the arm stands when joint `joint` fails, and where it must go.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// Every joint of the robot file (rad / m, file order); locked joints of the model
    /// at their lock values.
    pub q: Vec<Real>,
    /// The failed joint: an index into the model's free joints ([`Model::resolve_joint`]).
    pub joint: usize,
    /// The goal position (m, world frame).
    pub goal: [Real; 3],
    /// The goal attitude (`world_from_tool`); `None`: the tool's attitude at `q`.
    pub goal_attitude: Option<Rotation3<Real>>,
}

/// Why a recovery cannot be made (exit 1 in the CLI).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NotRecoverable {
    /// The locked arm cannot put its tool at the goal with any attitude.
    #[error("the goal {} is outside the degraded workspace: no attitude reaches it ({restarts} IK restarts)", point_text(*goal))]
    GoalOutsideWorkspace {
        /// The goal (m).
        goal: [Real; 3],
        /// Restarts of the position check.
        restarts: usize,
    },
    /// The goal position is reachable, the goal attitude there is not.
    #[error("the goal attitude is unreachable at {} by the locked arm (its position is reachable)", point_text(*goal))]
    GoalAttitudeUnreachable {
        /// The goal (m).
        goal: [Real; 3],
    },
    /// No path above the threshold (or none at all) between start and goal.
    #[error("{}", .0.message)]
    NoPath(NoPlan),
    /// The locked arm cannot follow the path from `q`.
    #[error("{} at s = {s:.3} m, point {}: {reason}", if *.leaves { "the arm cannot follow the path" } else { "the arm cannot leave q" }, point_text(*point))]
    CannotFollow {
        /// Whether any sample after `q` was accepted.
        leaves: bool,
        /// Arc length (m) of the first sample refused.
        s: Real,
        /// Its point (m).
        point: [Real; 3],
        /// Why.
        reason: FailureReason,
    },
}

impl NotRecoverable {
    /// Every [`NotRecoverable::kind`] (a tolerance checkpoint reads its cells' reasons back by it).
    pub const KINDS: [&'static str; 5] = [
        "goal-outside-workspace",
        "goal-attitude-unreachable",
        "no-path",
        "cannot-leave-q",
        "cannot-follow",
    ];

    /// The reason's short name, as JSON and tests spell it.
    pub fn kind(&self) -> &'static str {
        match self {
            NotRecoverable::GoalOutsideWorkspace { .. } => "goal-outside-workspace",
            NotRecoverable::GoalAttitudeUnreachable { .. } => "goal-attitude-unreachable",
            NotRecoverable::NoPath(_) => "no-path",
            NotRecoverable::CannotFollow { leaves: false, .. } => "cannot-leave-q",
            NotRecoverable::CannotFollow { leaves: true, .. } => "cannot-follow",
        }
    }
}

/// A recovered trajectory.
#[derive(Debug, Clone)]
pub struct Recovered {
    /// The cube path (start cube: the tool's; goal cube: the goal's).
    pub plan: Plan,
    /// The threshold the plan was found with (`None` for the plain cost).
    pub k: Option<Real>,
    /// Whether k came from `auto`.
    pub auto_k: bool,
    /// The waypoints followed (m): the tool's position, the cube centres between, the goal.
    pub waypoints: Vec<[Real; 3]>,
    /// The joint-space trajectory of the locked arm (free joints), from `q` itself.
    pub follow: FollowResult,
    /// Its timing under the rate limits.
    pub timing: Timing,
}

/// What [`recover`] decided.
#[derive(Debug, Clone)]
pub struct Recovery {
    /// The locked arm.
    pub failed: Model,
    /// The lock of the failed joint (at its value in `q`).
    pub lock: LockedJoint,
    /// `q` on the locked arm's free joints.
    pub q: Vec<Real>,
    /// The tool's position at `q` (m) and its attitude.
    pub start: ([Real; 3], Rotation3<Real>),
    /// The goal position (m) and attitude.
    pub goal: ([Real; 3], Rotation3<Real>),
    /// Cubes the lazy space decided (what the speed comes from).
    pub cubes_decided: usize,
    /// Whether the lazy space decided its pairs analytically.
    pub analytic: bool,
    /// The trajectory, or why there is none.
    pub outcome: Result<Recovered, NotRecoverable>,
}

impl Recovery {
    /// Whether a trajectory was found.
    pub fn recovered(&self) -> bool {
        self.outcome.is_ok()
    }
}

/// Locks the failed joint where it stands and recovers from there to the goal (see the
/// module docs). `model` is the arm before this failure (it may have other locked joints).
pub fn recover(model: &Model, failure: &Failure, request: &RecoverRequest) -> Result<Recovery, RecoverError> {
    recover_cached(model, failure, request, None)
}

/// [`recover`] with the degraded space's cubes taken from, and added to, `cache`
/// ([`MapCache`]): the same recovery, fewer cubes decided.
pub fn recover_cached(
    model: &Model,
    failure: &Failure,
    request: &RecoverRequest,
    cache: Option<&MapCache<'_>>,
) -> Result<Recovery, RecoverError> {
    let mut q = model.free_configuration(&failure.q, crate::model::LOCK_VALUE_TOLERANCE)?;
    model.check_configuration(&q, LIMIT_TOLERANCE)?;
    // Within the tolerance a value is on its limit (a table's degrees round-trip).
    for (v, j) in q.iter_mut().zip(model.joints()) {
        *v = v.clamp(j.limits.lower, j.limits.upper);
    }
    if !failure.goal.iter().all(|v| v.is_finite()) {
        return Err(RecoverError::Goal(failure.goal));
    }
    let joint = model.joints().get(failure.joint).ok_or(LockError::NoSuchJoint {
        index: failure.joint,
        dof: model.dof(),
    })?;
    let lock = LockedJoint::new(model, joint.source_index, q[failure.joint])?;
    let failed = fault::lock(model, std::slice::from_ref(&lock))?;
    let q: Vec<Real> = q
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != failure.joint)
        .map(|(_, v)| *v)
        .collect();
    let options = request.check(&failed).map_err(RecoverError::Request)?;
    let at = tool_pose(&failed, &q);
    let p0 = at.translation.vector;
    let start = ([p0.x, p0.y, p0.z], at.rotation);
    let goal = (failure.goal, failure.goal_attitude.unwrap_or(at.rotation));
    let mut space = LazySpace::new(&failed, request.voxel, &request.attitudes, request.ik, &q, request.seed)?;
    if let Some(cache) = cache {
        cache.load(&mut space);
    }
    let outcome = match check_goal(&failed, &q, goal, request.seed)? {
        Some(no) => Err(no),
        None => {
            space.keep(request.voxel.key_at_point(&p0));
            space.keep(request.voxel.key_at_point(&Vector3::from(goal.0)));
            let trip = Trip {
                failed: &failed,
                q: &q,
                start,
                goal,
            };
            trip.run(&space, request, options)?
        }
    };
    let (cubes_decided, analytic) = (space.decided(), space.analytic());
    if let Some(cache) = cache {
        cache.store(&space, cubes_decided);
    }
    drop(space);
    Ok(Recovery {
        cubes_decided,
        analytic,
        failed,
        lock,
        q,
        start,
        goal,
        outcome,
    })
}

/// What a recovery plans and follows: the locked arm, where it stands, where it goes.
struct Trip<'a> {
    failed: &'a Model,
    q: &'a [Real],
    start: ([Real; 3], Rotation3<Real>),
    goal: ([Real; 3], Rotation3<Real>),
}

impl Trip<'_> {
    /// Plans over `space`, follows from `q` with `options`, times the samples.
    fn run(
        &self,
        space: &LazySpace<'_>,
        request: &RecoverRequest,
        mut options: trajectory::FollowOptions,
    ) -> Result<Result<Recovered, NotRecoverable>, RecoverError> {
        // The plan avoids the scene's obstacles as `plan --scene` does, each cube
        // decided as the search reaches it (the space is lazy).
        let scene = request
            .checker
            .as_deref()
            .filter(|c| c.mode().checks_scene())
            .map(|c| c.scene());
        let guarded = scene.map(|scene| ObstacleBlocked::on_demand(space, scene));
        let view: &dyn DexteritySpace = match &guarded {
            Some(g) => g,
            None => space,
        };
        let (plan, k, auto_k) = match plan_lazily(view, self.start.0, self.goal.0, request)? {
            Ok(found) => found,
            Err(no) => return Ok(Err(NotRecoverable::NoPath(no))),
        };
        let (waypoints, candidates) = route(space, &plan, self.start, self.goal);
        options.initial_q = Some(self.q.to_vec());
        options.exact_start = true;
        let policy = AttitudePolicy::Best {
            per_waypoint_candidates: candidates,
        };
        let checker = request.checker.as_deref();
        let follow = trajectory::follow_checked(self.failed, &waypoints, policy, &options, checker)?;
        if let FollowOutcome::Failed { s, point, reason, .. } = &follow.outcome {
            return Ok(Err(NotRecoverable::CannotFollow {
                leaves: follow.samples.len() > 1,
                s: *s,
                point: *point,
                reason: reason.clone(),
            }));
        }
        let timing = trajectory::time_samples(self.failed, &follow.samples, &request.rate_limits(self.failed))?;
        Ok(Ok(Recovered {
            plan,
            k,
            auto_k,
            waypoints,
            follow,
            timing,
        }))
    }
}

/// `None` when the locked arm reaches the goal pose; else why not: the position with
/// no attitude at all, or only the attitude.
fn check_goal(
    failed: &Model,
    q: &[Real],
    goal: ([Real; 3], Rotation3<Real>),
    seed: u64,
) -> Result<Option<NotRecoverable>, RecoverError> {
    let target = pose(Vector3::from(goal.0), goal.1);
    let options = IkOptions {
        random_restarts: GOAL_RESTARTS,
        mask: TaskMask::Full,
        ..MapSettings::default_ik()
    };
    let mut solver = IkSolver::new(failed);
    let reached = match ik::choose(failed, ik::IkMethod::Auto, &options, SolverUse::Queries) {
        Ok(Chosen::Analytic(a)) => a.reachable(&target),
        _ => {
            solver
                .solve_seeded(&target, &[q], &options, seed ^ GOAL_SALT)
                .map_err(TrajectoryError::from)?
                .converged
        }
    };
    if reached {
        return Ok(None);
    }
    let position = IkOptions {
        mask: TaskMask::Position,
        ..options
    };
    let placed = solver
        .solve_seeded(&target, &[q], &position, seed ^ GOAL_SALT)
        .map_err(TrajectoryError::from)?
        .converged;
    Ok(Some(if placed {
        NotRecoverable::GoalAttitudeUnreachable { goal: goal.0 }
    } else {
        NotRecoverable::GoalOutsideWorkspace {
            goal: goal.0,
            restarts: GOAL_RESTARTS,
        }
    }))
}

/// A plan found: the path, its k and whether k was `auto`.
type Found = (Plan, Option<Real>, bool);

/// Plans over the lazy space (with the scene's obstacles blocked, if any). With `k auto` under reading A, A* with the paper's k
/// first: when it connects start and goal it is `auto`'s answer too (auto is
/// min(widest, 0.25)), found without the widest-path search over every reachable cube.
fn plan_lazily(
    space: &dyn DexteritySpace,
    start: [Real; 3],
    goal: [Real; 3],
    request: &RecoverRequest,
) -> Result<Result<Found, NoPlan>, RecoverError> {
    let auto = matches!(request.plan.k, None | Some(Threshold::Auto));
    if auto && request.plan.cost == planner::CostKind::PaperA {
        let options = request
            .plan
            .options_with_k(DEFAULT_K)
            .map_err(|e| RecoverError::Plan(e.into()))?;
        let voxel = space.voxel();
        let (s, g) = (
            voxel.key_at_point(&Vector3::from(start)),
            voxel.key_at_point(&Vector3::from(goal)),
        );
        if let SearchResult::Found(plan) = planner::plan(space, s, g, &options)? {
            return Ok(Ok((plan, Some(DEFAULT_K), true)));
        }
    }
    Ok(
        plan_between(space, start, goal, &request.plan, Snapping::Refuse { hint: "" })?
            .map(|p| (p.plan, p.options.cost.k(), p.auto_k)),
    )
}

/// The waypoints and their candidate attitudes: the tool's position and attitude, the
/// centres of the cubes between with the attitudes the lazy space reached there, the
/// goal and its attitude.
fn route(
    space: &LazySpace<'_>,
    plan: &Plan,
    start: ([Real; 3], Rotation3<Real>),
    goal: ([Real; 3], Rotation3<Real>),
) -> (Vec<[Real; 3]>, Vec<Vec<Rotation3<Real>>>) {
    let mut waypoints = vec![start.0];
    let mut candidates = vec![vec![start.1]];
    let between = plan.keys.len().saturating_sub(1);
    for (key, point) in plan.keys.iter().zip(&plan.points).take(between).skip(1) {
        waypoints.push(*point);
        candidates.push(space.reached_rotations(*key).unwrap_or_default());
    }
    waypoints.push(goal.0);
    candidates.push(vec![goal.1]);
    (waypoints, candidates)
}
