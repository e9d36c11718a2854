//! Widest-path k: the largest threshold that still connects start and goal, against
//! brute force and a hand-worked corridor.

use crate::common;

use common::planner::*;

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
