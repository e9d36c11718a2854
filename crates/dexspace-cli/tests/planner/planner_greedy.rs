//! The greedy walk: stuck in a U trap, straight to the goal on an open grid.

use crate::common;

use common::planner::*;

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
