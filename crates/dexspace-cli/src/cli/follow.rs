//! `follow`: a planned path as a joint-space trajectory of the locked arm, verified by FK.

use super::args::{XacroArgs, output_path, parse_numbers, split_list};
use super::ik::IkMethodArg;
use super::plan::{KArg, PlannerArgs};
use anyhow::{Context, Result, bail};
use dexspace::dexterity::DexterityMap;
use dexspace::dexterity::mapfile;
use dexspace::formats::{export, plan_csv};
use dexspace::ik::TaskMask;
use dexspace::io::policy::{self, OutputKind};
use dexspace::math::{Rotation3, euler_zyx, euler_zyx_from_rotation};
use dexspace::model::{JointKind, Model};
use dexspace::trajectory::{
    self, AttitudePolicy, FailureReason, FollowOptions, FollowOutcome, FollowResult, JointRateLimits, Timing,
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
    xacro: XacroArgs,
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
    #[arg(long, default_value_t = trajectory::DEFAULT_STEP, allow_hyphen_values = true)]
    step: f64,
    /// Largest joint change between consecutive samples (deg) [default: 0.2 rad = 11.46°];
    /// for prismatic joints the same value in radians is the limit in metres.
    #[arg(long, allow_hyphen_values = true)]
    max_jump: Option<f64>,
    /// Seed of the IK restarts.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// IK solver of the samples: `auto` (the analytic solver where the locked chain has a
    /// closed form: every solution at each sample, the one nearest the previous sample
    /// kept, so the joint path stays on one branch; numeric elsewhere), `analytic` (also
    /// the 1-D search, slower per sample) or `numeric` (warm-started Levenberg–Marquardt).
    #[arg(long = "ik", value_enum, default_value_t = IkMethodArg::Auto)]
    ik: IkMethodArg,
    /// Speed limit of every joint (deg/s; for prismatic joints the same value in radians is
    /// the limit in m/s) [default: the robot file's velocity limit per joint, else 60°/s].
    #[arg(long, value_name = "DEG_PER_S", allow_hyphen_values = true)]
    max_joint_speed: Option<f64>,
    /// Acceleration limit of every joint (deg/s²; prismatic: the value in radians as m/s²)
    /// [default: the robot file's limit per joint (URDF 1.2), else 180°/s²].
    #[arg(long, value_name = "DEG_PER_S2", allow_hyphen_values = true)]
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
}

/// The attitude option, parsed.
enum AttitudeArg {
    Best,
    Fixed([f64; 3]),
}

fn parse_attitude(text: &str) -> Result<AttitudeArg> {
    if text.trim().eq_ignore_ascii_case("best") {
        return Ok(AttitudeArg::Best);
    }
    let items = split_list(text);
    if items.len() != 3 {
        bail!("--attitude `{text}`: expected `best` or three angles alpha,beta,gamma in degrees");
    }
    Ok(AttitudeArg::Fixed(parse_numbers::<3>(text, "--attitude")?))
}

/// The robot the map was built for: loaded by name (or `--robot`), the header's locks
/// re-applied, and its fingerprint checked against the header.
pub(crate) fn map_model(map: &DexterityMap, map_path: &Path, robot: Option<&str>, xacro: &XacroArgs) -> Result<Model> {
    let name = robot.unwrap_or(map.robot());
    let healthy = xacro.load(name, None, None).with_context(|| {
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
    fn options(&self) -> Result<FollowOptions> {
        if !(self.step > 0.0 && self.step.is_finite()) {
            bail!("--step {}: must be a finite length > 0 (m)", self.step);
        }
        let mut options = FollowOptions {
            step: self.step,
            seed: self.seed,
            method: self.ik.into(),
            ..FollowOptions::default()
        };
        if let Some(jump) = self.max_jump {
            if !(jump > 0.0 && jump.is_finite()) {
                bail!("--max-jump {jump}: must be a finite value > 0 (deg)");
            }
            options.max_joint_jump = jump.to_radians();
        }
        Ok(options)
    }

    /// The speed and acceleration limits of `model`'s free joints (rad/s, rad/s²).
    fn rate_limits(&self, model: &Model) -> Result<JointRateLimits> {
        for (flag, v) in [
            ("--max-joint-speed", self.max_joint_speed),
            ("--max-joint-accel", self.max_joint_accel),
        ] {
            if let Some(v) = v
                && !(v > 0.0 && v.is_finite())
            {
                bail!("{flag} {v}: must be a finite value > 0");
            }
        }
        Ok(JointRateLimits::of_model(
            model,
            self.max_joint_speed.map(f64::to_radians),
            self.max_joint_accel.map(f64::to_radians),
        ))
    }

    /// The map's task, the one tracked (the axis task leaves the roll free), checked
    /// against `--ik analytic`.
    fn tracked_task(&self, map: &DexterityMap, model: &Model) -> Result<TaskMask> {
        let mask = trajectory::task_mask(map.attitudes().task());
        if self.ik == IkMethodArg::Analytic {
            if mask != TaskMask::Full {
                bail!(
                    "follow --ik analytic: map `{}` is of the {} task, which follow tracks by LM; use --ik auto or --ik numeric",
                    self.map.display(),
                    map.attitudes().task().name()
                );
            }
            if dexspace::ik::analytic::AnalyticIk::new(model).is_none() {
                bail!("{}", super::ik::analytic_unavailable(model, None));
            }
        }
        Ok(mask)
    }

    pub(crate) fn run(self) -> Result<ExitCode> {
        if self.plan.is_none() && (self.start.is_none() || self.goal.is_none()) {
            bail!("give --plan FILE or both --start and --goal");
        }
        let attitude = parse_attitude(&self.attitude)?;
        let mut options = self.options()?;
        if self.plan.is_some() && !self.planner.is_default() {
            bail!(
                "planner options (--cost, --lambda, --k, --q-in, --search) apply only with --start/--goal, not with --plan"
            );
        }
        if let Some(o) = &self.out {
            output_path(o, "--out")?;
            trajectory_kind(o)?;
        }
        if let Some(p) = &self.plot {
            output_path(p, "--plot")?;
        }
        let map = mapfile::load(&self.map)?;
        let model = map_model(&map, &self.map, self.robot.as_deref(), &self.xacro)?;
        options.ik.mask = self.tracked_task(&map, &model)?;
        let waypoints = match (&self.plan, &self.start, &self.goal) {
            (Some(plan), _, _) => read_plan(plan, &map)?,
            (None, Some(start), Some(goal)) => {
                let start = parse_numbers::<3>(start, "--start")?;
                let goal = parse_numbers::<3>(goal, "--goal")?;
                match super::plan::plan_between(&map, start, goal, &self.planner, KArg::Auto, None)? {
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
                        return Ok(ExitCode::from(1));
                    }
                }
            }
            _ => bail!("give --plan FILE or both --start and --goal"),
        };
        let policy = match attitude {
            AttitudeArg::Fixed([a, b, g]) => {
                AttitudePolicy::Fixed(euler_zyx(a.to_radians(), b.to_radians(), g.to_radians()))
            }
            AttitudeArg::Best => AttitudePolicy::best_on_map(&map, &waypoints)
                .with_context(|| format!("map `{}`", self.map.display()))?,
        };
        let limits = self.rate_limits(&model)?;
        let result = trajectory::follow(&model, &waypoints, policy, &options)?;
        let timing = trajectory::time_samples(&model, &result.samples, &limits)?;
        // The trajectory and its figure land together or not at all.
        let (plotted, _) = dexspace::io::policy::staged(|| -> Result<bool> {
            if let Some(out) = &self.out {
                write_timed_trajectory(out, &model, &result, &timing)?;
            }
            Ok(match &self.plot {
                Some(plot) if !result.samples.is_empty() => {
                    plot_joints(plot, &model, &result)?;
                    true
                }
                _ => false,
            })
        })?;
        self.print(&model, &waypoints, &result, &timing, plotted)?;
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
    ) -> Result<()> {
        if self.json {
            self.print_json(model, waypoints, result, timing, plotted);
            return Ok(());
        }
        print_failure(&result.outcome);
        if self.quiet {
            return Ok(());
        }
        self.print_summary(model, waypoints, result, timing)?;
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
    fn print_json(&self, model: &Model, waypoints: &[[f64; 3]], result: &FollowResult, timing: &Timing, plotted: bool) {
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
        if !result.samples.is_empty() {
            let limits = self.rate_limits(model)?;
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

fn outcome_json(outcome: &FollowOutcome) -> Value {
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
enum TrajectoryFile {
    /// CSV or `.npy`: the table of [`trajectory::export::table_columns`].
    Table,
    /// A ROS `JointTrajectory` JSON.
    RosJson,
}

fn trajectory_kind(path: &Path) -> Result<TrajectoryFile> {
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
pub(crate) fn write_trajectory(path: &Path, model: &Model, result: &FollowResult) -> Result<()> {
    let timing = trajectory::time_samples(model, &result.samples, &JointRateLimits::of_model(model, None, None))?;
    write_timed_trajectory(path, model, result, &timing)
}

/// Writes a trajectory by the output policy: the table (`.csv`, `.npy`) or the ROS
/// `JointTrajectory` (`.json`), every joint of the robot file.
pub(crate) fn write_timed_trajectory(path: &Path, model: &Model, result: &FollowResult, timing: &Timing) -> Result<()> {
    match trajectory_kind(path)? {
        TrajectoryFile::Table => {
            let columns = trajectory::export::table_columns(model);
            let columns: Vec<&str> = columns.iter().map(String::as_str).collect();
            export::write_table(path, &columns, &trajectory::export::table_rows(model, result, timing))?;
        }
        TrajectoryFile::RosJson => {
            let message = trajectory::export::ros_joint_trajectory(model, result, timing);
            policy::write(path, OutputKind::Json, |w| {
                serde_json::to_writer_pretty(&mut *w, &message)?;
                writeln!(w)
            })?;
        }
    }
    Ok(())
}

/// Every joint of the robot file along the path, named as in the file (`6 j6
/// (locked) [deg]`): a locked joint is the flat line at its lock value.
pub(crate) fn plot_joints(path: &Path, model: &Model, result: &FollowResult) -> Result<()> {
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
    super::figures::series_figure(path, &title, "arc length s [m]", ylabel, &refs)
}
