//! The paper's §4.3 scenario end to end: joint 6 locked at 149°, l = 1 m, Δ = 72°,
//! start (0, 6, -3), goal (0, -3, 1). Expected relations from the paper (docs/conventions.md §7) and
//! the lattice geometry, not from the code under test. The map comes from the analytic IK
//! (exact for this lock, and 0.3 s where Levenberg–Marquardt took 11 s).

use dexspace::attitude::AttitudeSet;
use dexspace::dexterity::{self, DexterityMap, MapEffort, MapSettings, NoProgress};
use dexspace::fault::lock_one;
use dexspace::grid::GridKey;
use dexspace::model::builtin::paper_7r;
use dexspace::planner::{self, AttitudeConstrained, Blocked, SearchOptions};
use std::sync::OnceLock;

fn paper_map() -> &'static DexterityMap {
    static MAP: OnceLock<DexterityMap> = OnceLock::new();
    MAP.get_or_init(|| {
        let arm = lock_one(&paper_7r(), 5, 149f64.to_radians()).unwrap();
        let settings = MapSettings {
            voxel: dexspace::grid::VoxelSize::new(1.0).unwrap(),
            attitudes: AttitudeSet::euler_grid(72.0).unwrap(),
            samples: 200_000,
            workspace: dexspace::dexterity::WorkspaceMode::Sampled,
            seed: 1,
            effort: MapEffort::Fast,
            ik: MapSettings::default_ik(),
            method: dexspace::ik::IkMethod::Analytic,
            collision: None,
        };
        dexterity::build(&arm, &settings, &NoProgress).unwrap()
    })
}

const START: [f64; 3] = [0.0, 6.0, -3.0];
const GOAL: [f64; 3] = [0.0, -3.0, 1.0];

#[test]
fn plain_length_is_the_lattice_distance_and_improved_trades_a_little_length_for_dexterity() {
    let map = paper_map();
    // "Several thousand" workspace cubes for an 11 m arm on a 1 m grid.
    assert!((3000..10000).contains(&map.len()), "{} cubes", map.len());
    let plain = planner::plan_points(map, START, GOAL, &SearchOptions::plain()).unwrap();
    let plain = plain.plan().expect("plain path");
    // Displacement (0, 9, 4): 4 diagonal + 5 straight moves = 5 + 4√2 m (the paper's 10.66 m).
    assert!(
        (plain.length - (5.0 + 4.0 * 2f64.sqrt())).abs() < 1e-9,
        "{}",
        plain.length
    );
    let improved = planner::plan_points(map, START, GOAL, &SearchOptions::default()).unwrap();
    let improved = improved.plan().expect("improved path");
    let growth = improved.length / plain.length - 1.0;
    // The paper: +6 % length; "a few percent".
    assert!((0.0..=0.15).contains(&growth), "length growth {growth}");
    assert!(improved.mean_dexterity() > plain.mean_dexterity() + 0.05);
    assert!(improved.min_dexterity() > plain.min_dexterity());
    assert!(
        improved.min_dexterity() >= planner::DEFAULT_K,
        "reading A admits no cube below k"
    );
}

#[test]
fn attitude_constrained_plans_use_only_cubes_that_reach_the_attitude() {
    let map = paper_map();
    // The attitude reached in the most cubes, and two far-apart cubes that reach it.
    let a = (0..map.attitude_count())
        .max_by_key(|&a| {
            map.cells()
                .iter()
                .filter(|c| map.reached(c.key, a) == Some(true))
                .count()
        })
        .unwrap();
    let holding: Vec<GridKey> = map
        .cells()
        .iter()
        .map(|c| c.key)
        .filter(|k| map.reached(*k, a) == Some(true))
        .collect();
    let (s, g) = (holding[0], holding[holding.len() - 1]);
    let space = AttitudeConstrained::new(map, a).unwrap();
    assert!(AttitudeConstrained::new(map, map.attitude_count()).is_none());
    // A workspace cube that misses the attitude cannot be an endpoint: it is not allowed.
    let missing = map
        .cells()
        .iter()
        .find(|c| map.reached(c.key, a) == Some(false))
        .unwrap();
    let err = planner::plan(&space, s, missing.key, &SearchOptions::plain()).unwrap_err();
    assert!(
        matches!(
            err.endpoint(),
            Some((
                planner::Endpoint::Goal,
                planner::EndpointError::NotTraversable {
                    blocked: Blocked::NotAllowed,
                    ..
                }
            ))
        ),
        "{err}"
    );
    let result = planner::plan(&space, s, g, &SearchOptions::plain()).unwrap();
    match result.plan() {
        Some(plan) => {
            for k in &plan.keys {
                assert_eq!(map.reached(*k, a), Some(true), "cube {k:?} does not hold attitude {a}");
            }
        }
        None => {
            // Then no path exists through the holding cubes: check by flood fill.
            let mut seen = std::collections::HashSet::from([s]);
            let mut stack = vec![s];
            while let Some(k) = stack.pop() {
                for (n, _) in map.grid().neighbours26(k) {
                    if map.reached(n, a) == Some(true) && seen.insert(n) {
                        stack.push(n);
                    }
                }
            }
            assert!(
                !seen.contains(&g),
                "the planner found no path but the holding cubes connect"
            );
        }
    }
}

#[test]
fn widest_k_bounds_the_threshold_and_auto_keeps_the_paper_plan() {
    let map = paper_map();
    let cost = planner::CostModel::improved();
    let s = planner::snap_point(map, planner::Endpoint::Start, START, &cost).unwrap();
    let g = planner::snap_point(map, planner::Endpoint::Goal, GOAL, &cost).unwrap();
    let w = planner::widest_k(map, s, g).unwrap().expect("start and goal connect");
    // The improved plan at k = 0.25 is one path: its smallest D between start and goal
    // cannot exceed the best bottleneck; the paper's k connects, so w ≥ 0.25.
    let improved = planner::plan(map, s, g, &SearchOptions::default())
        .unwrap()
        .into_plan()
        .unwrap();
    let inner = &improved.dexterity[1..improved.dexterity.len() - 1];
    let inner_min = inner.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(inner_min <= w && w < 1.0, "inner min {inner_min}, widest {w}");
    // Reading A plans at k = w and not above it.
    let at = SearchOptions::with_cost(cost.with_k(w));
    let at_w = planner::plan(map, s, g, &at)
        .unwrap()
        .into_plan()
        .expect("a path at k = widest");
    assert!(at_w.dexterity[1..at_w.dexterity.len() - 1].iter().all(|&d| d >= w));
    let above = SearchOptions::with_cost(cost.with_k(w.next_up()));
    assert!(planner::plan(map, s, g, &above).unwrap().plan().is_none());
    // `auto` is the paper's k here, so the default keeps the paper's improved plan.
    assert_eq!(planner::auto_k(map, s, g).unwrap(), Some(planner::DEFAULT_K));
}
