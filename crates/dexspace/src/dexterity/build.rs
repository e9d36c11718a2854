//! The map builder: the assembly of a map from attitude blocks over the workspace
//! cubes (`seeds`), decided by the solver `solver` chooses; the stages themselves
//! live in `stages`, their parallel driver in `driver`.

use super::driver::Counters;
use super::estimate::MapEstimate;
use super::fill::FillGuard;
use super::header::WorkspaceCounts;
use super::header::{MapHeader, MapStats, Provenance};
use super::map::{DexterityMap, MapCell};
use super::profile::BuildProfile;
use super::seeds::{CubeSeeds, neighbour_table, workspace_cubes};
use super::solver::{check_method, chosen, effective_settings};
use super::stages::{Builder, PROPAGATION, PROPAGATION_AFTER_BOUNDARY, State};
use super::{Certificate, MapError, MapSettings, Progress, WorkspaceMode};
use crate::attitude::Task;
use crate::grid::{GridKey, VoxelGrid};
use crate::ik::Chosen;
use crate::memory::MemoryLimit;
use crate::model::Model;
use std::sync::Mutex;

/// Builds the dexterity map of `model` (already locked, if it is a failed arm).
/// The result depends only on `model` and `settings`, not on the thread count.
/// The memory limit is the machine's available memory ([`build_within`]).
pub fn build(model: &Model, settings: &MapSettings, progress: &dyn Progress) -> Result<DexterityMap, MapError> {
    build_within(model, settings, MemoryLimit::Available, progress)
}

/// [`build`] under `limit`: refused ([`MapError::Memory`]) before anything is
/// allocated when the [`MapEstimate`] exceeds it, or when the flood fill outgrows it.
pub fn build_within(
    model: &Model,
    settings: &MapSettings,
    limit: MemoryLimit,
    progress: &dyn Progress,
) -> Result<DexterityMap, MapError> {
    let prepared = Prepared::new_within(model, settings, limit, progress)?;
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
    build_profiled_within(model, settings, MemoryLimit::Available, progress)
}

/// [`build_profiled`] under `limit` (as [`build_within`]).
pub fn build_profiled_within(
    model: &Model,
    settings: &MapSettings,
    limit: MemoryLimit,
    progress: &dyn Progress,
) -> Result<(DexterityMap, BuildProfile), MapError> {
    let prepared = Prepared::new_within(model, settings, limit, progress)?;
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
    /// Per cube (map order), the block's pairs reached only in collision; empty
    /// without collision checks.
    pub blocked: Vec<u32>,
}

impl AttitudeBlock {
    /// A block with its blocked pairs counted into its statistics.
    fn new(attitudes: &[usize], bits: Vec<u64>, stats: MapStats, blocked: Vec<u32>) -> AttitudeBlock {
        AttitudeBlock {
            attitudes: attitudes.to_vec(),
            bits,
            stats: MapStats {
                collision_blocked: blocked.iter().map(|&b| u64::from(b)).sum(),
                ..stats
            },
            blocked,
        }
    }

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
    /// Every pair is unreachable by the chain's generic rank ([`super::rank_decides`]).
    rank_decides: bool,
}

impl<'m> Prepared<'m> {
    /// Validates `settings`, samples the workspace and finds its cubes, under the
    /// machine's available memory ([`Prepared::new_within`]).
    pub fn new(model: &'m Model, settings: &MapSettings, progress: &dyn Progress) -> Result<Prepared<'m>, MapError> {
        Prepared::new_within(model, settings, MemoryLimit::Available, progress)
    }

    /// [`Prepared::new`] under `limit`, for a build of every attitude at once.
    pub fn new_within(
        model: &'m Model,
        settings: &MapSettings,
        limit: MemoryLimit,
        progress: &dyn Progress,
    ) -> Result<Prepared<'m>, MapError> {
        Prepared::prepare(model, settings, limit, settings.attitudes.len(), progress)
    }

    /// [`Prepared::new_within`] for builds of `block` attitudes at a time: refused
    /// when the [`MapEstimate`] exceeds `limit`, and the flood fill guarded by it.
    pub(crate) fn prepare(
        model: &'m Model,
        settings: &MapSettings,
        limit: MemoryLimit,
        block: usize,
        progress: &dyn Progress,
    ) -> Result<Prepared<'m>, MapError> {
        if settings.samples == 0 {
            return Err(MapError::Settings {
                field: "samples",
                message: "must be at least 1".into(),
            });
        }
        settings.ik.validate()?;
        check_method(model, settings)?;
        let settings = effective_settings(settings);
        let guard = FillGuard {
            estimate: MapEstimate::of_block(model, &settings, block),
            budget: limit.resolve(),
        };
        guard.estimate.check(&guard.budget)?;
        let (grid, mut cubes) = workspace_cubes(model, &settings, progress)?;
        let counters = Counters::default();
        let grid = match settings.workspace {
            WorkspaceMode::Sampled => grid,
            WorkspaceMode::Filled => {
                if super::fill::fill(model, &settings, &mut cubes, &counters, &guard, progress)? == 0 {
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
        let rank_decides = super::rank_decides(model, settings.attitudes.task());
        Ok(Prepared {
            model,
            settings,
            grid,
            cubes,
            neighbours,
            fill_stats: counters.stats(),
            rank_decides,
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
        if self.rank_decides {
            let words = attitudes.len().div_ceil(64);
            let block = AttitudeBlock {
                attitudes: attitudes.to_vec(),
                bits: vec![0; self.cubes.len() * words],
                stats: MapStats {
                    rank_decided: (self.cubes.len() * attitudes.len()) as u64,
                    ..MapStats::default()
                },
                blocked: self.no_blocked(),
            };
            return Ok((block, BuildProfile::default()));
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
            target_check: settings
                .collision
                .as_deref()
                .and_then(crate::collision::TargetCheck::new),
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
            let (bits, blocked) = builder.analytic_pass(&ik)?;
            let block = AttitudeBlock::new(attitudes, bits, builder.counters.stats(), self.keep_blocked(blocked));
            return Ok((block, builder.profile.into_inner().unwrap_or_else(|e| e.into_inner())));
        }
        let checks = settings.collision.is_some();
        let mut state = State::try_new(self.cubes.len(), attitudes.len(), self.model.dof(), checks)?;
        builder.seeded_pass(&self.cubes, &mut state)?;
        builder.propagate(PROPAGATION, &mut state)?;
        let budget = settings.effort.budget();
        if budget.boundary_restarts > 0 || budget.boundary_seeds > 0 {
            builder.boundary_pass(&self.cubes, &mut state)?;
            builder.propagate(PROPAGATION_AFTER_BOUNDARY, &mut state)?;
        }
        let bits = (0..self.cubes.len()).flat_map(|cell| state.bitset(cell)).collect();
        let blocked = (0..self.cubes.len()).map(|cell| state.blocked(cell)).collect();
        let block = AttitudeBlock::new(attitudes, bits, builder.counters.stats(), self.keep_blocked(blocked));
        Ok((block, builder.profile.into_inner().unwrap_or_else(|e| e.into_inner())))
    }

    /// Per cube, no pair blocked: zeros with collision checks, else empty.
    fn no_blocked(&self) -> Vec<u32> {
        self.keep_blocked(vec![0; self.cubes.len()])
    }

    /// `blocked` with collision checks, else empty.
    fn keep_blocked(&self, blocked: Vec<u32>) -> Vec<u32> {
        if self.settings.collision.is_some() {
            blocked
        } else {
            Vec::new()
        }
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
        let mut blocked = self.no_blocked();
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
            if block.blocked.len() == blocked.len() {
                blocked.iter_mut().zip(&block.blocked).for_each(|(t, b)| *t += b);
            } else if !block.blocked.is_empty() {
                return Err(bad(format!(
                    "has {} blocked counts for {n_cells} cubes",
                    block.blocked.len()
                )));
            }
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
        let map = DexterityMap::assemble(
            Provenance::of(self.model, &self.settings),
            self.settings.voxel,
            self.settings.attitudes.clone(),
            stats,
            cells_bits,
        )?;
        if self.settings.collision.is_some() {
            let mut ordered = vec![0; map.len()];
            for (c, b) in self.cubes.iter().zip(blocked) {
                ordered[map.cell_index(c.key).expect("a cube of the map")] = b;
            }
            map.with_blocked(ordered)
        } else {
            Ok(map)
        }
    }
}
