//! `export --format mcap`: the map, plans and a trajectory as ROS 2 messages in one
//! MCAP file (`dexspace::formats::mcap`; topics and frame in docs/ros.md).

use super::args::ChainArgs;
use super::figures::ColourRange;
use super::follow::{map_model, read_plan};
use super::trajectory_csv::{self, TrajectoryRow};
use anyhow::{Result, bail};
use dexspace::dexterity::DexterityMap;
use dexspace::formats::mcap::{self, McapInput, McapPlan};
use dexspace::io::policy::Outputs;
use dexspace::model::Model;
use dexspace::trajectory::export::{JointTrajectory, JointTrajectoryPoint, RosHeader, RosTime};
use std::path::{Path, PathBuf};

/// The options only `--format mcap` reads.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct McapArgs {
    /// --format mcap: a planned path (CSV from `plan --out`), drawn as a LINE_STRIP
    /// marker on /dexspace/plans. Repeatable.
    #[arg(long)]
    plan: Vec<PathBuf>,
    /// --format mcap: a trajectory (CSV from `follow --out`), as sensor_msgs/JointState
    /// on /joint_states at each row's t and one trajectory_msgs/JointTrajectory
    /// (default: none).
    #[arg(long)]
    trajectory: Option<PathBuf>,
    /// --format mcap: the robot file, if the map's robot is not built in (default: the
    /// map's robot).
    #[arg(long)]
    robot: Option<String>,
    #[command(flatten)]
    chain: ChainArgs,
    /// --format mcap: the markers' frame_id [default: the URDF chain's base link; `world`
    /// for a DH robot, the frame its [base] is given in].
    #[arg(long = "frame-id", value_name = "FRAME")]
    frame_id: Option<String>,
    /// --format mcap: the colour range of D, named in the map marker's namespace: `fixed`
    /// 0–1 (the viewer's, files compare) or `fit`, the map's smallest to largest D
    /// [default: fixed].
    #[arg(long = "colour-range", value_enum)]
    colour_range: Option<ColourRange>,
}

impl McapArgs {
    /// The first option given that only `--format mcap` reads, if any.
    pub(crate) fn given(&self) -> Option<&'static str> {
        if !self.plan.is_empty() {
            Some("--plan")
        } else if self.trajectory.is_some() {
            Some("--trajectory")
        } else if self.robot.is_some() {
            Some("--robot")
        } else if self.chain.given() {
            Some("--base-link/--tip-link/--xacro-arg/--package")
        } else if self.frame_id.is_some() {
            Some("--frame-id")
        } else if self.colour_range.is_some() {
            Some("--colour-range")
        } else {
            None
        }
    }

    /// Protects every file these options read, so `--out` cannot replace one.
    pub(crate) fn protect_inputs(&self, outputs: &Outputs) {
        self.plan
            .iter()
            .chain(&self.trajectory)
            .for_each(|p| outputs.protect(p));
        if let Some(file) = self.robot.as_deref().and_then(Model::file_of) {
            outputs.protect(file);
        }
    }

    /// Writes `map` (read from `map_path`) and these options' plans and trajectory to
    /// `out` by `outputs`.
    pub(crate) fn write(&self, map: &DexterityMap, map_path: &Path, out: &Path, outputs: &Outputs) -> Result<()> {
        let plans = self
            .plan
            .iter()
            .map(|p| {
                Ok(McapPlan {
                    name: super::view::file_label(p),
                    points: read_plan(p, map)?,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        // The arm is needed for a trajectory and for the default frame.
        let arm = if self.trajectory.is_some() || self.frame_id.is_none() {
            let robot = self.robot.as_deref();
            Some(map_model(map, map_path, robot, outputs, &self.chain)?)
        } else {
            None
        };
        let trajectory = match (&self.trajectory, &arm) {
            (Some(path), Some(arm)) => Some(joint_trajectory(path, arm)?),
            _ => None,
        };
        let frame_id = match (&self.frame_id, &arm) {
            (Some(f), _) => f.clone(),
            (None, Some(arm)) => mcap::base_frame(arm),
            (None, None) => mcap::WORLD_FRAME.to_string(),
        };
        if frame_id.is_empty() {
            bail!("--frame-id ``: a frame needs a name");
        }
        let colour_range = self.colour_range.unwrap_or(ColourRange::Fixed).of(map);
        let input = McapInput {
            map,
            frame_id,
            colour_range,
            plans,
            trajectory,
        };
        let counts = mcap::write_mcap(out, &input, outputs)?;
        let count = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
        outln!(
            "wrote {} cubes, {} and {} (ROS 2 MCAP, frame `{}`, colour range D {}..{}) to {}",
            counts.cubes,
            count(counts.plans, "plan"),
            count(counts.joint_states, "joint state"),
            dexspace::text::terminal_safe(&input.frame_id),
            colour_range.0,
            colour_range.1,
            out.display()
        );
        Ok(())
    }
}

/// The trajectory CSV at `path` of the map's arm as a ROS JointTrajectory: every joint
/// of the robot file (locked ones at their lock values), positions only.
fn joint_trajectory(path: &Path, arm: &Model) -> Result<JointTrajectory> {
    let rows = trajectory_csv::read_rows(path, arm)?;
    let file = path.display();
    let mut last = 0.0;
    let mut points = Vec::with_capacity(rows.len());
    for TrajectoryRow { line, t, q, .. } in rows {
        let Some(t) = t else {
            bail!("trajectory `{file}`: no `t` column (a file of dexspace before 0.3): run `follow --out` again");
        };
        if t < last {
            bail!(
                "trajectory `{file}` line {line}: t = {t} s is before {last} s (times start at 0 or later and never decrease)"
            );
        }
        last = t;
        points.push(JointTrajectoryPoint {
            positions: arm.full_configuration(&q),
            velocities: Vec::new(),
            accelerations: Vec::new(),
            effort: Vec::new(),
            time_from_start: RosTime::from_seconds(t),
        });
    }
    Ok(JointTrajectory {
        header: RosHeader {
            stamp: RosTime { sec: 0, nanosec: 0 },
            frame_id: String::new(),
        },
        joint_names: arm.source_joints().into_iter().map(|j| j.name).collect(),
        points,
    })
}
