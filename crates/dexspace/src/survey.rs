//! The fault-tolerance survey (docs/conventions.md §8): for the healthy arm and for every joint
//! locked at each of `N` angles spread across its limits, what the arm keeps.
//!
//! **Cases.** The healthy case is the model as given (it may itself be a locked
//! model: the survey then asks what a *further* failure costs). Each free joint `j`
//! with limits `[lower, upper]` is locked in turn at the midpoints of `N` equal bins
//! of its range, `lower + (k + ½)·(upper − lower)/N` for `k = 0 … N−1` (see
//! [`lock_values`]): evenly spaced, strictly inside the limits when the range is not
//! empty, and never both ends of a ±180° joint (which are the same pose). For
//! `N = 4` and ±180° that is −135°, −45°, 45°, 135°; an odd `N` on a symmetric range
//! includes 0°. `1 ≤ N ≤` [`MAX_ANGLES`] (docs/survey.md).
//!
//! **Degenerate locks.** A case whose lock lines up axes for the task
//! ([`dexterity::rank_decides`]: D = 0 by rank) carries the warning naming them
//! ([`SurveyCase::degenerate`], [`Survey::degenerate_cases`]).
//!
//! **Metrics of a case**, each computed from its dexterity map
//! ([`crate::dexterity::build`], fast effort, [`MapSettings::default_ik`]):
//! - *workspace volume* (m³) `= cubes · l³`, where `cubes` counts the voxel-grid
//!   cubes of side `l` that at least one of the `samples` Monte Carlo tool positions
//!   fell in. It is a cube-count estimate at resolution `l`: it counts every cube
//!   the workspace touches, so it over-estimates the true volume by up to about
//!   (workspace surface) · `l`, and it grows slowly with `samples` as thin corners
//!   of boundary cubes get hit. Compare cases only at equal `l` and `samples`.
//! - *mean dexterity*: the mean of `D` over the case's workspace cubes (so cubes
//!   whose centre is out of reach count as `D = 0`).
//! - *workspace kept*: `(cubes of the locked workspace that are also healthy
//!   cubes) / (healthy cubes)`, in `[0, 1]`; 1 for the healthy case. A locked arm's
//!   workspace is a subset of the healthy one, so locked cubes missing from the
//!   healthy map are Monte Carlo misses of the healthy sampling, not gains.
//! - on the shared cubes, the mean dexterity of the case and of the healthy arm,
//!   which separates the loss of dexterity from the change of workspace shape.
//!
//! **Determinism.** Cases run one after another (each map build is parallel
//! inside) and every case uses the same `seed` (common random numbers, so case
//! differences are not sampling noise of different streams); the result depends
//! only on the model and the settings, never on the thread count.

use crate::attitude::AttitudeSet;
use crate::dexterity::{self, DexterityMap, MapEffort, MapError, MapEstimate, MapSettings, NoProgress, Progress};
use crate::fault::{self, LockError};
use crate::math::Real;
use crate::memory::MemoryLimit;
use crate::model::{JointKind, JointLimits, JointValue, Model};
use serde::{Deserialize, Serialize};

pub mod pairs;
pub mod part;
mod request;

pub use request::{
    DEFAULT_ANGLES, DEFAULT_ATTITUDES, DEFAULT_SAMPLES, DEFAULT_VOXEL, MAX_ANGLES, SurveyRequest, angles,
};

/// Everything that determines a survey.
#[derive(Debug, Clone)]
pub struct SurveySettings {
    /// Lock angles per joint, `1 ≤ N ≤` [`MAX_ANGLES`] (midpoints of `N` equal bins of the limits).
    pub angles: usize,
    /// Cube side `l` (m).
    pub voxel: Real,
    /// The attitudes tested at each cube centre.
    pub attitudes: AttitudeSet,
    /// Monte Carlo samples of each case's workspace.
    pub samples: usize,
    /// Seed of every random process (the same for every case).
    pub seed: u64,
    /// How much memory each case's build may use (not part of the result).
    pub max_memory: MemoryLimit,
}

impl SurveySettings {
    /// The map settings of every case: these settings, fast effort, default IK.
    pub fn map_settings(&self) -> MapSettings {
        MapSettings {
            // `survey` checks the voxel before it asks for map settings.
            voxel: crate::grid::VoxelSize::new(self.voxel).expect("voxel checked by `survey`"),
            attitudes: self.attitudes.clone(),
            samples: self.samples,
            // The survey reproduces the paper's per-joint tables: its workspace definition.
            workspace: crate::dexterity::WorkspaceMode::Sampled,
            seed: self.seed,
            effort: MapEffort::Fast,
            ik: MapSettings::default_ik(),
            method: crate::ik::IkMethod::Auto,
            collision: None,
        }
    }
}

/// Why a survey was refused or failed.
#[derive(Debug, thiserror::Error)]
pub enum SurveyError {
    /// Bad settings or a model the survey cannot handle.
    #[error("survey: {field} {message}")]
    Settings {
        /// The setting (or `model`).
        field: &'static str,
        /// What is wrong, with the value.
        message: String,
    },
    /// A lock was refused (a bug if it happens: lock values are inside the limits).
    #[error("survey: {0}")]
    Lock(#[from] LockError),
    /// A dexterity map could not be built.
    #[error("survey: {0}")]
    Map(#[from] MapError),
}

/// Progress of a survey: per-case notices, and the progress of each map build.
pub trait SurveyProgress: Sync {
    /// Receives the stages of every map build.
    fn map_progress(&self) -> &dyn Progress;
    /// Case `index` (0-based) of `total` begins; `lock` is `None` for the healthy arm.
    fn case_started(&self, index: usize, total: usize, lock: Option<&SurveyLock>) {
        let _ = (index, total, lock);
    }
    /// Case `index` of `total` is done.
    fn case_finished(&self, index: usize, total: usize, case: &SurveyCase) {
        let _ = (index, total, case);
    }
}

impl SurveyProgress for NoProgress {
    fn map_progress(&self) -> &dyn Progress {
        self
    }
}

/// The joint a survey case locks and which of its lock values (see [`plan`]); the
/// lock itself is [`SurveyLock::locked_joint`], a [`crate::model::LockedJoint`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SurveyLock {
    /// 0-based index into the joints of the surveyed model.
    pub joint: usize,
    /// 1-based joint number in the robot as first loaded (the robot's own numbering,
    /// also when the surveyed model already has locked joints).
    pub number: usize,
    /// Joint name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Index of the lock value among the joint's `N` values.
    pub angle_index: usize,
    /// Lock value (rad for revolute, m for prismatic joints).
    pub value: Real,
}

impl SurveyLock {
    /// The lock value in degrees for a revolute joint, `None` for a prismatic one.
    pub fn degrees(&self) -> Option<Real> {
        (self.kind == JointKind::Revolute).then(|| self.value.to_degrees())
    }

    /// The 0-based index of the locked joint in the robot as first loaded.
    pub fn source_index(&self) -> usize {
        self.number - 1
    }

    /// The lock value with its unit.
    pub fn joint_value(&self) -> JointValue {
        JointValue::new(self.kind, self.value)
    }

    /// The lock value with its unit as tables show it, e.g. `-135.00°` or `0.250 m`
    /// ([`JointValue::table_text`]).
    pub fn value_text(&self) -> String {
        self.joint_value().table_text()
    }

    /// `joint 4 (j4)`-style label (the name only when it is not `j<number>`).
    pub fn label(&self) -> String {
        joint_label(self.number, &self.name)
    }
}

fn joint_label(number: usize, name: &str) -> String {
    if name == format!("j{number}") {
        format!("joint {number}")
    } else {
        format!("joint {number} ({name})")
    }
}

/// What one case (the healthy arm, or one joint at one lock value) keeps.
#[derive(Debug, Clone, PartialEq)]
pub struct SurveyCase {
    /// The locked joint, `None` for the healthy arm.
    pub lock: Option<SurveyLock>,
    /// Workspace cubes (cubes hit by Monte Carlo samples).
    pub cubes: usize,
    /// Workspace volume `cubes · l³` (m³); see the module docs for its resolution.
    pub volume: Real,
    /// Cubes with `D > 0`.
    pub reachable_cubes: usize,
    /// Mean dexterity over the workspace cubes, in `[0, 1]`.
    pub mean_dexterity: Real,
    /// Workspace cubes that are also cubes of the healthy workspace.
    pub shared_cubes: usize,
    /// `shared_cubes / healthy cubes`, in `[0, 1]`.
    pub workspace_kept: Real,
    /// Mean dexterity of this case over the shared cubes (0 if there are none).
    pub shared_mean_dexterity: Real,
    /// Mean dexterity of the healthy arm over the same shared cubes (0 if none).
    pub healthy_shared_mean_dexterity: Real,
    /// The case is degenerate for the survey's task ([`dexterity::rank_decides`]:
    /// the lock lines up axes, so D = 0 by rank): the warning naming the collinear
    /// joints ([`dexterity::task_warning`]). `None` otherwise.
    pub degenerate: Option<String>,
}

/// One joint's cases summarised over its lock values: worst case (minimum) and mean.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSummary {
    /// 0-based index into the joints of the surveyed model.
    pub joint: usize,
    /// 1-based joint number in the robot as first loaded.
    pub number: usize,
    /// Joint name.
    pub name: String,
    /// Smallest workspace volume over the lock values (m³).
    pub worst_volume: Real,
    /// Mean workspace volume over the lock values (m³).
    pub mean_volume: Real,
    /// Smallest mean dexterity over the lock values.
    pub worst_mean_dexterity: Real,
    /// Mean over the lock values of the mean dexterity.
    pub mean_mean_dexterity: Real,
    /// Smallest fraction of the healthy workspace kept.
    pub worst_workspace_kept: Real,
    /// Mean fraction of the healthy workspace kept.
    pub mean_workspace_kept: Real,
    /// Index into [`Survey::cases`] of this joint's case with the smallest mean dexterity.
    pub worst_case: usize,
}

impl JointSummary {
    /// `joint 4`-style label.
    pub fn label(&self) -> String {
        joint_label(self.number, &self.name)
    }
}

/// The result of [`survey`].
#[derive(Debug, Clone, PartialEq)]
pub struct Survey {
    /// Robot name.
    pub robot: String,
    /// Lock values per joint.
    pub angles: usize,
    /// Cube side (m).
    pub voxel: Real,
    /// Attitude set, e.g. `uniform:64`.
    pub attitudes: String,
    /// Number of attitudes.
    pub attitude_count: usize,
    /// Monte Carlo samples per case.
    pub samples: usize,
    /// Seed.
    pub seed: u64,
    /// The healthy arm (the model as given).
    pub healthy: SurveyCase,
    /// Every single-joint case: joint by joint, lock values in increasing order.
    pub cases: Vec<SurveyCase>,
    /// One summary per free joint, in joint order.
    pub joints: Vec<JointSummary>,
    /// Index into [`Survey::cases`] of the single-joint failure that costs the most
    /// mean dexterity (`healthy − case` largest; the first such case on ties).
    pub costliest: usize,
}

impl Survey {
    /// The cases degenerate for the survey's task ([`SurveyCase::degenerate`]), in case order.
    pub fn degenerate_cases(&self) -> impl Iterator<Item = &SurveyCase> {
        self.cases.iter().filter(|c| c.degenerate.is_some())
    }

    /// The single-joint failure that costs the most mean dexterity.
    pub fn costliest_case(&self) -> &SurveyCase {
        &self.cases[self.costliest]
    }

    /// The case of joint `joint` (0-based, surveyed model) at lock value `angle_index`.
    pub fn case(&self, joint: usize, angle_index: usize) -> Option<&SurveyCase> {
        (angle_index < self.angles)
            .then(|| self.cases.get(joint * self.angles + angle_index))
            .flatten()
    }

    /// The joint whose mean (over lock values) mean dexterity is the lowest.
    pub fn costliest_joint(&self) -> &JointSummary {
        self.joints
            .iter()
            .reduce(|best, j| {
                if j.mean_mean_dexterity < best.mean_mean_dexterity {
                    j
                } else {
                    best
                }
            })
            .expect("a survey has at least one joint")
    }

    /// Columns of [`Survey::csv_rows`]. `joint` is the 1-based joint number, 0 for the
    /// healthy row; `lock_deg` is the lock angle in degrees (NaN for the healthy row and
    /// prismatic joints); `lock_value` is the lock value in rad or m (NaN when healthy).
    pub const CSV_COLUMNS: [&'static str; 7] = [
        "joint",
        "lock_deg",
        "volume_m3",
        "mean_dexterity",
        "workspace_kept",
        "cubes",
        "lock_value",
    ];

    /// One row per case, the healthy row first, in [`Survey::CSV_COLUMNS`] order.
    pub fn csv_rows(&self) -> Vec<Vec<Real>> {
        std::iter::once(&self.healthy)
            .chain(&self.cases)
            .map(|c| {
                let (joint, deg, value) = match &c.lock {
                    None => (0.0, Real::NAN, Real::NAN),
                    Some(l) => (l.number as Real, l.degrees().unwrap_or(Real::NAN), l.value),
                };
                vec![
                    joint,
                    deg,
                    c.volume,
                    c.mean_dexterity,
                    c.workspace_kept,
                    c.cubes as Real,
                    value,
                ]
            })
            .collect()
    }
}

/// The `n` lock values of a joint with `limits`: the midpoints of `n` equal bins,
/// `lower + (k + ½)·(upper − lower)/n`, `k = 0 … n−1` (rad or m). Empty for `n = 0`.
pub fn lock_values(limits: &JointLimits, n: usize) -> Vec<Real> {
    let width = limits.span() / n as Real;
    (0..n).map(|k| limits.lower + (k as Real + 0.5) * width).collect()
}

/// The survey's lock cases of `model` after validating `settings`: joint by joint,
/// lock values in increasing order. Task 0 of a survey is the healthy arm and task
/// `n + 1` is case `n` (see [`crate::shard`] for how shards share them).
pub fn plan(model: &Model, settings: &SurveySettings) -> Result<Vec<SurveyLock>, SurveyError> {
    if settings.angles == 0 {
        return Err(SurveyError::Settings {
            field: "angles",
            message: "0: need at least one lock angle per joint".into(),
        });
    }
    if settings.angles > MAX_ANGLES {
        return Err(SurveyError::Settings {
            field: "angles",
            message: format!("{}: at most {MAX_ANGLES} lock values per joint", settings.angles),
        });
    }
    if !(settings.voxel > 0.0 && settings.voxel.is_finite()) {
        return Err(SurveyError::Settings {
            field: "voxel",
            message: format!("{}: must be a finite length > 0 (m)", settings.voxel),
        });
    }
    if settings.samples == 0 {
        return Err(SurveyError::Settings {
            field: "samples",
            message: "0: need at least one Monte Carlo sample".into(),
        });
    }
    if model.dof() < 2 {
        return Err(SurveyError::Settings {
            field: "model",
            message: format!(
                "`{}` has {} free joint(s): locking one must leave at least one free",
                model.name(),
                model.dof()
            ),
        });
    }
    Ok(model
        .joints()
        .iter()
        .enumerate()
        .flat_map(|(j, joint)| {
            lock_values(&joint.limits, settings.angles)
                .into_iter()
                .enumerate()
                .map(move |(angle_index, value)| SurveyLock {
                    joint: j,
                    number: joint.source_index + 1,
                    name: joint.name.clone(),
                    kind: joint.kind,
                    angle_index,
                    value,
                })
        })
        .collect())
}

/// Builds the dexterity map of one case (`None`: the healthy arm) and keeps what the
/// survey measures of it.
pub fn run_case(
    model: &Model,
    settings: &SurveySettings,
    lock: Option<&SurveyLock>,
    progress: &dyn Progress,
) -> Result<CaseCells, SurveyError> {
    let map_settings = settings.map_settings();
    let limit = settings.max_memory;
    let (map, degenerate) = match lock {
        None => (dexterity::build_within(model, &map_settings, limit, progress)?, None),
        Some(lock) => {
            let locked = fault::lock_one(model, lock.source_index(), lock.value)?;
            let degenerate = degenerate_warning(&locked, &settings.attitudes);
            (
                dexterity::build_within(&locked, &map_settings, limit, progress)?,
                degenerate,
            )
        }
    };
    Ok(CaseCells {
        degenerate,
        ..CaseCells::of(&map)
    })
}

/// The warning of a locked model that is degenerate for the task of `attitudes`
/// (collinear axes: D = 0 by rank, [`dexterity::rank_decides`]), else `None`.
pub fn degenerate_warning(locked: &Model, attitudes: &AttitudeSet) -> Option<String> {
    let task = attitudes.task();
    if !dexterity::rank_decides(locked, task) {
        return None;
    }
    dexterity::task_warning(locked, task, |t| format!("the attitude set `{}`", t.attitudes_hint()))
}

/// What the survey of `model` will take before anything is allocated: the
/// estimate of its largest case's map ([`MapEstimate`]; cases run one after
/// another), its peak raised by the cells every case keeps (a key and a count per cube).
pub fn estimate(model: &Model, settings: &SurveySettings) -> Result<MapEstimate, SurveyError> {
    let locks = plan(model, settings)?;
    let map_settings = settings.map_settings();
    let mut worst = MapEstimate::of(model, &map_settings);
    for lock in &locks {
        let locked = fault::lock_one(model, lock.source_index(), lock.value)?;
        let case = MapEstimate::of(&locked, &map_settings);
        if case.peak_bytes > worst.peak_bytes {
            worst = case;
        }
    }
    let per_cube = (std::mem::size_of::<[i32; 3]>() + std::mem::size_of::<u32>()) as u64;
    let kept = (locks.len() as u64 + 1)
        .saturating_mul(worst.cubes)
        .saturating_mul(per_cube);
    worst.peak_bytes = worst.peak_bytes.saturating_add(kept);
    Ok(worst)
}

/// [`estimate`], refused ([`MapError::Memory`]) when it exceeds the settings' limit.
pub fn check_memory(model: &Model, settings: &SurveySettings) -> Result<MapEstimate, SurveyError> {
    let estimate = estimate(model, settings)?;
    estimate.check(&settings.max_memory.resolve()).map_err(MapError::from)?;
    Ok(estimate)
}

/// Runs the survey of `model` (see the module docs). Cases run sequentially; each map
/// build is parallel inside and reports through `progress`. Refused before the first
/// case when its [`estimate`] exceeds the memory limit.
pub fn survey(model: &Model, settings: &SurveySettings, progress: &dyn SurveyProgress) -> Result<Survey, SurveyError> {
    check_memory(model, settings)?;
    let locks = plan(model, settings)?;
    let total = locks.len() + 1;

    progress.case_started(0, total, None);
    let healthy = run_case(model, settings, None, progress.map_progress())?;
    progress.case_finished(0, total, &measure(None, &healthy, &healthy));

    let mut cases = Vec::with_capacity(locks.len());
    for (n, lock) in locks.into_iter().enumerate() {
        progress.case_started(n + 1, total, Some(&lock));
        let cells = run_case(model, settings, Some(&lock), progress.map_progress())?;
        progress.case_finished(n + 1, total, &measure(Some(lock.clone()), &cells, &healthy));
        cases.push((lock, cells));
    }
    Ok(assemble(model.name(), settings, &healthy, cases))
}

/// The survey from the healthy arm's and every case's cells (cases in [`plan`]
/// order, all of them): the measurements, the per-joint summaries and the costliest
/// case. A survey merged from shards goes through here as the unsharded one does.
pub fn assemble(
    robot: &str,
    settings: &SurveySettings,
    healthy: &CaseCells,
    cases: Vec<(SurveyLock, CaseCells)>,
) -> Survey {
    let cases: Vec<SurveyCase> = cases
        .into_iter()
        .map(|(lock, cells)| measure(Some(lock), &cells, healthy))
        .collect();
    let joints = summarise(settings.angles, &cases);
    let costliest = cases.iter().enumerate().fold(0, |best, (n, c)| {
        if c.mean_dexterity < cases[best].mean_dexterity {
            n
        } else {
            best
        }
    });
    Survey {
        robot: robot.to_string(),
        angles: settings.angles,
        voxel: settings.voxel,
        attitudes: settings.attitudes.spec_string(),
        attitude_count: settings.attitudes.len(),
        samples: settings.samples,
        seed: settings.seed,
        healthy: measure(None, healthy, healthy),
        cases,
        joints,
        costliest,
    }
}

/// What the survey measures of one case's map: its cubes in map order, (k, j, i)
/// ascending, and how many attitudes each reaches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseCells {
    /// Cube side (m).
    pub voxel: Real,
    /// Attitudes per cube.
    pub attitude_count: usize,
    /// Cube keys `[i, j, k]`, sorted by `(k, j, i)`.
    pub keys: Vec<[i32; 3]>,
    /// Attitudes reached per cube.
    pub reached: Vec<u32>,
    /// [`SurveyCase::degenerate`]: the warning of a lock degenerate for the task.
    /// Left out of part files when `None`, so parts without it keep their hash.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub degenerate: Option<String>,
}

impl CaseCells {
    /// The cells of `map`.
    pub fn of(map: &DexterityMap) -> CaseCells {
        CaseCells {
            voxel: map.voxel(),
            attitude_count: map.attitude_count(),
            keys: map.cells().iter().map(|c| [c.key.i, c.key.j, c.key.k]).collect(),
            reached: map.cells().iter().map(|c| c.reached).collect(),
            degenerate: None,
        }
    }

    fn len(&self) -> usize {
        self.keys.len()
    }

    /// Dexterity of cube `n`, as [`DexterityMap::cell_dexterity`].
    fn dexterity(&self, n: usize) -> Real {
        self.reached[n] as Real / self.attitude_count as Real
    }

    fn index_of(&self, key: [i32; 3]) -> Option<usize> {
        self.keys
            .binary_search_by_key(&(key[2], key[1], key[0]), |k| (k[2], k[1], k[0]))
            .ok()
    }

    /// Mean dexterity, summed in cell order as [`DexterityMap::mean_dexterity`].
    fn mean_dexterity(&self) -> Real {
        if self.keys.is_empty() {
            return 0.0;
        }
        (0..self.len()).map(|n| self.dexterity(n)).sum::<Real>() / self.len() as Real
    }
}

/// The metrics of one case's cells against the healthy arm's.
fn measure(lock: Option<SurveyLock>, map: &CaseCells, healthy: &CaseCells) -> SurveyCase {
    let (mut shared, mut sum, mut healthy_sum) = (0usize, 0.0, 0.0);
    for (n, key) in map.keys.iter().enumerate() {
        if let Some(h) = healthy.index_of(*key) {
            shared += 1;
            sum += map.dexterity(n);
            healthy_sum += healthy.dexterity(h);
        }
    }
    let mean_or_zero = |total: Real| if shared == 0 { 0.0 } else { total / shared as Real };
    SurveyCase {
        lock,
        cubes: map.len(),
        volume: map.len() as Real * map.voxel.powi(3),
        reachable_cubes: map.reached.iter().filter(|&&r| r > 0).count(),
        mean_dexterity: map.mean_dexterity(),
        shared_cubes: shared,
        workspace_kept: if healthy.len() == 0 {
            0.0
        } else {
            shared as Real / healthy.len() as Real
        },
        shared_mean_dexterity: mean_or_zero(sum),
        healthy_shared_mean_dexterity: mean_or_zero(healthy_sum),
        degenerate: map.degenerate.clone(),
    }
}

/// Per-joint summaries of `cases` (joint-major, `angles` per joint, as [`plan`] orders them).
fn summarise(angles: usize, cases: &[SurveyCase]) -> Vec<JointSummary> {
    (0..cases.len() / angles)
        .map(|j| {
            let first = j * angles;
            let own = &cases[first..first + angles];
            let lock = own[0].lock.as_ref().expect("single-joint cases have a lock");
            let min = |f: fn(&SurveyCase) -> Real| own.iter().map(f).fold(Real::INFINITY, Real::min);
            let mean = |f: fn(&SurveyCase) -> Real| own.iter().map(f).sum::<Real>() / angles as Real;
            let worst_case = first
                + own.iter().enumerate().fold(0, |best, (n, c)| {
                    if c.mean_dexterity < own[best].mean_dexterity {
                        n
                    } else {
                        best
                    }
                });
            JointSummary {
                joint: j,
                number: lock.number,
                name: lock.name.clone(),
                worst_volume: min(|c| c.volume),
                mean_volume: mean(|c| c.volume),
                worst_mean_dexterity: min(|c| c.mean_dexterity),
                mean_mean_dexterity: mean(|c| c.mean_dexterity),
                worst_workspace_kept: min(|c| c.workspace_kept),
                mean_workspace_kept: mean(|c| c.workspace_kept),
                worst_case,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lock_values_are_bin_midpoints() {
        let limits = JointLimits {
            lower: -180f64.to_radians(),
            upper: 180f64.to_radians(),
        };
        let deg: Vec<Real> = lock_values(&limits, 4).iter().map(|v| v.to_degrees()).collect();
        for (got, want) in deg.iter().zip([-135.0, -45.0, 45.0, 135.0]) {
            assert!((got - want).abs() < 1e-9, "{deg:?}");
        }
        let one = lock_values(&JointLimits { lower: 0.1, upper: 0.5 }, 1);
        assert_eq!(one.len(), 1);
        assert!((one[0] - 0.3).abs() < 1e-15);
        assert!(lock_values(&limits, 0).is_empty());
    }
}
