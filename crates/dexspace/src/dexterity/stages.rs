//! The stages of a build: the analytic decision of every pair where the chain
//! decomposes, else the numerical seeded pass, propagation and boundary restarts
//! (see the module docs of [`crate::dexterity`]), all run by the one parallel
//! driver ([`Stage::run`]) over the cells of one attitude block.

use super::driver::{Counters, Query, STAGE_CHUNK, Stage};
use super::profile::BuildProfile;
use super::seeds::CubeSeeds;
use super::{BOUNDARY_SALT, Certificate, MapError, MapSettings, Progress, SEEDS_PER_CUBE, mix};
use crate::attitude::Task;
use crate::collision::{ArmCheck, ArmGate, Checker, Scratch, TargetCheck, WristCheck, WristGate};
use crate::ik::IkOptions;
use crate::ik::analytic::AnalyticIk;
use crate::ik::free::COLLISION_RETRIES;
use crate::math::{Pose, Real, Rotation3, Translation3, Vector3};
use crate::model::Model;
use std::sync::Mutex;
use std::time::Instant;

#[path = "stages_redundant.rs"]
mod redundant;

/// Mutable build state: per (cell, attitude) reach flag, solution, tries.
pub(super) struct State {
    attitudes: usize,
    dof: usize,
    reached: Vec<bool>,
    fresh: Vec<bool>,
    tries: Vec<u8>,
    boundary_done: Vec<bool>,
    solutions: Vec<f32>,
    /// Per query: a converged solution collided (empty without collision checks).
    blocked: Vec<bool>,
}

impl State {
    /// Zeroed state for `cells × attitudes` queries, or an error when it cannot be
    /// allocated (many samples with a tiny voxel make millions of cubes).
    pub(super) fn try_new(cells: usize, attitudes: usize, dof: usize, collision: bool) -> Result<State, MapError> {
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
            blocked: filled(queries.filter(|_| collision).or(Some(0)), false).ok_or_else(out_of_memory)?,
        })
    }

    /// Applies per-cell updates (cell order) and marks exactly them fresh; returns
    /// how many queries became reached.
    fn apply(&mut self, updates: Vec<Updates>) -> usize {
        self.fresh.iter_mut().for_each(|f| *f = false);
        let mut count = 0;
        for (cell, list) in updates.into_iter().enumerate() {
            for (a, found) in list {
                let idx = cell * self.attitudes + a;
                if self.reached[idx] {
                    continue;
                }
                let q = match found {
                    Found::Free(q) => q,
                    Found::Blocked => {
                        self.blocked[idx] = true;
                        continue;
                    }
                };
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
    pub(super) fn bitset(&self, cell: usize) -> Vec<u64> {
        let mut b = vec![0u64; self.attitudes.div_ceil(64)];
        for a in 0..self.attitudes {
            if self.reached[cell * self.attitudes + a] {
                b[a / 64] |= 1 << (a % 64);
            }
        }
        b
    }

    /// Queries of `cell` reached kinematically whose every solution tried collides.
    pub(super) fn blocked(&self, cell: usize) -> u32 {
        if self.blocked.is_empty() {
            return 0;
        }
        let range = cell * self.attitudes..(cell + 1) * self.attitudes;
        self.blocked[range.clone()]
            .iter()
            .zip(&self.reached[range])
            .filter(|&(&b, &r)| b && !r)
            .count() as u32
    }
}

/// Profile names of the stages.
pub(super) const SEEDED: &str = "seeded";
pub(super) const PROPAGATION: &str = "propagation";
pub(super) const BOUNDARY: &str = "boundary";
pub(super) const PROPAGATION_AFTER_BOUNDARY: &str = "propagation after boundary";
pub(super) const ANALYTIC: &str = "analytic";

/// What one search of a query found that the state keeps.
pub(super) enum Found {
    /// A collision-free solution.
    Free(Vec<Real>),
    /// Only solutions in collision.
    Blocked,
}

/// An update found by one pass for one cell: (attitude, what was found).
type Updates = Vec<(usize, Found)>;

/// Salt of the random streams of the searches after a colliding solution.
const COLLISION_SALT: u64 = 0xC011;

/// What every stage reads: the model, the settings, the query targets and the
/// neighbour table; plus the shared IK counters and the progress display.
pub(super) struct Builder<'a> {
    pub(super) model: &'a Model,
    pub(super) settings: &'a MapSettings,
    pub(super) centres: Vec<Vector3<Real>>,
    pub(super) rotations: &'a [Rotation3<Real>],
    /// The attitudes of the block being built: local query attitude `a` is attitude
    /// `block[a]` of the set, which picks its rotation and seeds its generator.
    pub(super) block: &'a [usize],
    pub(super) neighbours: &'a [Vec<u32>],
    pub(super) counters: Counters,
    pub(super) progress: &'a dyn Progress,
    /// The unreachability certificate of the numerical stages, if the chain has one.
    pub(super) certificate: Option<Certificate>,
    /// Per-stage figures of this block's build.
    pub(super) profile: Mutex<BuildProfile>,
    /// The broad phase per target of the collision checks (links fixed to the tool).
    pub(super) target_check: Option<TargetCheck>,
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

    /// [`Stage::run`] over the cells of the block, shown as `name`, its time and IK
    /// effort counted to `stage` in the profile.
    fn stage<S, T, I, F>(&self, stage: &str, name: &str, scratch: I, task: F) -> Result<Vec<T>, MapError>
    where
        T: Send,
        I: Fn() -> S + Sync + Send,
        F: Fn(&mut Query<'_, '_>, &mut S, usize) -> T + Sync + Send,
    {
        let mut out = Vec::new();
        self.timed(stage, |driver| {
            driver.run(name, self.cells(), self.cells().max(1), scratch, task, |_, results| {
                out = results
            })
        })?;
        Ok(out)
    }

    /// Runs `stage`'s passes with the block's driver ([`Stage::run`]), their time and
    /// IK effort counted to `stage` in the profile.
    fn timed(&self, stage: &str, run: impl FnOnce(&Stage<'_>) -> Result<(), MapError>) -> Result<(), MapError> {
        let before = self.counters.snapshot();
        let started = Instant::now();
        let driver = Stage {
            model: self.model,
            counters: &self.counters,
            progress: self.progress,
        };
        run(&driver)?;
        let seconds = started.elapsed().as_secs_f64();
        self.lock_profile()
            .add_round(stage, seconds, &before, &self.counters.snapshot());
        Ok(())
    }

    fn lock_profile(&self) -> std::sync::MutexGuard<'_, BuildProfile> {
        // Only the thread driving the stages touches the profile: never poisoned
        // by a panicking worker, but a poisoned lock still holds valid figures.
        self.profile.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A thread's collision scratch (`None` without collision checks).
    fn collision_scratch(&self) -> Option<Scratch> {
        self.settings.collision.as_ref().map(|c| c.scratch())
    }

    /// Whether a link fixed to the tool touches an obstacle at `target`: every
    /// solution collides.
    fn target_blocked(&self, target: &Pose) -> bool {
        match (&self.target_check, self.settings.collision.as_deref()) {
            (Some(t), Some(c)) => t.blocks(c, target),
            _ => false,
        }
    }

    /// Whether `q` (a configuration of the map's model) passes the collision checks.
    fn is_free(&self, col: &mut Option<Scratch>, q: &[Real]) -> bool {
        match (self.settings.collision.as_deref(), col.as_mut()) {
            (Some(c), Some(s)) => c.is_free(s, self.model, q),
            _ => true,
        }
    }

    /// What a converged solution `q` of `target` gives: itself when free, else the
    /// first free solution of up to `retries` searches from random starts (streams
    /// apart from the query's), else [`Found::Blocked`].
    fn settle(
        &self,
        query: &mut Query<'_, '_>,
        col: &mut Option<Scratch>,
        target: &Pose,
        q: Vec<Real>,
        stream: u64,
        retries: usize,
    ) -> Found {
        if self.is_free(col, &q) {
            return Found::Free(q);
        }
        if self.target_blocked(target) {
            return Found::Blocked;
        }
        let options = self.options(0);
        for k in 0..retries {
            let sol = query.solve(target, &[], &options, mix(stream ^ COLLISION_SALT, k as u64, 0));
            if sol.converged && self.is_free(col, &sol.q) {
                return Found::Free(sol.q);
            }
        }
        Found::Blocked
    }

    /// Applies a stage's updates and counts them to `stage`.
    fn apply(&self, stage: &str, state: &mut State, updates: Vec<Updates>) -> usize {
        let n = state.apply(updates);
        self.lock_profile().add_reached(stage, n as u64);
        n
    }

    /// Pass 1: per query, the cube's Monte Carlo seeds nearest in tool orientation,
    /// then random restarts.
    pub(super) fn seeded_pass(&self, cubes: &[CubeSeeds], state: &mut State) -> Result<(), MapError> {
        let budget = self.settings.effort.budget();
        let options = self.options(budget.first_pass_restarts);
        let dof = self.model.dof();
        let updates = self.stage(
            SEEDED,
            "seeded IK pass",
            || (Vec::<(Real, usize)>::new(), self.collision_scratch()),
            |query, (order, col), cell| {
                let cube = &cubes[cell];
                let mut updates = Updates::new();
                for a in 0..self.attitudes() {
                    let target = self.target(cell, a);
                    if !self.admits(&target) {
                        query.tally.rejected += 1;
                        continue;
                    }
                    self.closest_seeds(cube, a, order);
                    // Seeds on the stack: no allocation per query.
                    let mut seeds: [&[Real]; SEEDS_PER_CUBE] = [&[]; SEEDS_PER_CUBE];
                    let count = budget.sample_seeds.min(order.len());
                    for (slot, &(_, i)) in seeds.iter_mut().zip(order.iter().take(count)) {
                        *slot = &cube.configs[i * dof..(i + 1) * dof];
                    }
                    let stream = self.stream(0, cell, a);
                    let sol = query.solve(&target, &seeds[..count], &options, stream);
                    if sol.converged {
                        updates.push((a, self.settle(query, col, &target, sol.q, stream, COLLISION_RETRIES)));
                    }
                }
                updates
            },
        )?;
        self.apply(SEEDED, state, updates);
        Ok(())
    }

    /// Continuation: attitudes reached in a cube (freshly, in the last pass) seed
    /// the same attitude in neighbouring cubes; repeated until no query changes.
    pub(super) fn propagate(&self, stage: &str, state: &mut State) -> Result<(), MapError> {
        let n_att = self.attitudes();
        let dof = self.model.dof();
        let options = self.options(0);
        let tries_budget = self.settings.effort.budget().neighbour_tries;
        for round in 1.. {
            let st = &*state;
            let results = self.stage(
                stage,
                &format!("{stage} {round}"),
                || (vec![0.0; dof], self.collision_scratch()),
                |query, (seed, col), cell| {
                    let mut updates = Updates::new();
                    let mut tries = Vec::new();
                    for a in 0..n_att {
                        let idx = cell * n_att + a;
                        if st.reached[idx] {
                            continue;
                        }
                        let target = self.target(cell, a);
                        if !self.admits(&target) {
                            continue;
                        }
                        let mut used = st.tries[idx];
                        let mut found = None;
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
                            let sol = query.solve(&target, &[seed.as_slice()], &options, stream);
                            // A colliding solution: the next neighbour's may continue
                            // to a free branch.
                            if sol.converged {
                                found = Some(self.settle(query, col, &target, sol.q, stream, 0));
                                if matches!(found, Some(Found::Free(_))) {
                                    break;
                                }
                            }
                        }
                        if let Some(f) = found {
                            updates.push((a, f));
                        }
                        if used != st.tries[idx] {
                            tries.push((a, used));
                        }
                    }
                    (updates, tries)
                },
            )?;
            let mut updates = Vec::with_capacity(results.len());
            for (cell, (u, t)) in results.into_iter().enumerate() {
                for (a, used) in t {
                    state.tries[cell * n_att + a] = used;
                }
                updates.push(u);
            }
            if self.apply(stage, state, updates) == 0 {
                return Ok(());
            }
        }
        Ok(())
    }

    /// Queries still unreached next to at least `boundary_min_neighbours` cubes that
    /// reach the same attitude (each query at most once): the cube's Monte Carlo
    /// seeds after the seeded pass's, nearest
    /// in tool orientation first, one search each, then random restarts.
    pub(super) fn boundary_pass(&self, cubes: &[CubeSeeds], state: &mut State) -> Result<(), MapError> {
        let n_att = self.attitudes();
        let budget = self.settings.effort.budget();
        let seed_options = self.options(0);
        let restart_options = self.options(budget.boundary_restarts);
        let min_neighbours = budget.boundary_min_neighbours.max(1);
        let dof = self.model.dof();
        let st = &*state;
        let results = self.stage(
            BOUNDARY,
            "boundary seeds and restarts",
            || (Vec::<(Real, usize)>::new(), self.collision_scratch()),
            |query, (order, col), cell| {
                let mut updates = Updates::new();
                let mut tried = Vec::new();
                for a in 0..n_att {
                    let idx = cell * n_att + a;
                    if st.reached[idx] || st.boundary_done[idx] {
                        continue;
                    }
                    let reached_neighbours = self.neighbours[cell]
                        .iter()
                        .filter(|&&m| st.reached[m as usize * n_att + a])
                        .count();
                    if reached_neighbours < min_neighbours {
                        continue;
                    }
                    let target = self.target(cell, a);
                    if !self.admits(&target) {
                        continue;
                    }
                    tried.push(a);
                    let stream = self.stream(BOUNDARY_SALT, cell, a);
                    self.closest_seeds(&cubes[cell], a, order);
                    let cube = &cubes[cell];
                    let mut found = None;
                    for &(_, i) in order.iter().skip(budget.sample_seeds).take(budget.boundary_seeds) {
                        let seed = &cube.configs[i * dof..(i + 1) * dof];
                        let sol = query.solve(&target, &[seed], &seed_options, stream);
                        if sol.converged {
                            found = Some(self.settle(query, col, &target, sol.q, stream, 0));
                            if matches!(found, Some(Found::Free(_))) {
                                break;
                            }
                        }
                    }
                    let free = matches!(found, Some(Found::Free(_)));
                    if !free && budget.boundary_restarts > 0 {
                        let sol = query.solve(&target, &[], &restart_options, stream);
                        if sol.converged {
                            found = Some(self.settle(query, col, &target, sol.q, stream, COLLISION_RETRIES));
                        }
                    }
                    if let Some(f) = found {
                        updates.push((a, f));
                    }
                }
                (updates, tried)
            },
        )?;
        let mut updates = Vec::with_capacity(results.len());
        for (cell, (u, tried)) in results.into_iter().enumerate() {
            for a in tried {
                state.boundary_done[cell * n_att + a] = true;
            }
            updates.push(u);
        }
        self.apply(BOUNDARY, state, updates);
        Ok(())
    }

    /// `cube`'s Monte Carlo seeds into `order` as (−closeness, seed index), nearest
    /// in tool orientation to local attitude `a` first: a larger trace of Raᵀ·R is a
    /// smaller rotation angle; the axis task compares only the z axes (the roll is free).
    fn closest_seeds(&self, cube: &CubeSeeds, a: usize, order: &mut Vec<(Real, usize)>) {
        let axis = self.settings.attitudes.task() == Task::Axis;
        order.clear();
        let ra = self.rotations[self.block[a]].matrix();
        for (i, r) in cube.rotations.iter().enumerate() {
            let closeness = if axis {
                ra.column(2).dot(&r.matrix().column(2))
            } else {
                ra.component_mul(r.matrix()).sum()
            };
            order.push((-closeness, i));
        }
        order.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    }

    /// Whether the certificate (if any) lets `target` through to the IK searches.
    fn admits(&self, target: &Pose) -> bool {
        self.certificate.as_ref().is_none_or(|c| {
            c.admits(
                target,
                self.settings.ik.position_tolerance,
                self.settings.ik.orientation_tolerance,
            )
        })
    }

    /// The analytic stage: every pair of the block decided exactly (within the
    /// joint limits) by `ik`; with collision checks, every branch is offered to the
    /// checker until one is free. Returns the block's bits, cells in map order, and
    /// per cell the pairs reached only in collision.
    pub(super) fn analytic_pass(&self, ik: &AnalyticIk<'_>) -> Result<(Vec<u64>, Vec<u32>), MapError> {
        let n_att = self.attitudes();
        let words = n_att.div_ceil(64);
        // One flat vector: the cells' own bitsets live one chunk at a time; the
        // blocked counts only with collision checks.
        let mut bits = Vec::with_capacity(self.cells() * words);
        let checks = self.settings.collision.is_some();
        let mut blocked_per_cell = Vec::with_capacity(if checks { self.cells() } else { 0 });
        // The attitudes' share of the closed forms' work, done once for every cube.
        let rotations: Vec<Rotation3<Real>> = self.block.iter().map(|&i| self.rotations[i]).collect();
        let prepared = ik.prepare_attitudes(&rotations);
        let wrist = self.settings.collision.as_deref().and_then(|c| ik.wrist_check(c));
        let arm = self.settings.collision.as_deref().and_then(|c| ik.arm_check(c));
        self.timed(ANALYTIC, |driver| {
            driver.run(
                "analytic IK",
                self.cells(),
                STAGE_CHUNK,
                || self.collision_scratch(),
                |query, col, cell| {
                    let mut bits = vec![0u64; words];
                    let blocked = match (self.settings.collision.as_deref(), col.as_mut()) {
                        (Some(c), Some(s)) => {
                            self.analytic_checked(ik, (c, s, wrist.as_ref(), arm.as_ref()), cell, &mut bits)
                        }
                        _ => {
                            ik.reachable_each(&prepared, &self.centres[cell], |a| bits[a / 64] |= 1 << (a % 64));
                            0
                        }
                    };
                    query.tally.analytic += n_att as u64;
                    (bits, blocked)
                },
                |_, per_cell| {
                    for (b, n) in per_cell {
                        bits.extend_from_slice(&b);
                        if checks {
                            blocked_per_cell.push(n);
                        }
                    }
                },
            )
        })?;
        Ok((bits, blocked_per_cell))
    }

    /// One cell of the analytic stage with the collision checker `c` (and its
    /// scratch `col`, its wrist and arm tests): its reached attitudes set in
    /// `bits`; returns how many are reached only in collision.
    fn analytic_checked(
        &self,
        ik: &AnalyticIk<'_>,
        (c, col, wrist, arm): (&Checker, &mut Scratch, Option<&WristCheck>, Option<&ArmCheck>),
        cell: usize,
        bits: &mut [u64],
    ) -> u32 {
        // An axis chain's solver has the virtual roll as a sixth joint: dropped.
        let dof = self.model.dof();
        let mut blocked = 0;
        let mut gate = WristGate::default();
        let mut arm_gate = ArmGate::default();
        // One broad phase for the cube's targets: tool links clear at every attitude.
        let clear = self
            .target_check
            .as_ref()
            .is_none_or(|t| t.clear_around(c, &self.centres[cell]));
        for a in 0..self.attitudes() {
            let target = self.target(cell, a);
            let hit = if !clear && self.target_blocked(&target) {
                blocked += u32::from(ik.reachable(&target));
                false
            } else if wrist.is_some() || arm.is_some() {
                let r = ik.reachable_where_checked(
                    &target,
                    wrist.map(|w| |last| gate.blocks(w, c, &target, last)),
                    |cs| arm.is_some_and(|a| arm_gate.blocks(a, c, cs)),
                    |q| c.is_free(col, self.model, &q[..dof]),
                );
                blocked += u32::from(r.offered && !r.hit);
                r.hit
            } else {
                let mut offered = false;
                let hit = ik.reachable_where(&target, |q| {
                    offered = true;
                    c.is_free(col, self.model, &q[..dof])
                });
                blocked += u32::from(offered && !hit);
                hit
            };
            if hit {
                bits[a / 64] |= 1 << (a % 64);
            }
        }
        blocked
    }
}
