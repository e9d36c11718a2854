//! The receivers that stop at the first solution ([`AnalyticIk::reachable`],
//! [`AnalyticIk::reachable_where`], [`AnalyticIk::reachable_or_near`]): one
//! [`Emit`] for all of them, each kind of query saying only what it does with a
//! candidate.

use super::AnalyticIk;
use super::chain::{self, Emit};
use crate::math::{Pose, Real};
use std::ops::ControlFlow;

/// What a first-solution query does with one candidate (angles θ along the solved
/// chain, `exact` when every subproblem on its branch was): break at a solution.
pub(super) trait Candidate {
    /// Whether the kind takes every exact candidate within the limits, so that one
    /// may end the query unseen where no limit can bind ([`chain::emit_reach_lazy`]).
    const TAKES_EVERY_EXACT: bool;

    fn take(&mut self, ik: &AnalyticIk<'_>, target: &Pose, theta: &[Real; 6], exact: bool) -> ControlFlow<()>;
}

/// The receiver of a first-solution query of `kind` at `target`: breaks at the first
/// candidate `kind` takes; branches that provably miss the solver's tolerances are
/// skipped.
pub(super) struct FirstSolution<'a, 'm, K> {
    ik: &'a AnalyticIk<'m>,
    target: &'a Pose,
    pruning: chain::Pruning,
    /// Every joint's limits span a full turn: no limit can bind.
    all_full_turn: bool,
    pub(super) kind: K,
}

impl<'a, 'm, K: Candidate> FirstSolution<'a, 'm, K> {
    pub(super) fn new(ik: &'a AnalyticIk<'m>, target: &'a Pose, kind: K) -> Self {
        let all_full_turn = ik.full_turn.iter().all(|&f| f);
        Self::with_pruning(ik, target, (ik.pruning(target, true), all_full_turn), kind)
    }

    /// [`FirstSolution::new`] with `target`'s pruning bounds and whether every
    /// joint's limits span a full turn already in hand.
    pub(super) fn with_pruning(
        ik: &'a AnalyticIk<'m>,
        target: &'a Pose,
        (pruning, all_full_turn): (chain::Pruning, bool),
        kind: K,
    ) -> Self {
        FirstSolution {
            ik,
            target,
            pruning,
            all_full_turn,
            kind,
        }
    }
}

impl<K: Candidate> Emit for FirstSolution<'_, '_, K> {
    #[inline]
    fn emit(&mut self, theta: &[Real; 6], exact: bool) -> ControlFlow<()> {
        self.kind.take(self.ik, self.target, theta, exact)
    }

    #[inline]
    fn emit_lazy(&mut self, theta: impl FnOnce() -> [Real; 6], exact: bool, hopeless: bool) -> ControlFlow<()> {
        let exact_ends = K::TAKES_EVERY_EXACT && self.all_full_turn;
        chain::emit_reach_lazy(self, theta, exact, hopeless, exact_ends)
    }

    #[inline]
    fn pruning(&self) -> Option<chain::Pruning> {
        Some(self.pruning)
    }
}

/// [`AnalyticIk::reachable`]: any candidate within the limits.
pub(super) struct Any;

impl Candidate for Any {
    const TAKES_EVERY_EXACT: bool = true;

    #[inline]
    fn take(&mut self, ik: &AnalyticIk<'_>, target: &Pose, theta: &[Real; 6], exact: bool) -> ControlFlow<()> {
        if ik.accepts(target, theta, exact) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// [`AnalyticIk::reachable_where`]: a candidate within the limits that the
/// predicate accepts.
pub(super) struct Accepting<F>(pub(super) F);

impl<F: FnMut(&[Real; 6]) -> bool> Candidate for Accepting<F> {
    const TAKES_EVERY_EXACT: bool = false;

    #[inline]
    fn take(&mut self, ik: &AnalyticIk<'_>, target: &Pose, theta: &[Real; 6], exact: bool) -> ControlFlow<()> {
        let q = ik.joint_values(theta);
        if !exact && !ik.meets(&ik.error(target, &q)) {
            return ControlFlow::Continue(());
        }
        match ik.within_limits(&q) {
            Some(q) if (self.0)(&q) => ControlFlow::Break(()),
            _ => ControlFlow::Continue(()),
        }
    }
}
