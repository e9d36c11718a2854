//! `query`: the cube and dexterity of a point in a map.

use super::args::parse_numbers;
use crate::cli::out;
use anyhow::Result;
use dexspace::attitude::Task;
use dexspace::dexterity::mapfile;
use dexspace::math::Vector3;
use serde::Serialize;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub(crate) struct QueryCmd {
    /// Map file.
    #[arg(long)]
    map: PathBuf,
    /// A point `x,y,z` (m).
    #[arg(long, allow_hyphen_values = true)]
    point: String,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

impl QueryCmd {
    pub(crate) fn run(self) -> Result<ExitCode> {
        let map = mapfile::load(&self.map)?;
        let [x, y, z] = parse_numbers::<3>(&self.point, "--point")?;
        let key = map.key_at_point(&Vector3::new(x, y, z));
        let c = map.centre(key);
        let d = map.dexterity(key);
        let reached = map.reached_attitudes(key);
        let task = map.header().task;
        // The axis task's targets are directions: list them as unit vectors too.
        let directions: Option<Vec<[f64; 3]>> = (task == Task::Axis)
            .then(|| map.reached_directions(key))
            .flatten()
            .map(|ds| ds.iter().map(|d| [d.x, d.y, d.z]).collect());
        if self.json {
            let answer = QueryAnswer {
                cube: [key.i, key.j, key.k],
                centre: [c.x, c.y, c.z],
                in_workspace: d.is_some(),
                task,
                dexterity: d,
                reached_attitudes: reached.as_deref(),
                reached_directions: directions.as_deref(),
                quality: map.quality().map(|q| QualityAnswer {
                    measure: q.spec.measure.name(),
                    rows: &q.spec.rows,
                    value: map.cell_quality(key).filter(|v| !v.is_nan()),
                }),
                blocked_by_collision: map.cell_blocked(key),
            };
            out::json(&answer, false)?;
        } else {
            match d {
                Some(d) => outln!(
                    "point ({x}, {y}, {z}) m is in cube {key} centred at ({:.3}, {:.3}, {:.3}) m: D = {d:.4} ({} of {} targets, task {})",
                    c.x,
                    c.y,
                    c.z,
                    reached.as_ref().map_or(0, |r| r.len()),
                    map.attitude_count(),
                    map.header().task.name()
                ),
                None => {
                    outln!("point ({x}, {y}, {z}) m is in cube {key}, which is outside the workspace of this map")
                }
            }
            if let Some(b) = map.cell_blocked(key) {
                outln!("{b} more targets reached kinematically but only in collision (blocked by collision)");
            }
            if let Some(ds) = &directions {
                let list: Vec<String> = ds
                    .iter()
                    .map(|d| format!("({:.3}, {:.3}, {:.3})", d[0], d[1], d[2]))
                    .collect();
                outln!("tool z directions reached (world frame): {}", list.join(" "));
            }
            if let (Some(q), Some(v)) = (map.quality(), map.cell_quality(key)) {
                let value = if v.is_nan() {
                    "none (no IK solution at the cube)".to_string()
                } else {
                    format!("{v:.6}")
                };
                outln!(
                    "best {} (rows {}) over the solutions: {value}",
                    q.spec.measure,
                    q.spec.rows
                );
            }
        }
        // A point outside the workspace is a "no" result: the answer is printed, exit 1.
        Ok(if d.is_some() {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        })
    }
}

/// `query --json`.
#[derive(Serialize)]
struct QueryAnswer<'a> {
    cube: [i32; 3],
    centre: [f64; 3],
    in_workspace: bool,
    /// `pose`, `axis` or `position`.
    task: Task,
    dexterity: Option<f64>,
    /// Indices of the reached targets (attitudes, or directions of the axis task).
    reached_attitudes: Option<&'a [usize]>,
    /// The axis task only: the reached tool z directions (unit vectors, world frame).
    #[serde(skip_serializing_if = "Option::is_none")]
    reached_directions: Option<&'a [[f64; 3]]>,
    /// Maps built with `map --quality` only: the cube's best measure.
    #[serde(skip_serializing_if = "Option::is_none")]
    quality: Option<QualityAnswer<'a>>,
    /// Maps built with collision checks only: the targets reached kinematically but
    /// only in collision.
    #[serde(skip_serializing_if = "Option::is_none")]
    blocked_by_collision: Option<u32>,
}

/// `query --json`'s `quality`.
#[derive(Serialize)]
struct QualityAnswer<'a> {
    /// `manipulability` or `fault-tolerance`.
    measure: &'static str,
    /// The Jacobian rows (`all`, `position`, `x,y`, …).
    rows: &'a str,
    /// The best value over the cube's IK solutions (null: none, or outside the workspace).
    value: Option<f64>,
}
