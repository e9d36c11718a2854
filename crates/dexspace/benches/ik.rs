//! `IkSolver::solve` on the paper's arm (issue "IK engine"), healthy and with joint 6
//! locked at 149° (the paper's path-planning case), from random starts over a fixed
//! set of reachable targets (FK of uniformly random in-limit configurations).
//!
//! Correctness is checked while timing: every solve is counted and at least 99.9 %
//! must converge. The analytic solver (all solutions per query) is timed on the
//! same kind of targets, and every query must return the generating configuration. Each target has its own fixed start seed, so a target that fails
//! once fails on every pass and the check cannot be passed by luck.
use criterion::{Criterion, criterion_group};
use dexspace::fault::lock_one;
use dexspace::ik::analytic::{AnalyticIk, SolutionSet};
use dexspace::ik::{IkOptions, IkSolver};
use dexspace::kinematics::tool_pose;
use dexspace::math::{Pose, Real};
use dexspace::model::Model;
use dexspace::model::builtin::{paper_7r, ur5};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::hint::black_box;

/// Reachable targets per benchmark.
const TARGETS: usize = 200;
/// Smallest accepted fraction of converged solves.
const MIN_SUCCESS_RATE: f64 = 0.999;

/// `(q, world_from_tool, start seed)` per target.
fn reachable_targets(model: &Model, seed: u64) -> Vec<(Vec<Real>, Pose, u64)> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..TARGETS)
        .map(|i| {
            let q: Vec<Real> = model
                .joints()
                .iter()
                .map(|j| j.limits.lower + rng.random::<Real>() * j.limits.span())
                .collect();
            let pose = tool_pose(model, &q);
            (q, pose, seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(i as u64))
        })
        .collect()
}

/// Times one solve per iteration, cycling through the targets; `warm` starts each
/// solve from the generating configuration with every other joint moved by 0.05 rad.
fn bench_solve(c: &mut Criterion, name: &str, model: &Model, warm: bool) {
    let targets = reachable_targets(model, 11);
    let perturbed: Vec<Vec<Real>> = targets
        .iter()
        .map(|(q, _, _)| q.iter().enumerate().map(|(k, v)| v + 0.05 * (k % 2) as Real).collect())
        .collect();
    let options = IkOptions::default();
    let mut solver = IkSolver::new(model);
    let (mut solves, mut converged, mut next) = (0usize, 0usize, 0usize);
    c.bench_function(name, |b| {
        b.iter(|| {
            let k = next % TARGETS;
            next += 1;
            let (_, target, seed) = &targets[k];
            let seeds: &[&[Real]] = if warm { &[&perturbed[k]] } else { &[] };
            let sol = solver
                .solve_seeded(black_box(target), seeds, &options, *seed)
                .expect("valid input");
            solves += 1;
            converged += sol.converged as usize;
            sol.converged
        })
    });
    // A benchmark left out by a name filter runs no solve: nothing to check.
    if solves == 0 {
        return;
    }
    let rate = converged as f64 / solves as f64;
    assert!(
        rate >= MIN_SUCCESS_RATE,
        "{name}: {converged} of {solves} solves converged ({rate})"
    );
}

/// Times `solve_all` per iteration, cycling through the targets; checks that each
/// query's solutions contain the configuration the target came from.
fn bench_analytic(c: &mut Criterion, name: &str, model: &Model) {
    let targets = reachable_targets(model, 13);
    let ik = AnalyticIk::new(model).expect("the chain decomposes");
    let mut set = SolutionSet::new();
    let (mut queries, mut found, mut next) = (0usize, 0usize, 0usize);
    c.bench_function(name, |b| {
        b.iter(|| {
            let k = next % TARGETS;
            next += 1;
            let (q, target, _) = &targets[k];
            ik.solve_all(black_box(target), &mut set);
            queries += 1;
            let hit = set.solutions().iter().any(|s| {
                s.iter()
                    .zip(q)
                    .all(|(a, b)| dexspace::math::wrap_angle(a - b).abs() < 1e-7)
            });
            found += hit as usize;
            set.len()
        })
    });
    assert_eq!(
        found, queries,
        "{name}: {found} of {queries} queries returned the generating q"
    );
}

fn bench(c: &mut Criterion) {
    let healthy = paper_7r();
    let locked = lock_one(&healthy, 5, 149f64.to_radians()).expect("149° is within ±180°");
    bench_analytic(c, "ik analytic paper-7r joint 6 locked at 149°, all solutions", &locked);
    bench_analytic(
        c,
        "ik analytic ur5, all solutions (8 branches × 64 turn copies)",
        &ur5(),
    );
    bench_solve(c, "ik paper-7r healthy, random starts", &healthy, false);
    bench_solve(c, "ik paper-7r joint 6 locked at 149°, random starts", &locked, false);
    bench_solve(c, "ik paper-7r healthy, warm start", &healthy, true);
    bench_solve(c, "ik paper-7r joint 6 locked at 149°, warm start", &locked, true);
}

// No plots: criterion's plotters backend panics on machines without system fonts.
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
