//! The map builder: workspace cubes from Monte Carlo samples, the choice of the
//! deciding solver, and the assembly of a map from attitude blocks; the stages
//! themselves live in `stages`, their parallel driver in `driver`.

use super::driver::Counters;
use super::header::WorkspaceCounts;
use super::header::{MapHeader, MapStats, Provenance};
use super::map::{DexterityMap, MapCell};
use super::profile::BuildProfile;
use super::stages::{Builder, PROPAGATION, PROPAGATION_AFTER_BOUNDARY, State};
use super::{Certificate, MapEffort, MapError, MapSettings, Progress, SEEDS_PER_CUBE, WorkspaceMode};
use crate::attitude::Task;
use crate::grid::{GridError, GridKey, NEIGHBOUR_OFFSETS, VoxelGrid};
use crate::ik::{self, Chosen, IkMethod, IkOptions, SolverUnavailable, SolverUse, TaskMask};
use crate::math::{Real, Rotation3};
use crate::model::Model;
use crate::workspace;
use rayon::prelude::*;
use std::sync::Mutex;

/// The settings a build actually uses: the reference mode searches without the
/// fast mode's early exits.
pub(crate) fn effective_settings(settings: &MapSettings) -> MapSettings {
    match settings.effort {
        MapEffort::Fast => settings.clone(),
        MapEffort::Exhaustive => MapSettings {
            ik: MapSettings::reference_ik(&settings.ik),
            ..settings.clone()
        },
    }
}

/// The solver that decides the pairs of a map of `model` built with `settings`:
/// [`ik::choose`] for the map's task at its IK tolerances.
pub(crate) fn chosen<'m>(model: &'m Model, settings: &MapSettings) -> Result<Chosen<'m>, SolverUnavailable> {
    let options = IkOptions {
        mask: super::task_mask(settings.attitudes.task(), TaskMask::Full),
        ..settings.ik.clone()
    };
    ik::choose(model, settings.method, &options, SolverUse::Queries)
}

/// The solver that decides the pairs of a map of `model` built with `settings`:
/// [`IkMethod::Analytic`] or [`IkMethod::Numeric`] (what the header records).
pub fn decided_by(model: &Model, settings: &MapSettings) -> IkMethod {
    chosen(model, settings).map_or(IkMethod::Numeric, |c| c.method())
}

/// Why `settings` ask for the analytic solver where it cannot decide the pairs.
fn check_method(model: &Model, settings: &MapSettings) -> Result<(), MapError> {
    chosen(model, settings).map(|_| ()).map_err(|e| MapError::Settings {
        field: "ik",
        message: format!("analytic: {e}"),
    })
}

/// Builds the dexterity map of `model` (already locked, if it is a failed arm).
/// The result depends only on `model` and `settings`, not on the thread count.
pub fn build(model: &Model, settings: &MapSettings, progress: &dyn Progress) -> Result<DexterityMap, MapError> {
    let prepared = Prepared::new(model, settings, progress)?;
    let all: Vec<usize> = (0..prepared.attitude_count()).collect();
    let block = prepared.build_block(&all, progress)?;
    prepared.finish(vec![block])
}

/// [`build`] with the per-stage figures of the build (time, IK effort, pairs
/// reached, iterations per converged query); the map is the same.
pub fn build_profiled(
    model: &Model,
    settings: &MapSettings,
    progress: &dyn Progress,
) -> Result<(DexterityMap, BuildProfile), MapError> {
    let prepared = Prepared::new(model, settings, progress)?;
    let all: Vec<usize> = (0..prepared.attitude_count()).collect();
    let (block, profile) = prepared.build_block_profiled(&all, progress)?;
    Ok((prepared.finish(vec![block])?, profile))
}

/// The reached bits of some attitudes in every cube of a [`Prepared`] build.
#[derive(Debug, Clone, PartialEq)]
pub struct AttitudeBlock {
    /// The attitudes (indices into the attitude set), increasing.
    pub attitudes: Vec<usize>,
    /// [`AttitudeBlock::words`] words per cube, cubes in map order: bit `m` is `attitudes[m]`.
    pub bits: Vec<u64>,
    /// IK effort spent on the block.
    pub stats: MapStats,
}

impl AttitudeBlock {
    /// Words per cube, `ceil(attitudes / 64)`.
    pub fn words(&self) -> usize {
        self.attitudes.len().div_ceil(64)
    }
}

/// The attitude-independent part of a build: the workspace cubes with their IK
/// seeds and neighbours. Every stage combines results of one attitude only (an
/// attitude reached in a cube seeds the same attitude in its neighbours), and every
/// query's generator is seeded from `(seed, cube, attitude)`, so any set of
/// attitudes built on its own ([`Prepared::build_block`]) gets exactly the bits those
/// attitudes have in the whole map. Shards and checkpoints rely on this.
pub struct Prepared<'m> {
    model: &'m Model,
    settings: MapSettings,
    grid: VoxelGrid,
    cubes: Vec<CubeSeeds>,
    neighbours: Vec<Vec<u32>>,
    /// IK effort of the workspace fill (added to the map's once, in `finish`).
    fill_stats: MapStats,
}

impl<'m> Prepared<'m> {
    /// Validates `settings`, samples the workspace and finds its cubes.
    pub fn new(model: &'m Model, settings: &MapSettings, progress: &dyn Progress) -> Result<Prepared<'m>, MapError> {
        if settings.samples == 0 {
            return Err(MapError::Settings {
                field: "samples",
                message: "must be at least 1".into(),
            });
        }
        settings.ik.validate()?;
        check_method(model, settings)?;
        let settings = effective_settings(settings);
        let (grid, mut cubes) = workspace_cubes(model, &settings, progress)?;
        let counters = Counters::default();
        let grid = match settings.workspace {
            WorkspaceMode::Sampled => grid,
            WorkspaceMode::Filled => {
                if super::fill::fill(model, &settings, &mut cubes, &counters, progress)? == 0 {
                    grid
                } else {
                    // Added cubes may lie outside the samples' bounding box.
                    let first = cubes.first().expect("added cubes").key;
                    let (lo, hi) = cubes.iter().fold((first, first), |(lo, hi), c| {
                        (
                            GridKey::new(lo.i.min(c.key.i), lo.j.min(c.key.j), lo.k.min(c.key.k)),
                            GridKey::new(hi.i.max(c.key.i), hi.j.max(c.key.j), hi.k.max(c.key.k)),
                        )
                    });
                    VoxelGrid::from_size_keys(settings.voxel, lo, hi)?
                }
            }
        };
        let neighbours = neighbour_table(&grid, &cubes);
        Ok(Prepared {
            model,
            settings,
            grid,
            cubes,
            neighbours,
            fill_stats: counters.stats(),
        })
    }

    /// Attitudes of the map.
    pub fn attitude_count(&self) -> usize {
        self.settings.attitudes.len()
    }

    /// Workspace cubes.
    pub fn cube_count(&self) -> usize {
        self.cubes.len()
    }

    /// The header of the map this build makes.
    pub fn header(&self) -> MapHeader {
        MapHeader::assemble(
            &Provenance::of(self.model, &self.settings),
            self.settings.voxel,
            &self.settings.attitudes,
            self.workspace_counts(),
        )
    }

    /// Workspace cubes by origin.
    fn workspace_counts(&self) -> WorkspaceCounts {
        let sampled = self.cubes.iter().filter(|c| c.samples > 0).count();
        WorkspaceCounts {
            sampled,
            added: self.cubes.len() - sampled,
        }
    }

    /// Runs every stage for `attitudes` (increasing, each below
    /// [`Prepared::attitude_count`]) and returns their bits.
    pub fn build_block(&self, attitudes: &[usize], progress: &dyn Progress) -> Result<AttitudeBlock, MapError> {
        Ok(self.build_block_profiled(attitudes, progress)?.0)
    }

    /// [`Prepared::build_block`] with the per-stage figures of the block's build.
    pub fn build_block_profiled(
        &self,
        attitudes: &[usize],
        progress: &dyn Progress,
    ) -> Result<(AttitudeBlock, BuildProfile), MapError> {
        let n_att = self.attitude_count();
        if attitudes.windows(2).any(|w| w[0] >= w[1]) || attitudes.last().is_some_and(|&a| a >= n_att) {
            return Err(MapError::Settings {
                field: "attitudes",
                message: format!("block {attitudes:?} is not increasing below {n_att}"),
            });
        }
        let settings = &self.settings;
        let builder = Builder {
            model: self.model,
            settings,
            centres: self.cubes.iter().map(|c| self.grid.centre(c.key)).collect(),
            rotations: settings.attitudes.rotations(),
            block: attitudes,
            neighbours: &self.neighbours,
            counters: Counters::default(),
            progress,
            certificate: match settings.attitudes.task() {
                Task::Pose => Certificate::new(self.model),
                Task::Position | Task::Axis => None,
            },
            profile: Mutex::new(BuildProfile::default()),
        };
        let chosen = chosen(self.model, settings).ok();
        let axis_ik = match &chosen {
            Some(Chosen::Axis(c)) => c.solver(settings.ik.position_tolerance, settings.ik.orientation_tolerance),
            _ => None,
        };
        let analytic = match &chosen {
            Some(Chosen::Analytic(a)) => Some(a.clone()),
            _ => axis_ik.map(|a| a.pose_solver().clone()),
        };
        if let Some(ik) = analytic {
            let bits = builder.analytic_pass(&ik)?;
            let block = AttitudeBlock {
                attitudes: attitudes.to_vec(),
                bits,
                stats: builder.counters.stats(),
            };
            return Ok((block, builder.profile.into_inner().unwrap_or_else(|e| e.into_inner())));
        }
        let mut state = State::try_new(self.cubes.len(), attitudes.len(), self.model.dof())?;
        builder.seeded_pass(&self.cubes, &mut state)?;
        builder.propagate(PROPAGATION, &mut state)?;
        let budget = settings.effort.budget();
        if budget.boundary_restarts > 0 || budget.boundary_seeds > 0 {
            builder.boundary_pass(&self.cubes, &mut state)?;
            builder.propagate(PROPAGATION_AFTER_BOUNDARY, &mut state)?;
        }
        let block = AttitudeBlock {
            attitudes: attitudes.to_vec(),
            bits: (0..self.cubes.len()).flat_map(|cell| state.bitset(cell)).collect(),
            stats: builder.counters.stats(),
        };
        Ok((block, builder.profile.into_inner().unwrap_or_else(|e| e.into_inner())))
    }

    /// Drops the fill's IK effort from the statistics `finish` reports (for every
    /// shard but the first, which alone counts it).
    pub(crate) fn forget_fill_stats(&mut self) {
        self.fill_stats = MapStats::default();
    }

    /// The map from `blocks` (each attitude in at most one; attitudes in none stay
    /// unreached, as in a shard's share).
    pub fn finish(self, blocks: Vec<AttitudeBlock>) -> Result<DexterityMap, MapError> {
        let n_att = self.attitude_count();
        let words = n_att.div_ceil(64);
        let n_cells = self.cubes.len();
        let mut seen = vec![false; n_att];
        let mut bits = vec![0u64; n_cells * words];
        let mut stats = self.fill_stats.clone();
        let bad = |message: String| MapError::Settings {
            field: "attitude block",
            message,
        };
        for block in &blocks {
            let own = block.words();
            if block.bits.len() != n_cells * own {
                return Err(bad(format!(
                    "has {} words, expected {}",
                    block.bits.len(),
                    n_cells * own
                )));
            }
            for &a in &block.attitudes {
                if a >= n_att || std::mem::replace(&mut seen[a], true) {
                    return Err(bad(format!("attitude {a} is out of range or in two blocks")));
                }
            }
            stats = stats.combined(&block.stats);
            for cell in 0..n_cells {
                let src = &block.bits[cell * own..(cell + 1) * own];
                for (m, &a) in block.attitudes.iter().enumerate() {
                    if src[m / 64] >> (m % 64) & 1 == 1 {
                        bits[cell * words + a / 64] |= 1 << (a % 64);
                    }
                }
            }
        }
        let cells_bits = self
            .cubes
            .iter()
            .enumerate()
            .map(|(cell, c)| {
                let cell_info = MapCell {
                    key: c.key,
                    samples: c.samples,
                    reached: 0,
                };
                (cell_info, bits[cell * words..(cell + 1) * words].to_vec())
            })
            .collect();
        DexterityMap::assemble(
            Provenance::of(self.model, &self.settings),
            self.settings.voxel,
            self.settings.attitudes.clone(),
            stats,
            cells_bits,
        )
    }
}

/// Per-cube IK seeds: Monte Carlo configurations, or the fill's solution.
pub(super) struct CubeSeeds {
    pub(super) key: GridKey,
    pub(super) samples: u32,
    pub(super) configs: Vec<Real>,
    pub(super) rotations: Vec<Rotation3<Real>>,
}

/// Samples the workspace and returns its grid and its cubes with their seed
/// configurations (nearest the centre first), in linear-index order.
fn workspace_cubes(
    model: &Model,
    settings: &MapSettings,
    progress: &dyn Progress,
) -> Result<(VoxelGrid, Vec<CubeSeeds>), MapError> {
    progress.start("workspace samples", settings.samples as u64);
    let report = |n: u64| progress.advance(n);
    let samples = workspace::sample_with_progress(model, settings.samples, settings.seed, &report)?;
    progress.finish();
    let grid = VoxelGrid::new(&samples.bounds, settings.voxel.get()).map_err(|e| match e {
        GridError::TooLarge { .. } => MapError::Settings {
            field: "voxel",
            message: format!(
                "{} is too small for this workspace: the grid would not fit in memory ({e})",
                settings.voxel
            ),
        },
        e => MapError::Grid(e),
    })?;
    let occupancy = workspace::occupied_voxels_with_seeds(&samples, &grid, SEEDS_PER_CUBE);
    let dof = model.dof();
    // Occupancy is in linear-index order, i.e. sorted by (k, j, i): deterministic.
    let cubes = occupancy
        .voxels
        .par_iter()
        .map(|v| {
            let mut configs = Vec::with_capacity(v.seeds.len() * dof);
            let mut rotations = Vec::with_capacity(v.seeds.len());
            for &s in &v.seeds {
                let q = samples.configuration(s).expect("seed index from occupancy");
                configs.extend_from_slice(q);
                rotations.push(crate::kinematics::tool_pose(model, q).rotation);
            }
            CubeSeeds {
                key: v.key,
                samples: v.count.min(u32::MAX as usize) as u32,
                configs,
                rotations,
            }
        })
        .collect();
    Ok((grid, cubes))
}

/// Per cube, the indices of its neighbouring workspace cubes, face neighbours
/// first (they are the best continuation seeds).
fn neighbour_table(grid: &VoxelGrid, cubes: &[CubeSeeds]) -> Vec<Vec<u32>> {
    const NONE: u32 = u32::MAX;
    let mut slot = vec![NONE; grid.len()];
    for (n, c) in cubes.iter().enumerate() {
        slot[grid.index_of(c.key).expect("a cube of the grid")] = n as u32;
    }
    let cell_of_key = |key: GridKey| -> Option<u32> {
        let i = grid.index_of(key)?;
        (slot[i] != NONE).then_some(slot[i])
    };
    let mut offsets = NEIGHBOUR_OFFSETS;
    offsets.sort_by_key(|o| o.iter().map(|v| v.abs()).sum::<i32>());
    cubes
        .iter()
        .map(|c| {
            offsets
                .iter()
                .filter_map(|&[di, dj, dk]| c.key.checked_offset(di, dj, dk).and_then(cell_of_key))
                .collect()
        })
        .collect()
}
