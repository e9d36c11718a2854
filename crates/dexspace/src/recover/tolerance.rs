//! Which failures a planned task survives (docs/tolerance.md): for every joint J and
//! instant t of a trajectory of the healthy arm, what [`super::recover`] decides when J
//! locks at `q_J(t)` and the arm must go from `q(t)` to the task's goal.
//!
//! The cells are independent: they run in parallel (rayon) and come back in the order
//! joints × instants, each decided by the same deterministic recovery whatever the
//! number of threads; so finished blocks of cells can be kept in a checkpoint folder
//! and a resumed scan gives the same cells ([`ScanStore`], `checkpoint`).

mod checkpoint;

pub use checkpoint::BLOCK_CELLS;

use super::{Failure, LIMIT_TOLERANCE, MapCache, RecoverError, RecoverRequest, Recovery, TrajectoryTable, reach_box};
use crate::dexterity::PROCESS_BASELINE;
use crate::dexterity::Progress;
use crate::ik::lock_range::LockScanOptions;
use crate::io::policy::Outputs;
use crate::kinematics::tool_pose;
use crate::math::{Pose, Real, Rotation3, Vector3, euler_zyx_from_rotation};
use crate::memory::{Budget, MemoryLimit};
use crate::model::{LOCK_VALUE_TOLERANCE, Model};
use crate::request::RequestError;
use crate::trajectory::tolerant::{self, TolerantRange};
use serde::Serialize;
use std::path::Path;

/// Instants of the default choice: at most this many, evenly spread over the rows,
/// the first and the last always among them.
pub const DEFAULT_INSTANTS: usize = 100;
/// Most recoveries one request may ask for (joints × instants): at 0.2–100 ms each,
/// 10⁵ recoveries are minutes to hours.
pub const MAX_RECOVERIES: usize = 100_000;
/// The columns of a tolerance table (`tolerance --out cells.csv`), in order; see
/// [`ToleranceCell`] for each.
pub const CELL_COLUMNS: [&str; 10] = [
    "joint",
    "name",
    "sample",
    "s",
    "lock_value",
    "recoverable",
    "reason",
    "length",
    "extra",
    "min_dexterity",
];
/// Cells listed in each of the summary's two lists of worst instants.
pub const WORST_LISTED: usize = 10;
/// Bytes a planner search keeps per cube of a lazy space's box (its open list, costs
/// and parents; about 21 bytes measured, [`super::MAX_LAZY_CUBES`]), rounded up.
const PLANNER_BYTES_PER_CUBE: u64 = 32;
/// Bytes of one decided cube beside its attitude flags: its hash-table entry and the
/// flags' vector header, with the table's growth slack.
const DECIDED_CUBE_BYTES: u64 = 96;
/// Bytes of one answered cell (its name, numbers and the vector's slack).
const CELL_BYTES: u64 = 256;

/// A tolerance scan as a user asks for it (`dexspace tolerance`, Python's
/// `ds.tolerance`): the recovery's settings and what to scan.
#[derive(Debug, Clone, Default)]
pub struct ToleranceRequest {
    /// The settings of every recovery (lazy space, planner, follower, timing).
    pub recover: RecoverRequest,
    /// The goal position (m, world frame); `None`: the tool's position at the last row.
    pub goal: Option<[Real; 3]>,
    /// The goal attitude (`world_from_tool`); `None`: the tool's attitude at the last row.
    pub goal_attitude: Option<Rotation3<Real>>,
    /// Every how many rows an instant is taken (rows 0, N, 2N, … and the last); `None`:
    /// at most [`DEFAULT_INSTANTS`] evenly spread, the first and last among them.
    pub every: Option<usize>,
    /// The joints that fail, by reference (`3`, `#3`, `j3`, `name:j3`, as `--lock`);
    /// `None`: every free joint.
    pub joints: Option<Vec<String>>,
    /// The memory the scan may use (default the machine's available memory).
    pub max_memory: MemoryLimit,
}

/// A checked scan: the rows, the instants, the joints and the goal, ready to run.
#[derive(Debug, Clone)]
pub struct ToleranceTask<'a> {
    model: &'a Model,
    request: &'a ToleranceRequest,
    /// Every joint of the robot file per row (rad / m), within the limits.
    rows: Vec<Vec<Real>>,
    /// The tool's arc length (m) at each row, from the first.
    arc: Vec<Real>,
    /// The failing joints (indices into the model's free joints), in the order asked.
    pub joints: Vec<usize>,
    /// The rows scanned, increasing.
    pub instants: Vec<usize>,
    /// The goal position (m) and attitude.
    pub goal: ([Real; 3], Rotation3<Real>),
}

/// What a scan will take, before it starts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ToleranceEstimate {
    /// Recoveries to run (joints × instants).
    pub recoveries: usize,
    /// Cubes in each lazy space's box.
    pub box_cubes: u64,
    /// Attitudes per cube.
    pub attitudes: usize,
    /// Recoveries running at once (rayon's threads).
    pub threads: usize,
    /// Peak memory (bytes): the process, the table and the cells, and per running
    /// recovery its planner over the whole box and every cube of the box decided.
    pub peak_bytes: u64,
}

impl ToleranceEstimate {
    /// One line: `700 recoveries, 2 at a time over at most 19683 cubes × 125 attitudes each, peak about 16.0 MiB`.
    pub fn summary(&self) -> String {
        format!(
            "{} recoveries, {} at a time over at most {} cubes × {} attitudes each, peak about {}",
            self.recoveries,
            self.threads,
            self.box_cubes,
            self.attitudes,
            crate::io::input::fmt_bytes(self.peak_bytes)
        )
    }

    /// Refuses a scan whose peak exceeds `budget`.
    pub fn check(&self, budget: &Budget) -> Result<(), RequestError> {
        if self.peak_bytes <= budget.bytes {
            return Ok(());
        }
        Err(RequestError::new(
            "max_memory",
            crate::io::input::fmt_bytes(budget.bytes),
            format!(
                "the scan needs about {} ({}), more than the limit of {budget}; use a larger voxel or a larger limit",
                crate::io::input::fmt_bytes(self.peak_bytes),
                self.summary()
            ),
        ))
    }
}

/// Where a scan keeps its work ([`ToleranceTask::run_stored`]): finished cells in a
/// checkpoint folder (`tolerance --checkpoint`), the degraded spaces' cubes in a map
/// cache (`--cache`), files written through `outputs` (default: the default policy).
#[derive(Debug, Default, Clone, Copy)]
pub struct ScanStore<'a> {
    /// The checkpoint folder.
    pub checkpoint: Option<&'a Path>,
    /// The map cache.
    pub cache: Option<&'a MapCache<'a>>,
    /// The output policy of the checkpoint's files.
    pub outputs: Option<&'a Outputs>,
}

impl ScanStore<'_> {
    fn outputs(&self) -> &Outputs {
        static DEFAULT: Outputs = Outputs::new(crate::io::policy::Replace::SameKind);
        self.outputs.unwrap_or(&DEFAULT)
    }
}

/// One failure of the scan: joint `joint` locks at row `sample`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ToleranceCell {
    /// The failed joint's 1-based number in the robot file.
    pub joint: usize,
    /// Its name.
    pub name: String,
    /// The row of the trajectory (from 0 after the header).
    pub sample: usize,
    /// The path fraction: the tool's arc length up to the row over the whole (0–1; 0
    /// for a trajectory whose tool does not move).
    pub s: Real,
    /// The lock value (rad, or m for a prismatic joint).
    pub lock_value: Real,
    /// Whether the recovery reaches the goal.
    pub recoverable: bool,
    /// Why not ([`super::NotRecoverable::kind`]); `None` when recoverable.
    pub reason: Option<&'static str>,
    /// The recovered tool path's length (m).
    pub length: Option<Real>,
    /// `length` minus the healthy trajectory's remaining tool-path length from the row (m).
    pub extra: Option<Real>,
    /// The least dexterity D of the cubes the recovery's plan passes.
    pub min_dexterity: Option<Real>,
}

/// How one joint's failures fare.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointTolerance {
    /// 1-based number in the robot file.
    pub joint: usize,
    /// Its name.
    pub name: String,
    /// Instants scanned.
    pub cells: usize,
    /// Of them, recoverable.
    pub survived: usize,
    /// `survived / cells`.
    pub surviving_fraction: Real,
    /// The joint's tolerant lock range R_J at the goal (docs/tolerant-ranges.md): sorted
    /// disjoint intervals of lock values (rad, or m) from which the goal stays reachable.
    pub tolerant_range: Vec<[Real; 2]>,
    /// The share of the trajectory's rows (all of them, not only the instants) where
    /// the joint's value lies in R_J.
    pub inside_tolerant_range: Real,
}

/// The scan's summary (the JSON of `dexspace tolerance`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ToleranceSummary {
    /// The robot.
    pub robot: String,
    /// Data rows of the trajectory.
    pub rows: usize,
    /// Instants scanned.
    pub instants: usize,
    /// The healthy trajectory's tool-path length (m).
    pub length: Real,
    /// The goal position (m).
    pub goal: [Real; 3],
    /// The goal attitude, Z-Y-X Euler angles (deg).
    pub goal_attitude_deg: [Real; 3],
    /// Cells (joints × instants).
    pub cells: usize,
    /// Recoverable cells.
    pub survived: usize,
    /// The fraction of failures the task survives: `survived / cells`.
    pub surviving_fraction: Real,
    /// Per failing joint, in the order scanned.
    pub joints: Vec<JointTolerance>,
    /// The first [`WORST_LISTED`] unrecoverable cells along the path.
    pub worst_unrecoverable: Vec<ToleranceCell>,
    /// The [`WORST_LISTED`] recoverable cells of the largest extra length.
    pub largest_extra: Vec<ToleranceCell>,
}

/// A scan's answer: every cell (joints × instants, joint-major) and the summary.
#[derive(Debug, Clone, PartialEq)]
pub struct Tolerance {
    /// The cells.
    pub cells: Vec<ToleranceCell>,
    /// The summary.
    pub summary: ToleranceSummary,
}

impl ToleranceRequest {
    /// Checks the request against `model` (the healthy arm, or one with locks of its
    /// own) and the trajectory `table` read from `path` (named in messages).
    pub fn task<'a>(
        &'a self,
        model: &'a Model,
        table: &TrajectoryTable,
        path: &Path,
    ) -> Result<ToleranceTask<'a>, RecoverError> {
        let bad = |message: String| RecoverError::Table {
            path: path.display().to_string(),
            message,
        };
        if table.rows.is_empty() {
            return Err(bad("no data rows after the header".to_string()));
        }
        let joints = self.failing_joints(model)?;
        let instants = instants(table.rows.len(), self.every).map_err(RecoverError::Request)?;
        let recoveries = joints.len() * instants.len();
        if recoveries > MAX_RECOVERIES {
            let (field, value) = match self.every {
                Some(n) => ("every", n.to_string()),
                None => ("joints", joints.len().to_string()),
            };
            return Err(RecoverError::Request(RequestError::new(
                field,
                value,
                format!("{recoveries} recoveries, more than the limit of {MAX_RECOVERIES}"),
            )));
        }
        let rows = table
            .rows
            .iter()
            .enumerate()
            .map(|(i, full)| checked_row(model, full).map_err(|e| bad(format!("row {i}: {e}"))))
            .collect::<Result<Vec<_>, _>>()?;
        let arc = arc_lengths(model, &rows);
        let last = tool_pose(model, &free(model, rows.last().expect("rows checked non-empty")));
        let p = last.translation.vector;
        let goal = (
            self.goal.unwrap_or([p.x, p.y, p.z]),
            self.goal_attitude.unwrap_or(last.rotation),
        );
        if !goal.0.iter().all(|v| v.is_finite()) {
            return Err(RecoverError::Goal(goal.0));
        }
        // The settings, checked once against the first failure's locked arm.
        let lock = crate::model::LockedJoint::new(
            model,
            model.joints()[joints[0]].source_index,
            free(model, &rows[0])[joints[0]],
        )?;
        let failed = crate::fault::lock(model, std::slice::from_ref(&lock))?;
        self.recover.check(&failed).map_err(RecoverError::Request)?;
        Ok(ToleranceTask {
            model,
            request: self,
            rows,
            arc,
            joints,
            instants,
            goal,
        })
    }

    /// The failing joints: every free joint, or the references given (duplicates once).
    fn failing_joints(&self, model: &Model) -> Result<Vec<usize>, RecoverError> {
        let Some(list) = &self.joints else {
            if model.dof() == 0 {
                return Err(RecoverError::Request(RequestError::new(
                    "joints",
                    "all",
                    "the arm has no free joint",
                )));
            }
            return Ok((0..model.dof()).collect());
        };
        if list.is_empty() {
            return Err(RecoverError::Request(RequestError::new(
                "joints",
                "",
                "need at least one joint",
            )));
        }
        let mut out = Vec::with_capacity(list.len());
        for reference in list {
            let j = model
                .resolve_joint(reference)
                .map_err(|e| RecoverError::Request(RequestError::new("joints", reference, e.to_string())))?;
            if !out.contains(&j) {
                out.push(j);
            }
        }
        Ok(out)
    }
}

/// The free joints of a full configuration (the model's locked ones dropped).
fn free(model: &Model, full: &[Real]) -> Vec<Real> {
    model
        .free_configuration(full, LOCK_VALUE_TOLERANCE)
        .expect("rows are checked on reading")
}

/// A row as `recover` takes it: every joint, within the limits (values within
/// [`LIMIT_TOLERANCE`] of a limit put on it, as `recover` does).
fn checked_row(model: &Model, full: &[Real]) -> Result<Vec<Real>, RecoverError> {
    let mut q = model.free_configuration(full, LOCK_VALUE_TOLERANCE)?;
    model.check_configuration(&q, LIMIT_TOLERANCE)?;
    for (v, j) in q.iter_mut().zip(model.joints()) {
        *v = v.clamp(j.limits.lower, j.limits.upper);
    }
    Ok(model.full_configuration(&q))
}

/// The tool's arc length (m) at each row: the polyline through the FK positions.
fn arc_lengths(model: &Model, rows: &[Vec<Real>]) -> Vec<Real> {
    let points: Vec<_> = rows
        .iter()
        .map(|r| tool_pose(model, &free(model, r)).translation.vector)
        .collect();
    let mut arc = Vec::with_capacity(points.len());
    let mut total = 0.0;
    for (i, p) in points.iter().enumerate() {
        if i > 0 {
            total += (p - points[i - 1]).norm();
        }
        arc.push(total);
    }
    arc
}

/// The rows scanned (see [`ToleranceRequest::every`]).
fn instants(rows: usize, every: Option<usize>) -> Result<Vec<usize>, RequestError> {
    let mut out: Vec<usize> = match every {
        Some(0) => return Err(RequestError::new("every", 0, "need at least one row between instants")),
        Some(n) => (0..rows).step_by(n).collect(),
        None if rows <= DEFAULT_INSTANTS => (0..rows).collect(),
        // Rounded i·(rows − 1)/(N − 1): distinct, since the spacing exceeds one row.
        None => (0..DEFAULT_INSTANTS)
            .map(|i| (i * (rows - 1) + (DEFAULT_INSTANTS - 1) / 2) / (DEFAULT_INSTANTS - 1))
            .collect(),
    };
    if out.last() != Some(&(rows - 1)) {
        out.push(rows - 1);
    }
    Ok(out)
}

impl ToleranceTask<'_> {
    /// Every joint of the robot file per row (rad / m).
    pub fn rows(&self) -> &[Vec<Real>] {
        &self.rows
    }

    /// The tool's arc length (m) at each row, from the first.
    pub fn arc(&self) -> &[Real] {
        &self.arc
    }

    /// Recoveries the scan runs.
    pub fn recoveries(&self) -> usize {
        self.joints.len() * self.instants.len()
    }

    /// What the scan will take (see [`ToleranceEstimate::peak_bytes`]).
    pub fn estimate(&self) -> ToleranceEstimate {
        let settings = &self.request.recover;
        let (_, _, cubes) = reach_box(self.model, settings.voxel);
        let box_cubes = u64::try_from(cubes).unwrap_or(u64::MAX);
        let attitudes = settings.attitudes.len();
        let threads = rayon::current_num_threads();
        let per_recovery = box_cubes.saturating_mul(PLANNER_BYTES_PER_CUBE + DECIDED_CUBE_BYTES + attitudes as u64);
        let table = (self.rows.len() * (self.model.source_dof() + 1) * size_of::<Real>()) as u64;
        let cells = self.recoveries() as u64 * CELL_BYTES;
        ToleranceEstimate {
            recoveries: self.recoveries(),
            box_cubes,
            attitudes,
            threads,
            peak_bytes: PROCESS_BASELINE
                .saturating_add(table + cells)
                .saturating_add(per_recovery.saturating_mul(threads as u64)),
        }
    }

    /// Runs every recovery (in parallel), reporting each to `progress`.
    pub fn run(&self, progress: &dyn Progress) -> Result<Tolerance, RecoverError> {
        self.run_stored(progress, &ScanStore::default())
    }

    /// [`ToleranceTask::run`] keeping its work in `store`: finished cells in its
    /// checkpoint folder, degraded spaces' cubes in its map cache. The answer is the
    /// same.
    pub fn run_stored(&self, progress: &dyn Progress, store: &ScanStore<'_>) -> Result<Tolerance, RecoverError> {
        let pairs: Vec<(usize, usize)> = self
            .joints
            .iter()
            .flat_map(|&j| self.instants.iter().map(move |&t| (j, t)))
            .collect();
        progress.start("recoveries", pairs.len() as u64);
        let cells = self.scan(&pairs, progress, store);
        progress.finish();
        let cells = cells?;
        let goal = Pose::from_parts(Vector3::from(self.goal.0).into(), self.goal.1);
        let scan = LockScanOptions {
            method: self.request.recover.ik,
            seed: self.request.recover.seed,
            ..LockScanOptions::default()
        };
        let ranges = tolerant::tolerant_ranges(self.model, &goal, &scan)?;
        let summary = self.summary(&cells, &ranges);
        Ok(Tolerance { cells, summary })
    }

    /// Joint `j` (free index) fails at row `t`.
    fn cell(&self, j: usize, t: usize, cache: Option<&MapCache<'_>>) -> Result<ToleranceCell, RecoverError> {
        let failure = Failure {
            q: self.rows[t].clone(),
            joint: j,
            goal: self.goal.0,
            goal_attitude: Some(self.goal.1),
        };
        let recovery: Recovery = super::recover_cached(self.model, &failure, &self.request.recover, cache)?;
        let total = self.arc.last().copied().unwrap_or(0.0);
        let joint = &self.model.joints()[j];
        let mut cell = ToleranceCell {
            joint: joint.source_index + 1,
            name: joint.name.clone(),
            sample: t,
            s: if total > 0.0 { self.arc[t] / total } else { 0.0 },
            lock_value: recovery.lock.value(),
            recoverable: recovery.recovered(),
            reason: None,
            length: None,
            extra: None,
            min_dexterity: None,
        };
        match &recovery.outcome {
            Ok(found) => {
                cell.length = Some(found.follow.length);
                cell.extra = Some(found.follow.length - (total - self.arc[t]));
                cell.min_dexterity = found.plan.dexterity.iter().copied().reduce(Real::min);
            }
            Err(no) => cell.reason = Some(no.kind()),
        }
        Ok(cell)
    }

    fn summary(&self, cells: &[ToleranceCell], ranges: &[TolerantRange]) -> ToleranceSummary {
        let survived = cells.iter().filter(|c| c.recoverable).count();
        let fraction = |n: usize, of: usize| if of == 0 { 0.0 } else { n as Real / of as Real };
        let joints = self
            .joints
            .iter()
            .map(|&j| {
                let joint = &self.model.joints()[j];
                let own: Vec<&ToleranceCell> = cells.iter().filter(|c| c.joint == joint.source_index + 1).collect();
                let ok = own.iter().filter(|c| c.recoverable).count();
                let range = &ranges[j];
                let inside = self
                    .rows
                    .iter()
                    .filter(|q| range.contains(q[joint.source_index]))
                    .count();
                JointTolerance {
                    joint: joint.source_index + 1,
                    name: joint.name.clone(),
                    cells: own.len(),
                    survived: ok,
                    surviving_fraction: fraction(ok, own.len()),
                    tolerant_range: range.ranges.clone(),
                    inside_tolerant_range: fraction(inside, self.rows.len()),
                }
            })
            .collect();
        let mut unrecoverable: Vec<ToleranceCell> = cells.iter().filter(|c| !c.recoverable).cloned().collect();
        unrecoverable.sort_by_key(|c| c.sample);
        unrecoverable.truncate(WORST_LISTED);
        let mut largest: Vec<ToleranceCell> = cells.iter().filter(|c| c.recoverable).cloned().collect();
        // Stable: equal extras keep the scan's order.
        largest.sort_by(|a, b| b.extra.unwrap_or(0.0).total_cmp(&a.extra.unwrap_or(0.0)));
        largest.truncate(WORST_LISTED);
        let (a, b, g) = euler_zyx_from_rotation(&self.goal.1);
        ToleranceSummary {
            robot: self.model.name().to_string(),
            rows: self.rows.len(),
            instants: self.instants.len(),
            length: self.arc.last().copied().unwrap_or(0.0),
            goal: self.goal.0,
            goal_attitude_deg: [a.to_degrees() + 0.0, b.to_degrees() + 0.0, g.to_degrees() + 0.0],
            cells: cells.len(),
            survived,
            surviving_fraction: fraction(survived, cells.len()),
            joints,
            worst_unrecoverable: unrecoverable,
            largest_extra: largest,
        }
    }
}

/// Checks `request` against `model` and `table` (read from `path`), refuses a scan
/// whose estimate exceeds the memory limit, and runs it.
pub fn tolerance(
    model: &Model,
    table: &TrajectoryTable,
    path: &Path,
    request: &ToleranceRequest,
    progress: &dyn Progress,
) -> Result<Tolerance, RecoverError> {
    let task = request.task(model, table, path)?;
    task.estimate()
        .check(&request.max_memory.resolve())
        .map_err(RecoverError::Request)?;
    task.run(progress)
}
