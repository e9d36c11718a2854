//! `follow`: a planned path as a joint-space trajectory of the locked arm, verified by FK.

use super::args::{ChainArgs, named, output_path, parse_numbers, positive, request_error};
use super::collision::CollisionArgs;
use super::follow_collision::{checker_for, clearance_json, clearance_line};
use super::follow_tolerant::Tolerant;
use super::plan::PlannerArgs;
use anyhow::{Context, Result, bail};
use dexspace::dexterity::DexterityMap;
use dexspace::dexterity::mapfile;
use dexspace::formats::{export, plan_csv};
use dexspace::ik::IkMethod;
use dexspace::io::policy::{OutputKind, Outputs, Sink};
use dexspace::math::{Rotation3, euler_zyx_from_rotation};
use dexspace::model::{JointKind, Model};
use dexspace::planner::Snapping;
use dexspace::trajectory::{
    self, AttitudeChoice, FailureReason, FollowOutcome, FollowRequest, FollowResult, JointRateLimits, Timing,
};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub(crate) struct FollowCmd {
    /// Dexterity map (.dexmap). The robot and its locked joints come from its header.
    #[arg(long)]
    map: PathBuf,
    /// Robot file (.toml, .urdf or .xacro) when the map's robot is not built in; it must
    /// be the model the map was built for (default: the map's built-in robot).
    #[arg(long)]
    robot: Option<String>,
    #[command(flatten)]
    chain: ChainArgs,
    /// The path: a CSV written by `dexspace plan --out` (header `x,y,z,D` or `x,y,z`, one
    /// cube centre of the map per row, m) (default: none, plan with --start/--goal).
    #[arg(long, conflicts_with_all = ["start", "goal"])]
    plan: Option<PathBuf>,
    /// Plan from this point `x,y,z` (m) instead of reading a plan (default: none).
    #[arg(long, allow_hyphen_values = true)]
    start: Option<String>,
    /// Goal point `x,y,z` (m) of the plan (default: none).
    #[arg(long, allow_hyphen_values = true)]
    goal: Option<String>,
    /// Planner settings (with --start/--goal), as for `dexspace plan`.
    #[command(flatten)]
    planner: PlannerArgs,
    /// Tool attitude: `alpha,beta,gamma` in degrees (Z-Y-X Euler, R = Rz(alpha)·Ry(beta)·Rx(gamma))
    /// held along the whole path, or `best`: per waypoint, an attitude the map reached there,
    /// changing as little as possible.
    #[arg(long, default_value = "best", allow_hyphen_values = true)]
    attitude: String,
    /// Sample spacing along the path (m).
    #[arg(long, default_value_t = trajectory::DEFAULT_STEP, allow_hyphen_values = true, value_parser = positive("step", "m"))]
    step: f64,
    /// Largest joint change between consecutive samples (deg) [default: 0.2 rad = 11.46°];
    /// for prismatic joints the same value in radians is the limit in metres.
    #[arg(long, allow_hyphen_values = true, value_parser = positive("max_jump", "deg"))]
    max_jump: Option<f64>,
    /// Seed of the IK restarts.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// IK solver of the samples: `auto` (the analytic solver where the locked chain has a
    /// closed form: every solution at each sample, the one nearest the previous sample
    /// kept, so the joint path stays on one branch; numeric elsewhere), `analytic` (also
    /// the 1-D search, slower per sample) or `numeric` (warm-started Levenberg–Marquardt).
    #[arg(long = "ik", value_parser = named::<IkMethod>(), default_value_t = IkMethod::Auto)]
    ik: IkMethod,
    /// Speed limit of every joint (deg/s; for prismatic joints the same value in radians is
    /// the limit in m/s) [default: the robot file's velocity limit per joint, else 60°/s].
    #[arg(long, value_name = "DEG_PER_S", allow_hyphen_values = true, value_parser = positive("max_joint_speed", "deg/s"))]
    max_joint_speed: Option<f64>,
    /// Acceleration limit of every joint (deg/s²; prismatic: the value in radians as m/s²)
    /// [default: the robot file's limit per joint (URDF 1.2), else 180°/s²].
    #[arg(long, value_name = "DEG_PER_S2", allow_hyphen_values = true, value_parser = positive("max_joint_accel", "deg/s²"))]
    max_joint_accel: Option<f64>,
    /// Write the trajectory: `.csv` (columns s,t,x,y,z,alpha,beta,gamma, then every joint of
    /// the robot file by name, locked ones `NAME (locked)`; s, m, deg), `.npy` (the same
    /// columns) or `.json` (a ROS trajectory_msgs/JointTrajectory: rad, m, s) (default: none, not written).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Draw the joint angles (deg) against the arc length s (m) to this PNG (default: none, not drawn).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Print only where and why the arm cannot follow (nothing when it can).
    #[arg(long)]
    quiet: bool,
    /// Fault-tolerant following (pose-task maps): find each joint's tolerant lock range
    /// R_J at the path's goal (the lock values from which the arm, that joint locked,
    /// still reaches the goal pose), follow the path from more starts (other IK branches,
    /// other points of a redundant arm's self-motion), and keep the trajectory whose
    /// joints stay inside R_J most; R_J is drawn as bands on --plot (docs/tolerant-ranges.md).
    #[arg(long)]
    tolerant: bool,
    /// Collision checks of every sample and of the motion between samples (docs/collision.md).
    #[command(flatten)]
    collision: CollisionArgs,
}

/// The robot the map was built for: loaded by name (or `--robot`), the header's locks
/// re-applied, and its fingerprint checked against the header. Its file, if it has
/// one, is protected from `outputs`.
pub(crate) fn map_model(
    map: &DexterityMap,
    map_path: &Path,
    robot: Option<&str>,
    outputs: &Outputs,
    chain: &ChainArgs,
) -> Result<Model> {
    let name = robot.unwrap_or(map.robot());
    if let Some(file) = Model::file_of(name) {
        outputs.protect(file);
    }
    let healthy = chain.load(name).with_context(|| {
        format!(
            "map `{}` was built for robot `{}`{}",
            map_path.display(),
            map.robot(),
            if robot.is_none() {
                "; give its robot file with --robot"
            } else {
                ""
            }
        )
    })?;
    map.model_from(&healthy)
        .with_context(|| format!("map `{}`", map_path.display()))
}

/// Reads a plan CSV and checks every row against the map: the cube centres (m) in order.
pub(crate) fn read_plan(path: &Path, map: &DexterityMap) -> Result<Vec<[f64; 3]>> {
    Ok(plan_csv::read_for_map(path, map)?)
}

impl FollowCmd {
    /// The library request of these arguments (each value checked by its parser).
    fn request(&self) -> FollowRequest {
        FollowRequest {
            step: self.step,
            max_joint_jump: self.max_jump.map(f64::to_radians),
            seed: self.seed,
            ik: self.ik,
        }
    }

    /// The speed and acceleration limits of `model`'s free joints (rad/s, rad/s²).
    fn rate_limits(&self, model: &Model) -> JointRateLimits {
        JointRateLimits::of_model(
            model,
            self.max_joint_speed.map(f64::to_radians),
            self.max_joint_accel.map(f64::to_radians),
        )
    }

    /// The path's waypoints (m): the plan file, or a plan from --start to --goal around
    /// the scene's obstacles; `Err(exit code)` when there is no plan (already printed).
    fn waypoints(&self, map: &DexterityMap) -> Result<std::result::Result<Vec<[f64; 3]>, ExitCode>> {
        Ok(Ok(match (&self.plan, &self.start, &self.goal) {
            (Some(plan), _, _) => read_plan(plan, map)?,
            (None, Some(start), Some(goal)) => {
                let start = parse_numbers::<3>(start, "--start")?;
                let goal = parse_numbers::<3>(goal, "--goal")?;
                let guarded = super::follow_collision::guarded_view(map, &self.collision, false)?;
                let view: &dyn dexspace::planner::DexteritySpace = match &guarded {
                    Some(g) => g,
                    None => map,
                };
                match super::plan::plan_between(
                    view,
                    start,
                    goal,
                    &self.planner.request(),
                    Snapping::Refuse { hint: "" },
                )? {
                    Ok(planned) => planned.plan.points,
                    Err(no) => {
                        let message = no.message;
                        if self.json {
                            outln!(
                                "{}",
                                json!({"followed": false, "outcome": {"status": "no-path", "message": message}})
                            );
                        } else {
                            outln!("{message}");
                        }
                        return Ok(Err(ExitCode::from(1)));
                    }
                }
            }
            _ => bail!("give --plan FILE or both --start and --goal"),
        }))
    }

    pub(crate) fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        outputs.protect(&self.map);
        if let Some(plan) = &self.plan {
            outputs.protect(plan);
        }
        if self.plan.is_none() && (self.start.is_none() || self.goal.is_none()) {
            bail!("give --plan FILE or both --start and --goal");
        }
        let attitude: AttitudeChoice = self.attitude.parse().map_err(request_error)?;
        if self.plan.is_some() && !self.planner.request().is_default() {
            bail!(
                "planner options (--cost, --lambda, --k, --q-in, --search) apply only with --start/--goal, not with --plan"
            );
        }
        if let Some(o) = &self.out {
            output_path(o, "--out", outputs)?;
            trajectory_kind(o)?;
        }
        if let Some(p) = &self.plot {
            output_path(p, "--plot", outputs)?;
        }
        let map = mapfile::load(&self.map)?;
        let model = map_model(&map, &self.map, self.robot.as_deref(), outputs, &self.chain)?;
        let robot = self.robot.as_deref().unwrap_or(map.robot());
        let checker = checker_for(&self.collision, robot, &self.chain)?;
        let options = self
            .request()
            .options_for(&model, map.attitudes().task())
            .map_err(request_error)?;
        let waypoints = match self.waypoints(&map)? {
            Ok(w) => w,
            Err(no) => return Ok(no),
        };
        let policy = attitude
            .policy(&map, &waypoints)
            .with_context(|| format!("map `{}`", self.map.display()))?;
        let limits = self.rate_limits(&model);
        let result = trajectory::follow_checked(&model, &waypoints, policy.clone(), &options, checker.as_ref())?;
        let (result, tolerant) = if self.tolerant {
            let task = map.attitudes().task();
            let default = (&options, result);
            match super::follow_tolerant::choose(&model, task, &waypoints, policy, default, checker.as_ref())? {
                Ok(t) => (t.chosen.tolerant.clone(), Some(t)),
                Err(default) => (default, None),
            }
        } else {
            (result, None)
        };
        let timing = trajectory::time_samples(&model, &result.samples, &limits)?;
        // The trajectory and its figure land together or not at all.
        let (plotted, _) = outputs.staged(|set| -> Result<bool> {
            if let Some(out) = &self.out {
                write_timed_trajectory(out, &model, &result, &timing, set)?;
            }
            Ok(match &self.plot {
                Some(plot) if !result.samples.is_empty() => {
                    let bands = tolerant.as_ref().map(|t| t.bands(&model));
                    plot_joints_with(plot, &model, &result, bands, set)?;
                    true
                }
                _ => false,
            })
        })?;
        self.print(&model, &waypoints, &result, &timing, plotted, tolerant.as_ref())?;
        Ok(if result.followed() {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        })
    }

    fn print(
        &self,
        model: &Model,
        waypoints: &[[f64; 3]],
        result: &FollowResult,
        timing: &Timing,
        plotted: bool,
        tolerant: Option<&Tolerant>,
    ) -> Result<()> {
        if self.json {
            self.print_json(model, waypoints, result, timing, plotted, tolerant);
            return Ok(());
        }
        print_failure(&result.outcome);
        if self.quiet {
            return Ok(());
        }
        self.print_summary(model, waypoints, result, timing)?;
        if let Some(t) = tolerant {
            t.print(model);
        }
        if let Some(o) = &self.out {
            outln!("wrote {}", o.display());
        }
        if let Some(p) = &self.plot {
            if plotted {
                outln!("wrote {}", p.display());
            } else {
                outln!("no samples: {} not drawn", p.display());
            }
        }
        Ok(())
    }

    /// `follow --json`: one JSON object.
    fn print_json(
        &self,
        model: &Model,
        waypoints: &[[f64; 3]],
        result: &FollowResult,
        timing: &Timing,
        plotted: bool,
        tolerant: Option<&Tolerant>,
    ) {
        let full =
            |sample: Option<&dexspace::trajectory::TrajectorySample>| sample.map(|s| model.full_configuration(&s.q));
        let mut summary = json!({
            "robot": model.name(),
            "dof": model.dof(),
            "locks": model.locks().iter().map(|l| json!({"joint": l.number(), "name": l.name(), "kind": l.kind(), "value": l.value()})).collect::<Vec<_>>(),
            "attitude": self.attitude,
            "waypoints": waypoints.len(),
            "length": result.length,
            "step": self.step,
            "samples": result.samples.len(),
            "max_position_error": result.max_position_error,
            "max_orientation_error": result.max_orientation_error,
            "max_joint_jump": result.max_joint_jump,
            "within_limits": result.within_limits,
            "attempts": result.attempts,
            "ik": result.solver,
            "joints": model.source_joints(),
            "q_start": full(result.samples.first()),
            "q_end": full(result.samples.last()),
            "duration": timing.duration(),
            "followed": result.followed(),
            "outcome": outcome_json(&result.outcome),
        });
        if let Some(o) = &self.out {
            summary["out"] = json!(o.display().to_string());
        }
        if plotted && let Some(p) = &self.plot {
            summary["plot"] = json!(p.display().to_string());
        }
        if let Some(t) = tolerant {
            summary["tolerant"] = t.json();
        }
        if let Some(c) = &result.clearance {
            summary["clearance"] = clearance_json(c);
        }
        outln!("{summary}");
    }

    /// What was followed, the FK check and the timing, in text.
    fn print_summary(
        &self,
        model: &Model,
        waypoints: &[[f64; 3]],
        result: &FollowResult,
        timing: &Timing,
    ) -> Result<()> {
        let verb = if result.followed() {
            "followed the path"
        } else {
            "followed up to there"
        };
        outln!(
            "{verb}: {} samples (step {} m) over {} of {} waypoints, path length {:.3} m, attitude {}; {} segment traces ({} IK)",
            result.samples.len(),
            self.step,
            result.waypoint_samples.len(),
            waypoints.len(),
            result.length,
            self.attitude,
            result.attempts,
            result.solver
        );
        outln!(
            "FK check: max position error {:.2e} m, max orientation error {:.2e} rad; max joint jump {:.4} rad ({:.3}°) between samples; {}",
            result.max_position_error,
            result.max_orientation_error,
            result.max_joint_jump,
            result.max_joint_jump.to_degrees(),
            if result.within_limits {
                "every joint within its limits"
            } else {
                "SOME JOINT OUTSIDE ITS LIMITS"
            }
        );
        if let Some(c) = &result.clearance {
            outln!("{}", clearance_line(c));
        }
        if !result.samples.is_empty() {
            let limits = self.rate_limits(model);
            outln!(
                "timed: {:.3} s from the first sample to the last (joint speed and acceleration limits per joint: {} deg/s, {} deg/s²)",
                timing.duration(),
                limits_text(&limits.velocity),
                limits_text(&limits.acceleration)
            );
        }
        Ok(())
    }
}

/// Where and why following stopped (nothing when it did not stop).
fn print_failure(outcome: &FollowOutcome) {
    if let FollowOutcome::Failed {
        s,
        segment,
        point,
        attitude,
        reason,
    } = outcome
    {
        let attitude = attitude.map_or(String::new(), |r| format!(", attitude {}", euler_text(&r)));
        outln!(
            "cannot follow the path: at s = {s:.3} m on segment {segment} (waypoint {segment} -> {}, counted from 0), point ({:.3}, {:.3}, {:.3}) m{attitude}: {reason}",
            segment + 1,
            point[0],
            point[1],
            point[2]
        );
    }
}

fn euler_text(r: &Rotation3<f64>) -> String {
    let (a, b, g) = euler_zyx_from_rotation(r);
    format!(
        "(alpha, beta, gamma) = ({:.2}, {:.2}, {:.2})°",
        a.to_degrees() + 0.0,
        b.to_degrees() + 0.0,
        g.to_degrees() + 0.0
    )
}

pub(crate) fn outcome_json(outcome: &FollowOutcome) -> Value {
    let FollowOutcome::Failed {
        s,
        segment,
        point,
        attitude,
        reason,
    } = outcome
    else {
        return json!({"status": "followed"});
    };
    let mut value = json!({
        "status": "failed",
        "s": s,
        "segment": segment,
        "point": point,
        "attitude_deg": attitude.map(|r| {
            let (a, b, g) = euler_zyx_from_rotation(&r);
            [a.to_degrees() + 0.0, b.to_degrees() + 0.0, g.to_degrees() + 0.0]
        }),
        "message": reason.to_string(),
    });
    let unit = |kind: &JointKind| if *kind == JointKind::Revolute { "rad" } else { "m" };
    value["reason"] = match reason {
        FailureReason::NoAttitude { waypoint } => json!({"kind": "no-attitude", "waypoint": waypoint}),
        FailureReason::Unreachable {
            restarts,
            position_error,
            orientation_error,
        } => json!({
            "kind": "unreachable", "restarts": restarts, "position_error": position_error, "orientation_error": orientation_error
        }),
        FailureReason::JointJump {
            joint,
            name,
            kind,
            jump,
            threshold,
        } => json!({
            "kind": "joint-jump", "joint": joint, "name": name, "jump": jump, "threshold": threshold, "unit": unit(kind)
        }),
        FailureReason::JointLimit {
            joint,
            name,
            kind,
            value,
            lower,
            upper,
        } => json!({
            "kind": "joint-limit", "joint": joint, "name": name, "value": value, "lower": lower, "upper": upper,
            "unit": unit(kind)
        }),
        FailureReason::Collision {
            contact,
            between,
            unproven,
        } => json!({"kind": "collision", "contact": contact, "between_samples": between, "unproven": unproven}),
    };
    value
}

fn joint_value_for_people(kind: JointKind, v: f64) -> f64 {
    match kind {
        JointKind::Revolute => v.to_degrees(),
        JointKind::Prismatic => v,
    }
}

/// `60` when every joint has the same limit, else `60, 60, 90, …` (deg/s or deg/s²).
fn limits_text(values: &[f64]) -> String {
    let shown: Vec<String> = values.iter().map(|v| format!("{:.4}", v.to_degrees())).collect();
    let shown: Vec<String> = shown
        .iter()
        .map(|t| t.trim_end_matches('0').trim_end_matches('.').to_string())
        .collect();
    if shown.windows(2).all(|w| w[0] == w[1]) {
        shown.first().cloned().unwrap_or_default()
    } else {
        shown.join(", ")
    }
}

/// What `--out` writes, by its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum TrajectoryFile {
    /// CSV or `.npy`: the table of [`trajectory::export::table_columns`].
    Table,
    /// A ROS `JointTrajectory` JSON.
    RosJson,
}

pub(crate) fn trajectory_kind(path: &Path) -> Result<TrajectoryFile> {
    match OutputKind::from_path(path) {
        Some(OutputKind::Csv | OutputKind::Npy) => Ok(TrajectoryFile::Table),
        Some(OutputKind::Json) => Ok(TrajectoryFile::RosJson),
        _ => bail!(
            "--out `{}`: unknown trajectory file type: expected a .csv, .npy or .json extension",
            path.display()
        ),
    }
}

/// Writes a trajectory timed with the default limits of `model` (see [`write_timed_trajectory`]).
pub(crate) fn write_trajectory(path: &Path, model: &Model, result: &FollowResult, out: &impl Sink) -> Result<()> {
    let timing = trajectory::time_samples(model, &result.samples, &JointRateLimits::of_model(model, None, None))?;
    write_timed_trajectory(path, model, result, &timing, out)
}

/// Writes a trajectory to `out`: the table (`.csv`, `.npy`) or the ROS
/// `JointTrajectory` (`.json`), every joint of the robot file.
pub(crate) fn write_timed_trajectory(
    path: &Path,
    model: &Model,
    result: &FollowResult,
    timing: &Timing,
    out: &impl Sink,
) -> Result<()> {
    match trajectory_kind(path)? {
        TrajectoryFile::Table => {
            let columns = trajectory::export::table_columns(model);
            let columns: Vec<&str> = columns.iter().map(String::as_str).collect();
            export::write_table(
                path,
                &columns,
                &trajectory::export::table_rows(model, result, timing),
                out,
            )?;
        }
        TrajectoryFile::RosJson => {
            let message = trajectory::export::ros_joint_trajectory(model, result, timing);
            out.write(path, OutputKind::Json, |w| {
                serde_json::to_writer_pretty(&mut *w, &message)?;
                writeln!(w)
            })?;
        }
    }
    Ok(())
}

/// Every joint of the robot file along the path, named as in the file (`6 j6
/// (locked) [deg]`): a locked joint is the flat line at its lock value.
pub(crate) fn plot_joints(path: &Path, model: &Model, result: &FollowResult, out: &impl Sink) -> Result<()> {
    plot_joints_with(path, model, result, None, out)
}

/// [`plot_joints`] with `bands` `(joint of the file from 0, low, high)` shaded (deg or m).
pub(crate) fn plot_joints_with(
    path: &Path,
    model: &Model,
    result: &FollowResult,
    bands: Option<Vec<(usize, f64, f64)>>,
    out: &impl Sink,
) -> Result<()> {
    let full: Vec<Vec<f64>> = result.samples.iter().map(|s| model.full_configuration(&s.q)).collect();
    let series: Vec<(String, Vec<(f64, f64)>)> = model
        .source_joints()
        .iter()
        .enumerate()
        .map(|(k, j)| {
            let unit = if j.kind == JointKind::Revolute { "deg" } else { "m" };
            let points = result
                .samples
                .iter()
                .zip(&full)
                .map(|(s, q)| (s.s, joint_value_for_people(j.kind, q[k])))
                .collect();
            let locked = if j.locked { " (locked)" } else { "" };
            (format!("{} {}{locked} [{unit}]", k + 1, j.name), points)
        })
        .collect();
    let refs: Vec<(&str, &[(f64, f64)])> = series.iter().map(|(l, p)| (l.as_str(), p.as_slice())).collect();
    let title = format!(
        "Joint angles along the path ({}, {})",
        model.name(),
        dexspace::fault::describe_locks(model)
    );
    let ylabel = if model.joints().iter().any(|j| j.kind == JointKind::Prismatic) {
        "joint value [deg; m for prismatic]"
    } else {
        "joint angle [deg]"
    };
    match bands {
        Some(bands) => super::follow_tolerant::series_with_bands(path, &title, "arc length s [m]", &refs, &bands, out),
        None => super::figures::series_figure(path, &title, "arc length s [m]", ylabel, &refs, out),
    }
}
