//! Reading a `follow --out` trajectory CSV (for `view` and `export --format mcap`):
//! every row's tool position is checked against FK of its joint values on the map's arm.

use anyhow::{Context, Result, anyhow, bail};
use dexspace::io::input::{self, InputKind};
use dexspace::kinematics;
use dexspace::model::{JointKind, LOCK_VALUE_TOLERANCE, Model};
use dexspace::trajectory;
use std::path::Path;

/// A trajectory row's tool position must match FK of its joint values to this (m):
/// `follow` writes both at full precision, so only rounding separates them.
const TOOL_POSITION_TOLERANCE: f64 = 1e-6;

/// Leading columns of a trajectory CSV written by `follow --out` before dexspace 0.3
/// (then one column `qN` per free joint); still read.
const LEGACY_COLUMNS: [&str; 7] = ["s", "x", "y", "z", "alpha", "beta", "gamma"];

/// One row of a trajectory CSV.
#[derive(Debug, Clone)]
pub(crate) struct TrajectoryRow {
    /// Its 1-based line number.
    pub(crate) line: usize,
    /// Arc length (m).
    pub(crate) s: f64,
    /// Time from the start (s); `None` in the legacy layout, which has no `t`.
    pub(crate) t: Option<f64>,
    /// The free joints' values (rad or m), FK-checked.
    pub(crate) q: Vec<f64>,
}

/// Reads the rows of the trajectory CSV at `path` for `arm` (the map's locked arm).
pub(crate) fn read_rows(path: &Path, arm: &Model) -> Result<Vec<TrajectoryRow>> {
    let file = path.display().to_string();
    let text = input::read_to_string(path, InputKind::TrajectoryCsv).context("--trajectory")?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or_else(|| anyhow!("trajectory `{file}`: empty file"))?;
    let layout = TrajectoryLayout::of(arm, header, &file)?;
    let rows = lines
        .map(|(index, line)| layout.row(arm, line, index + 1, &file))
        .collect::<Result<Vec<_>>>()?;
    if rows.is_empty() {
        bail!("trajectory `{file}`: no samples after the header");
    }
    Ok(rows)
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

    /// Row `n` (1-based line number), its tool position checked against FK.
    fn row(&self, arm: &Model, line: &str, n: usize, file: &str) -> Result<TrajectoryRow> {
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
        Ok(TrajectoryRow {
            line: n,
            s: values[0],
            t: (!self.is_legacy).then(|| values[1]),
            q,
        })
    }
}
