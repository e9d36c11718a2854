//! Planner tests. Expected values come from hand derivations or from the independent
//! Dijkstra below, which re-implements the cost definition of spec §6 from scratch.

use dexspace::grid::{GridKey, VoxelGrid, VoxelSize};
use dexspace::planner::{
    self, Blocked, CostError, CostModel, DEFAULT_K, DEFAULT_LAMBDA, DexteritySpace, Endpoint, EndpointError, GridSpace,
    Location, PlanError, QIn, SearchKind, SearchOptions, SearchResult, SpaceError, StuckReason,
};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

const SQRT2: f64 = std::f64::consts::SQRT_2;

/// The tests write keys as arrays; the planner takes [`GridKey`]s.
type Key = [i32; 3];

fn gk(key: Key) -> GridKey {
    GridKey::from(key)
}

fn arr(key: GridKey) -> Key {
    [key.i, key.j, key.k]
}

/// The keys of a plan's path as arrays.
fn path_keys(plan: &planner::Plan) -> Vec<Key> {
    plan.keys.iter().map(|&k| arr(k)).collect()
}

/// The grid of side `voxel` with `dims` cubes per axis from `min`.
fn grid_of(voxel: f64, min: Key, dims: [usize; 3]) -> Result<VoxelGrid, SpaceError> {
    let max = [0, 1, 2].map(|a| min[a] + dims[a] as i32 - 1);
    Ok(VoxelGrid::from_keys(voxel, gk(min), gk(max))?)
}

fn space_from_fn(
    voxel: f64,
    min: Key,
    dims: [usize; 3],
    mut dexterity: impl FnMut(Key) -> Option<f64>,
) -> Result<GridSpace, SpaceError> {
    GridSpace::from_fn(grid_of(voxel, min, dims)?, |k| dexterity(arr(k)))
}

fn filled(voxel: f64, min: Key, dims: [usize; 3], value: f64) -> Result<GridSpace, SpaceError> {
    GridSpace::filled(grid_of(voxel, min, dims)?, value)
}

/// [`planner::plan`] between two array keys.
fn search(
    space: &(impl DexteritySpace + ?Sized),
    start: Key,
    goal: Key,
    options: &SearchOptions,
) -> Result<SearchResult, PlanError> {
    planner::plan(space, gk(start), gk(goal), options)
}

/// The key box `(min, max)` of a grid space.
fn bounds(space: &GridSpace) -> (Key, Key) {
    (arr(space.grid().min_key()), arr(space.grid().max_key()))
}

fn paper_a(lambda: f64, k: f64) -> CostModel {
    CostModel::PaperA { lambda, k }
}

fn paper_b(lambda: f64, k: f64) -> CostModel {
    CostModel::PaperB { lambda, k }
}

fn greedy(cost: CostModel) -> SearchOptions {
    SearchOptions {
        search: SearchKind::Greedy,
        ..SearchOptions::with_cost(cost)
    }
}

// ---------------------------------------------------------------------------------------
// Independent reference: Q from the spec's formulas, and an O(n²) array Dijkstra.

/// Q (m) of entering a cube, or None if it cannot be entered; written from spec §6.
fn reference_q(model: &CostModel, d: Option<f64>, allowed: bool, voxel: f64) -> Option<f64> {
    let d = d?;
    if !allowed {
        return None;
    }
    match *model {
        CostModel::Plain => Some(0.0),
        CostModel::PaperA { lambda, k } => (d >= k).then(|| lambda * voxel / d),
        CostModel::PaperB { lambda, k } => {
            if d >= k {
                Some(lambda * voxel)
            } else if d > 0.0 {
                Some(lambda * voxel / d)
            } else {
                None
            }
        }
    }
}

/// Q (m) of entering a cube as the goal: start and goal are exempt from the dexterity
/// rule, and a goal it would block costs Q at the threshold (λ·l/k in reading A, λ·l in B).
fn reference_goal_q(model: &CostModel, d: Option<f64>, allowed: bool, voxel: f64) -> Option<f64> {
    d?;
    if !allowed {
        return None;
    }
    reference_q(model, d, allowed, voxel).or(match *model {
        CostModel::Plain => None,
        CostModel::PaperA { lambda, k } => Some(lambda * voxel / k),
        CostModel::PaperB { lambda, .. } => Some(lambda * voxel),
    })
}

struct RefGrid {
    voxel: f64,
    min: Key,
    dims: [usize; 3],
    q: Vec<Option<f64>>,
    /// Q of entering each cube as the goal; `Some` exactly for usable endpoints.
    goal_q: Vec<Option<f64>>,
}

impl RefGrid {
    fn new(grid: &GridSpace, model: &CostModel) -> Self {
        let (min, max) = bounds(grid);
        let dims = [0, 1, 2].map(|a| (max[a] - min[a] + 1) as usize);
        let (mut q, mut goal_q) = (Vec::new(), Vec::new());
        for i in 0..dims[0] {
            for j in 0..dims[1] {
                for k in 0..dims[2] {
                    let key = [min[0] + i as i32, min[1] + j as i32, min[2] + k as i32];
                    let voxel = grid.grid().voxel();
                    q.push(reference_q(model, grid.get(gk(key)), grid.allowed(gk(key)), voxel));
                    goal_q.push(reference_goal_q(model, grid.get(gk(key)), grid.allowed(gk(key)), voxel));
                }
            }
        }
        Self {
            voxel: grid.grid().voxel(),
            min,
            dims,
            q,
            goal_q,
        }
    }

    fn index(&self, key: Key) -> Option<usize> {
        let mut index = 0;
        for a in 0..3 {
            let l = key[a] - self.min[a];
            if l < 0 || l as usize >= self.dims[a] {
                return None;
            }
            index = index * self.dims[a] + l as usize;
        }
        Some(index)
    }

    fn key(&self, index: usize) -> Key {
        let [_, ny, nz] = self.dims;
        [
            self.min[0] + (index / (ny * nz)) as i32,
            self.min[1] + ((index / nz) % ny) as i32,
            self.min[2] + (index % nz) as i32,
        ]
    }

    /// Least `Σ (|step| + Q(entered))` from start to goal, None if unreachable.
    fn dijkstra(&self, start: Key, goal: Key) -> Option<f64> {
        let n = self.q.len();
        let mut dist = vec![f64::INFINITY; n];
        let mut done = vec![false; n];
        dist[self.index(start)?] = 0.0;
        let goal_index = self.index(goal)?;
        loop {
            let mut best = None;
            for i in 0..n {
                if !done[i] && dist[i].is_finite() && best.is_none_or(|b: usize| dist[i] < dist[b]) {
                    best = Some(i);
                }
            }
            let u = best?;
            if self.key(u) == goal {
                return Some(dist[u]);
            }
            done[u] = true;
            let ku = self.key(u);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if (dx, dy, dz) == (0, 0, 0) {
                            continue;
                        }
                        let Some(v) = self.index([ku[0] + dx, ku[1] + dy, ku[2] + dz]) else {
                            continue;
                        };
                        let entered = if v == goal_index { self.goal_q[v] } else { self.q[v] };
                        let Some(q) = entered else { continue };
                        let step = self.voxel * ((dx * dx + dy * dy + dz * dz) as f64).sqrt();
                        if dist[u] + step + q < dist[v] {
                            dist[v] = dist[u] + step + q;
                        }
                    }
                }
            }
        }
    }

    /// Checks a plan's path independently and returns its cost and length.
    fn check_path(&self, plan: &planner::Plan, start: Key, goal: Key) -> (f64, f64) {
        let keys = path_keys(plan);
        assert_eq!(keys.first(), Some(&start));
        assert_eq!(keys.last(), Some(&goal));
        assert_eq!(plan.points.len(), keys.len());
        assert_eq!(plan.dexterity.len(), keys.len());
        let (mut cost, mut length) = (0.0, 0.0);
        for (n, key) in keys.iter().enumerate() {
            let index = self.index(*key).expect("path key inside the grid");
            let endpoint = n == 0 || n + 1 == keys.len();
            let q = if endpoint { self.goal_q[index] } else { self.q[index] };
            assert!(q.is_some(), "path enters blocked cube {key:?}");
            for a in 0..3 {
                assert!((plan.points[n][a] - key[a] as f64 * self.voxel).abs() < 1e-12);
            }
            if n > 0 {
                let prev = keys[n - 1];
                let d: Vec<i32> = (0..3).map(|a| key[a] - prev[a]).collect();
                assert!(
                    d.iter().all(|v| v.abs() <= 1) && d.iter().any(|&v| v != 0),
                    "{prev:?} -> {key:?}"
                );
                let step = self.voxel * (d.iter().map(|v| v * v).sum::<i32>() as f64).sqrt();
                length += step;
                cost = cost + step + q.unwrap();
            }
        }
        (cost, length)
    }
}

fn random_grid(rng: &mut Xoshiro256PlusPlus, dims: [usize; 3], voxel: f64, hole: f64) -> GridSpace {
    let min = [
        rng.random_range(-3..=3),
        rng.random_range(-3..=3),
        rng.random_range(-3..=3),
    ];
    let mut grid = space_from_fn(voxel, min, dims, |_| {
        let u: f64 = rng.random();
        if u < hole {
            None
        } else if u < hole + 0.05 {
            Some(0.0)
        } else {
            Some(rng.random())
        }
    })
    .unwrap();
    let (lo, hi) = bounds(&grid);
    for i in lo[0]..=hi[0] {
        for j in lo[1]..=hi[1] {
            for k in lo[2]..=hi[2] {
                if rng.random::<f64>() < 0.05 {
                    grid.set_allowed(gk([i, j, k]), false).unwrap();
                }
            }
        }
    }
    grid
}

/// A random key of the grid, traversable under the reference's model four times in five
/// (when there is one), so both successful searches and endpoint errors occur.
fn random_key(rng: &mut Xoshiro256PlusPlus, reference: &RefGrid) -> Key {
    let open: Vec<usize> = (0..reference.q.len()).filter(|&i| reference.q[i].is_some()).collect();
    if !open.is_empty() && rng.random::<f64>() < 0.8 {
        reference.key(open[rng.random_range(0..open.len())])
    } else {
        reference.key(rng.random_range(0..reference.q.len()))
    }
}

// ---------------------------------------------------------------------------------------

#[test]
fn plain_path_for_paper_displacement_is_5_plus_4_sqrt2() {
    // Spec §5: the paper's 10.66 m is the 26-connected lattice distance of (0, 9, 4) on a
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
        let dims = [
            rng.random_range(1..=6),
            rng.random_range(2..=6),
            rng.random_range(1..=5),
        ];
        let voxel = [1.0, 0.5, 0.2][trial % 3];
        let hole = rng.random_range(0.0..0.45);
        let mut grid = random_grid(&mut rng, dims, voxel, hole);
        if trial % 2 == 0 {
            // A wall across y makes both sides mutually unreachable.
            let (lo, hi) = bounds(&grid);
            let y = rng.random_range(lo[1]..=hi[1]);
            for x in lo[0]..=hi[0] {
                for z in lo[2]..=hi[2] {
                    grid.set(gk([x, y, z]), None).unwrap();
                }
            }
        }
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
                    // The literal variants find valid paths, never cheaper than the optimum.
                    let priority = SearchOptions {
                        q_in: QIn::Priority,
                        ..SearchOptions::with_cost(model)
                    };
                    for options in [priority, greedy(model)] {
                        let result = search(&grid, start, goal, &options).unwrap();
                        let plan = match &result {
                            SearchResult::Found(plan) => plan,
                            SearchResult::Stuck { .. } if options.search == SearchKind::Greedy => continue,
                            other => panic!("trial {trial} {options:?}: {other:?}"),
                        };
                        let (cost, _) = reference.check_path(plan, start, goal);
                        assert!((cost - plan.cost).abs() < 1e-9);
                        assert!(plan.cost >= best - 1e-9, "{options:?} beat the optimum");
                    }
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

/// A 5 × 9 × 5 box of D = 1 with a 3 × 3 patch of D = 0.1 across the straight line
/// from (0, 0, 0) to (0, 8, 0) at y = 4.
fn slab_grid() -> GridSpace {
    space_from_fn(1.0, [-2, 0, -2], [5, 9, 5], |[x, y, z]| {
        Some(if y == 4 && x.abs() <= 1 && z.abs() <= 1 {
            0.1
        } else {
            1.0
        })
    })
    .unwrap()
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

/// A U-shaped workspace in the plane z = 0: a dead-end corridor (1..=5, 0) pointing at the
/// goal (10, 0), and the way round: up x = 0 to the row y = 3 and down x = 10.
fn u_trap() -> GridSpace {
    space_from_fn(1.0, [0, 0, 0], [11, 4, 1], |[x, y, _]| {
        let corridor = y == 0 && x <= 5;
        let way_round = y == 3 || x == 0 || x == 10;
        (corridor || way_round).then_some(0.8)
    })
    .unwrap()
}

#[test]
fn greedy_walk_reports_stuck_in_u_trap() {
    let grid = u_trap();
    let (start, goal) = ([0, 0, 0], [10, 0, 0]);
    // From (0, 0) the corridor cube (1, 0) scores 1 + 9 = 10 against 1 + √101 for (0, 1): the
    // walk enters the corridor and ends at its closed end (5, 0), every neighbour walked or empty.
    for cost in [CostModel::Plain, CostModel::improved()] {
        match search(&grid, start, goal, &greedy(cost)).unwrap() {
            SearchResult::Stuck { walked, reason } => {
                assert_eq!(reason, StuckReason::DeadEnd);
                assert_eq!(path_keys(&walked), (0..=5).map(|x| [x, 0, 0]).collect::<Vec<_>>());
                assert_eq!(walked.length, 5.0);
            }
            other => panic!("expected stuck, got {other:?}"),
        }
        // A* goes round: (0,0)→(0,1)→(0,2)→(1,3)… corner diagonals, 3 + 8 + 2 moves (hand-derived).
        let plan = search(&grid, start, goal, &SearchOptions::with_cost(cost))
            .unwrap()
            .into_plan()
            .unwrap();
        assert!(
            (plan.length - (2.0 + 2.0 * SQRT2 + 8.0 + 2.0)).abs() < 1e-12,
            "{}",
            plan.length
        );
        assert!(path_keys(&plan).iter().all(|k| k[1] != 0 || k[0] == 0 || k[0] == 10));
    }
    let limited = SearchOptions {
        greedy_step_limit: Some(3),
        ..greedy(CostModel::Plain)
    };
    match search(&grid, start, goal, &limited).unwrap() {
        SearchResult::Stuck {
            walked,
            reason: StuckReason::StepLimit { limit: 3 },
        } => {
            assert_eq!(walked.keys.last(), Some(&gk([3, 0, 0])));
        }
        other => panic!("expected the step limit, got {other:?}"),
    }
}

#[test]
fn greedy_walk_reaches_goal_on_open_grid() {
    let grid = filled(1.0, [0, 0, 0], [1, 10, 5], 1.0).unwrap();
    let plan = search(&grid, [0, 0, 0], [0, 9, 4], &greedy(CostModel::Plain))
        .unwrap()
        .into_plan()
        .unwrap();
    assert_eq!(plan.keys.last(), Some(&gk([0, 9, 4])));
    assert!(plan.length >= 5.0 + 4.0 * SQRT2 - 1e-12);
}

#[test]
fn unreachable_goal_is_a_result() {
    // A full wall at y = 2 of cubes outside the workspace; A* expands all 3 · 2 · 3 cubes before it.
    let grid = space_from_fn(1.0, [0, 0, 0], [3, 5, 3], |[_, y, _]| (y != 2).then_some(1.0)).unwrap();
    for options in [SearchOptions::plain(), SearchOptions::default()] {
        let result = search(&grid, [1, 0, 1], [1, 4, 1], &options).unwrap();
        assert!(
            matches!(result, SearchResult::Unreachable { expanded: 18 }),
            "{result:?}"
        );
        assert!(result.plan().is_none());
    }
    // A wall of forbidden cubes does the same.
    let mut grid = filled(1.0, [0, 0, 0], [3, 5, 3], 1.0).unwrap();
    for x in 0..3 {
        for z in 0..3 {
            grid.set_allowed(gk([x, 2, z]), false).unwrap();
        }
    }
    let result = search(&grid, [1, 0, 1], [1, 4, 1], &SearchOptions::plain()).unwrap();
    assert!(matches!(result, SearchResult::Unreachable { .. }));
}

#[test]
fn start_equal_to_goal_is_a_one_cube_plan() {
    let grid = slab_grid();
    let plan = search(&grid, [1, 1, 1], [1, 1, 1], &SearchOptions::default())
        .unwrap()
        .into_plan()
        .unwrap();
    assert_eq!(path_keys(&plan), vec![[1, 1, 1]]);
    assert_eq!((plan.length, plan.cost), (0.0, 0.0));
}

#[test]
fn endpoint_outside_space_names_point_and_nearest_cube() {
    let grid = slab_grid(); // keys x, z ∈ [-2, 2], y ∈ [0, 8]
    let err = planner::plan_points(&grid, [0.2, 20.0, 0.0], [0.0, 0.0, 0.0], &SearchOptions::plain()).unwrap_err();
    match err.endpoint() {
        Some((Endpoint::Start, EndpointError::OutsideBounds { nearest, .. })) => {
            let n = nearest.unwrap();
            assert_eq!(arr(n.key), [0, 8, 0]);
            assert!((n.distance - (0.04f64 + 144.0).sqrt()).abs() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    let text = err.to_string();
    assert!(
        text.starts_with("start point (0.200, 20.000, 0.000) m lies outside"),
        "{text}"
    );
    assert!(text.contains("(0, 8, 0)") && text.contains("12.002 m away"), "{text}");

    // Given as a key: the distance is from the key's centre.
    let err = search(&grid, [0, 0, 0], [3, 8, 0], &SearchOptions::plain()).unwrap_err();
    match err.endpoint() {
        Some((Endpoint::Goal, EndpointError::OutsideBounds { location, nearest, .. })) => {
            assert_eq!(*location, Location::Key(gk([3, 8, 0])));
            assert_eq!(arr(nearest.unwrap().key), [2, 8, 0]);
            assert_eq!(nearest.unwrap().distance, 1.0);
        }
        other => panic!("{other:?}"),
    }
    let err = planner::plan_points(&grid, [0.0, 0.0, 0.0], [f64::NAN, 0.0, 0.0], &SearchOptions::plain()).unwrap_err();
    assert!(matches!(
        err.endpoint(),
        Some((Endpoint::Goal, EndpointError::NonFinite { .. }))
    ));
}

#[test]
fn endpoint_in_blocked_cube_names_reason_and_nearest_cube() {
    let grid = slab_grid();
    // (0.3, 4.2, -0.1) falls in cube (0, 4, 0), D = 0.1 < k: the start is exempt from the
    // threshold, so reading A starts there; the straight path to (0, 0, 0) leaves the slab
    // at once: 4 straight steps through D = 1 cubes.
    let plan = planner::plan_points(&grid, [0.3, 4.2, -0.1], [0.0, 0.0, 0.0], &SearchOptions::default())
        .unwrap()
        .into_plan()
        .unwrap();
    assert_eq!(path_keys(&plan)[0], [0, 4, 0]);
    assert_eq!(plan.length, 4.0);
    assert!(plan.dexterity[1..].iter().all(|&d| d == 1.0), "{:?}", plan.dexterity);
    // Entering a goal below k costs Q at the threshold, λ·l/k (hand-derived): 4 + λ/k + 3λ.
    let plan = search(&grid, [0, 0, 0], [0, 4, 0], &SearchOptions::default())
        .unwrap()
        .into_plan()
        .unwrap();
    assert_eq!(plan.length, 4.0);
    let want = 4.0 + DEFAULT_LAMBDA / DEFAULT_K + 3.0 * DEFAULT_LAMBDA;
    assert!((plan.cost - want).abs() < 1e-12, "{} vs {want}", plan.cost);

    // Not in the workspace, not allowed, and D = 0 under reading B.
    let mut grid = filled(1.0, [0, 0, 0], [4, 1, 1], 0.5).unwrap();
    grid.set(gk([0, 0, 0]), None).unwrap();
    grid.set_allowed(gk([1, 0, 0]), false).unwrap();
    grid.set(gk([2, 0, 0]), Some(0.0)).unwrap();
    let goal = [3, 0, 0];
    let cases = [
        (
            [0, 0, 0],
            CostModel::Plain,
            Blocked::NotInWorkspace,
            "cube (0, 0, 0) is not part of the workspace",
        ),
        (
            [1, 0, 0],
            CostModel::Plain,
            Blocked::NotAllowed,
            "cube (1, 0, 0) is not allowed",
        ),
    ];
    for (start, model, want, message) in cases {
        let err = search(&grid, start, goal, &SearchOptions::with_cost(model)).unwrap_err();
        match err.endpoint() {
            Some((Endpoint::Start, EndpointError::NotTraversable { blocked, nearest, .. })) => {
                assert_eq!(*blocked, want);
                assert_eq!(arr(nearest.unwrap().key), [2, 0, 0]);
            }
            other => panic!("{other:?}"),
        }
        assert!(err.to_string().starts_with(&format!("start {message}")), "{err}");
    }
    // A start of D = 0 is exempt under reading B too (and plain traverses D = 0).
    for options in [SearchOptions::plain(), SearchOptions::with_cost(paper_b(0.5, 0.25))] {
        assert!(search(&grid, [2, 0, 0], goal, &options).unwrap().plan().is_some());
    }
}

#[test]
fn nothing_traversable_says_so() {
    let mut grid = filled(1.0, [0, 0, 0], [2, 2, 2], 0.1).unwrap();
    // Below k everywhere, but start and goal are exempt and adjacent: a one-step plan.
    assert!(
        search(&grid, [0, 0, 0], [1, 1, 1], &SearchOptions::default())
            .unwrap()
            .plan()
            .is_some()
    );
    for key in grid.grid().keys().collect::<Vec<_>>() {
        grid.set_allowed(key, false).unwrap();
    }
    let err = search(&grid, [0, 0, 0], [1, 1, 1], &SearchOptions::default()).unwrap_err();
    assert!(
        err.to_string()
            .ends_with("no cube of the space can be a start or a goal"),
        "{err}"
    );
}

#[test]
fn snapping_rounds_to_the_nearest_centre() {
    let grid = filled(0.5, [-4, -4, -4], [9, 9, 9], 1.0).unwrap();
    let cost = CostModel::Plain;
    assert_eq!(
        planner::snap_point(&grid, Endpoint::Start, [1.2, -0.2, 0.26], &cost).unwrap(),
        gk([2, 0, 1])
    );
    assert_eq!(
        planner::snap_point(&grid, Endpoint::Start, [-1.9, 1.74, 2.1], &cost).unwrap(),
        gk([-4, 3, 4])
    );
    assert!(planner::snap_point(&grid, Endpoint::Start, [2.3, 0.0, 0.0], &cost).is_err());
    // On a face between two cubes: the + side, whatever the sign.
    assert_eq!(
        planner::snap_point(&grid, Endpoint::Start, [0.25, -0.25, -0.75], &cost).unwrap(),
        gk([1, 0, -1])
    );
}

#[test]
fn invalid_cost_parameters_are_rejected() {
    let grid = slab_grid();
    let bad = [
        (paper_a(-1.0, 0.3), "lambda = -1"),
        (paper_b(f64::NAN, 0.3), "lambda = NaN"),
        (paper_a(f64::INFINITY, 0.3), "lambda = inf"),
        (paper_a(0.5, 0.0), "k = 0 "),
        (paper_b(0.5, 1.0), "k = 1 "),
        (paper_b(0.5, f64::NAN), "k = NaN"),
    ];
    for (model, text) in bad {
        let err = search(&grid, [0, 0, 0], [0, 8, 0], &SearchOptions::with_cost(model)).unwrap_err();
        assert!(matches!(
            err,
            PlanError::Cost(CostError::Lambda { .. } | CostError::Threshold { .. })
        ));
        assert!(
            err.to_string().contains(text) && err.to_string().contains(model.name()),
            "{err}"
        );
    }
    // λ = 0 is allowed: reading B then costs the length only.
    let plan = search(
        &grid,
        [0, 0, 0],
        [0, 8, 0],
        &SearchOptions::with_cost(paper_b(0.0, 0.5)),
    )
    .unwrap();
    assert_eq!(plan.plan().unwrap().cost, 8.0);
}

/// A row of five cubes (0..=4, 0, 0) whose dexterity is computed, with an invalid value
/// in one cube.
struct BadSpace;

impl DexteritySpace for BadSpace {
    fn voxel(&self) -> VoxelSize {
        VoxelSize::new(1.0).unwrap()
    }
    fn cube_count(&self) -> usize {
        5
    }
    fn cube_key(&self, n: usize) -> GridKey {
        GridKey::new(n as i32, 0, 0)
    }
    fn cube_index(&self, key: GridKey) -> Option<usize> {
        ((0..5).contains(&key.i) && key.j == 0 && key.k == 0).then_some(key.i as usize)
    }
    fn cube_dexterity(&self, n: usize) -> Option<f64> {
        Some(if n == 2 { f64::NAN } else { 0.5 })
    }
}

#[test]
fn invalid_dexterity_from_a_space_is_an_error() {
    let err = search(&BadSpace, [0, 0, 0], [4, 0, 0], &SearchOptions::plain()).unwrap_err();
    assert!(
        matches!(err, PlanError::InvalidDexterity { key, .. } if key == gk([2, 0, 0])),
        "{err}"
    );
    assert!(filled(1.0, [0, 0, 0], [1, 1, 1], 1.5).is_err());
    assert!(filled(0.0, [0, 0, 0], [1, 1, 1], 0.5).is_err());
    assert!(GridSpace::new(grid_of(1.0, [0, 0, 0], [2, 1, 1]).unwrap(), vec![Some(0.5)]).is_err());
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

// ---------------------------------------------------------------------------------------
// Widest-path k: the largest threshold that still connects start and goal.

/// Brute force: for every candidate threshold (each cube's D, and 1), breadth-first
/// connectivity through usable cubes with D ≥ candidate (start and goal exempt); the
/// largest candidate that connects. `None` if none does.
fn brute_force_widest(grid: &GridSpace, start: Key, goal: Key) -> Option<f64> {
    let usable = |k: Key| grid.get(gk(k)).is_some() && grid.allowed(gk(k));
    let mut candidates: Vec<f64> = grid.values().iter().flatten().copied().chain([1.0]).collect();
    candidates.sort_by(|a, b| b.total_cmp(a));
    candidates.dedup();
    let connects = |c: f64| {
        let mut seen = std::collections::HashSet::from([start]);
        let mut queue = std::collections::VecDeque::from([start]);
        while let Some(k) = queue.pop_front() {
            if k == goal {
                return true;
            }
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let n = [k[0] + dx, k[1] + dy, k[2] + dz];
                        let open = usable(n) && (n == goal || grid.get(gk(n)).unwrap() >= c);
                        if open && seen.insert(n) {
                            queue.push_back(n);
                        }
                    }
                }
            }
        }
        false
    };
    candidates.into_iter().find(|&c| connects(c))
}

#[test]
fn widest_k_equals_brute_force_and_is_the_largest_k_that_plans() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x0b07_71e5);
    let (mut between, mut adjacent, mut zero, mut apart) = (0, 0, 0, 0);
    for trial in 0..200 {
        let dims = [
            rng.random_range(1..=5),
            rng.random_range(2..=6),
            rng.random_range(1..=4),
        ];
        let hole = rng.random_range(0.0..0.5);
        let grid = random_grid(&mut rng, dims, 1.0, hole);
        let reference = RefGrid::new(&grid, &CostModel::Plain);
        let usable: Vec<Key> = (0..reference.q.len())
            .map(|i| reference.key(i))
            .filter(|&k| grid.get(gk(k)).is_some() && grid.allowed(gk(k)))
            .collect();
        if usable.is_empty() {
            continue;
        }
        for _ in 0..3 {
            let start = usable[rng.random_range(0..usable.len())];
            let goal = usable[rng.random_range(0..usable.len())];
            let got = planner::widest_k(&grid, gk(start), gk(goal)).unwrap();
            let want = brute_force_widest(&grid, start, goal);
            assert_eq!(got, want, "trial {trial}: {start:?} -> {goal:?}");
            let auto = planner::auto_k(&grid, gk(start), gk(goal)).unwrap();
            assert_eq!(auto, want.map(|w| w.min(planner::AUTO_K_CAP)).filter(|&k| k > 0.0));
            match got {
                None => apart += 1,
                Some(1.0) => adjacent += 1,
                Some(0.0) => zero += 1,
                Some(w) => {
                    between += 1;
                    // Reading A plans at k = w and not just above it.
                    let at = SearchOptions::with_cost(paper_a(0.3, w));
                    assert!(search(&grid, start, goal, &at).unwrap().plan().is_some());
                    let above = SearchOptions::with_cost(paper_a(0.3, w.next_up()));
                    assert!(matches!(
                        search(&grid, start, goal, &above).unwrap(),
                        SearchResult::Unreachable { .. }
                    ));
                    // And auto finds a path, its cubes between at D ≥ auto.
                    let k = auto.unwrap();
                    let plan = search(&grid, start, goal, &SearchOptions::with_cost(paper_a(0.3, k)))
                        .unwrap()
                        .into_plan()
                        .unwrap();
                    let inner = &plan.dexterity[1..plan.dexterity.len() - 1];
                    assert!(inner.iter().all(|&d| d >= k));
                }
            }
        }
    }
    assert!(
        between > 100 && adjacent > 10 && zero > 2 && apart > 5,
        "{between} {adjacent} {zero} {apart}"
    );
}

#[test]
fn widest_k_on_a_hand_worked_corridor() {
    // A row y = 0..=4 at x = z = 0 only: D = (·, 0.7, 0.2, 0.9, ·); start and goal at the
    // ends hold D = 0 and are exempt. The bottleneck is 0.2 (hand-derived).
    let d = [0.0, 0.7, 0.2, 0.9, 0.0];
    let grid = space_from_fn(1.0, [0, 0, 0], [1, 5, 1], |[_, y, _]| Some(d[y as usize])).unwrap();
    assert_eq!(
        planner::widest_k(&grid, gk([0, 0, 0]), gk([0, 4, 0])).unwrap(),
        Some(0.2)
    );
    assert_eq!(planner::auto_k(&grid, gk([0, 0, 0]), gk([0, 4, 0])).unwrap(), Some(0.2));
    // Adjacent: nothing between, any k works.
    assert_eq!(
        planner::widest_k(&grid, gk([0, 0, 0]), gk([0, 1, 0])).unwrap(),
        Some(1.0)
    );
    assert_eq!(
        planner::auto_k(&grid, gk([0, 0, 0]), gk([0, 1, 0])).unwrap(),
        Some(planner::AUTO_K_CAP)
    );
    // The default k = 0.25 cannot pass the 0.2 cube; k = 0.2 can.
    let result = search(&grid, [0, 0, 0], [0, 4, 0], &SearchOptions::default()).unwrap();
    assert!(matches!(result, SearchResult::Unreachable { .. }));
    let plan = search(
        &grid,
        [0, 0, 0],
        [0, 4, 0],
        &SearchOptions::with_cost(paper_a(0.25, 0.2)),
    )
    .unwrap();
    assert_eq!(plan.plan().unwrap().length, 4.0);
    // A D = 0 cube between: no k > 0 connects.
    let mut grid = grid;
    grid.set(gk([0, 2, 0]), Some(0.0)).unwrap();
    assert_eq!(
        planner::widest_k(&grid, gk([0, 0, 0]), gk([0, 4, 0])).unwrap(),
        Some(0.0)
    );
    assert_eq!(planner::auto_k(&grid, gk([0, 0, 0]), gk([0, 4, 0])).unwrap(), None);
    // A hole between: not connected at all.
    grid.set(gk([0, 2, 0]), None).unwrap();
    assert_eq!(planner::widest_k(&grid, gk([0, 0, 0]), gk([0, 4, 0])).unwrap(), None);
    // An unusable endpoint is an endpoint error.
    assert!(
        planner::widest_k(&grid, gk([0, 2, 0]), gk([0, 4, 0]))
            .unwrap_err()
            .endpoint()
            .is_some()
    );
}

#[test]
fn snap_endpoint_moves_to_the_nearest_usable_cube_and_says_so() {
    let grid = slab_grid(); // keys x, z ∈ [-2, 2], y ∈ [0, 8]
    let cost = CostModel::improved();
    // Outside: moved to (0, 8, 0), √(0.04 + 144) m away (hand-derived).
    let s = planner::snap_endpoint(&grid, Endpoint::Start, [0.2, 20.0, 0.0], &cost).unwrap();
    assert_eq!((arr(s.key), s.centre), ([0, 8, 0], [0.0, 8.0, 0.0]));
    assert!((s.moved.unwrap() - (0.04f64 + 144.0).sqrt()).abs() < 1e-12);
    assert_eq!(s.requested, [0.2, 20.0, 0.0]);
    // Inside a usable cube (even one below k: endpoints are exempt): not moved.
    let s = planner::snap_endpoint(&grid, Endpoint::Goal, [0.3, 4.2, -0.1], &cost).unwrap();
    assert_eq!((arr(s.key), s.moved), ([0, 4, 0], None));
    // A cube the space does not allow: moved to its nearest allowed neighbour.
    let mut grid = grid;
    grid.set_allowed(gk([0, 4, 0]), false).unwrap();
    let s = planner::snap_endpoint(&grid, Endpoint::Goal, [0.3, 4.2, -0.1], &cost).unwrap();
    // Nearest centre to (0.3, 4.2, -0.1) among the others: (0, 4, 0) excluded, so (1, 4, 0)
    // at √(0.49 + 0.04 + 0.01) = √0.54, against (0, 5, 0) at √0.74 (hand-derived).
    assert_eq!(arr(s.key), [1, 4, 0]);
    assert!((s.moved.unwrap() - 0.54f64.sqrt()).abs() < 1e-12);
    // Without snapping, that is an error naming the same cube.
    let err = planner::snap_point(&grid, Endpoint::Goal, [0.3, 4.2, -0.1], &cost).unwrap_err();
    assert_eq!(arr(err.endpoint().unwrap().1.nearest().unwrap().key), [1, 4, 0]);
    // Non-finite points are still refused.
    assert!(planner::snap_endpoint(&grid, Endpoint::Goal, [f64::NAN, 0.0, 0.0], &cost).is_err());
}
