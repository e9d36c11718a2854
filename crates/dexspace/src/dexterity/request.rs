//! [`MapRequest`]: a dexterity map as a user asks for it (`dexspace map`, `bench
//! map`, Python's `DexterityMap.build`), every field already of its checked type.

use super::{MapEffort, MapEstimate, MapSettings, MemoryRefusal, WorkspaceMode, solver};
use crate::attitude::{AttitudeSet, Task};
use crate::collision::Checker;
use crate::grid::VoxelSize;
use crate::ik::IkMethod;
use crate::memory::MemoryLimit;
use crate::model::Model;
use crate::request::RequestError;
use std::num::NonZeroUsize;
use std::sync::Arc;

/// Default Monte Carlo samples: enough to hit every cube of a 1 m grid over an
/// 11 m arm many times (the paper's 1000 leaves most cubes empty).
pub const DEFAULT_SAMPLES: usize = 200_000;

/// The default attitude set: the paper's Euler grid, Δ = 72°, 125 attitudes.
pub const DEFAULT_ATTITUDES: &str = "euler:72";

/// Default cube side (m): the paper's.
pub const DEFAULT_VOXEL: f64 = 1.0;

/// A map request: what the user chooses; [`MapRequest::settings_for`] adds the IK
/// budget and checks the solver against the model. The task follows from the
/// attitude set (`directions:N` → axis, `position` → position, else pose). Build
/// it with `dexterity::build_within(model, &settings, request.max_memory, …)`.
#[derive(Debug, Clone)]
pub struct MapRequest {
    /// Cube side `l`.
    pub voxel: VoxelSize,
    /// The targets tested at each cube centre.
    pub attitudes: AttitudeSet,
    /// Monte Carlo samples of the workspace.
    pub samples: NonZeroUsize,
    /// Seed of every random process.
    pub seed: u64,
    /// Workspace cubes: sampled, or closed by the flood fill (default).
    pub workspace: WorkspaceMode,
    /// Fast (default) or the exhaustive reference mode.
    pub effort: MapEffort,
    /// The solver deciding the pairs; `auto` by default.
    pub ik: IkMethod,
    /// How much memory the build may use: the machine's available memory by default.
    /// Not part of the map: only whether it is built.
    pub max_memory: MemoryLimit,
    /// The collision checks ([`MapSettings::collision`]); `None` by default.
    pub collision: Option<Arc<Checker>>,
}

impl Default for MapRequest {
    /// The CLI's defaults: 1 m cubes, `euler:72`, 200 000 samples, seed 1, filled
    /// workspace, fast effort, `auto` solver.
    fn default() -> MapRequest {
        MapRequest {
            voxel: VoxelSize::new(DEFAULT_VOXEL).expect("1 m is a valid cube side"),
            attitudes: AttitudeSet::euler_grid(72.0).expect("72 divides 360"),
            samples: NonZeroUsize::new(DEFAULT_SAMPLES).expect("non-zero"),
            seed: 1,
            workspace: WorkspaceMode::Filled,
            effort: MapEffort::Fast,
            ik: IkMethod::Auto,
            max_memory: MemoryLimit::Available,
            collision: None,
        }
    }
}

impl MapRequest {
    /// The task of the attitude set.
    pub fn task(&self) -> Task {
        self.attitudes.task()
    }

    /// What building this request for `model` will take, before anything is
    /// allocated ([`MapEstimate`]; `settings_for` checks the solver).
    pub fn estimate(&self, model: &Model) -> MapEstimate {
        MapEstimate::of(model, &self.settings())
    }

    /// [`MapRequest::estimate`], refused when it exceeds [`MapRequest::max_memory`].
    pub fn check_memory(&self, model: &Model) -> Result<MapEstimate, Box<MemoryRefusal>> {
        let estimate = self.estimate(model);
        estimate.check(&self.max_memory.resolve())?;
        Ok(estimate)
    }

    /// The settings of this request without the model check.
    pub fn settings(&self) -> MapSettings {
        MapSettings {
            voxel: self.voxel,
            attitudes: self.attitudes.clone(),
            samples: self.samples.get(),
            workspace: self.workspace,
            seed: self.seed,
            effort: self.effort,
            ik: MapSettings::default_ik(),
            method: self.ik,
            collision: self.collision.clone(),
        }
    }

    /// The settings for `model`: [`MapRequest::settings`], and `ik analytic` only
    /// where the analytic solver decides the pairs (an error of field `ik` otherwise).
    pub fn settings_for(&self, model: &Model) -> Result<MapSettings, RequestError> {
        let settings = self.settings();
        solver::available(model, &settings)
            .map_err(|e| RequestError::new("ik", self.ik, e.to_string()).or_use(&["numeric", "auto"]))?;
        Ok(settings)
    }
}
