//! The optimal search (plain and improved A*): hand-worked paths, equality with the
//! independent Dijkstra of `common::planner`, detours, determinism, the documented tie
//! order, and memory by cube count.

use crate::common;

use common::planner::*;

// ---------------------------------------------------------------------------------------

#[test]
fn plain_path_for_paper_displacement_is_5_plus_4_sqrt2() {
    // docs/conventions.md §5: the paper's 10.66 m is the 26-connected lattice distance of (0, 9, 4) on a
    // 1 m grid: 4 diagonal moves in the y-z plane (4√2) and 5 straight ones.
    let grid = filled(1.0, [-2, -5, -5], [5, 13, 10], 1.0).unwrap();
    let expected = 5.0 + 4.0 * SQRT2;
    for (start, goal) in [([0, -2, -2], [0, 7, 2]), ([0, 6, -3], [0, -3, 1])] {
        let plan = search(&grid, start, goal, &SearchOptions::plain())
            .unwrap()
            .into_plan()
            .unwrap();
        assert!((plan.length - expected).abs() < 1e-12, "length {}", plan.length);
        assert!((plan.length - 10.657).abs() < 5e-4);
        assert_eq!(plan.cost, plan.length, "plain cost is the length");
        assert_eq!(plan.node_count(), 10, "9 moves");
        let diagonal = path_keys(&plan)
            .windows(2)
            .filter(|w| (0..3).filter(|&a| w[0][a] != w[1][a]).count() == 2)
            .count();
        assert_eq!(diagonal, 4);
        assert!(path_keys(&plan).iter().all(|k| k[0] == 0), "stays in the y-z plane");
        // With D = 1 everywhere every model adds λ per move; the 9-move shortest path stays optimal.
        let improved = search(&grid, start, goal, &SearchOptions::default())
            .unwrap()
            .into_plan()
            .unwrap();
        assert!((improved.length - expected).abs() < 1e-12);
        assert!((improved.cost - (expected + 9.0 * DEFAULT_LAMBDA)).abs() < 1e-12);
    }
}

#[test]
fn astar_cost_equals_independent_dijkstra_on_random_grids() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x5eed_6a57);
    let (mut found, mut unreachable, mut endpoint_errors) = (0, 0, 0);
    for trial in 0..240 {
        let grid = trial_grid(&mut rng, trial);
        let lambda = rng.random_range(0.0..2.0);
        let k = rng.random_range(0.05..0.95);
        let model = [CostModel::Plain, paper_a(lambda, k), paper_b(lambda, k)][(trial / 3) % 3];
        let reference = RefGrid::new(&grid, &model);
        for _ in 0..4 {
            let (start, goal) = (random_key(&mut rng, &reference), random_key(&mut rng, &reference));
            let start_ok = reference.goal_q[reference.index(start).unwrap()].is_some();
            let goal_ok = reference.goal_q[reference.index(goal).unwrap()].is_some();
            let result = search(&grid, start, goal, &SearchOptions::with_cost(model));
            if !(start_ok && goal_ok) {
                let role = if start_ok { Endpoint::Goal } else { Endpoint::Start };
                let err = result.unwrap_err();
                assert!(
                    matches!(err.endpoint(), Some((r, EndpointError::NotTraversable { .. })) if r == role),
                    "expected a not-traversable {role} error, got {err:?}"
                );
                endpoint_errors += 1;
                continue;
            }
            let expected = reference.dijkstra(start, goal);
            match (result.unwrap(), expected) {
                (SearchResult::Found(plan), Some(best)) => {
                    let (cost, length) = reference.check_path(&plan, start, goal);
                    assert!(
                        (plan.cost - best).abs() < 1e-9,
                        "trial {trial}: a* {} vs dijkstra {best}",
                        plan.cost
                    );
                    assert!((cost - plan.cost).abs() < 1e-9 && (length - plan.length).abs() < 1e-9);
                    check_literal_variants(&reference, (&grid, start, goal), model, best, trial);
                    found += 1;
                }
                (SearchResult::Unreachable { .. }, None) => {
                    // The literal A* variant agrees: reachability does not depend on costs.
                    let options = SearchOptions {
                        q_in: QIn::Priority,
                        ..SearchOptions::with_cost(model)
                    };
                    assert!(matches!(
                        search(&grid, start, goal, &options),
                        Ok(SearchResult::Unreachable { .. })
                    ));
                    unreachable += 1;
                }
                (got, want) => panic!("trial {trial} {model}: a* {got:?}, dijkstra {want:?}"),
            }
        }
    }
    assert!(
        found > 300 && unreachable > 50 && endpoint_errors > 50,
        "{found} {unreachable} {endpoint_errors}"
    );
}

/// Trial `trial`'s random grid: random dimensions and holes, the voxel cycling through
/// 1, 0.5 and 0.2 m, and on even trials a wall across y, which makes both sides
/// mutually unreachable.
fn trial_grid(rng: &mut Xoshiro256PlusPlus, trial: usize) -> GridSpace {
    let dims = [
        rng.random_range(1..=6),
        rng.random_range(2..=6),
        rng.random_range(1..=5),
    ];
    let voxel = [1.0, 0.5, 0.2][trial % 3];
    let hole = rng.random_range(0.0..0.45);
    let mut grid = random_grid(rng, dims, voxel, hole);
    if trial % 2 == 0 {
        let (lo, hi) = bounds(&grid);
        let y = rng.random_range(lo[1]..=hi[1]);
        for x in lo[0]..=hi[0] {
            for z in lo[2]..=hi[2] {
                grid.set(gk([x, y, z]), None).unwrap();
            }
        }
    }
    grid
}

/// The literal variants (A* with the priority Q_in, greedy) find valid paths, never
/// cheaper than the optimum `best` (the reference Dijkstra's); greedy may be stuck.
fn check_literal_variants(
    reference: &RefGrid,
    (grid, start, goal): (&GridSpace, Key, Key),
    model: CostModel,
    best: f64,
    trial: usize,
) {
    let priority = SearchOptions {
        q_in: QIn::Priority,
        ..SearchOptions::with_cost(model)
    };
    for options in [priority, greedy(model)] {
        let result = search(grid, start, goal, &options).unwrap();
        let plan = match &result {
            SearchResult::Found(plan) => plan,
            SearchResult::Stuck { .. } if options.search == SearchKind::Greedy => continue,
            other => panic!("trial {trial} {options:?}: {other:?}"),
        };
        let (cost, _) = reference.check_path(plan, start, goal);
        assert!((cost - plan.cost).abs() < 1e-9);
        assert!(plan.cost >= best - 1e-9, "{options:?} beat the optimum");
    }
}

#[test]
fn improved_plan_detours_around_low_dexterity_slab() {
    let grid = slab_grid();
    let (start, goal) = ([0, 0, 0], [0, 8, 0]);
    // Plain: the straight line is the unique path of length 8.
    let plain = search(&grid, start, goal, &SearchOptions::plain())
        .unwrap()
        .into_plan()
        .unwrap();
    let straight: Vec<Key> = (0..=8).map(|y| [0, y, 0]).collect();
    assert_eq!(path_keys(&plain), straight);
    assert_eq!(plain.min_dexterity(), 0.1);
    // Going round the patch at |x| = 2 or |z| = 2 costs 4 + 4√2 m, 8 moves (hand-derived);
    // reading A forbids the patch, reading B charges 9λ more for it than for a D = 1 cube,
    // which beats the 4√2 − 4 ≈ 1.66 m detour for λ = 0.5.
    for model in [CostModel::improved(), paper_b(0.5, 0.25)] {
        let plan = search(&grid, start, goal, &SearchOptions::with_cost(model))
            .unwrap()
            .into_plan()
            .unwrap();
        assert!(
            plan.keys.iter().all(|&k| grid.get(k) == Some(1.0)),
            "{model}: {:?}",
            path_keys(&plan)
        );
        let crossing: Vec<Key> = path_keys(&plan).into_iter().filter(|k| k[1] == 4).collect();
        assert_eq!(crossing.len(), 1);
        assert!(crossing[0][0].abs() == 2 || crossing[0][2].abs() == 2);
        assert!(
            (plan.length - (4.0 + 4.0 * SQRT2)).abs() < 1e-12,
            "{model}: {}",
            plan.length
        );
        assert_eq!(plan.min_dexterity(), 1.0);
        let cmp = planner::compare(&plain, &plan);
        assert!((cmp.length_change_pct.unwrap() - 100.0 * (4.0 * SQRT2 - 4.0) / 8.0).abs() < 1e-9);
        let plain_mean = (8.0 + 0.1) / 9.0;
        assert!((cmp.mean_dexterity_change_pct.unwrap() - 100.0 * (1.0 - plain_mean) / plain_mean).abs() < 1e-9);
        assert!((cmp.min_dexterity_change_pct.unwrap() - 900.0).abs() < 1e-9);
        assert_eq!(cmp.node_count_change, 0);
    }
    // Reading B with λ below the break-even 1.657 / 9 ≈ 0.184 goes straight through.
    let cheap = search(&grid, start, goal, &SearchOptions::with_cost(paper_b(0.15, 0.25))).unwrap();
    assert_eq!(path_keys(cheap.plan().unwrap()), straight);
}

#[test]
fn same_input_gives_same_path() {
    // Few distinct dexterities make many equal-cost ties.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let grid = space_from_fn(1.0, [0, 0, 0], [12, 12, 12], |_| {
        Some([0.3, 0.6, 1.0][rng.random_range(0..3)])
    })
    .unwrap();
    let copy = grid.clone();
    for options in [
        SearchOptions::plain(),
        SearchOptions::default(),
        greedy(paper_b(0.5, 0.7)),
    ] {
        let a = search(&grid, [0, 0, 0], [11, 7, 9], &options).unwrap();
        let b = search(&copy, [0, 0, 0], [11, 7, 9], &options).unwrap();
        let c = search(&grid as &dyn DexteritySpace, [0, 0, 0], [11, 7, 9], &options).unwrap();
        assert_eq!(a, b);
        assert_eq!(a, c);
    }
}

#[test]
fn lambda_in_voxel_lengths_keeps_the_plan_when_the_voxel_changes() {
    // Halving the voxel halves every step and every penalty: same keys, half the cost.
    let d = |[x, y, z]: Key| Some(0.3 + 0.7 * (((x * 7 + y * 3 + z * 5) % 11) as f64 / 10.0));
    let coarse = space_from_fn(1.0, [0, 0, 0], [8, 8, 8], d).unwrap();
    let fine = space_from_fn(0.5, [0, 0, 0], [8, 8, 8], d).unwrap();
    for model in [CostModel::improved(), paper_b(0.8, 0.6)] {
        let options = SearchOptions::with_cost(model);
        let a = search(&coarse, [0, 1, 0], [7, 5, 6], &options)
            .unwrap()
            .into_plan()
            .unwrap();
        let b = search(&fine, [0, 1, 0], [7, 5, 6], &options)
            .unwrap()
            .into_plan()
            .unwrap();
        assert_eq!(a.keys, b.keys);
        assert!((a.cost - 2.0 * b.cost).abs() < 1e-9 && (a.length - 2.0 * b.length).abs() < 1e-9);
    }
}

#[test]
fn metrics_and_dexterity_along_the_path() {
    let grid = space_from_fn(1.0, [0, 0, 0], [3, 3, 1], |[x, y, _]| Some(0.2 + 0.1 * (x + y) as f64)).unwrap();
    let plan = search(&grid, [0, 0, 0], [2, 2, 0], &SearchOptions::plain())
        .unwrap()
        .into_plan()
        .unwrap();
    // The unique shortest path is the diagonal: D = 0.2, 0.4, 0.6.
    assert_eq!(path_keys(&plan), vec![[0, 0, 0], [1, 1, 0], [2, 2, 0]]);
    let m = plan.metrics();
    assert!((m.mean_dexterity - 0.4).abs() < 1e-12 && (m.min_dexterity - 0.2).abs() < 1e-12);
    assert_eq!(m.nodes, 3);
    let along = plan.dexterity_along();
    assert_eq!(along.len(), 3);
    assert!((along[2].arc_length - 2.0 * SQRT2).abs() < 1e-12);
    assert!((along[1].dexterity - 0.4).abs() < 1e-12);
    assert_eq!(planner::percent_change(0.0, 1.0), None);
    assert_eq!(planner::percent_change(2.0, 3.0), Some(50.0));
}

#[test]
fn default_options_are_the_improved_optimal_astar() {
    let options = SearchOptions::default();
    assert_eq!(
        options.cost,
        CostModel::PaperA {
            lambda: DEFAULT_LAMBDA,
            k: DEFAULT_K
        }
    );
    assert_eq!((options.q_in, options.search), (QIn::Cost, SearchKind::AStar));
    assert!(options.cost.validate().is_ok());
}

#[test]
fn ties_follow_the_documented_order_on_hand_worked_grids() {
    // Equal f: the smaller h first. 3 × 2 cubes in z = 0, all D = 1, from (0, 0) to (2, 1):
    // two paths of length 1 + √2. Expanding the start puts (1, 0) at g = 1, h = √2 and
    // (1, 1) at g = √2, h = 1 in the open list, both f = 1 + √2; the smaller h pops (1, 1),
    // which reaches the goal at f = 1 + √2, h = 0, before (1, 0): 3 nodes expanded.
    let grid = filled(1.0, [0, 0, 0], [3, 2, 1], 1.0).unwrap();
    let plan = search(&grid, [0, 0, 0], [2, 1, 0], &SearchOptions::plain())
        .unwrap()
        .into_plan()
        .unwrap();
    assert_eq!(path_keys(&plan), vec![[0, 0, 0], [1, 1, 0], [2, 1, 0]]);
    assert_eq!(plan.expanded, 3);

    // Equal f and h: the smaller key in lexicographic (i, j, k) order. 3 × 3 × 3 cubes,
    // i ∈ 0..=2, j, k ∈ -1..=1, the centre (1, 0, 0) outside the workspace; from (0, 0, 0)
    // to (2, 0, 0). Four cubes tie at g = h = √2: (1, -1, 0), (1, 0, -1), (1, 0, 1),
    // (1, 1, 0) (every other neighbour of the start has f ≥ 1 + √5). The smallest key is
    // (1, -1, 0) — not the first of them in neighbour-offset order, (1, 0, -1) — and from it
    // the goal is one edge away: path (0, 0, 0), (1, -1, 0), (2, 0, 0), 3 nodes expanded.
    let walled = space_from_fn(1.0, [0, -1, -1], [3, 3, 3], |k| (k != [1, 0, 0]).then_some(1.0)).unwrap();
    let expected = vec![[0, 0, 0], [1, -1, 0], [2, 0, 0]];
    let plain = search(&walled, [0, 0, 0], [2, 0, 0], &SearchOptions::plain())
        .unwrap()
        .into_plan()
        .unwrap();
    assert_eq!(path_keys(&plain), expected);
    assert_eq!(plain.expanded, 3);
    assert!((plain.length - 2.0 * SQRT2).abs() < 1e-12);
    // With D = 1 everywhere the improved model adds the same λ per move to every candidate,
    // and the greedy walk breaks its (f, h) ties by the same key order.
    for options in [
        SearchOptions::default(),
        greedy(CostModel::Plain),
        greedy(CostModel::improved()),
    ] {
        let plan = search(&walled, [0, 0, 0], [2, 0, 0], &options)
            .unwrap()
            .into_plan()
            .unwrap();
        assert_eq!(path_keys(&plan), expected, "{options:?}");
    }
}

/// Two cubes 10⁶ voxel lengths apart on every axis: their bounding box holds about 10¹⁸
/// cubes, the space two.
struct FarApart;

const FAR: i32 = 1_000_000;

impl DexteritySpace for FarApart {
    fn voxel(&self) -> VoxelSize {
        VoxelSize::new(0.5).unwrap()
    }
    fn cube_count(&self) -> usize {
        2
    }
    fn cube_key(&self, n: usize) -> GridKey {
        if n == 0 {
            GridKey::new(0, 0, 0)
        } else {
            GridKey::new(FAR, FAR, FAR)
        }
    }
    fn cube_index(&self, key: GridKey) -> Option<usize> {
        [self.cube_key(0), self.cube_key(1)].iter().position(|&k| k == key)
    }
    fn cube_dexterity(&self, _: usize) -> Option<f64> {
        Some(0.9)
    }
}

#[test]
fn memory_follows_the_cube_count_not_the_bounding_box() {
    // A dense box over these two cubes would not even be a grid.
    let box_of_two = VoxelGrid::from_keys(0.5, GridKey::new(0, 0, 0), GridKey::new(FAR, FAR, FAR));
    assert!(matches!(box_of_two, Err(dexspace::grid::GridError::TooLarge { .. })));
    let (near, far) = (GridKey::new(0, 0, 0), GridKey::new(FAR, FAR, FAR));
    // Search state sized by the box would be ~10¹⁹ bytes: the allocation would abort the
    // test (and a planner that refused large boxes would return an error instead).
    for options in [
        SearchOptions::plain(),
        SearchOptions::default(),
        greedy(CostModel::Plain),
    ] {
        match planner::plan(&FarApart, near, far, &options).unwrap() {
            SearchResult::Unreachable { expanded } => assert_eq!(expanded, 1),
            SearchResult::Stuck { walked, reason } => {
                assert_eq!((path_keys(&walked), reason), (vec![[0, 0, 0]], StuckReason::DeadEnd));
            }
            other => panic!("{options:?}: {other:?}"),
        }
    }
    // Points: the far cube's centre snaps to it; a point between the cubes lies inside
    // their box but in no cube, and the nearest cube is the origin's, 2.5·10⁵ m away.
    let far_point = [0.5 * f64::from(FAR); 3];
    assert_eq!(
        planner::snap_point(&FarApart, Endpoint::Goal, far_point, &CostModel::Plain).unwrap(),
        far
    );
    let err = planner::plan_points(&FarApart, [0.0; 3], [2.5e5, 0.0, 0.0], &SearchOptions::plain()).unwrap_err();
    match err.endpoint() {
        Some((Endpoint::Goal, EndpointError::NotTraversable { blocked, nearest, .. })) => {
            assert_eq!(*blocked, Blocked::NotInWorkspace);
            assert_eq!((nearest.unwrap().key, nearest.unwrap().distance), (near, 2.5e5));
        }
        other => panic!("{other:?}"),
    }
    // Beyond the box, and beyond the i32 range of keys: outside the space.
    for point in [[-1.0, 0.0, 0.0], [1e300, 0.0, 0.0]] {
        let err = planner::plan_points(&FarApart, [0.0; 3], point, &SearchOptions::plain()).unwrap_err();
        assert!(
            matches!(
                err.endpoint(),
                Some((Endpoint::Goal, EndpointError::OutsideBounds { .. }))
            ),
            "{err}"
        );
    }
}

/// A space without cubes.
struct Empty;

impl DexteritySpace for Empty {
    fn voxel(&self) -> VoxelSize {
        VoxelSize::new(1.0).unwrap()
    }
    fn cube_count(&self) -> usize {
        0
    }
    fn cube_key(&self, _: usize) -> GridKey {
        unreachable!("an empty space has no cube to name")
    }
    fn cube_index(&self, _: GridKey) -> Option<usize> {
        None
    }
    fn cube_dexterity(&self, _: usize) -> Option<f64> {
        None
    }
}

#[test]
fn an_empty_space_says_so() {
    let err = search(&Empty, [0, 0, 0], [1, 0, 0], &SearchOptions::plain()).unwrap_err();
    assert!(
        matches!(
            err.endpoint(),
            Some((Endpoint::Start, EndpointError::EmptySpace { .. }))
        ),
        "{err}"
    );
    assert!(err.to_string().contains("has no cubes"), "{err}");
}
