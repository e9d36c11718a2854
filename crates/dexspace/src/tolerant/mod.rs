//! The failure-tolerant dexterity space (Roberts, Jamisola & Maciejewski 2007;
//! Bader & Maciejewski 2020; docs/fault-tolerance.md).
//!
//! The healthy arm works inside artificial ranges `A = ∏[a_i⁻, a_i⁺]` within its
//! limits. Per cube of the map's grid, the attitudes reached with the joints in
//! `A` (the pre-failure map of the arm limited to `A`) are intersected with the
//! attitudes reached after a lock of every joint `i` at every value of
//! `[a_i⁻, a_i⁺]`, the other joints keeping their physical limits (the lock-range
//! scan's `forall`, [`crate::ik::lock_range`]). `D_FT = |intersection| / |set|`
//! is stored as the map's dexterity; the header records the ranges
//! ([`TolerantSpec`]). For the position task `D_FT ∈ {0, 1}`: the cubes of
//! `F(A) = W_A ∩ ⋂_i ⋂_c W_i(c)`.
//!
//! The worst failure of a cube: for each joint, the lock value at which its scans
//! failed for the most attitudes (its most frequent witness; ties: the smaller
//! value); of these candidate locks, the one removing the most of the cube's
//! pre-failure attitudes, counted exactly at that value; ties: the lower joint
//! number. It is a lower bound of the worst lock over the continuum (only the
//! witnesses are counted).
//!
//! Each cube's result depends on that cube alone, so the map is the same whatever
//! the thread count.

mod checkpoint;
mod cube;
mod optimise;
mod request;

pub use checkpoint::{BLOCK_CUBES, PRE_FOLDER};
pub use optimise::{DEFAULT_MAX_ITERATIONS, MIN_STEP, OptimiseOptions, OptimiseStep, Optimised, optimise};
pub use request::{DEFAULT_SCAN_STEP, JointRange, SCAN_RESTARTS, TolerantRequest};

use crate::attitude::Task;
use crate::dexterity::{
    self, ArtificialRange, DexterityMap, MapError, MapEstimate, MemoryRefusal, Progress, TolerantSpec, rank_decides,
};
use crate::ik::lock_range::{LockFamily, LockScanError, LockScanOptions};
use crate::io::policy::Outputs;
use crate::math::{Real, Vector3};
use crate::model::{JointLimits, Model};
use crate::request::RequestError;
use serde::Serialize;
use std::path::Path;

/// Why a tolerant build did not run.
#[derive(Debug, thiserror::Error)]
pub enum TolerantError {
    /// A request field is wrong (one line naming it).
    #[error(transparent)]
    Request(#[from] RequestError),
    /// The pre-failure map's build failed (or was cancelled).
    #[error(transparent)]
    Map(#[from] MapError),
    /// The build would exceed `max_memory`.
    #[error(transparent)]
    Memory(#[from] Box<MemoryRefusal>),
    /// A lock scan could not be set up.
    #[error(transparent)]
    Scan(#[from] LockScanError),
    /// The checkpoint folder cannot be used (`tolerant --checkpoint`).
    #[error(transparent)]
    Checkpoint(#[from] crate::dexterity::checkpoint::CheckpointError),
}

/// The worst failures of the cubes, by joint.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorstFailures {
    /// The joint, 1-based in the robot as first loaded.
    pub joint: usize,
    /// Its name.
    pub name: String,
    /// Cubes whose worst failure is a lock of this joint.
    pub cubes: usize,
}

/// One cube's worst failure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct WorstFailure {
    /// The joint, 1-based in the robot as first loaded.
    pub joint: usize,
    /// The lock value (rad or m).
    pub value: Real,
    /// Pre-failure attitudes of the cube the lock removes.
    pub removed: u32,
}

/// The tolerant stage's answer: per cube (cell order) its tolerant bitset and worst
/// failure.
type Scanned = (Vec<Vec<u64>>, Vec<Option<WorstFailure>>);

/// What a tolerant build found (JSON of `dexspace tolerant`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TolerantSummary {
    /// Robot name.
    pub robot: String,
    /// The task (`pose`, `axis`, `position`).
    pub task: Task,
    /// Cube side l (m).
    pub voxel: Real,
    /// Attitudes per cube.
    pub attitudes: usize,
    /// The artificial ranges A (rad or m), model order.
    pub ranges: Vec<ArtificialRange>,
    /// Workspace cubes of the pre-failure map (joints inside A).
    pub workspace_cubes: usize,
    /// Cubes with D > 0 before the failure (joints inside A).
    pub cubes_before: usize,
    /// Cubes with D_FT > 0.
    pub tolerant_cubes: usize,
    /// `tolerant_cubes × l³` (m³).
    pub tolerant_volume: Real,
    /// `tolerant_cubes × l²` (m²) when every workspace cube centre lies in one plane
    /// (a planar arm), else `None`.
    pub tolerant_area: Option<Real>,
    /// Mean D before the failure over the workspace cubes.
    pub mean_dexterity_before: Real,
    /// Mean D_FT over the workspace cubes.
    pub mean_dexterity: Real,
    /// Worst failures by joint (cubes with a failure removing at least one attitude).
    pub worst_failures: Vec<WorstFailures>,
    /// Locks in the ranges that leave the task unreachable by the rank (collinear
    /// axes): one warning each; they remove every attitude of the pose/axis task.
    pub degenerate: Vec<String>,
    /// The scan's coarse step (rad or m).
    pub scan_step: Real,
    /// [`build_soft`] only (`--optimise-ranges --soft`): the soft tolerant volume
    /// (m³; area, m², for a planar arm): the sum over the cubes reached before a
    /// failure of each one's best, over its attitudes, product over joints of the
    /// share of the joint's lock samples in A that keep it, times l³ (l²). At least
    /// the tolerant volume, at most the volume reached before a failure.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub soft_objective: Option<Real>,
}

/// A failure-tolerant map with its summary and per-cube worst failures.
#[derive(Debug, Clone)]
pub struct Tolerant {
    /// The map: its bits are the tolerant attitudes, its D is D_FT.
    pub map: DexterityMap,
    /// The summary.
    pub summary: TolerantSummary,
    /// Per workspace cube (map cell order): the worst failure, `None` when no lock
    /// removes an attitude (or the cube has none).
    pub worst: Vec<Option<WorstFailure>>,
}

/// What a tolerant build will take: the pre-failure map's estimate plus the
/// tolerant bitsets and the scanners' locked models.
#[derive(Debug, Clone)]
pub struct TolerantEstimate {
    /// The pre-failure map's build.
    pub map: MapEstimate,
    /// Bytes added by the tolerant stage.
    pub scan_bytes: u64,
    /// Upper bound of the lock scans' coarse evaluations (pairs × joints × samples).
    pub scan_evaluations: u64,
}

/// Bytes of one locked model with its solver, for the estimate (a 7-joint model
/// with its analytic solver's tables is about 3 KiB; rounded up).
const MODEL_BYTES: u64 = 8 * 1024;

impl TolerantEstimate {
    /// The estimate with the tolerant stage's bytes added to the peak.
    pub fn total(&self) -> MapEstimate {
        let mut total = self.map.clone();
        total.peak_bytes += self.scan_bytes;
        total
    }
}

/// The estimate of `request` on `model`, before anything is allocated.
pub fn estimate(model: &Model, request: &TolerantRequest) -> Result<TolerantEstimate, TolerantError> {
    let limits = request.limits(model)?;
    let limited = model
        .with_limits(&limits)
        .map_err(|e| RequestError::new("range", "", e.to_string()))?;
    let map = request.map.estimate(&limited);
    let samples: u64 = limits
        .iter()
        .map(|l| ((l.span() / request.scan_step).ceil().max(1.0) as u64).next_power_of_two() + 1)
        .sum();
    let words = request.map.attitudes.len().div_ceil(64) as u64;
    let threads = rayon::current_num_threads() as u64;
    Ok(TolerantEstimate {
        scan_bytes: map.cubes * words * 8 * 2 + samples * MODEL_BYTES * (1 + threads),
        scan_evaluations: map.pairs * samples,
        map,
    })
}

/// Builds the failure-tolerant map of `request` on `model` (see the module docs):
/// refused past `request.map.max_memory` before anything is built.
pub fn build(model: &Model, request: &TolerantRequest, progress: &dyn Progress) -> Result<Tolerant, TolerantError> {
    build_checkpointed(model, request, progress, None, &Outputs::default())
}

/// [`build`] with a checkpoint folder (`tolerant --checkpoint`, [`checkpoint`]'s module
/// docs): finished work is saved there through `outputs` at once and reused by a run of
/// the same build; the map is the same.
pub fn build_checkpointed(
    model: &Model,
    request: &TolerantRequest,
    progress: &dyn Progress,
    checkpoint: Option<&Path>,
    outputs: &Outputs,
) -> Result<Tolerant, TolerantError> {
    build_inner(model, request, progress, checkpoint, outputs, false)
}

/// [`build`] with the soft tolerant volume (area for a planar arm) in
/// [`TolerantSummary::soft_objective`]: the ascent's second key
/// ([`OptimiseOptions::soft`]). Every lock sample of every joint is evaluated for
/// every pre-failure attitude (no early stop), so it costs more than [`build`];
/// the map and the other fields are [`build`]'s.
pub fn build_soft(
    model: &Model,
    request: &TolerantRequest,
    progress: &dyn Progress,
) -> Result<Tolerant, TolerantError> {
    build_inner(model, request, progress, None, &Outputs::default(), true)
}

fn build_inner(
    model: &Model,
    request: &TolerantRequest,
    progress: &dyn Progress,
    checkpoint: Option<&Path>,
    outputs: &Outputs,
    soft: bool,
) -> Result<Tolerant, TolerantError> {
    let limits = request.limits(model)?;
    estimate(model, request)?
        .total()
        .check(&request.map.max_memory.resolve())?;
    let limited = model
        .with_limits(&limits)
        .map_err(|e| RequestError::new("range", "", e.to_string()))?;
    let settings = request.map.settings_for(&limited)?;
    let limit = request.map.max_memory;
    let pre = match checkpoint {
        None => dexterity::build_within(&limited, &settings, limit, progress)?,
        Some(dir) => {
            let pre_dir = dir.join(PRE_FOLDER);
            let whole = crate::shard::Shard::WHOLE;
            dexterity::checkpoint::build_share(&limited, &settings, whole, Some(&pre_dir), limit, progress, outputs)
                .map_err(|e| match e {
                    dexterity::checkpoint::CheckpointError::Map(m) => TolerantError::Map(m),
                    other => TolerantError::Checkpoint(other),
                })?
        }
    };
    let task = settings.attitudes.task();
    let options = LockScanOptions {
        step: request.scan_step,
        // LM's full budget, not the map's fast one: `forall` loses an attitude at the
        // first miss of 129 samples, so a false negative costs more than a search.
        ik: crate::ik::IkOptions {
            position_tolerance: settings.ik.position_tolerance,
            orientation_tolerance: settings.ik.orientation_tolerance,
            random_restarts: SCAN_RESTARTS,
            ..crate::ik::IkOptions::default()
        },
        method: settings.method,
        seed: settings.seed,
        ..LockScanOptions::default()
    };
    let families = model
        .joints()
        .iter()
        .zip(&limits)
        .map(|(j, l)| LockFamily::new(model, j.source_index, l.lower, l.upper, &options))
        .collect::<Result<Vec<_>, _>>()?;
    let (degenerate, warnings) = degenerate_locks(model, &families, task);
    let blocks = checkpoint
        .map(|dir| checkpoint::CubeBlocks::open(dir, model, &pre, &limits, request.scan_step, outputs))
        .transpose()?;
    let ((bits, worst), soft_cubes) =
        cube::scan_all(&pre, &families, &degenerate, task, soft, progress, blocks.as_ref())?;
    let spec = TolerantSpec {
        ranges: artificial_ranges(model, &limits),
        scan_step: request.scan_step,
    };
    let map = pre.tolerant_from(model, spec.clone(), bits)?;
    let mut summary = summarise(model, &pre, &map, &worst, spec, warnings);
    if soft {
        let l = summary.voxel;
        summary.soft_objective = Some(
            soft_cubes
                * if summary.tolerant_area.is_some() {
                    l * l
                } else {
                    l.powi(3)
                },
        );
    }
    Ok(Tolerant { map, summary, worst })
}

/// Per joint: the first coarse sample whose lock the rank decides (collinear axes),
/// with a warning naming it.
fn degenerate_locks(model: &Model, families: &[LockFamily], task: Task) -> (Vec<Option<usize>>, Vec<String>) {
    let mut warnings = Vec::new();
    let found = families
        .iter()
        .zip(model.joints())
        .map(|(f, j)| {
            let k = f.models().iter().position(|m| rank_decides(m, task))?;
            let value = crate::model::JointValue::new(j.kind, f.values()[k]);
            let why =
                dexterity::task_warning(&f.models()[k], task, |t| format!("the {} task", t.name())).unwrap_or_default();
            warnings.push(format!(
                "joint {} `{}` locked at {value} (within its range): {why}; that lock removes every attitude",
                j.source_index + 1,
                j.name
            ));
            Some(k)
        })
        .collect();
    (found, warnings)
}

fn artificial_ranges(model: &Model, limits: &[JointLimits]) -> Vec<ArtificialRange> {
    model
        .joints()
        .iter()
        .zip(limits)
        .map(|(j, l)| ArtificialRange {
            joint: j.source_index + 1,
            name: j.name.clone(),
            lower: l.lower,
            upper: l.upper,
        })
        .collect()
}

fn summarise(
    model: &Model,
    pre: &DexterityMap,
    map: &DexterityMap,
    worst: &[Option<WorstFailure>],
    spec: TolerantSpec,
    degenerate: Vec<String>,
) -> TolerantSummary {
    let l = map.voxel();
    let tolerant_cubes = map.reachable_cells();
    let centres: Vec<Vector3<Real>> = map.cells().iter().map(|c| map.centre(c.key)).collect();
    let worst_failures = model
        .joints()
        .iter()
        .filter_map(|j| {
            let number = j.source_index + 1;
            let cubes = worst.iter().flatten().filter(|w| w.joint == number).count();
            (cubes > 0).then(|| WorstFailures {
                joint: number,
                name: j.name.clone(),
                cubes,
            })
        })
        .collect();
    TolerantSummary {
        robot: model.name().to_string(),
        task: map.attitudes().task(),
        voxel: l,
        attitudes: map.attitude_count(),
        ranges: spec.ranges,
        workspace_cubes: map.len(),
        cubes_before: pre.reachable_cells(),
        tolerant_cubes,
        tolerant_volume: tolerant_cubes as Real * l.powi(3),
        tolerant_area: coplanar(&centres, l).then_some(tolerant_cubes as Real * l * l),
        mean_dexterity_before: pre.mean_dexterity(),
        mean_dexterity: map.mean_dexterity(),
        worst_failures,
        degenerate,
        scan_step: spec.scan_step,
        soft_objective: None,
    }
}

/// Relative distance (in cube sides) within which points count as in one plane.
const PLANE_TOLERANCE: Real = 1e-9;

/// Whether every point lies in one plane (fewer than 4 points always do).
fn coplanar(points: &[Vector3<Real>], l: Real) -> bool {
    let eps = PLANE_TOLERANCE * l;
    let Some(p0) = points.first() else { return true };
    let Some(p1) = points.iter().find(|p| (*p - p0).norm() > eps) else {
        return true;
    };
    let u = p1 - p0;
    let Some(normal) = points
        .iter()
        .map(|p| u.cross(&(p - p0)))
        .find(|n| n.norm() > eps * u.norm())
    else {
        return true;
    };
    let n = normal.normalize();
    points.iter().all(|p| n.dot(&(p - p0)).abs() <= eps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coplanar_points() {
        let flat: Vec<Vector3<Real>> = (0..5).map(|i| Vector3::new(i as Real, (i * i) as Real, 0.0)).collect();
        assert!(coplanar(&flat, 1.0));
        let mut solid = flat.clone();
        solid.push(Vector3::new(0.0, 0.0, 1.0));
        assert!(!coplanar(&solid, 1.0));
        assert!(coplanar(&flat[..2], 1.0));
    }
}
