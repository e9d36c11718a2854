//! The one parallel driver of the build's stages ([`Stage::run`]), with the IK
//! effort counters every stage adds to and the per-thread [`Query`] handle.

use super::{MapError, MapStats, Progress};
use crate::ik::{IkOptions, IkSolution, IkSolver};
use crate::math::{Pose, Real};
use crate::model::Model;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// Bins of the histogram of iterations per converged query: one per iteration
/// count up to the reference search's limit, the last bin holding every larger count.
pub(super) const ITERATION_BINS: usize = super::REFERENCE_MAX_ITERATIONS + 1;

/// IK effort over all tasks of a build.
pub(super) struct Counters {
    queries: AtomicU64,
    searches: AtomicU64,
    iterations: AtomicU64,
    analytic: AtomicU64,
    rejected: AtomicU64,
    converged: [AtomicU64; ITERATION_BINS],
}

impl Default for Counters {
    fn default() -> Self {
        Counters {
            queries: AtomicU64::new(0),
            searches: AtomicU64::new(0),
            iterations: AtomicU64::new(0),
            analytic: AtomicU64::new(0),
            rejected: AtomicU64::new(0),
            converged: std::array::from_fn(|_| AtomicU64::new(0)),
        }
    }
}

/// A snapshot of [`Counters`], to take the effort of one stage as a difference.
#[derive(Clone)]
pub(super) struct Snapshot {
    pub(super) stats: MapStats,
    /// Converged queries by the iterations they took (all their searches).
    pub(super) converged: [u64; ITERATION_BINS],
}

impl Counters {
    fn add(&self, t: &Tally) {
        self.queries.fetch_add(t.queries, Ordering::Relaxed);
        self.searches.fetch_add(t.searches, Ordering::Relaxed);
        self.iterations.fetch_add(t.iterations, Ordering::Relaxed);
        self.analytic.fetch_add(t.analytic, Ordering::Relaxed);
        self.rejected.fetch_add(t.rejected, Ordering::Relaxed);
        for (c, &n) in self.converged.iter().zip(&t.converged) {
            if n > 0 {
                c.fetch_add(n, Ordering::Relaxed);
            }
        }
    }

    pub(super) fn snapshot(&self) -> Snapshot {
        Snapshot {
            stats: self.stats(),
            converged: std::array::from_fn(|i| self.converged[i].load(Ordering::Relaxed)),
        }
    }

    pub(super) fn stats(&self) -> MapStats {
        MapStats {
            ik_queries: self.queries.load(Ordering::Relaxed),
            ik_searches: self.searches.load(Ordering::Relaxed),
            ik_iterations: self.iterations.load(Ordering::Relaxed),
            analytic_pairs: self.analytic.load(Ordering::Relaxed),
            certificate_rejected: self.rejected.load(Ordering::Relaxed),
            rank_decided: 0,
            // Counted from the pairs' final state, not per query ([`super::build`]).
            collision_blocked: 0,
        }
    }
}

/// IK effort of one task, added to the shared [`Counters`] once at its end.
pub(super) struct Tally {
    queries: u64,
    searches: u64,
    iterations: u64,
    /// Pairs decided by the analytic solver.
    pub(super) analytic: u64,
    /// Pairs rejected by the certificate.
    pub(super) rejected: u64,
    converged: [u64; ITERATION_BINS],
}

impl Default for Tally {
    fn default() -> Self {
        Tally {
            queries: 0,
            searches: 0,
            iterations: 0,
            analytic: 0,
            rejected: 0,
            converged: [0; ITERATION_BINS],
        }
    }
}

impl Tally {
    fn record(&mut self, sol: &IkSolution) {
        self.queries += 1;
        self.searches += sol.searches as u64;
        self.iterations += sol.iterations as u64;
        if sol.converged {
            self.converged[sol.iterations.min(ITERATION_BINS - 1)] += 1;
        }
    }
}

/// A thread's IK solver and the running task's IK tally, handed to each stage's task.
pub(super) struct Query<'s, 'm> {
    solver: &'s mut IkSolver<'m>,
    pub(super) tally: &'s mut Tally,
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

/// Items per chunk of a chunked [`Stage::run`]: one chunk's results are alive at once.
pub(super) const STAGE_CHUNK: usize = 1 << 16;

/// What every run of a stage shares: the model, the IK counters, the progress display.
pub(super) struct Stage<'a> {
    pub(super) model: &'a Model,
    pub(super) counters: &'a Counters,
    pub(super) progress: &'a dyn Progress,
}

impl Stage<'_> {
    /// The one parallel driver of the build's stages: runs `task` on every item
    /// `0..count` (a cell, or a fill candidate) with a per-thread IK solver and
    /// scratch value, adds each task's IK effort to `counters` and advances the
    /// progress display by one per item. Results come back in item order, and a task
    /// sees only its item and the state of the previous stage, so the outcome does
    /// not depend on the thread count. Before each item it asks
    /// [`Progress::cancelled`]; once that is true no further item starts and the
    /// stage returns [`MapError::Cancelled`].
    /// The results are handed to `consume` chunk by chunk (`consume(first item,
    /// results)`, items in order, at most `chunk` at a time, one progress display for
    /// all), so a stage over millions of items never holds all their results at once.
    pub(super) fn run<S, T, I, F, C>(
        &self,
        name: &str,
        count: usize,
        chunk: usize,
        scratch: I,
        task: F,
        mut consume: C,
    ) -> Result<(), MapError>
    where
        T: Send,
        I: Fn() -> S + Sync + Send,
        F: Fn(&mut Query<'_, '_>, &mut S, usize) -> T + Sync + Send,
        C: FnMut(usize, Vec<T>),
    {
        let (model, counters, progress) = (self.model, self.counters, self.progress);
        if progress.cancelled() {
            return Err(MapError::Cancelled);
        }
        progress.start(name, count as u64);
        let mut first = 0;
        loop {
            let end = count.min(first + chunk);
            let results: Option<Vec<T>> = (first..end)
                .into_par_iter()
                .map_init(
                    || (IkSolver::new(model), scratch()),
                    |(solver, scratch), item| {
                        if progress.cancelled() {
                            return None;
                        }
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
                        Some(out)
                    },
                )
                .collect();
            let Some(results) = results else {
                progress.finish();
                return Err(MapError::Cancelled);
            };
            consume(first, results);
            if end == count {
                break;
            }
            first = end;
        }
        progress.finish();
        Ok(())
    }
}
