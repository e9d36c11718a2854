//! [`AnalyticIk::reachable_where`]: a target's candidates offered to a predicate
//! (a collision check) until one is accepted, optionally starting from the
//! candidate accepted for the previous target ([`BranchStart`]).
//!
//! The order only decides which candidate is offered first: the answer (some
//! candidate accepted or none) and whether any was offered do not depend on it.

use super::{AnalyticIk, Solver, chain, chain::Emit};
use crate::math::{Pose, Real};
use std::ops::ControlFlow;

/// Where [`AnalyticIk::reachable_where_from`] starts offering a target's candidates:
/// at the position (in the solver's order) of the one accepted last time. The
/// next target of a map (the next attitude of the cube) mostly has the same
/// branch free, and the candidates before it are skipped without computing their
/// angles. Start from [`BranchStart::default`] for each run of related targets.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BranchStart(usize);

impl AnalyticIk<'_> {
    /// Whether `target` has a solution within the limits that `accept` takes (a
    /// collision check, say): every candidate branch in turn, its first copy within
    /// the limits (2π copies of a joint place the arm alike), until `accept` says yes.
    pub fn reachable_where(&self, target: &Pose, accept: impl FnMut(&[Real; 6]) -> bool) -> bool {
        self.reachable_where_from(target, &mut BranchStart::default(), accept)
    }

    /// [`AnalyticIk::reachable_where`], offering the candidates from position
    /// `start` on and then those before it; `start` becomes the accepted one's
    /// position, or the beginning when none is accepted. The same answer, and the
    /// same candidates offered when none is accepted, as from the beginning. The
    /// 1-D search solver always starts at the beginning (a second pass over its
    /// candidates would cost a second search).
    pub fn reachable_where_from(
        &self,
        target: &Pose,
        start: &mut BranchStart,
        accept: impl FnMut(&[Real; 6]) -> bool,
    ) -> bool {
        let first = if matches!(self.solver, Solver::Search(_)) {
            0
        } else {
            start.0
        };
        let mut reach = ReachWhere {
            ik: self,
            target,
            pruning: self.pruning(target, true),
            accept,
            next: 0,
            from: first,
            until: usize::MAX,
            accepted: None,
        };
        let _ = self.enumerate(target, &mut reach);
        if reach.accepted.is_none() && first > 0 {
            // The candidates before the start, in a second pass that stops there.
            (reach.next, reach.from, reach.until) = (0, 0, first);
            let _ = self.enumerate(target, &mut reach);
        }
        start.0 = reach.accepted.unwrap_or(0);
        reach.accepted.is_some()
    }
}

/// The receiver of [`AnalyticIk::reachable_where_from`]: offers the candidates at
/// positions `from..until` and breaks at the first that its predicate accepts
/// (or at `until`).
struct ReachWhere<'a, 'm, F> {
    ik: &'a AnalyticIk<'m>,
    target: &'a Pose,
    pruning: chain::Pruning,
    accept: F,
    /// The next candidate's position in the solver's order.
    next: usize,
    from: usize,
    until: usize,
    accepted: Option<usize>,
}

impl<F: FnMut(&[Real; 6]) -> bool> ReachWhere<'_, '_, F> {
    /// The next candidate's position, and whether it is past the pass's end.
    #[inline]
    fn advance(&mut self) -> (usize, ControlFlow<()>) {
        let at = self.next;
        self.next += 1;
        let flow = if at >= self.until {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        };
        (at, flow)
    }

    #[inline]
    fn offer(&mut self, at: usize, theta: &[Real; 6], exact: bool) -> ControlFlow<()> {
        let q = self.ik.joint_values(theta);
        if !exact && !self.ik.meets(&self.ik.error(self.target, &q)) {
            return ControlFlow::Continue(());
        }
        match self.ik.within_limits(&q) {
            Some(q) if (self.accept)(&q) => {
                self.accepted = Some(at);
                ControlFlow::Break(())
            }
            _ => ControlFlow::Continue(()),
        }
    }
}

impl<F: FnMut(&[Real; 6]) -> bool> Emit for ReachWhere<'_, '_, F> {
    #[inline]
    fn emit(&mut self, theta: &[Real; 6], exact: bool) -> ControlFlow<()> {
        let (at, flow) = self.advance();
        if flow.is_break() || at < self.from {
            return flow;
        }
        self.offer(at, theta, exact)
    }

    #[inline]
    fn emit_lazy(&mut self, theta: impl FnOnce() -> [Real; 6], exact: bool, hopeless: bool) -> ControlFlow<()> {
        let (at, flow) = self.advance();
        if flow.is_break() || hopeless || at < self.from {
            return flow;
        }
        self.offer(at, &theta(), exact)
    }

    #[inline]
    fn pruning(&self) -> Option<chain::Pruning> {
        Some(self.pruning)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::tool_pose;
    use crate::model::builtin;
    use rand::{Rng, SeedableRng};

    /// The candidates `reachable_where_from` offers and its answer, the predicate
    /// accepting a configuration when `accept(q)`.
    fn offered(
        ik: &AnalyticIk<'_>,
        target: &Pose,
        start: &mut BranchStart,
        accept: impl Fn(&[Real; 6]) -> bool,
    ) -> (Vec<[u64; 6]>, bool) {
        let mut seen = Vec::new();
        let hit = ik.reachable_where_from(target, start, |q| {
            seen.push(q.map(Real::to_bits));
            accept(q)
        });
        (seen, hit)
    }

    #[test]
    fn any_start_gives_the_same_answer_and_offers_the_same_candidates() {
        // The UR5 (three parallel axes) and the ABB IRB 120 (spherical wrist):
        // random reachable targets, a predicate that takes a fraction of the
        // branches (an elbow and a shoulder sign), every start.
        let ur5 = builtin::ur5();
        let abb = builtin::abb_irb120();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let (mut rotated, mut none) = (0, 0);
        for model in [&ur5, &abb] {
            let ik = AnalyticIk::new(model).unwrap();
            assert!(!matches!(ik.solver, Solver::Search(_)), "a closed form");
            for _ in 0..300 {
                let q: Vec<Real> = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
                let target = tool_pose(model, &q);
                let (s1, s2) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                let accept = |q: &[Real; 6]| q[2].sin() * s1 > 0.0 && q[0].cos() * s2 > 0.2;
                let (all, want) = offered(&ik, &target, &mut BranchStart::default(), accept);
                // Every candidate: a predicate that takes none.
                let (every, _) = offered(&ik, &target, &mut BranchStart::default(), |_| false);
                assert_eq!(ik.reachable_where(&target, accept), want);
                // The accepted candidate is the last one offered from the beginning.
                let mut from = BranchStart::default();
                let (_, hit) = offered(&ik, &target, &mut from, accept);
                assert_eq!(hit, want);
                for k in 0..10 {
                    let mut start = BranchStart(k);
                    let (seen, hit) = offered(&ik, &target, &mut start, accept);
                    assert_eq!(hit, want, "start {k}");
                    if !want {
                        // The same candidates, each once, whatever the order.
                        assert_eq!(all, every);
                        let (mut a, mut b) = (seen.clone(), every.clone());
                        a.sort_unstable();
                        b.sort_unstable();
                        assert_eq!(a, b, "start {k}");
                        assert_eq!(start, BranchStart::default());
                        none += 1;
                    } else {
                        assert!(seen.iter().all(|s| every.contains(s)));
                        rotated += usize::from(start != from);
                    }
                }
                // Starting at the accepted candidate offers it first.
                if want {
                    let (seen, _) = offered(&ik, &target, &mut from.clone(), accept);
                    assert_eq!(seen.len(), 1);
                    assert_eq!(seen[0], *all.last().unwrap());
                }
            }
        }
        assert!(rotated > 100 && none > 100, "{rotated} rotated, {none} none accepted");
    }
}
