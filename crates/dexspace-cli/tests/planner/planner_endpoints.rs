//! Endpoints and bad input: unreachable goals, outside or blocked endpoints with the
//! nearest cube named, snapping, invalid cost parameters and dexterity values.

use crate::common;

use common::planner::*;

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
