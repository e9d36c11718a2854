//! The map builder: workspace cubes from Monte Carlo samples, then the seeded
//! pass, propagation and boundary restarts (see the module docs of
//! [`crate::dexterity`]), each run by one parallel driver, [`Builder::stage`].

use super::header::WorkspaceCounts;
use super::header::{MapHeader, MapStats, Provenance};
use super::map::{DexterityMap, MapCell};
use super::{BOUNDARY_SALT, MapEffort, MapError, MapSettings, Progress, SEEDS_PER_CUBE, WorkspaceMode, mix};
use crate::attitude::Task;
use crate::grid::{GridError, GridKey, NEIGHBOUR_OFFSETS, VoxelGrid};
use crate::ik::{IkOptions, IkSolution, IkSolver};
use crate::math::{Pose, Real, Rotation3, Translation3, Vector3};
use crate::model::Model;
use crate::workspace;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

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

/// Builds the dexterity map of `model` (already locked, if it is a failed arm).
/// The result depends only on `model` and `settings`, not on the thread count.
pub fn build(model: &Model, settings: &MapSettings, progress: &dyn Progress) -> Result<DexterityMap, MapError> {
    let prepared = Prepared::new(model, settings, progress)?;
    let all: Vec<usize> = (0..prepared.attitude_count()).collect();
    let block = prepared.build_block(&all, progress)?;
    prepared.finish(vec![block])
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
        let settings = effective_settings(settings);
        let (grid, mut cubes) = workspace_cubes(model, &settings, progress)?;
        let counters = Counters::default();
        let grid = match settings.workspace {
            WorkspaceMode::Sampled => grid,
            WorkspaceMode::Filled => {
                if super::fill::fill(model, &settings, &mut cubes, &counters, progress) == 0 {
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
        };
        let mut state = State::try_new(self.cubes.len(), attitudes.len(), self.model.dof())?;
        builder.seeded_pass(&self.cubes, &mut state);
        builder.propagate(&mut state);
        if settings.effort.budget().boundary_restarts > 0 {
            builder.boundary_pass(&mut state);
            builder.propagate(&mut state);
        }
        Ok(AttitudeBlock {
            attitudes: attitudes.to_vec(),
            bits: (0..self.cubes.len()).flat_map(|cell| state.bitset(cell)).collect(),
            stats: builder.counters.stats(),
        })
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
            stats.ik_queries += block.stats.ik_queries;
            stats.ik_searches += block.stats.ik_searches;
            stats.ik_iterations += block.stats.ik_iterations;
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

/// Mutable build state: per (cell, attitude) reach flag, solution, tries.
struct State {
    attitudes: usize,
    dof: usize,
    reached: Vec<bool>,
    fresh: Vec<bool>,
    tries: Vec<u8>,
    boundary_done: Vec<bool>,
    solutions: Vec<f32>,
}

impl State {
    /// Zeroed state for `cells × attitudes` queries, or an error when it cannot be
    /// allocated (many samples with a tiny voxel make millions of cubes).
    fn try_new(cells: usize, attitudes: usize, dof: usize) -> Result<State, MapError> {
        let out_of_memory = || {
            let bytes = (cells as u128) * (attitudes as u128) * (4 + 4 * dof as u128);
            MapError::Settings {
                field: "build state",
                message: format!(
                    "for {cells} workspace cubes × {attitudes} attitudes needs {bytes} bytes, which do not fit in \
                     memory: use a larger voxel, fewer samples or fewer attitudes"
                ),
            }
        };
        fn filled<T: Clone>(len: Option<usize>, value: T) -> Option<Vec<T>> {
            let mut v = Vec::new();
            v.try_reserve_exact(len?).ok()?;
            v.resize(len?, value);
            Some(v)
        }
        let queries = cells.checked_mul(attitudes);
        let solutions = queries.and_then(|q| q.checked_mul(dof));
        Ok(State {
            attitudes,
            dof,
            solutions: filled(solutions, 0.0).ok_or_else(out_of_memory)?,
            reached: filled(queries, false).ok_or_else(out_of_memory)?,
            fresh: filled(queries, false).ok_or_else(out_of_memory)?,
            tries: filled(queries, 0).ok_or_else(out_of_memory)?,
            boundary_done: filled(queries, false).ok_or_else(out_of_memory)?,
        })
    }

    /// Applies per-cell updates (cell order) and marks exactly them fresh; returns
    /// how many queries became reached.
    fn apply(&mut self, updates: Vec<Updates>) -> usize {
        self.fresh.iter_mut().for_each(|f| *f = false);
        let mut count = 0;
        for (cell, list) in updates.into_iter().enumerate() {
            for (a, q) in list {
                let idx = cell * self.attitudes + a;
                if self.reached[idx] {
                    continue;
                }
                self.reached[idx] = true;
                self.fresh[idx] = true;
                for (dst, v) in self.solutions[idx * self.dof..(idx + 1) * self.dof].iter_mut().zip(&q) {
                    *dst = *v as f32;
                }
                count += 1;
            }
        }
        count
    }

    /// The reached-attitude bitset of `cell`.
    fn bitset(&self, cell: usize) -> Vec<u64> {
        let mut b = vec![0u64; self.attitudes.div_ceil(64)];
        for a in 0..self.attitudes {
            if self.reached[cell * self.attitudes + a] {
                b[a / 64] |= 1 << (a % 64);
            }
        }
        b
    }
}

/// IK effort over all tasks of a build.
#[derive(Default)]
pub(super) struct Counters {
    queries: AtomicU64,
    searches: AtomicU64,
    iterations: AtomicU64,
}

impl Counters {
    fn add(&self, t: &Tally) {
        self.queries.fetch_add(t.queries, Ordering::Relaxed);
        self.searches.fetch_add(t.searches, Ordering::Relaxed);
        self.iterations.fetch_add(t.iterations, Ordering::Relaxed);
    }

    fn stats(&self) -> MapStats {
        MapStats {
            ik_queries: self.queries.load(Ordering::Relaxed),
            ik_searches: self.searches.load(Ordering::Relaxed),
            ik_iterations: self.iterations.load(Ordering::Relaxed),
        }
    }
}

/// IK effort of one task, added to the shared [`Counters`] once at its end.
#[derive(Default)]
struct Tally {
    queries: u64,
    searches: u64,
    iterations: u64,
}

impl Tally {
    fn record(&mut self, sol: &IkSolution) {
        self.queries += 1;
        self.searches += sol.searches as u64;
        self.iterations += sol.iterations as u64;
    }
}

/// An update found by one pass for one cell: (attitude, solution).
type Updates = Vec<(usize, Vec<Real>)>;

/// What every stage reads: the model, the settings, the query targets and the
/// neighbour table; plus the shared IK counters and the progress display.
struct Builder<'a> {
    model: &'a Model,
    settings: &'a MapSettings,
    centres: Vec<Vector3<Real>>,
    rotations: &'a [Rotation3<Real>],
    /// The attitudes of the block being built: local query attitude `a` is attitude
    /// `block[a]` of the set, which picks its rotation and seeds its generator.
    block: &'a [usize],
    neighbours: &'a [Vec<u32>],
    counters: Counters,
    progress: &'a dyn Progress,
}

/// A thread's IK solver and the running task's IK tally, handed to each stage's task.
pub(super) struct Query<'s, 'm> {
    solver: &'s mut IkSolver<'m>,
    tally: &'s mut Tally,
}

impl Query<'_, '_> {
    /// Solves one query and records its IK effort.
    pub(super) fn solve(&mut self, target: &Pose, seeds: &[&[Real]], options: &IkOptions, stream: u64) -> IkSolution {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(stream);
        let sol = self
            .solver
            .solve(target, seeds, options, &mut rng)
            .expect("validated input");
        self.tally.record(&sol);
        sol
    }
}

impl Builder<'_> {
    fn cells(&self) -> usize {
        self.centres.len()
    }

    fn attitudes(&self) -> usize {
        self.block.len()
    }

    /// The tool pose of query (cell, local attitude `a`).
    fn target(&self, cell: usize, a: usize) -> Pose {
        Pose::from_parts(Translation3::from(self.centres[cell]), self.rotations[self.block[a]])
    }

    /// The generator stream of query (cell, local attitude `a`): from the cube's and
    /// the attitude's indices in the whole map, never from the block's order.
    fn stream(&self, salt: u64, cell: usize, a: usize) -> u64 {
        mix(self.settings.seed ^ salt, cell as u64, self.block[a] as u64)
    }

    /// The IK options of a stage with `restarts` random restarts per query.
    fn options(&self, restarts: usize) -> IkOptions {
        IkOptions {
            random_restarts: restarts,
            mask: super::task_mask(self.settings.attitudes.task(), self.settings.ik.mask),
            ..self.settings.ik.clone()
        }
    }

    /// The one parallel driver: runs `task` on every cell with a per-thread IK
    /// solver and scratch value, adds each task's IK effort to the counters and
    /// advances the progress display by one per cell. Results come back in cell
    /// order, and a task sees only its cell and the state of the previous stage,
    /// so the outcome does not depend on the thread count.
    fn stage<S, T, I, F>(&self, name: &str, scratch: I, task: F) -> Vec<T>
    where
        T: Send,
        I: Fn() -> S + Sync + Send,
        F: Fn(&mut Query<'_, '_>, &mut S, usize) -> T + Sync + Send,
    {
        run_stage(
            self.model,
            &self.counters,
            self.progress,
            name,
            self.cells(),
            scratch,
            task,
        )
    }

    /// Pass 1: per query, the cube's Monte Carlo seeds nearest in tool orientation,
    /// then random restarts.
    fn seeded_pass(&self, cubes: &[CubeSeeds], state: &mut State) {
        let budget = self.settings.effort.budget();
        let options = self.options(budget.first_pass_restarts);
        let axis = self.settings.attitudes.task() == Task::Axis;
        let dof = self.model.dof();
        let updates = self.stage("seeded IK pass", Vec::<(Real, usize)>::new, |query, order, cell| {
            let cube = &cubes[cell];
            let mut updates = Updates::new();
            for a in 0..self.attitudes() {
                order.clear();
                let ra = self.rotations[self.block[a]].matrix();
                for (i, r) in cube.rotations.iter().enumerate() {
                    // Larger trace of Raᵀ·R = smaller rotation angle; the axis task
                    // compares only the z axes (the roll is free).
                    let closeness = if axis {
                        ra.column(2).dot(&r.matrix().column(2))
                    } else {
                        ra.component_mul(r.matrix()).sum()
                    };
                    order.push((-closeness, i));
                }
                order.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
                // Seeds on the stack: no allocation per query.
                let mut seeds: [&[Real]; SEEDS_PER_CUBE] = [&[]; SEEDS_PER_CUBE];
                let count = budget.sample_seeds.min(order.len());
                for (slot, &(_, i)) in seeds.iter_mut().zip(order.iter().take(count)) {
                    *slot = &cube.configs[i * dof..(i + 1) * dof];
                }
                let stream = self.stream(0, cell, a);
                let sol = query.solve(&self.target(cell, a), &seeds[..count], &options, stream);
                if sol.converged {
                    updates.push((a, sol.q));
                }
            }
            updates
        });
        state.apply(updates);
    }

    /// Continuation: attitudes reached in a cube (freshly, in the last pass) seed
    /// the same attitude in neighbouring cubes; repeated until no query changes.
    fn propagate(&self, state: &mut State) {
        let n_att = self.attitudes();
        let dof = self.model.dof();
        let options = self.options(0);
        let tries_budget = self.settings.effort.budget().neighbour_tries;
        for round in 1.. {
            let st = &*state;
            let results = self.stage(
                &format!("propagation {round}"),
                || vec![0.0; dof],
                |query, seed, cell| {
                    let mut updates = Updates::new();
                    let mut tries = Vec::new();
                    for a in 0..n_att {
                        let idx = cell * n_att + a;
                        if st.reached[idx] {
                            continue;
                        }
                        let mut used = st.tries[idx];
                        for &m in &self.neighbours[cell] {
                            if used as usize >= tries_budget {
                                break;
                            }
                            let midx = m as usize * n_att + a;
                            if !st.fresh[midx] {
                                continue;
                            }
                            used += 1;
                            for (d, v) in seed.iter_mut().zip(&st.solutions[midx * dof..(midx + 1) * dof]) {
                                *d = *v as Real;
                            }
                            let stream = self.stream(0, cell, a);
                            let sol = query.solve(&self.target(cell, a), &[seed.as_slice()], &options, stream);
                            if sol.converged {
                                updates.push((a, sol.q));
                                break;
                            }
                        }
                        if used != st.tries[idx] {
                            tries.push((a, used));
                        }
                    }
                    (updates, tries)
                },
            );
            let mut updates = Vec::with_capacity(results.len());
            for (cell, (u, t)) in results.into_iter().enumerate() {
                for (a, used) in t {
                    state.tries[cell * n_att + a] = used;
                }
                updates.push(u);
            }
            if state.apply(updates) == 0 {
                break;
            }
        }
    }

    /// Random restarts for queries still unreached next to a cube that reaches
    /// the same attitude (each query at most once).
    fn boundary_pass(&self, state: &mut State) {
        let n_att = self.attitudes();
        let options = self.options(self.settings.effort.budget().boundary_restarts);
        let st = &*state;
        let results = self.stage(
            "boundary restarts",
            || (),
            |query, _, cell| {
                let mut updates = Updates::new();
                let mut tried = Vec::new();
                for a in 0..n_att {
                    let idx = cell * n_att + a;
                    if st.reached[idx] || st.boundary_done[idx] {
                        continue;
                    }
                    if !self.neighbours[cell]
                        .iter()
                        .any(|&m| st.reached[m as usize * n_att + a])
                    {
                        continue;
                    }
                    tried.push(a);
                    let stream = self.stream(BOUNDARY_SALT, cell, a);
                    let sol = query.solve(&self.target(cell, a), &[], &options, stream);
                    if sol.converged {
                        updates.push((a, sol.q));
                    }
                }
                (updates, tried)
            },
        );
        let mut updates = Vec::with_capacity(results.len());
        for (cell, (u, tried)) in results.into_iter().enumerate() {
            for a in tried {
                state.boundary_done[cell * n_att + a] = true;
            }
            updates.push(u);
        }
        state.apply(updates);
    }
}

/// The one parallel driver of the build's stages: runs `task` on every item
/// `0..count` (a cell, or a fill candidate) with a per-thread IK solver and
/// scratch value, adds each task's IK effort to `counters` and advances the
/// progress display by one per item. Results come back in item order, and a task
/// sees only its item and the state of the previous stage, so the outcome does
/// not depend on the thread count.
pub(super) fn run_stage<S, T, I, F>(
    model: &Model,
    counters: &Counters,
    progress: &dyn Progress,
    name: &str,
    count: usize,
    scratch: I,
    task: F,
) -> Vec<T>
where
    T: Send,
    I: Fn() -> S + Sync + Send,
    F: Fn(&mut Query<'_, '_>, &mut S, usize) -> T + Sync + Send,
{
    progress.start(name, count as u64);
    let results = (0..count)
        .into_par_iter()
        .map_init(
            || (IkSolver::new(model), scratch()),
            |(solver, scratch), item| {
                let mut tally = Tally::default();
                let out = task(
                    &mut Query {
                        solver,
                        tally: &mut tally,
                    },
                    scratch,
                    item,
                );
                counters.add(&tally);
                progress.advance(1);
                out
            },
        )
        .collect();
    progress.finish();
    results
}
