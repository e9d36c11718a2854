//! `recover`: a joint fails where the arm stands; lock it there, plan over the lazily
//! decided degraded dexterity and follow from the configuration itself.

use super::args::{RobotArgs, named, output_path, parse_attitudes, parse_configuration, parse_numbers, parse_voxel};
use super::args::{positive, request_error};
use super::follow::{outcome_json, plot_joints, trajectory_kind, write_timed_trajectory};
use super::plan::PlannerArgs;
use anyhow::{Context, Result, anyhow, bail};
use dexspace::attitude::AttitudeSet;
use dexspace::grid::VoxelSize;
use dexspace::ik::IkMethod;
use dexspace::io::policy::{Outputs, Sink};
use dexspace::math::{Rotation3, euler_zyx, euler_zyx_from_rotation};
use dexspace::model::Model;
use dexspace::recover::{self, Failure, RecoverError, RecoverRequest, Recovered, Recovery};
use dexspace::trajectory::{self, FollowRequest};
use serde_json::{Value, json};
use std::path::PathBuf;
use std::process::ExitCode;

/// The lazy dexterity space's settings, as `map` spells them.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct LazyArgs {
    /// Cube side l (m) of the degraded dexterity space.
    #[arg(long, default_value = "1", value_parser = parse_voxel, allow_negative_numbers = true)]
    pub(crate) voxel: VoxelSize,
    /// The attitudes tested at each cube centre: `euler:DEG` or `uniform:N` (the pose
    /// task, as for `map`).
    #[arg(long, value_name = "SET", default_value = dexspace::dexterity::DEFAULT_ATTITUDES, value_parser = parse_attitudes)]
    pub(crate) attitudes: AttitudeSet,
    /// Solver deciding each (cube, attitude) pair: `auto` (analytic where the locked
    /// chain decomposes), `analytic` or `numeric` (LM), as for `map`.
    #[arg(long = "ik", value_parser = named::<IkMethod>(), default_value_t = IkMethod::Auto)]
    pub(crate) ik: IkMethod,
    /// Seed of every random draw (numeric pairs, goal checks, the follower's restarts).
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
}

/// The follower's and the timing's settings of a recovery, as `follow` spells them.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct FollowerArgs {
    /// Sample spacing along the path (m).
    #[arg(long, default_value_t = trajectory::DEFAULT_STEP, allow_hyphen_values = true, value_parser = positive("step", "m"))]
    pub(crate) step: f64,
    /// Largest joint change between consecutive samples (deg) [default: 0.2 rad = 11.46°].
    #[arg(long, allow_hyphen_values = true, value_parser = positive("max_jump", "deg"))]
    pub(crate) max_jump: Option<f64>,
    /// Speed limit of every joint (deg/s) [default: the robot file's, else 60°/s].
    #[arg(long, value_name = "DEG_PER_S", allow_hyphen_values = true, value_parser = positive("max_joint_speed", "deg/s"))]
    pub(crate) max_joint_speed: Option<f64>,
    /// Acceleration limit of every joint (deg/s²) [default: the robot file's, else 180°/s²].
    #[arg(long, value_name = "DEG_PER_S2", allow_hyphen_values = true, value_parser = positive("max_joint_accel", "deg/s²"))]
    pub(crate) max_joint_accel: Option<f64>,
}

impl FollowerArgs {
    /// Sets `request`'s follower step and jump and its rate limits (rad, rad/s, rad/s²).
    pub(crate) fn apply(&self, request: &mut RecoverRequest) {
        request.follow.step = self.step;
        request.follow.max_joint_jump = self.max_jump.map(f64::to_radians);
        request.max_joint_speed = self.max_joint_speed.map(f64::to_radians);
        request.max_joint_accel = self.max_joint_accel.map(f64::to_radians);
    }
}

#[derive(Debug, clap::Args)]
pub(crate) struct RecoverCmd {
    #[command(flatten)]
    robot: RobotArgs,
    /// The configuration at the failure: every joint of the robot file (deg; m for
    /// prismatic; a `rad` suffix for radians), or a configuration name such as `initial`
    /// (default: none, then --from and --row).
    #[arg(
        long,
        allow_hyphen_values = true,
        conflicts_with = "from",
        required_unless_present = "from"
    )]
    q: Option<String>,
    /// Read the configuration from a trajectory table as `follow --out traj.csv` writes
    /// it (the joint columns by name), row --row (default: none, then --q).
    #[arg(long, requires = "row")]
    from: Option<PathBuf>,
    /// With --from: the row, counted from 0 after the header (default: none).
    #[arg(long, requires = "from")]
    row: Option<usize>,
    /// The failed joint: a number or a name, as for --lock; it locks at its value in q.
    #[arg(long)]
    fail: String,
    /// Goal position `x,y,z` (m, world frame).
    #[arg(long, allow_hyphen_values = true)]
    goal: String,
    /// Goal attitude `alpha,beta,gamma` (deg, Z-Y-X Euler) [default: the tool's attitude at q].
    #[arg(long, allow_hyphen_values = true)]
    goal_attitude: Option<String>,
    #[command(flatten)]
    lazy: LazyArgs,
    /// Planner settings, as for `dexspace plan`.
    #[command(flatten)]
    planner: PlannerArgs,
    #[command(flatten)]
    follower: FollowerArgs,
    /// Write the trajectory: `.csv` / `.npy` (the table of `follow`) or `.json` (a ROS
    /// JointTrajectory) (default: none, not written).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Draw the joint angles (deg) against the arc length s (m) to this PNG (default: none).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Keep the degraded space's decided cubes in this folder (created if missing), one
    /// entry per locked arm and settings, and reuse them: the same recovery, fewer
    /// cubes decided (docs/recover.md) (default: none, no cache).
    #[arg(long, value_name = "DIR")]
    cache: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// The library request of a recovery's settings.
pub(crate) fn recover_request(lazy: &LazyArgs, planner: &PlannerArgs) -> RecoverRequest {
    RecoverRequest {
        voxel: lazy.voxel,
        attitudes: lazy.attitudes.clone(),
        ik: lazy.ik,
        seed: lazy.seed,
        plan: planner.request(),
        follow: FollowRequest {
            seed: lazy.seed,
            ..FollowRequest::default()
        },
        ..RecoverRequest::default()
    }
}

/// A recovery's bad input as one CLI line: a setting names its flag.
pub(crate) fn recover_error(e: RecoverError) -> anyhow::Error {
    match e {
        RecoverError::Request(r) => request_error(r),
        other => anyhow!(other),
    }
}

/// On stderr: what the map cache did (its warnings, cubes reused and decided).
pub(crate) fn cache_note(cache: &recover::MapCache<'_>) {
    for w in cache.warnings() {
        errln!("warning: {}", dexspace::text::one_line(&w));
    }
    errln!(
        "map cache: {} cubes reused, {} decided",
        cache.reused(),
        cache.decided()
    );
}

impl RecoverCmd {
    /// The configuration at the failure, every joint of the robot file (rad / m).
    fn configuration(&self, model: &Model) -> Result<Vec<f64>> {
        if let Some(text) = &self.q {
            let q = parse_configuration(model, text)?;
            return Ok(model.full_configuration(&q));
        }
        let (Some(path), Some(row)) = (&self.from, self.row) else {
            bail!("give --q Q or --from FILE --row N");
        };
        let full = recover::table_row(path, model, row).with_context(|| format!("--from `{}`", path.display()))?;
        let free = model
            .free_configuration(&full, dexspace::model::LOCK_VALUE_TOLERANCE)
            .with_context(|| format!("--from `{}` --row {row}", path.display()))?;
        model
            .check_configuration(&free, recover::LIMIT_TOLERANCE)
            .with_context(|| format!("--from `{}` --row {row}", path.display()))?;
        Ok(full)
    }

    fn request(&self) -> RecoverRequest {
        let mut request = recover_request(&self.lazy, &self.planner);
        self.follower.apply(&mut request);
        request
    }

    pub(crate) fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        self.robot.protect(outputs);
        if let Some(from) = &self.from {
            outputs.protect(from);
        }
        if let Some(o) = &self.out {
            output_path(o, "--out", outputs)?;
            trajectory_kind(o)?;
        }
        if let Some(p) = &self.plot {
            output_path(p, "--plot", outputs)?;
        }
        let model = self.robot.load()?;
        let q = self.configuration(&model)?;
        let joint = model
            .resolve_joint(&self.fail)
            .with_context(|| format!("--fail `{}`", self.fail))?;
        let goal = parse_numbers::<3>(&self.goal, "--goal")?;
        let goal_attitude = match &self.goal_attitude {
            Some(text) => {
                let [a, b, g] = parse_numbers::<3>(text, "--goal-attitude")?;
                Some(euler_zyx(a.to_radians(), b.to_radians(), g.to_radians()))
            }
            None => None,
        };
        let failure = Failure {
            q,
            joint,
            goal,
            goal_attitude,
        };
        let cache = self
            .cache
            .as_deref()
            .map(|dir| recover::MapCache::open(dir, outputs))
            .transpose()?;
        let recovery =
            recover::recover_cached(&model, &failure, &self.request(), cache.as_ref()).map_err(recover_error)?;
        if let Some(cache) = &cache {
            cache_note(cache);
        }
        let Ok(found) = &recovery.outcome else {
            self.print_no(&recovery);
            return Ok(ExitCode::from(1));
        };
        let failed = &recovery.failed;
        // The trajectory and its figure land together or not at all.
        outputs.staged(|set| -> Result<()> {
            if let Some(out) = &self.out {
                write_timed_trajectory(out, failed, &found.follow, &found.timing, set)?;
            }
            if let Some(plot) = &self.plot {
                plot_joints(plot, failed, &found.follow, set)?;
            }
            Ok(())
        })?;
        if self.json {
            let mut summary = summary_json(&recovery, found);
            if let Some(o) = &self.out {
                summary["out"] = json!(o.display().to_string());
            }
            if let Some(p) = &self.plot {
                summary["plot"] = json!(p.display().to_string());
            }
            outln!("{summary}");
        } else {
            print_recovered(&recovery, found);
            for path in self.out.iter().chain(&self.plot) {
                outln!("wrote {}", path.display());
            }
        }
        Ok(ExitCode::SUCCESS)
    }

    fn print_no(&self, recovery: &Recovery) {
        let Err(no) = &recovery.outcome else { return };
        if self.json {
            let mut value = head_json(recovery);
            value["recovered"] = json!(false);
            value["reason"] = json!(no.kind());
            value["message"] = json!(no.to_string());
            outln!("{value}");
        } else {
            outln!("{}", lock_line(recovery));
            outln!("not recoverable: {no}");
        }
    }
}

fn euler_deg(r: &Rotation3<f64>) -> [f64; 3] {
    let (a, b, g) = euler_zyx_from_rotation(r);
    [a.to_degrees() + 0.0, b.to_degrees() + 0.0, g.to_degrees() + 0.0]
}

fn lock_line(recovery: &Recovery) -> String {
    let (p, r) = &recovery.start;
    let [a, b, g] = euler_deg(r);
    format!(
        "joint {} `{}` locked at {}: the tool at ({:.3}, {:.3}, {:.3}) m, attitude ({a:.2}, {b:.2}, {g:.2})°; {} cubes decided ({} IK)",
        recovery.lock.number(),
        recovery.lock.name(),
        recovery.lock.joint_value(),
        p[0],
        p[1],
        p[2],
        recovery.cubes_decided,
        if recovery.analytic { "analytic" } else { "numeric" },
    )
}

fn print_recovered(recovery: &Recovery, found: &Recovered) {
    outln!("{}", lock_line(recovery));
    let plan = &found.plan;
    outln!(
        "plan: {} cubes, {:.3} m between cube centres, k = {}{}, min D {:.3}, mean D {:.3}",
        plan.keys.len(),
        plan.length,
        found.k.map_or("none".to_string(), |k| k.to_string()),
        if found.auto_k { " (auto)" } else { "" },
        plan.dexterity.iter().copied().fold(f64::INFINITY, f64::min),
        plan.mean_dexterity(),
    );
    let f = &found.follow;
    outln!(
        "recovered: {} samples over {} waypoints, path length {:.3} m; FK check: max position error {:.2e} m, max orientation error {:.2e} rad; max joint jump {:.3}°; timed: {:.3} s",
        f.samples.len(),
        found.waypoints.len(),
        f.length,
        f.max_position_error,
        f.max_orientation_error,
        f.max_joint_jump.to_degrees(),
        found.timing.duration(),
    );
}

/// What every `--json` answer of `recover` starts with.
fn head_json(recovery: &Recovery) -> Value {
    let failed = &recovery.failed;
    json!({
        "robot": failed.name(),
        "failed_joint": {"joint": recovery.lock.number(), "name": recovery.lock.name(), "kind": recovery.lock.kind(), "value": recovery.lock.value()},
        "q": failed.full_configuration(&recovery.q),
        "start": recovery.start.0,
        "start_attitude_deg": euler_deg(&recovery.start.1),
        "goal": recovery.goal.0,
        "goal_attitude_deg": euler_deg(&recovery.goal.1),
        "cubes_decided": recovery.cubes_decided,
        "ik": if recovery.analytic { "analytic" } else { "numeric" },
    })
}

fn summary_json(recovery: &Recovery, found: &Recovered) -> Value {
    let failed = &recovery.failed;
    let f = &found.follow;
    let mut value = head_json(recovery);
    value["recovered"] = json!(true);
    value["plan"] = json!({
        "cubes": found.plan.keys.len(),
        "length": found.plan.length,
        "k": found.k,
        "auto_k": found.auto_k,
        "mean_dexterity": found.plan.mean_dexterity(),
        "expanded": found.plan.expanded,
    });
    value["waypoints"] = json!(found.waypoints.len());
    value["samples"] = json!(f.samples.len());
    value["length"] = json!(f.length);
    value["max_position_error"] = json!(f.max_position_error);
    value["max_orientation_error"] = json!(f.max_orientation_error);
    value["max_joint_jump"] = json!(f.max_joint_jump);
    value["within_limits"] = json!(f.within_limits);
    value["joints"] = json!(failed.source_joints());
    value["q_end"] = json!(f.samples.last().map(|s| failed.full_configuration(&s.q)));
    value["duration"] = json!(found.timing.duration());
    value["outcome"] = outcome_json(&f.outcome);
    value
}
