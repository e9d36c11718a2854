//! `AnalyticIk::reachable_where`: reachability with a predicate on the solution (the
//! collision check of maps), checked against `solve_all`'s solution set.

use crate::common::random_q;
use crate::ik_analytic::analytic_cases;
use dexspace::ik::analytic::{AnalyticIk, SolutionSet};
use dexspace::kinematics::tool_pose_reference;
use dexspace::math::{Real, wrap_angle};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Random targets per case.
const TARGETS: usize = 60;
/// Two joint vectors this close (rad, every joint, modulo 2π) place the arm alike.
const SAME: Real = 1e-7;

fn same(a: &[Real], b: &[Real]) -> bool {
    a.iter().zip(b).all(|(x, y)| wrap_angle(x - y).abs() < SAME)
}

#[test]
fn the_predicate_sees_every_branch_and_decides_reachability() {
    let mut set = SolutionSet::new();
    for (c, (model, label)) in analytic_cases().iter().enumerate() {
        let ik = AnalyticIk::new(model).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(900 + c as u64);
        for t in 0..TARGETS {
            let target = tool_pose_reference(model, &random_q(model, &mut rng));
            ik.solve_all(&target, &mut set);
            // Accepting everything is plain reachability; accepting nothing is "no".
            assert_eq!(
                ik.reachable_where(&target, |_| true),
                ik.reachable(&target),
                "{label} {t}"
            );
            let mut seen: Vec<[Real; 6]> = Vec::new();
            assert!(!ik.reachable_where(&target, |q| {
                seen.push(*q);
                false
            }));
            // Every branch of the solution set is offered, and only solutions within
            // the limits are.
            for b in set.branches() {
                assert!(seen.iter().any(|s| same(s, b)), "{label} {t}: branch {b:?} not offered");
            }
            for s in &seen {
                assert!(
                    model.joints().iter().zip(s).all(|(j, v)| j.limits.contains(*v, 1e-9)),
                    "{label} {t}: {s:?} outside the limits"
                );
                assert!(
                    set.branches().iter().any(|b| same(s, b)),
                    "{label} {t}: {s:?} is no branch"
                );
            }
            // Refusing one branch leaves the target reachable iff another branch exists.
            if let Some(first) = set.branches().first().copied() {
                let others = set.branches().iter().any(|b| !same(b, &first));
                assert_eq!(ik.reachable_where(&target, |q| !same(q, &first)), others, "{label} {t}");
            }
        }
    }
}
