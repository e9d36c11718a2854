//! A* over a 25³ dense dexterity grid ([`GridSpace`]) with random dexterity (seeded). Each run's plan is
//! checked while timed: it exists, its length is finite and at least the straight-line
//! distance between the endpoints' centres.
use criterion::{Criterion, criterion_group};
use dexspace::grid::{GridKey, VoxelGrid};
use dexspace::planner::{self, CostModel, GridSpace, QIn, SearchOptions};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    // 5 % of the cubes outside the workspace, the rest D ~ U(0, 1).
    let (start, goal) = (GridKey::new(-12, -12, -12), GridKey::new(12, 12, 12));
    let lattice = VoxelGrid::from_keys(1.0, start, goal).unwrap();
    let grid = GridSpace::from_fn(lattice, |_| (rng.random::<f64>() >= 0.05).then(|| rng.random::<f64>())).unwrap();
    // Make sure both endpoints are traversable under every model benchmarked.
    let mut grid = grid;
    grid.set(start, Some(1.0)).unwrap();
    grid.set(goal, Some(1.0)).unwrap();
    let straight = 24.0 * 3f64.sqrt();

    let cases = [
        ("planner a* plain 25^3", SearchOptions::plain()),
        ("planner a* improved (paper-a default) 25^3", SearchOptions::default()),
        (
            "planner a* paper-b 25^3",
            SearchOptions::with_cost(CostModel::PaperB { lambda: 0.5, k: 0.25 }),
        ),
        (
            "planner a* paper-a, q in priority 25^3",
            SearchOptions {
                q_in: QIn::Priority,
                ..SearchOptions::default()
            },
        ),
    ];
    for (name, options) in cases {
        c.bench_function(name, |b| {
            b.iter(|| {
                let result = planner::plan(black_box(&grid), start, goal, black_box(&options)).unwrap();
                let plan = result.plan().expect("the random grid connects opposite corners");
                assert!(
                    plan.length.is_finite() && plan.length >= straight - 1e-9,
                    "length {}",
                    plan.length
                );
                plan.length
            })
        });
    }
}

criterion_group!(benches, bench);
