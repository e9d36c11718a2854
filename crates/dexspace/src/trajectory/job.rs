//! One run of [`super::follow`]: the fixed description of the run ([`Job`]: model,
//! settings, path, candidate attitudes) apart from the mutable state it needs
//! ([`Tracer`]: IK solvers, random stream, seed buffer and running totals), and the
//! joint-space measures the tracer and the diagnosis share.

use super::collide::{Blocked, Collisions};
use super::path::Polyline;
use super::{FollowOptions, SAME_ATTITUDE, TrajectoryError};
use crate::ik::analytic::{AnalyticIk, SolutionSet};
use crate::ik::{IkMethod, IkOptions, IkSolution, IkSolver};
use crate::math::{Pose, Real, Rotation3};
use crate::model::{JointKind, Model};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::TAU;

/// Everything one run of [`super::follow`] reads and never changes.
pub(super) struct Job<'a> {
    pub(super) model: &'a Model,
    pub(super) options: &'a FollowOptions,
    /// The IK settings of every search (`random_restarts` = 0).
    pub(super) ik: IkOptions,
    pub(super) path: Polyline,
    /// Per waypoint, the candidate attitudes (`world_from_tool`).
    pub(super) candidates: Vec<Vec<Rotation3<Real>>>,
    /// Per waypoint and candidate, the run of following waypoints listing it (≥ 1).
    pub(super) runs: Vec<Vec<usize>>,
    /// The collision checker every sample and motion must pass, if any.
    pub(super) checker: Option<&'a crate::collision::Checker>,
}

/// The mutable state of one run: solvers with their scratch, the random stream and
/// running totals.
pub(super) struct Tracer<'a> {
    pub(super) solver: IkSolver<'a>,
    /// The analytic solver, where it tracks the samples, and its solution scratch.
    pub(super) analytic: Option<AnalyticIk<'a>>,
    solutions: SolutionSet,
    /// A solver for the model with its limits lifted (see [`super::diagnose`]).
    pub(super) relaxed: Option<IkSolver<'a>>,
    pub(super) rng: Xoshiro256PlusPlus,
    pub(super) seed_buffer: Vec<Real>,
    /// Segment traces tried.
    pub(super) attempts: usize,
    /// Smallest (position, orientation) error of the start searches, when none converged.
    pub(super) start_error: (Real, Real),
    /// The collision checks (see [`super::collide`]), with `--collision`.
    pub(super) collisions: Option<Collisions<'a>>,
    /// A start configuration refused for a collision, when no start was left.
    pub(super) start_blocked: Option<Blocked>,
}

impl<'a> Tracer<'a> {
    /// A tracer for `model`; `relaxed` is the same model with its limits lifted.
    pub(super) fn new(
        model: &'a Model,
        relaxed: Option<&'a Model>,
        analytic: Option<AnalyticIk<'a>>,
        seed: u64,
        checker: Option<&'a crate::collision::Checker>,
    ) -> Tracer<'a> {
        Tracer {
            solver: IkSolver::new(model),
            analytic,
            solutions: SolutionSet::new(),
            relaxed: relaxed.map(IkSolver::new),
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            seed_buffer: vec![0.0; model.dof()],
            attempts: 0,
            start_error: (Real::INFINITY, Real::INFINITY),
            collisions: checker.map(Collisions::new),
            start_blocked: None,
        }
    }

    /// Whether `q` may be the motion's next sample after `previous`: always without
    /// collision checks; else `q` free and the motion certified (see [`super::collide`]).
    pub(super) fn admit(&mut self, model: &Model, previous: &[Real], q: &[Real]) -> Result<(), Blocked> {
        match self.collisions.as_mut() {
            Some(c) => c.admit(model, previous, q),
            None => Ok(()),
        }
    }

    /// Whether `q` may start the motion: free (always without collision checks); a
    /// refusal is kept in `start_blocked`.
    pub(super) fn free_start(&mut self, model: &Model, q: &[Real]) -> bool {
        let Some(c) = self.collisions.as_mut() else {
            return true;
        };
        match c.free(model, q) {
            Ok(_) => true,
            Err(b) => {
                self.start_blocked.get_or_insert(b);
                false
            }
        }
    }

    pub(super) fn note_start_error(&mut self, solution: &IkSolution) {
        keep_lower(
            &mut self.start_error,
            (solution.position_error, solution.orientation_error),
        );
    }

    /// Every analytic solution of `target`, each shifted by whole turns towards
    /// `reference` (within the limits), with its largest joint change from `reference`
    /// (without a reference: one per branch, change 0); `None` without an analytic
    /// solver. Also the (position, orientation) residual of the best least-squares
    /// candidate when there is no solution.
    pub(super) fn analytic_solutions(
        &mut self,
        model: &Model,
        target: &Pose,
        reference: Option<&[Real]>,
    ) -> Option<AnalyticAnswer> {
        let ik = self.analytic.as_ref()?;
        ik.solve_all(target, &mut self.solutions);
        let residual = self
            .solutions
            .best_residual()
            .map_or((Real::INFINITY, Real::INFINITY), |(r, _)| (r.position, r.orientation));
        let listed = match reference {
            Some(_) => self.solutions.solutions(),
            None => self.solutions.branches(),
        };
        let solutions = listed
            .iter()
            .map(|s| {
                let mut q = s.to_vec();
                let jump = match reference {
                    Some(r) => {
                        unwrap_towards(model, &mut q, r, true);
                        largest_jump(&q, r)
                    }
                    None => (0, 0.0),
                };
                (q, jump)
            })
            .collect();
        Some(AnalyticAnswer { solutions, residual })
    }

    /// The solver that tracks the samples.
    pub(super) fn method(&self) -> IkMethod {
        if self.analytic.is_some() {
            IkMethod::Analytic
        } else {
            IkMethod::Numeric
        }
    }
}

/// A joint vector and the (joint, largest change) that reach it from a reference.
pub(super) type Moved = (Vec<Real>, (usize, Real));

/// The analytic solutions of one pose (see [`Tracer::analytic_solutions`]).
pub(super) struct AnalyticAnswer {
    /// Joint vector and (joint, largest change) from the reference.
    pub(super) solutions: Vec<Moved>,
    /// Position (m) and orientation (rad) residual of the best least-squares candidate
    /// when there is no solution (infinite when there is no candidate at all).
    pub(super) residual: (Real, Real),
}

/// One sample to place: the target pose, the last accepted configuration and the one
/// before it (for the extrapolated seed).
#[derive(Clone, Copy)]
pub(super) struct Step<'s> {
    pub(super) target: &'s Pose,
    pub(super) previous: &'s [Real],
    pub(super) before: Option<&'s [Real]>,
}

impl Job<'_> {
    /// One LM search for `target`, from the tracer's seed buffer when `seeded`, else
    /// from a random start: the converged solution shifted by whole turns towards
    /// `previous` (within the limits), with its (joint, largest change) from
    /// `previous`. `None` when the search does not converge; its (position,
    /// orientation) error (m, rad) is then kept in `best_error` if lower.
    pub(super) fn solve_near(
        &self,
        tracer: &mut Tracer,
        target: &Pose,
        seeded: bool,
        previous: &[Real],
        best_error: &mut (Real, Real),
    ) -> Result<Option<Moved>, TrajectoryError> {
        let buffer = [tracer.seed_buffer.as_slice()];
        let seeds: &[&[Real]] = if seeded { &buffer } else { &[] };
        let mut solution = tracer.solver.solve(target, seeds, &self.ik, &mut tracer.rng)?;
        if !solution.converged {
            keep_lower(best_error, (solution.position_error, solution.orientation_error));
            return Ok(None);
        }
        unwrap_towards(self.model, &mut solution.q, previous, true);
        let jump = largest_jump(&solution.q, previous);
        Ok(Some((solution.q, jump)))
    }
}

/// Keeps in `best` the (position, orientation) error `error` when its position error is lower.
pub(super) fn keep_lower(best: &mut (Real, Real), error: (Real, Real)) {
    if error.0 < best.0 {
        *best = error;
    }
}

/// For each waypoint and candidate, how many consecutive waypoints from it on list the
/// same attitude (≥ 1).
pub(super) fn persistence(candidates: &[Vec<Rotation3<Real>>]) -> Vec<Vec<usize>> {
    let mut runs: Vec<Vec<usize>> = candidates.iter().map(|l| vec![1; l.len()]).collect();
    for w in (0..candidates.len().saturating_sub(1)).rev() {
        for c in 0..candidates[w].len() {
            let next = candidates[w + 1]
                .iter()
                .position(|r| same_attitude(r, &candidates[w][c]));
            runs[w][c] = 1 + next.map_or(0, |n| runs[w + 1][n]);
        }
    }
    runs
}

fn same_attitude(a: &Rotation3<Real>, b: &Rotation3<Real>) -> bool {
    (a.matrix() - b.matrix()).abs().max() < SAME_ATTITUDE
}

/// Shifts revolute joints of `q` by whole turns towards `reference`, keeping them within
/// the limits of `model` when `respect_limits`.
pub(super) fn unwrap_towards(model: &Model, q: &mut [Real], reference: &[Real], respect_limits: bool) {
    for ((v, r), j) in q.iter_mut().zip(reference).zip(model.joints()) {
        if j.kind == JointKind::Revolute {
            let shifted = *v + TAU * ((*r - *v) / TAU).round();
            if !respect_limits || j.limits.contains(shifted, 0.0) {
                *v = shifted;
            }
        }
    }
}

/// The joint that moves most from `a` to `b` and by how much.
pub(super) fn largest_jump(a: &[Real], b: &[Real]) -> (usize, Real) {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).enumerate().fold(
        (0, 0.0),
        |best, (i, d)| {
            if d > best.1 { (i, d) } else { best }
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::rot_z;

    #[test]
    fn persistence_counts_runs_of_the_same_attitude() {
        let a = rot_z(0.1);
        let b = rot_z(0.7);
        let c = vec![vec![a, b], vec![b], vec![b, a], vec![a]];
        let runs = persistence(&c);
        assert_eq!(runs, vec![vec![1, 3], vec![2], vec![1, 2], vec![1]]);
    }
}
