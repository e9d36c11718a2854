//! Per-stage figures of a build ([`super::build_profiled`], shown by `bench map`):
//! wall time, IK effort, pairs reached and the spread of iterations per converged
//! query. They hold timings, so they are never stored in a map.

use super::driver::{ITERATION_BINS, Snapshot};
use serde::Serialize;

/// What one stage of a build did, summed over its rounds (propagation repeats until
/// nothing changes) and over the attitude blocks of the build.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StageFigures {
    /// The stage: `seeded`, `propagation`, `boundary`, `propagation after boundary`,
    /// `analytic`.
    pub stage: String,
    /// Rounds of the stage (one per call of the parallel driver).
    pub rounds: u64,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// IK queries (solve calls).
    pub ik_queries: u64,
    /// IK searches (seeds plus random restarts) over those queries.
    pub ik_searches: u64,
    /// IK iterations over those queries.
    pub ik_iterations: u64,
    /// Pairs the certificate rejected in this stage.
    pub certificate_rejected: u64,
    /// Pairs the stage decided analytically.
    pub analytic_pairs: u64,
    /// Pairs that became reached in this stage.
    pub reached: u64,
    /// Converged IK queries (a query reached by a stage converged once).
    pub converged: u64,
    /// Median of the iterations a converged query took (over all its searches).
    pub converged_iterations_p50: usize,
    /// 99th percentile of the same.
    pub converged_iterations_p99: usize,
    /// Largest of the same ([`super::REFERENCE_MAX_ITERATIONS`] or more counts as that).
    pub converged_iterations_max: usize,
    #[serde(skip)]
    histogram: Vec<u64>,
}

impl StageFigures {
    fn new(stage: &str) -> StageFigures {
        StageFigures {
            stage: stage.to_string(),
            rounds: 0,
            seconds: 0.0,
            ik_queries: 0,
            ik_searches: 0,
            ik_iterations: 0,
            certificate_rejected: 0,
            analytic_pairs: 0,
            reached: 0,
            converged: 0,
            converged_iterations_p50: 0,
            converged_iterations_p99: 0,
            converged_iterations_max: 0,
            histogram: vec![0; ITERATION_BINS],
        }
    }

    /// The quantiles of the histogram, after it changed.
    fn summarise(&mut self) {
        self.converged = self.histogram.iter().sum();
        let quantile = |q: f64| -> usize {
            // The smallest count with at least q of the converged queries at or below it.
            let need = (q * self.converged as f64).ceil().max(1.0) as u64;
            let mut seen = 0;
            for (i, &n) in self.histogram.iter().enumerate() {
                seen += n;
                if seen >= need {
                    return i;
                }
            }
            0
        };
        if self.converged > 0 {
            self.converged_iterations_p50 = quantile(0.5);
            self.converged_iterations_p99 = quantile(0.99);
            self.converged_iterations_max = self.histogram.iter().rposition(|&n| n > 0).unwrap_or(0);
        }
    }

    fn absorb(&mut self, other: &StageFigures) {
        self.rounds += other.rounds;
        self.seconds += other.seconds;
        self.ik_queries += other.ik_queries;
        self.ik_searches += other.ik_searches;
        self.ik_iterations += other.ik_iterations;
        self.certificate_rejected += other.certificate_rejected;
        self.analytic_pairs += other.analytic_pairs;
        self.reached += other.reached;
        for (h, o) in self.histogram.iter_mut().zip(&other.histogram) {
            *h += o;
        }
        self.summarise();
    }
}

/// The stages of a build in the order they first ran.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct BuildProfile {
    /// One entry per stage.
    pub stages: Vec<StageFigures>,
}

impl BuildProfile {
    fn entry(&mut self, stage: &str) -> &mut StageFigures {
        let at = match self.stages.iter().position(|s| s.stage == stage) {
            Some(at) => at,
            None => {
                self.stages.push(StageFigures::new(stage));
                self.stages.len() - 1
            }
        };
        &mut self.stages[at]
    }

    /// Adds one round of `stage` that took `seconds` and moved the counters from
    /// `before` to `after`.
    pub(super) fn add_round(&mut self, stage: &str, seconds: f64, before: &Snapshot, after: &Snapshot) {
        let (b, a) = (&before.stats, &after.stats);
        let mut round = StageFigures::new(stage);
        round.rounds = 1;
        round.seconds = seconds;
        round.ik_queries = a.ik_queries - b.ik_queries;
        round.ik_searches = a.ik_searches - b.ik_searches;
        round.ik_iterations = a.ik_iterations - b.ik_iterations;
        round.certificate_rejected = a.certificate_rejected - b.certificate_rejected;
        round.analytic_pairs = a.analytic_pairs - b.analytic_pairs;
        for (h, (x, y)) in round
            .histogram
            .iter_mut()
            .zip(after.converged.iter().zip(&before.converged))
        {
            *h = x - y;
        }
        self.entry(stage).absorb(&round);
    }

    /// Counts `pairs` more pairs reached by `stage`.
    pub(super) fn add_reached(&mut self, stage: &str, pairs: u64) {
        self.entry(stage).reached += pairs;
    }

    /// The profile of two parts of one build (attitude blocks): stage by stage.
    pub fn combined(&self, other: &BuildProfile) -> BuildProfile {
        let mut out = self.clone();
        for s in &other.stages {
            out.entry(&s.stage).absorb(s);
        }
        out
    }
}
