//! Spaces that decide their cubes on demand (`DexteritySpace::dexterity_bound`, the
//! recover command's lazy space): A* and the widest path enter an undecided cube at its
//! bound and decide it when it leaves the open list. The optimal cost must equal the
//! from-scratch Dijkstra's, the widest k the eager search's (itself checked against
//! brute force), and fewer cubes must be decided than an eager search asks for.

use crate::common;

use common::planner::*;
use std::cell::RefCell;
use std::collections::HashSet;

/// A grid space seen as a lazy one: every cube undecided (bound 1) until asked for.
struct Lazy<'a> {
    inner: &'a GridSpace,
    asked: RefCell<HashSet<usize>>,
}

impl<'a> Lazy<'a> {
    fn new(inner: &'a GridSpace) -> Lazy<'a> {
        Lazy {
            inner,
            asked: RefCell::new(HashSet::new()),
        }
    }
}

impl DexteritySpace for Lazy<'_> {
    fn voxel(&self) -> VoxelSize {
        self.inner.voxel()
    }
    fn cube_count(&self) -> usize {
        self.inner.cube_count()
    }
    fn cube_key(&self, n: usize) -> GridKey {
        self.inner.cube_key(n)
    }
    fn cube_index(&self, key: GridKey) -> Option<usize> {
        self.inner.cube_index(key)
    }
    fn cube_dexterity(&self, n: usize) -> Option<f64> {
        self.asked.borrow_mut().insert(n);
        self.inner.cube_dexterity(n)
    }
    fn cube_allowed(&self, n: usize) -> bool {
        self.inner.cube_allowed(n)
    }
    fn dexterity_bound(&self, n: usize) -> Option<f64> {
        (!self.asked.borrow().contains(&n)).then_some(1.0)
    }
}

/// The eager space with its asked cubes counted.
struct Counting<'a>(Lazy<'a>);

impl DexteritySpace for Counting<'_> {
    fn voxel(&self) -> VoxelSize {
        self.0.voxel()
    }
    fn cube_count(&self) -> usize {
        self.0.cube_count()
    }
    fn cube_key(&self, n: usize) -> GridKey {
        self.0.cube_key(n)
    }
    fn cube_index(&self, key: GridKey) -> Option<usize> {
        self.0.cube_index(key)
    }
    fn cube_dexterity(&self, n: usize) -> Option<f64> {
        self.0.cube_dexterity(n)
    }
    fn cube_allowed(&self, n: usize) -> bool {
        self.0.cube_allowed(n)
    }
}

#[test]
fn lazy_a_star_is_optimal_and_decides_fewer_cubes() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x1a2b_3c4d);
    let (mut found, mut lazy_asked, mut eager_asked) = (0, 0, 0);
    for trial in 0..150 {
        let dims = [
            rng.random_range(2..=7),
            rng.random_range(2..=9),
            rng.random_range(1..=6),
        ];
        let hole = rng.random_range(0.0..0.3);
        let grid = random_grid(&mut rng, dims, 1.0, hole);
        let model = if trial % 2 == 0 {
            paper_a(0.3, 0.2)
        } else {
            paper_b(0.5, 0.4)
        };
        let reference = RefGrid::new(&grid, &model);
        let (start, goal) = (random_key(&mut rng, &reference), random_key(&mut rng, &reference));
        let options = SearchOptions::with_cost(model);
        let lazy = Lazy::new(&grid);
        let eager = Counting(Lazy::new(&grid));
        let (got, want) = (
            search(&lazy, start, goal, &options),
            search(&eager, start, goal, &options),
        );
        match (got, want) {
            (Ok(SearchResult::Found(plan)), Ok(SearchResult::Found(_))) => {
                let best = reference.dijkstra(start, goal).expect("the reference finds it too");
                let (cost, _) = reference.check_path(&plan, start, goal);
                assert!((cost - best).abs() < 1e-9, "trial {trial}: {cost} vs {best}");
                assert!((plan.cost - best).abs() < 1e-9, "trial {trial}");
                found += 1;
                lazy_asked += lazy.asked.borrow().len();
                eager_asked += eager.0.asked.borrow().len();
            }
            (Ok(SearchResult::Unreachable { .. }), Ok(SearchResult::Unreachable { .. })) => {
                assert_eq!(reference.dijkstra(start, goal), None, "trial {trial}");
            }
            (Err(a), Err(b)) => assert_eq!(a, b, "trial {trial}"),
            (a, b) => panic!("trial {trial}: lazy {a:?}, eager {b:?}"),
        }
    }
    assert!(found > 50, "{found} plans");
    assert!(lazy_asked < eager_asked, "lazy {lazy_asked} cubes, eager {eager_asked}");
}

#[test]
fn lazy_widest_k_equals_the_eager_one() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x5eed_0f0d);
    for trial in 0..150 {
        let dims = [
            rng.random_range(1..=5),
            rng.random_range(2..=7),
            rng.random_range(1..=4),
        ];
        let hole = rng.random_range(0.0..0.4);
        let grid = random_grid(&mut rng, dims, 1.0, hole);
        let reference = RefGrid::new(&grid, &CostModel::Plain);
        let (start, goal) = (random_key(&mut rng, &reference), random_key(&mut rng, &reference));
        let lazy = Lazy::new(&grid);
        let got = planner::widest_k(&lazy, gk(start), gk(goal));
        let want = planner::widest_k(&grid, gk(start), gk(goal));
        assert_eq!(got, want, "trial {trial}: {start:?} -> {goal:?}");
    }
}
