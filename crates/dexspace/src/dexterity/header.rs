//! What a map file records about a map: [`MapHeader`], derived from the map's
//! grid, attitude set and provenance, and checked once when a map is loaded.

use super::{MAP_FORMAT_VERSION, MapBudget, MapEffort, MapError, MapSettings, WorkspaceMode};
use crate::attitude::{AttitudeKind, AttitudeSet, Task};
use crate::collision::{Checker, CollisionMode};
use crate::grid::VoxelSize;
use crate::ik::IkMethod;
use crate::math::Real;
use crate::model::{LockedJoint, Model};
use serde::{Deserialize, Serialize};

/// Everything needed to trust or reproduce a map. Nothing in it depends on the
/// run (thread count, time): equal settings give equal headers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapHeader {
    /// [`MAP_FORMAT_VERSION`].
    pub format_version: u32,
    /// dexspace version that wrote the map.
    pub tool_version: String,
    /// Robot name.
    pub robot: String,
    /// [`Model::fingerprint`] of the (locked) model, hex.
    pub model_fingerprint: String,
    /// Free joints of the mapped model.
    pub dof: usize,
    /// The locks applied to the robot.
    pub locks: Vec<LockedJoint>,
    /// Cube side.
    pub voxel: VoxelSize,
    /// The IK task of every query: `pose`, `axis` or `position` (decided by the target set).
    pub task: Task,
    /// Target set, written e.g. `euler:72`, `uniform:500`, `directions:100` or `position`.
    pub attitudes: AttitudeKind,
    /// Number of attitudes.
    pub attitude_count: usize,
    /// [`AttitudeSet::fingerprint`], hex.
    pub attitude_fingerprint: String,
    /// Monte Carlo samples.
    pub samples: usize,
    /// Workspace definition.
    pub workspace: WorkspaceMode,
    /// Workspace cubes by origin (derived from the cells; zero in
    /// [`MapHeader::expected`], which cannot know them).
    pub cubes: WorkspaceCounts,
    /// Seed.
    pub seed: u64,
    /// Effort level.
    pub effort: MapEffort,
    /// IK budget used.
    pub budget: MapBudget,
    /// IK position tolerance (m).
    pub position_tolerance: Real,
    /// IK orientation tolerance (rad).
    pub orientation_tolerance: Real,
    /// IK iterations per search.
    pub max_iterations: usize,
    /// The solver that decided the pairs: `numeric` or `analytic` (what
    /// [`IkMethod::Auto`] resolved to, never `auto`).
    pub ik: IkMethod,
    /// A failure-tolerant map (`dexspace tolerant`): the artificial ranges, and the
    /// dexterity is D_FT. Absent (not written) for an ordinary map.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerant: Option<TolerantSpec>,
    /// The collision checks the pairs passed (docs/collision.md). Absent (not
    /// written) for a kinematic map, so maps of arms without geometry keep their bytes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub collision: Option<CollisionSpec>,
}

/// A map's collision checks: what was checked and the checker's fingerprint (its
/// geometry, allowed-collision matrix, scene with margins and exemptions). Maps
/// with different specs answer different questions: a merge refuses to mix them.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CollisionSpec {
    /// `self`, `scene` or `all`.
    pub mode: CollisionMode,
    /// [`Checker::fingerprint`], hex.
    pub fingerprint: String,
}

impl CollisionSpec {
    /// The spec of `checker`.
    pub fn of(checker: &Checker) -> CollisionSpec {
        CollisionSpec {
            mode: checker.mode(),
            fingerprint: format!("{:016x}", checker.fingerprint()),
        }
    }
}

/// What makes a map failure tolerant: its bits are the attitudes reached with the
/// joints inside `ranges` and after a lock of any joint at any value of its range
/// (docs/fault-tolerance.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TolerantSpec {
    /// The artificial range of every free joint, model order.
    pub ranges: Vec<ArtificialRange>,
    /// The lock-range scan's coarse step (rad or m, `ik::lock_range`).
    pub scan_step: Real,
}

/// One joint's artificial range `[lower, upper]` (rad or m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArtificialRange {
    /// The joint, 1-based in the robot as first loaded.
    pub joint: usize,
    /// Its name.
    pub name: String,
    /// Lower end (rad or m).
    pub lower: Real,
    /// Upper end (rad or m).
    pub upper: Real,
}

/// A map's workspace cubes by origin.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct WorkspaceCounts {
    /// Cubes Monte Carlo samples fell in.
    pub sampled: usize,
    /// Cubes the workspace fill added (reached by position-only IK at the centre, no samples).
    pub added: usize,
}

/// What the header records beyond the map's grid and attitude set.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Provenance {
    tool_version: String,
    robot: String,
    model_fingerprint: String,
    dof: usize,
    locks: Vec<LockedJoint>,
    samples: usize,
    workspace: WorkspaceMode,
    seed: u64,
    effort: MapEffort,
    budget: MapBudget,
    position_tolerance: Real,
    orientation_tolerance: Real,
    max_iterations: usize,
    ik: IkMethod,
    tolerant: Option<TolerantSpec>,
    collision: Option<CollisionSpec>,
}

impl Provenance {
    /// The provenance of a map built from `model` with `settings`.
    pub(crate) fn of(model: &Model, settings: &MapSettings) -> Provenance {
        let ik = super::solver::decided_by(model, settings);
        Provenance {
            tool_version: env!("CARGO_PKG_VERSION").to_string(),
            robot: model.name().to_string(),
            model_fingerprint: model_fingerprint(model),
            dof: model.dof(),
            locks: model.locks().to_vec(),
            samples: settings.samples,
            workspace: settings.workspace,
            seed: settings.seed,
            effort: settings.effort,
            budget: settings.effort.recorded_budget(ik),
            position_tolerance: settings.ik.position_tolerance,
            orientation_tolerance: settings.ik.orientation_tolerance,
            max_iterations: settings.ik.max_iterations,
            ik,
            tolerant: None,
            collision: settings.collision.as_deref().map(CollisionSpec::of),
        }
    }

    /// This provenance as a failure-tolerant map's: the model is `healthy` (its
    /// physical limits; the pre-failure map was built within the artificial ranges).
    pub(crate) fn tolerant(self, healthy: &Model, spec: TolerantSpec) -> Provenance {
        Provenance {
            model_fingerprint: model_fingerprint(healthy),
            dof: healthy.dof(),
            locks: healthy.locks().to_vec(),
            tolerant: Some(spec),
            ..self
        }
    }

    /// The robot name.
    pub(crate) fn robot(&self) -> &str {
        &self.robot
    }

    /// The locks the model was built with.
    pub(crate) fn locks(&self) -> &[LockedJoint] {
        &self.locks
    }

    /// The model fingerprint, hex.
    pub(crate) fn model_fingerprint(&self) -> &str {
        &self.model_fingerprint
    }
}

/// [`Model::fingerprint`] as the header writes it.
pub(crate) fn model_fingerprint(model: &Model) -> String {
    format!("{:016x}", model.fingerprint())
}

fn attitude_fingerprint(attitudes: &AttitudeSet) -> String {
    format!("{:016x}", attitudes.fingerprint())
}

impl MapHeader {
    /// The header a map built from `model` and `settings` will carry.
    pub fn expected(model: &Model, settings: &MapSettings) -> MapHeader {
        let settings = super::solver::effective_settings(settings);
        MapHeader::assemble(
            &Provenance::of(model, &settings),
            settings.voxel,
            &settings.attitudes,
            WorkspaceCounts::default(),
        )
    }

    /// Whether `self` and `other` describe maps built with the same settings: equal
    /// but for the cube counts (which [`MapHeader::expected`] cannot know).
    pub fn same_settings(&self, other: &MapHeader) -> bool {
        let strip = |h: &MapHeader| MapHeader {
            cubes: WorkspaceCounts::default(),
            ..h.clone()
        };
        strip(self) == strip(other)
    }

    /// The header of a map with this provenance, cube side, attitude set and cube counts.
    pub(crate) fn assemble(
        p: &Provenance,
        voxel: VoxelSize,
        attitudes: &AttitudeSet,
        cubes: WorkspaceCounts,
    ) -> MapHeader {
        MapHeader {
            format_version: MAP_FORMAT_VERSION,
            tool_version: p.tool_version.clone(),
            robot: p.robot.clone(),
            model_fingerprint: p.model_fingerprint.clone(),
            dof: p.dof,
            locks: p.locks.clone(),
            voxel,
            task: attitudes.task(),
            attitudes: attitudes.kind(),
            attitude_count: attitudes.len(),
            attitude_fingerprint: attitude_fingerprint(attitudes),
            samples: p.samples,
            workspace: p.workspace,
            cubes,
            seed: p.seed,
            effort: p.effort,
            budget: p.budget,
            position_tolerance: p.position_tolerance,
            orientation_tolerance: p.orientation_tolerance,
            max_iterations: p.max_iterations,
            ik: p.ik,
            tolerant: p.tolerant.clone(),
            collision: p.collision.clone(),
        }
    }

    /// Splits a header read from a file into what the map keeps, rebuilding the
    /// attitude set from its description and checking it against the recorded
    /// count and fingerprint (the one check a loaded map's attitudes get).
    pub(crate) fn into_parts(self) -> Result<(Provenance, VoxelSize, AttitudeSet, WorkspaceCounts), MapError> {
        let attitudes = AttitudeSet::new(self.attitudes)?;
        if attitudes.task() != self.task {
            return Err(MapError::Settings {
                field: "task",
                message: format!(
                    "`{}` does not fit the target set `{}` (a `{}` set)",
                    self.task.name(),
                    self.attitudes,
                    attitudes.task().name()
                ),
            });
        }
        if attitudes.len() != self.attitude_count || attitude_fingerprint(&attitudes) != self.attitude_fingerprint {
            return Err(MapError::Settings {
                field: "attitudes",
                message: format!(
                    "`{}` rebuilt here ({} attitudes, fingerprint {}) does not match the header's ({} attitudes, \
                     fingerprint {})",
                    self.attitudes,
                    attitudes.len(),
                    attitude_fingerprint(&attitudes),
                    self.attitude_count,
                    self.attitude_fingerprint
                ),
            });
        }
        let provenance = Provenance {
            tool_version: self.tool_version,
            robot: self.robot,
            model_fingerprint: self.model_fingerprint,
            dof: self.dof,
            locks: self.locks,
            samples: self.samples,
            workspace: self.workspace,
            seed: self.seed,
            effort: self.effort,
            budget: self.budget,
            position_tolerance: self.position_tolerance,
            orientation_tolerance: self.orientation_tolerance,
            max_iterations: self.max_iterations,
            ik: self.ik,
            tolerant: self.tolerant,
            collision: self.collision,
        };
        Ok((provenance, self.voxel, attitudes, self.cubes))
    }
}

/// What building cost (not part of a map's identity, but the same for the same
/// settings whatever the thread count: every query's work is fixed by its seed).
/// Wall-clock time is measured by the caller and never stored in a map.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MapStats {
    /// IK queries (solve calls).
    pub ik_queries: u64,
    /// IK searches over all queries.
    pub ik_searches: u64,
    /// IK iterations over all queries.
    pub ik_iterations: u64,
    /// (cube, attitude) pairs the analytic solver decided (none of them counts as
    /// an IK query above).
    #[serde(default)]
    pub analytic_pairs: u64,
    /// (cube, attitude) pairs the [`super::Certificate`] rejected before any search.
    #[serde(default)]
    pub certificate_rejected: u64,
    /// (cube, attitude) pairs decided unreachable by the chain's generic rank, none
    /// of them searched: a degenerate lock (collinear axes) leaves fewer effective
    /// joints than the task's constraints ([`super::rank_decides`]). Not written when 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub rank_decided: u64,
    /// (cube, attitude) pairs the arm reaches kinematically but only in collision:
    /// a solution was found and every one tried collides (analytic: every branch
    /// within the limits). Not written when 0 (kinematic maps).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub collision_blocked: u64,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

impl MapStats {
    /// The effort of two disjoint parts of one build: every count adds up.
    pub fn combined(&self, other: &MapStats) -> MapStats {
        MapStats {
            ik_queries: self.ik_queries + other.ik_queries,
            ik_searches: self.ik_searches + other.ik_searches,
            ik_iterations: self.ik_iterations + other.ik_iterations,
            analytic_pairs: self.analytic_pairs + other.analytic_pairs,
            certificate_rejected: self.certificate_rejected + other.certificate_rejected,
            rank_decided: self.rank_decided + other.rank_decided,
            collision_blocked: self.collision_blocked + other.collision_blocked,
        }
    }
}
