//! `view`: one self-contained HTML page with the map, plans and a trajectory.

use super::follow::{map_model, read_plan};
use anyhow::{Context, Result, anyhow, bail};
use dexspace::dexterity::DexterityMap;
use dexspace::dexterity::mapfile;
use dexspace::io::policy::Outputs;
use dexspace::kinematics;
use dexspace::model::{JointKind, LOCK_VALUE_TOLERANCE, Model};
use dexspace::trajectory;
use dexspace::view::{self, ArmTrajectory, PlanPath, ViewerInput};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// A trajectory row's tool position must match FK of its joint values to this (m):
/// `follow` writes both at full precision, so only rounding separates them.
const TOOL_POSITION_TOLERANCE: f64 = 1e-6;

/// Leading columns of a trajectory CSV written by `follow --out` before dexspace 0.3
/// (then one column `qN` per free joint); still read.
const LEGACY_COLUMNS: [&str; 7] = ["s", "x", "y", "z", "alpha", "beta", "gamma"];

#[derive(Debug, clap::Args)]
pub struct ViewCmd {
    /// Dexterity map (.dexmap).
    #[arg(long)]
    map: PathBuf,
    /// A planned path (CSV from `plan --out`, header `x,y,z,D` or `x,y,z`). Repeatable.
    #[arg(long)]
    plan: Vec<PathBuf>,
    /// A trajectory (CSV from `follow --out`: s,t,x,y,z,alpha,beta,gamma, every joint) to draw the arm
    /// along (default: none, no arm).
    #[arg(long)]
    trajectory: Option<PathBuf>,
    /// The robot file, if the map's robot is not built in (default: the map's built-in robot).
    #[arg(long)]
    robot: Option<String>,
    #[command(flatten)]
    xacro: super::args::XacroArgs,
    /// Output page (.html).
    #[arg(long)]
    out: PathBuf,
}

impl ViewCmd {
    pub fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        let inputs = std::iter::once(&self.map).chain(&self.plan).chain(&self.trajectory);
        inputs.for_each(|p| outputs.protect(p));
        super::args::output_path(&self.out, "--out", outputs)?;
        let map = mapfile::load(&self.map)?;
        let plans = self
            .plan
            .iter()
            .map(|p| {
                Ok(PlanPath {
                    name: file_label(p),
                    points: read_plan(p, &map)?,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let trajectory = match &self.trajectory {
            Some(path) => Some(read_trajectory(
                path,
                &map,
                &self.map,
                self.robot.as_deref(),
                outputs,
                &self.xacro,
            )?),
            None => None,
        };
        let title = map_title(&map, &self.map, self.robot.as_deref(), outputs, &self.xacro);
        let input = ViewerInput {
            map: &map,
            title,
            plans,
            trajectory,
        };
        view::write_html(&self.out, &input, outputs)?;
        let bytes = std::fs::metadata(&self.out).map(|m| m.len()).unwrap_or(0);
        outln!(
            "wrote {} ({:.2} MB: {} cubes, {} plans{})",
            self.out.display(),
            bytes as f64 / 1e6,
            map.len(),
            input.plans.len(),
            if input.trajectory.is_some() {
                ", 1 trajectory"
            } else {
                ""
            }
        );
        Ok(ExitCode::SUCCESS)
    }
}

/// `paper-7r, joint 6 locked at 149°` (the failure from the robot when it loads, else
/// from the header).
fn map_title(
    map: &DexterityMap,
    map_path: &Path,
    robot: Option<&str>,
    outputs: &Outputs,
    xacro: &super::args::XacroArgs,
) -> String {
    match map_model(map, map_path, robot, outputs, xacro) {
        Ok(model) => format!("{}, {}", model.name(), dexspace::fault::describe_locks(&model)),
        Err(_) => map.header().robot.clone(),
    }
}

fn file_label(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

/// Reads a `follow --out` CSV and computes the arm's frames at each sample on the
/// map's robot; every row's tool position is checked against FK of its joint values.
fn read_trajectory(
    path: &Path,
    map: &DexterityMap,
    map_path: &Path,
    robot: Option<&str>,
    outputs: &Outputs,
    xacro: &super::args::XacroArgs,
) -> Result<ArmTrajectory> {
    let arm = map_model(map, map_path, robot, outputs, xacro)?;
    let healthy = xacro.load(robot.unwrap_or(&map.header().robot), None, None)?;
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).with_context(|| format!("--trajectory `{file}`: cannot read"))?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or_else(|| anyhow!("trajectory `{file}`: empty file"))?;
    let layout = TrajectoryLayout::of(&arm, header, &file)?;
    let samples = lines
        .map(|(index, line)| layout.sample(&arm, line, index + 1, &file))
        .collect::<Result<Vec<_>>>()?;
    if samples.is_empty() {
        bail!("trajectory `{file}`: no samples after the header");
    }
    Ok(ArmTrajectory::new(&healthy, &arm, &file_label(path), samples)?)
}

/// Where a trajectory CSV keeps what: the current layout (every joint of the robot
/// file) or the legacy one (`s,x,y,z,…,q1,…`, free joints only).
struct TrajectoryLayout {
    is_legacy: bool,
    /// Number of columns.
    columns: usize,
    /// Column of `x`.
    position_at: usize,
    /// Column of the first joint.
    joints_at: usize,
    /// The kind of each joint column.
    kinds: Vec<JointKind>,
}

impl TrajectoryLayout {
    /// The layout `header` announces, which must be one of the two for `arm`.
    fn of(arm: &Model, header: &str, file: &str) -> Result<TrajectoryLayout> {
        let expected = trajectory::export::table_columns(arm);
        let mut legacy: Vec<String> = LEGACY_COLUMNS.iter().map(|c| c.to_string()).collect();
        legacy.extend(arm.joints().iter().map(|j| format!("q{}", j.source_index + 1)));
        let columns: Vec<&str> = header.split(',').map(str::trim).collect();
        let is_legacy = columns == legacy;
        if columns != expected && !is_legacy {
            bail!(
                "trajectory `{file}` line 1: header `{header}` is not `{}` (the map's arm, {})",
                expected.join(","),
                dexspace::fault::describe_locks(arm)
            );
        }
        Ok(if is_legacy {
            TrajectoryLayout {
                is_legacy,
                columns: columns.len(),
                position_at: 1,
                joints_at: LEGACY_COLUMNS.len(),
                kinds: arm.joints().iter().map(|j| j.kind).collect(),
            }
        } else {
            TrajectoryLayout {
                is_legacy,
                columns: columns.len(),
                position_at: 2,
                joints_at: trajectory::export::TABLE_LEADING_COLUMNS.len(),
                kinds: arm.source_joints().iter().map(|j| j.kind).collect(),
            }
        })
    }

    /// Row `n` (1-based line number): `(s, free joint vector)`, its tool position
    /// checked against FK.
    fn sample(&self, arm: &Model, line: &str, n: usize, file: &str) -> Result<(f64, Vec<f64>)> {
        let values = line
            .split(',')
            .map(|f| {
                f.trim().parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                    anyhow!(
                        "trajectory `{file}` line {n}: value `{}` is not a finite number",
                        f.trim()
                    )
                })
            })
            .collect::<Result<Vec<f64>>>()?;
        if values.len() != self.columns {
            bail!(
                "trajectory `{file}` line {n}: {} values, expected {}",
                values.len(),
                self.columns
            );
        }
        let q: Vec<f64> = self
            .kinds
            .iter()
            .zip(&values[self.joints_at..])
            .map(|(kind, v)| match kind {
                JointKind::Revolute => v.to_radians(),
                JointKind::Prismatic => *v,
            })
            .collect();
        let q = if self.is_legacy {
            q
        } else {
            arm.free_configuration(&q, LOCK_VALUE_TOLERANCE)
                .with_context(|| format!("trajectory `{file}` line {n}"))?
        };
        let p = &values[self.position_at..self.position_at + 3];
        let tool = kinematics::tool_pose(arm, &q).translation.vector;
        let gap = ((tool.x - p[0]).powi(2) + (tool.y - p[1]).powi(2) + (tool.z - p[2]).powi(2)).sqrt();
        if gap > TOOL_POSITION_TOLERANCE {
            bail!(
                "trajectory `{file}` line {n}: tool position ({}, {}, {}) m is {gap:.3e} m from FK of its joint values: not a trajectory of this map's arm",
                p[0],
                p[1],
                p[2]
            );
        }
        Ok((values[0], q))
    }
}
