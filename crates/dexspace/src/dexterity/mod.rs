//! The dexterity map (paper §2.3.2, Eq. 3; docs/conventions.md §4–§5).
//!
//! For every workspace cube (a cube of the voxel grid that Monte Carlo samples
//! fell in) and every attitude `R_a` of an [`AttitudeSet`], inverse kinematics
//! decides whether the tool pose `[R_a, centre]` is reachable; the cube's
//! dexterity is `D = (reached attitudes) / (attitudes)`. The map keeps, per cube,
//! the bitset of reached attitudes, so later queries can ask for one attitude.
//!
//! Building is the expensive step, so the builder spends IK effort where it
//! changes the answer:
//! 1. **seeded pass** — every (cube, attitude) query starts from the Monte Carlo
//!    configurations that landed in the cube, nearest in tool orientation first,
//!    then a few random restarts;
//! 2. **propagation** — an attitude reached in a cube seeds the same attitude in
//!    each neighbouring cube where it is not yet reached (continuation across a
//!    1-cube step converges in a few iterations); repeated until nothing changes;
//!    Every neighbour that reaches the attitude is tried ([`FAST_NEIGHBOUR_TRIES`]):
//!    a neighbour's solution may lie on an IK branch that ends before the cube;
//! 3. **boundary seeds** — queries still unreached next to several cubes that reach
//!    the same attitude ([`FAST_BOUNDARY_MIN_NEIGHBOURS`]) get the cube's other
//!    Monte Carlo seeds ([`FAST_BOUNDARY_SEEDS`], other branches), then propagation
//!    runs again. The figures each budget comes from are at its constant;
//!    `dexspace bench map` shows them per stage.
//!
//! Every pass reads only the state left by the previous pass and every query's
//! generator is seeded from `(seed, cube, attitude)`, so the map is identical for
//! the same settings whatever the thread count. [`MapEffort::Exhaustive`] is the
//! reference mode (a large restart budget) used to measure the fast mode's
//! false-negative rate.
//!
//!
//! Where the chain decomposes ([`crate::ik::analytic::AnalyticIk`]) and the task is
//! `pose`, [`crate::ik::IkMethod::Auto`] (the default) skips all of that: every
//! (cube, attitude) pair is decided exactly by the analytic solver, within the
//! joint limits, in one stage. Elsewhere the numerical stages run, and the
//! [`Certificate`] (necessary conditions from the link geometry) rejects pairs
//! that no configuration can reach before any LM search.
//!
//! The module is split by concept: [`map`] (the map and its queries), [`header`]
//! (what a map file records), [`mapfile`] (the `.dexmap` file), `estimate` (the
//! cubes, pairs and memory of a build before it starts), `seeds` (the
//! workspace cubes and their IK seeds), `solver` (the choice of the deciding
//! solver), `build` (the assembly of a map), `stages` (the analytic and numerical
//! stages), `driver` (the one parallel driver of every stage), `certificate` (the
//! unreachability certificates), `audit` (the reference re-check) and [`quality`]
//! (the optional per-cube best local measure, computed on a finished map).

mod audit;
mod build;
pub mod certificate;
pub mod checkpoint;
mod driver;
mod estimate;
mod fill;
pub mod header;
mod keybits;
pub mod map;
pub mod mapfile;
pub mod profile;
pub mod quality;
mod quality_spec;
mod request;
mod seeds;
pub mod shard;
mod solver;
mod stages;
mod task_fit;

pub use crate::grid::interior_holes;
pub use audit::{Audit, audit};
pub use build::{AttitudeBlock, Prepared, build, build_profiled, build_profiled_within, build_within};
pub use certificate::Certificate;
pub use estimate::{MapEstimate, MemoryRefusal, PROCESS_BASELINE};
pub use header::{ArtificialRange, CollisionSpec, MapHeader, MapStats, TolerantSpec, WorkspaceCounts};
pub use map::{DexterityMap, MapCell};
pub use profile::{BuildProfile, StageFigures};
pub use quality_spec::{MapQuality, QualityMeasure, QualitySpec};
pub use request::{DEFAULT_ATTITUDES, DEFAULT_SAMPLES, DEFAULT_VOXEL, MapRequest};
pub use solver::decided_by;
pub use task_fit::{rank_decides, task_warning};

use crate::attitude::{AttitudeError, AttitudeSet, Task};
use crate::collision::Checker;
use crate::grid::{GridError, VoxelSize};
use crate::ik::{IkMethod, IkOptions, TaskMask};
use crate::workspace::WorkspaceError;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Version of the map format and of the builder's semantics. 2: the build time
/// left the file (content identity), locks record their joint kind. 3: the
/// header records the workspace definition and its sampled and added cube counts,
/// and the task (`pose`, `axis`, `position`). 4: the header records the solver
/// that decided the pairs (`numeric` or `analytic`), the statistics the pairs
/// the analytic solver decided and the certificates rejected.
pub const MAP_FORMAT_VERSION: u32 = 4;

/// Most Monte Carlo configurations kept per cube as IK seeds.
pub const SEEDS_PER_CUBE: usize = 16;

/// IK iterations per search of the fast mode (see [`MapSettings::default_ik`]).
/// Also the propagation searches' limit: it sits near the 99th percentile of their
/// converged searches (23 iterations on the joint-4 map, l = 1 m, Δ = 72°; the
/// largest 30), and capping them at 23 saved 0.05 % of propagation iterations (the
/// failing searches end on the stall and progress checks, 9.5 iterations on
/// average) while losing 23 reachable pairs, so propagation keeps this limit.
pub const FAST_MAX_ITERATIONS: usize = 30;
/// Stalled iterations after which a fast-mode search gives up.
pub const FAST_STALL_ITERATIONS: usize = 4;
/// Window (iterations) of the fast mode's progress check.
pub const FAST_PROGRESS_WINDOW: usize = 5;
/// Error-energy ratio the fast mode's progress window must reach.
pub const FAST_PROGRESS_RATIO: f64 = 0.5;
/// IK iterations per search of the reference searches (exhaustive mode, audit).
pub const REFERENCE_MAX_ITERATIONS: usize = 100;
/// Stalled iterations after which a reference search gives up.
pub const REFERENCE_STALL_ITERATIONS: usize = 6;

/// How hard the builder tries before calling an attitude unreachable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MapEffort {
    /// The default: seeded pass, propagation, boundary restarts.
    Fast,
    /// Reference mode: every seed, a large random-restart budget, full propagation.
    Exhaustive,
}

crate::names::named_enum!(MapEffort, "map effort", {
    MapEffort::Fast => "fast",
    MapEffort::Exhaustive => "exhaustive",
});

/// The IK budget of each stage (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct MapBudget {
    /// Monte Carlo seeds tried per query in the seeded pass.
    pub sample_seeds: usize,
    /// Random restarts per query in the seeded pass.
    pub first_pass_restarts: usize,
    /// Most neighbour solutions tried per query during propagation.
    pub neighbour_tries: usize,
    /// Random restarts per unreached query next to a cube that reaches its attitude.
    pub boundary_restarts: usize,
    /// Monte Carlo seeds of the query's own cube tried after the seeded pass's
    /// (next nearest in tool orientation) per unreached query next to a cube that
    /// reaches its attitude. Not written when 0 (maps before the re-budget).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub boundary_seeds: usize,
    /// Neighbouring cubes reaching the attitude that a query needs for the boundary
    /// stage (0 or 1: one). Not written when 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub boundary_min_neighbours: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// Monte Carlo seeds per query of the fast seeded pass.
pub const FAST_SAMPLE_SEEDS: usize = 2;
/// Neighbour solutions the fast propagation tries per query: every neighbour
/// (26) that reaches the attitude. Measured on the joint-4 map (`bench map --lock
/// 4=75 --ik numeric`, l = 1 m, Δ = 72°): 6 tries left 1063 of the 159 224
/// reachable pairs unreached (0.67 %), 26 left 303, for 46 % more propagation queries
/// (1.04 M → 1.52 M); the misses sit next to 10–11 reached neighbours (all 1063 of
/// them next to at least one; 927 at the workspace's edge; 52 within 5° of a joint
/// limit), on an IK branch only some of their solutions continue to. On the joint-6
/// map (`--lock 6=149`) the unreached reachable pairs after propagation went from
/// 71 to 6 of 330 106.
pub const FAST_NEIGHBOUR_TRIES: usize = 26;
/// Monte Carlo seeds of the boundary stage: the cube's remaining seeds. Measured on
/// the joint-4 map: after full propagation, the cube's other 14 seeds reach 250
/// more pairs (303 → 61 unreached after the last propagation), where 3 random
/// restarts reached 12 (with 6 neighbour tries 58, for 13 % of the build's time),
/// so the random restarts went; 6 seeds left 124 unreached. The price: the stage
/// makes 1.6 M searches on the joint-4 map and 0.9 M on the joint-6 map (with
/// [`FAST_BOUNDARY_MIN_NEIGHBOURS`]), where it reaches only 5 pairs (6 → 1
/// unreached): almost every query it makes is unreachable and passes the certificates.
pub const FAST_BOUNDARY_SEEDS: usize = SEEDS_PER_CUBE - FAST_SAMPLE_SEEDS;
/// Neighbouring cubes reaching the attitude that a fast boundary query needs: every
/// one of the 1063 reachable pairs the joint-4 map missed before the re-budget had
/// at least 6 (most 10–13). Measured: 6 instead of 1 cuts the boundary stage's
/// queries by 19 % on the joint-4 map (2.00 M → 1.61 M) and 45 % on the joint-6 map
/// (1.62 M → 0.90 M), with the same pairs reached (61 and 1 missed).
pub const FAST_BOUNDARY_MIN_NEIGHBOURS: usize = 6;
/// The fast budget before the re-budget of issue 11 (6 neighbour tries, 3 boundary
/// restarts, no boundary seeds): what the header of an analytic map records, so
/// that analytic maps, which run no numerical stage, stay byte-identical.
pub(crate) const FORMAT_4_FAST_BUDGET: MapBudget = MapBudget {
    sample_seeds: FAST_SAMPLE_SEEDS,
    first_pass_restarts: 0,
    neighbour_tries: 6,
    boundary_restarts: 3,
    boundary_seeds: 0,
    boundary_min_neighbours: 0,
};

impl MapEffort {
    /// The budget of this effort level.
    pub fn budget(self) -> MapBudget {
        match self {
            MapEffort::Fast => MapBudget {
                sample_seeds: FAST_SAMPLE_SEEDS,
                first_pass_restarts: 0,
                neighbour_tries: FAST_NEIGHBOUR_TRIES,
                boundary_restarts: 0,
                boundary_seeds: FAST_BOUNDARY_SEEDS,
                boundary_min_neighbours: FAST_BOUNDARY_MIN_NEIGHBOURS,
            },
            MapEffort::Exhaustive => MapBudget {
                sample_seeds: SEEDS_PER_CUBE,
                first_pass_restarts: 100,
                neighbour_tries: 26,
                boundary_restarts: 0,
                boundary_seeds: 0,
                boundary_min_neighbours: 0,
            },
        }
    }

    /// The budget a map's header records: [`MapEffort::budget`], but for a map the
    /// analytic solver decides, the fast budget of format 4 ([`FORMAT_4_FAST_BUDGET`]).
    pub(crate) fn recorded_budget(self, decided_by: IkMethod) -> MapBudget {
        match (self, decided_by) {
            (MapEffort::Fast, IkMethod::Analytic) => FORMAT_4_FAST_BUDGET,
            _ => self.budget(),
        }
    }
}

/// Which cubes are workspace cubes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WorkspaceMode {
    /// The paper's definition: the cubes Monte Carlo samples fell in. Fine grids
    /// have holes (cubes inside the workspace that no sample hit).
    Sampled,
    /// The sampled cubes, then a flood fill to closure: every cube next to the
    /// workspace whose centre position-only IK reaches is added, layer by layer,
    /// until a layer adds nothing.
    Filled,
}

crate::names::named_enum!(WorkspaceMode, "workspace mode", {
    WorkspaceMode::Sampled => "sampled",
    WorkspaceMode::Filled => "filled",
});

/// Everything that determines a map.
#[derive(Debug, Clone)]
pub struct MapSettings {
    /// Cube side `l`.
    pub voxel: VoxelSize,
    /// The attitudes tested at each cube centre.
    pub attitudes: AttitudeSet,
    /// Monte Carlo samples of the workspace.
    pub samples: usize,
    /// Workspace definition: sampled cubes only, or closed by a flood fill.
    pub workspace: WorkspaceMode,
    /// Seed of every random process.
    pub seed: u64,
    /// Effort level.
    pub effort: MapEffort,
    /// IK tolerances and per-search iteration limit (restarts come from the budget).
    pub ik: IkOptions,
    /// Which solver decides the (cube, attitude) pairs: [`IkMethod::Auto`] takes the
    /// analytic one where the chain decomposes and the task is `pose`;
    /// [`IkMethod::Analytic`] on any other chain or task is a settings error.
    pub method: IkMethod,
    /// The collision checks (docs/collision.md): a pair counts as reached only with
    /// a collision-free solution. `None`: the kinematic map. The checker belongs to
    /// the robot as loaded (the model built may be a locked model of it); the
    /// header records its mode and fingerprint.
    pub collision: Option<Arc<Checker>>,
}

impl MapSettings {
    /// Default IK settings for map queries: tolerances 1e-6 m / 1e-6 rad, at most
    /// [`FAST_MAX_ITERATIONS`] iterations per search, abandoned after
    /// [`FAST_STALL_ITERATIONS`] stalled iterations or when
    /// [`FAST_PROGRESS_WINDOW`] iterations do not reduce the error energy by
    /// [`FAST_PROGRESS_RATIO`]. Most queries are unreachable, so the cost of a map
    /// is the cost of giving up; these limits were tuned on the paper's joint-6
    /// map against the audit (`dexspace bench map`). The exhaustive mode lifts
    /// them ([`MapSettings::reference_ik`]).
    pub fn default_ik() -> IkOptions {
        IkOptions {
            max_iterations: FAST_MAX_ITERATIONS,
            stall_iterations: FAST_STALL_ITERATIONS,
            progress_window: FAST_PROGRESS_WINDOW,
            progress_ratio: FAST_PROGRESS_RATIO,
            ..IkOptions::default()
        }
    }

    /// `ik` without the fast mode's early exits, as the exhaustive mode and the
    /// audit search: [`REFERENCE_MAX_ITERATIONS`] iterations, no progress check.
    pub fn reference_ik(ik: &IkOptions) -> IkOptions {
        IkOptions {
            max_iterations: REFERENCE_MAX_ITERATIONS,
            stall_iterations: REFERENCE_STALL_ITERATIONS,
            progress_window: 0,
            ..ik.clone()
        }
    }
}

/// Errors while building, saving or loading a map.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// Bad settings.
    #[error("map: {field} {message}")]
    Settings {
        /// The setting.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// A model does not match the one a map was built from.
    #[error("map was built for a different robot model (fingerprint {map} in the map, {model} for `{robot}`)")]
    WrongModel {
        /// The map's model fingerprint, hex.
        map: String,
        /// The given model's fingerprint, hex.
        model: String,
        /// The given model's robot name.
        robot: String,
    },
    /// The voxel grid could not be made.
    #[error("map: {0}")]
    Grid(#[from] GridError),
    /// The attitude set recorded in a map could not be rebuilt.
    #[error("map: {0}")]
    Attitudes(#[from] AttitudeError),
    /// Workspace sampling failed.
    #[error("map: {0}")]
    Workspace(#[from] WorkspaceError),
    /// IK rejected its input (a bug if it happens: inputs are validated here).
    #[error("map: {0}")]
    Ik(#[from] crate::ik::IkError),
    /// The build would need more memory than its limit ([`MapEstimate`]), refused
    /// before anything was allocated or when the flood fill outgrew the limit.
    #[error("{0}")]
    Memory(Box<MemoryRefusal>),
    /// The build was cancelled through [`Progress::cancelled`]; nothing was kept.
    #[error("map: build cancelled")]
    Cancelled,
    /// The model a map header describes could not be rebuilt.
    #[error("map: {0}")]
    Model(#[from] crate::model::ModelError),
    /// A lock recorded in a map header could not be applied.
    #[error("map: {0}")]
    Lock(#[from] crate::fault::LockError),
}

impl From<Box<MemoryRefusal>> for MapError {
    fn from(refusal: Box<MemoryRefusal>) -> MapError {
        MapError::Memory(refusal)
    }
}

/// Progress reporting for long builds; implemented by the CLI with a progress bar.
pub trait Progress: Sync {
    /// A stage with `total` units of work begins.
    fn start(&self, stage: &str, total: u64);
    /// `n` more units are done.
    fn advance(&self, n: u64);
    /// The stage is done.
    fn finish(&self);
    /// Whether the caller wants the build stopped: checked before every item of
    /// every stage, so a build ends with [`MapError::Cancelled`] within one item's
    /// work (a cube's attitudes, milliseconds) of the request. Default: never.
    fn cancelled(&self) -> bool {
        false
    }
}

/// A [`Progress`] that reports nothing.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {}
    fn finish(&self) {}
}

/// The IK mask of a map's queries: the task's, or for the pose task `pose_mask`
/// (the settings' own, [`TaskMask::Full`] by default).
pub(crate) fn task_mask(task: Task, pose_mask: TaskMask) -> TaskMask {
    match task {
        Task::Pose => pose_mask,
        Task::Axis => TaskMask::Axis,
        Task::Position => TaskMask::Position,
    }
}

/// Salt of the boundary-restart stage's random streams (apart from the seeded pass's).
pub(crate) const BOUNDARY_SALT: u64 = 0xB0B0;
/// Salt of the workspace fill's random streams.
pub(crate) const FILL_SALT: u64 = 0xF111;
/// Salt of the audit's random streams.
pub(crate) const AUDIT_SALT: u64 = 0xA0D1;

/// The seed of query `(a, b)` (cube, attitude) of a stream seeded by `seed`:
/// independent streams per query, whatever thread runs it.
pub(crate) fn mix(seed: u64, a: u64, b: u64) -> u64 {
    // SplitMix64 finaliser over a combination (its published constants).
    let mut z = seed ^ a.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ b.wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
