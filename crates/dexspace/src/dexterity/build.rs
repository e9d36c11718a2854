//! The map builder: the assembly of a map from attitude blocks over the workspace
//! cubes (`seeds`), decided by the solver `solver` chooses; the stages themselves
//! live in `stages`, their parallel driver in `driver`.

use super::driver::Counters;
use super::estimate::MapEstimate;
use super::fill::FillGuard;
use super::fill::FillStart;
use super::header::WorkspaceCounts;
use super::header::{MapHeader, MapStats, Provenance};
use super::map::{DexterityMap, MapCell};
use super::profile::BuildProfile;
use super::seeds::{CubeSeeds, Cubes, neighbour_table, workspace_cubes};
use super::solver::{check_method, chosen, effective_settings, redundant, redundant_applies};
use super::stages::{Builder, PROPAGATION, PROPAGATION_AFTER_BOUNDARY, State};
use super::{Certificate, MapError, MapSettings, Progress, WorkspaceMode};
use crate::attitude::Task;
use crate::grid::{GridKey, VoxelGrid};
use crate::ik::Chosen;
use crate::math::Real;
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
    /// The workspace cubes, sorted by `(k, j, i)`: the map's cells.
    keys: Vec<GridKey>,
    /// Monte Carlo samples per cube (0 for a cube the fill added).
    samples: Vec<u32>,
    /// The numeric stages' IK seeds and neighbour lists per cube; both empty when
    /// the analytic solver (or the rank) decides the pairs, which needs neither.
    seeds: Vec<CubeSeeds>,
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
        let rank_decides = super::rank_decides(model, settings.attitudes.task());
        let numeric = !rank_decides && !decided_analytically(model, &settings);
        let (grid, sampled) = workspace_cubes(model, &settings, numeric, progress)?;
        let counters = Counters::default();
        let (grid, cubes) = match settings.workspace {
            WorkspaceMode::Sampled => (grid, Cubes::sampled(sampled, numeric)),
            WorkspaceMode::Filled => {
                let keys: Vec<GridKey> = sampled.iter().map(|c| c.key).collect();
                let dof = model.dof();
                let first_seeds: Vec<Real> = sampled.iter().flat_map(|c| c.configs[..dof].iter().copied()).collect();
                let start = FillStart {
                    keys: &keys,
                    first_seeds: &first_seeds,
                    keep_solutions: numeric,
                };
                let added = super::fill::fill(model, &settings, &start, &counters, &guard, progress)?;
                drop((keys, first_seeds));
                if added.keys.is_empty() {
                    (grid, Cubes::sampled(sampled, numeric))
                } else {
                    let cubes = Cubes::merged(model, sampled, added, numeric);
                    // Added cubes may lie outside the samples' bounding box.
                    (
                        VoxelGrid::from_size_keys(settings.voxel, cubes.lo(), cubes.hi())?,
                        cubes,
                    )
                }
            }
        };
        let neighbours = if numeric {
            neighbour_table(&grid, &cubes.keys)
        } else {
            Vec::new()
        };
        Ok(Prepared {
            model,
            settings,
            grid,
            keys: cubes.keys,
            samples: cubes.samples,
            seeds: cubes.seeds,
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
        self.keys.len()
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
        let sampled = self.samples.iter().filter(|&&n| n > 0).count();
        WorkspaceCounts {
            sampled,
            added: self.keys.len() - sampled,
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
            return Ok((self.rank_decided_block(attitudes), BuildProfile::default()));
        }
        let settings = &self.settings;
        let builder = self.builder(attitudes, progress);
        let healthy_7r = redundant(self.model, settings);
        if let Some(ik) = healthy_7r
            .as_ref()
            .and_then(|c| c.solver(settings.ik.position_tolerance, settings.ik.orientation_tolerance))
        {
            let bits = builder.redundant_pass(&ik)?;
            let block = AttitudeBlock::new(attitudes, bits, builder.counters.stats(), self.no_blocked());
            return Ok((block, builder.profile.into_inner().unwrap_or_else(|e| e.into_inner())));
        }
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
        let mut state = State::try_new(self.keys.len(), attitudes.len(), self.model.dof(), checks)?;
        builder.seeded_pass(&self.seeds, &mut state)?;
        builder.propagate(PROPAGATION, &mut state)?;
        let budget = settings.effort.budget();
        if budget.boundary_restarts > 0 || budget.boundary_seeds > 0 {
            builder.boundary_pass(&self.seeds, &mut state)?;
            builder.propagate(PROPAGATION_AFTER_BOUNDARY, &mut state)?;
        }
        let bits = (0..self.keys.len()).flat_map(|cell| state.bitset(cell)).collect();
        let blocked = (0..self.keys.len()).map(|cell| state.blocked(cell)).collect();
        let block = AttitudeBlock::new(attitudes, bits, builder.counters.stats(), self.keep_blocked(blocked));
        Ok((block, builder.profile.into_inner().unwrap_or_else(|e| e.into_inner())))
    }

    /// The block when the chain's rank decides every pair unreachable: no bit set, no IK.
    fn rank_decided_block(&self, attitudes: &[usize]) -> AttitudeBlock {
        let words = attitudes.len().div_ceil(64);
        AttitudeBlock {
            attitudes: attitudes.to_vec(),
            bits: vec![0; self.keys.len() * words],
            stats: MapStats {
                rank_decided: (self.keys.len() * attitudes.len()) as u64,
                ..MapStats::default()
            },
            blocked: self.no_blocked(),
        }
    }

    /// The stages' shared state for the block `attitudes`: cube centres, the
    /// certificate of a pose task, the collision broad phase per target.
    fn builder<'a>(&'a self, attitudes: &'a [usize], progress: &'a dyn Progress) -> Builder<'a> {
        let settings = &self.settings;
        Builder {
            model: self.model,
            settings,
            centres: self.keys.iter().map(|&k| self.grid.centre(k)).collect(),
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
        }
    }

    /// Per cube, no pair blocked: zeros with collision checks, else empty.
    fn no_blocked(&self) -> Vec<u32> {
        self.keep_blocked(vec![0; self.keys.len()])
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
        let collision = self.settings.collision.is_some();
        let no_blocked = self.no_blocked();
        let Prepared {
            model,
            settings,
            keys,
            samples,
            seeds,
            neighbours,
            fill_stats,
            ..
        } = self;
        drop((seeds, neighbours));
        let n_att = settings.attitudes.len();
        let blocked = merge_blocked(&blocks, no_blocked, keys.len())?;
        let (bits, stats) = merge_blocks(blocks, keys.len(), n_att, fill_stats)?;
        let cells = keys
            .into_iter()
            .zip(samples)
            .map(|(key, samples)| MapCell {
                key,
                samples,
                reached: 0,
            })
            .collect();
        let map = DexterityMap::assemble_sorted(
            Provenance::of(model, &settings),
            settings.voxel,
            settings.attitudes.clone(),
            stats,
            cells,
            bits,
        )?;
        // The cells are the sorted keys: the blocked counts are in map order already.
        if collision { map.with_blocked(blocked) } else { Ok(map) }
    }
}

/// The blocked counts per cube of `blocks` summed onto `total` (zeros with collision
/// checks, else empty; a block without counts adds none).
fn merge_blocked(blocks: &[AttitudeBlock], mut total: Vec<u32>, n_cells: usize) -> Result<Vec<u32>, MapError> {
    for block in blocks {
        if block.blocked.len() == total.len() {
            total.iter_mut().zip(&block.blocked).for_each(|(t, b)| *t += b);
        } else if !block.blocked.is_empty() {
            return Err(MapError::Settings {
                field: "attitude block",
                message: format!("has {} blocked counts for {n_cells} cubes", block.blocked.len()),
            });
        }
    }
    Ok(total)
}

/// The map's bits (`ceil(n_att / 64)` words per cube) and statistics from `blocks`
/// over `n_cells` cubes, after the fill's `stats`; one block of every attitude in
/// order is the map's bits as they are.
fn merge_blocks(
    blocks: Vec<AttitudeBlock>,
    n_cells: usize,
    n_att: usize,
    mut stats: MapStats,
) -> Result<(Vec<u64>, MapStats), MapError> {
    let words = n_att.div_ceil(64);
    let mut seen = vec![false; n_att];
    let bad = |message: String| MapError::Settings {
        field: "attitude block",
        message,
    };
    for block in &blocks {
        if block.bits.len() != n_cells * block.words() {
            return Err(bad(format!(
                "has {} words, expected {}",
                block.bits.len(),
                n_cells * block.words()
            )));
        }
        for &a in &block.attitudes {
            if a >= n_att || std::mem::replace(&mut seen[a], true) {
                return Err(bad(format!("attitude {a} is out of range or in two blocks")));
            }
        }
        stats = stats.combined(&block.stats);
    }
    let whole = blocks.len() == 1 && blocks[0].attitudes.iter().copied().eq(0..n_att);
    if whole {
        let block = blocks.into_iter().next().expect("one block");
        return Ok((block.bits, stats));
    }
    let mut bits = vec![0u64; n_cells * words];
    for block in &blocks {
        let own = block.words();
        for cell in 0..n_cells {
            let src = &block.bits[cell * own..(cell + 1) * own];
            for (m, &a) in block.attitudes.iter().enumerate() {
                if src[m / 64] >> (m % 64) & 1 == 1 {
                    bits[cell * words + a / 64] |= 1 << (a % 64);
                }
            }
        }
    }
    Ok((bits, stats))
}

/// Whether the analytic solver decides the pairs of a build (as
/// [`Prepared::build_block_profiled`] chooses it): then no numeric stage runs, and
/// the cubes keep neither seeds nor neighbour lists.
fn decided_analytically(model: &Model, settings: &MapSettings) -> bool {
    if redundant_applies(model, settings) {
        return true;
    }
    match chosen(model, settings) {
        Ok(Chosen::Analytic(_)) => true,
        Ok(Chosen::Axis(c)) => c
            .solver(settings.ik.position_tolerance, settings.ik.orientation_tolerance)
            .is_some(),
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::AttitudeSet;
    use crate::dexterity::PROCESS_BASELINE;
    use crate::grid::VoxelSize;
    use crate::ik::IkMethod;

    fn settings(method: IkMethod) -> MapSettings {
        MapSettings {
            voxel: VoxelSize::new(2.0).unwrap(),
            attitudes: AttitudeSet::euler_grid(72.0).unwrap(),
            samples: 3000,
            workspace: WorkspaceMode::Filled,
            seed: 1,
            effort: super::super::MapEffort::Fast,
            ik: MapSettings::default_ik(),
            method,
            collision: None,
        }
    }

    /// The analytic path keeps neither per-cube seeds nor neighbour lists, and its
    /// estimate counts no per-pair numeric state: with joint 6 locked the paper arm
    /// decomposes (closed form); the same map by LM keeps both, and its estimate holds
    /// the per-pair state (with the paper's 125 attitudes, more than the whole
    /// analytic estimate beyond the process).
    #[test]
    fn the_analytic_path_allocates_no_numeric_state() {
        let arm = crate::model::Model::load("paper-7r").unwrap();
        let locked = crate::fault::lock_one(&arm, 5, 149f64.to_radians()).unwrap();
        let analytic = Prepared::new(&locked, &settings(IkMethod::Auto), &super::super::NoProgress).unwrap();
        assert!(analytic.cube_count() > 100, "{}", analytic.cube_count());
        assert!(analytic.seeds.is_empty() && analytic.neighbours.is_empty());
        let numeric = Prepared::new(&locked, &settings(IkMethod::Numeric), &super::super::NoProgress).unwrap();
        assert_eq!(numeric.keys, analytic.keys, "the fill does not depend on the solver");
        assert_eq!(numeric.seeds.len(), numeric.cube_count());
        assert_eq!(numeric.neighbours.len(), numeric.cube_count());
        let (a, n) = (
            MapEstimate::of(&locked, &settings(IkMethod::Auto)),
            MapEstimate::of(&locked, &settings(IkMethod::Numeric)),
        );
        assert!(!a.numeric && n.numeric);
        assert_eq!(a.build_state(a.cubes), 0);
        assert!(n.build_state(n.cubes) > 0);
        let state = n.build_state(n.cubes);
        assert!(n.peak_bytes >= PROCESS_BASELINE + state, "{n:?}");
        assert!(a.peak_bytes < PROCESS_BASELINE + state, "{a:?} holds the state {state}");
    }
}
