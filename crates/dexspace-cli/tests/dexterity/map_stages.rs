//! The numerical map stages (issue 11): the per-stage figures of a profiled build
//! add up to the map's own statistics and reached pairs, and the numerical map of
//! the joint-4 chain, whose pairs the analytic solver (the 1-D search) decides
//! exactly, reaches no pair the analytic map does not and misses at most the
//! target rate of the pairs it does.

use crate::common;

use common::locked;
use dexspace::dexterity::{self, DexterityMap, FAST_MAX_ITERATIONS, MapEffort, MapSettings, NoProgress};
use dexspace::ik::IkMethod;
use dexspace::model::{Model, builtin};

/// Largest false-negative rate of the numeric joint-4 map at l = 2 m, Δ = 72°.
/// Issue 11's target, 0.05 %, holds at the paper's l = 1 m (`bench map --lock 4=75`:
/// 61 of 159 224 pairs missed, 0.038 %; 0.67 % before the re-budget); on the
/// coarser grid propagation has fewer neighbours to continue from, and the map
/// misses 24 of 20 068 (0.12 %), where the budget before the re-budget (6 neighbour
/// tries, 3 boundary restarts, no boundary seeds) missed 236 (1.18 %).
const COARSE_FALSE_NEGATIVE_RATE: f64 = 0.0025;

/// Seed 1, the fast effort.
fn settings(voxel: f64, attitudes: &str, samples: usize, method: IkMethod) -> MapSettings {
    common::sampled_settings(voxel, attitudes, samples, 1, MapEffort::Fast, method)
}

/// The paper arm with joint 4 locked at 75°: no closed form, an exact 1-D search.
fn joint4() -> Model {
    locked(&builtin::paper_7r(), 3, 75.0)
}

fn reached_pairs(map: &DexterityMap) -> u64 {
    (0..map.len())
        .map(|n| map.cell_bits(n).iter().map(|w| u64::from(w.count_ones())).sum::<u64>())
        .sum()
}

/// (pairs both reach, pairs only `analytic` reaches, pairs only `numeric` reaches).
fn compare(analytic: &DexterityMap, numeric: &DexterityMap) -> (u64, u64, u64) {
    assert_eq!(analytic.len(), numeric.len(), "the same workspace cubes");
    let (mut both, mut analytic_only, mut numeric_only) = (0, 0, 0);
    for n in 0..analytic.len() {
        assert_eq!(analytic.cells()[n].key, numeric.cells()[n].key);
        for (a, b) in analytic.cell_bits(n).iter().zip(numeric.cell_bits(n)) {
            both += u64::from((a & b).count_ones());
            analytic_only += u64::from((a & !b).count_ones());
            numeric_only += u64::from((b & !a).count_ones());
        }
    }
    (both, analytic_only, numeric_only)
}

#[test]
fn a_profiled_build_is_the_same_map_and_its_stage_figures_add_up() {
    let model = joint4();
    let s = settings(3.0, "euler:120", 20_000, IkMethod::Numeric);
    let plain = dexterity::build(&model, &s, &NoProgress).unwrap();
    let (map, profile) = dexterity::build_profiled(&model, &s, &NoProgress).unwrap();
    assert_eq!(
        dexspace::dexterity::mapfile::to_bytes(&map),
        dexspace::dexterity::mapfile::to_bytes(&plain),
        "profiling changes the map"
    );
    let names: Vec<&str> = profile.stages.iter().map(|s| s.stage.as_str()).collect();
    assert_eq!(
        names,
        ["seeded", "propagation", "boundary", "propagation after boundary"]
    );
    let sum = |f: &dyn Fn(&dexterity::StageFigures) -> u64| profile.stages.iter().map(f).sum::<u64>();
    let stats = map.stats();
    assert_eq!(sum(&|s| s.ik_queries), stats.ik_queries);
    assert_eq!(sum(&|s| s.ik_searches), stats.ik_searches);
    assert_eq!(sum(&|s| s.ik_iterations), stats.ik_iterations);
    assert_eq!(sum(&|s| s.certificate_rejected), stats.certificate_rejected);
    // Every pair a stage reaches is one converged query, and the map's bits are
    // exactly the pairs the stages reached.
    let reached = reached_pairs(&map);
    assert!(reached > 100, "the map reaches {reached} pairs");
    assert_eq!(sum(&|s| s.reached), reached);
    assert_eq!(sum(&|s| s.converged), reached);
    for s in &profile.stages {
        assert!(s.rounds >= 1 && s.seconds >= 0.0, "{s:?}");
        assert!(
            s.converged_iterations_p50 <= s.converged_iterations_p99
                && s.converged_iterations_p99 <= s.converged_iterations_max,
            "{s:?}"
        );
    }
    // A propagation query is one search from one neighbour's solution; a boundary
    // query one search per seed: neither converges past the search's limit.
    for s in profile.stages.iter().filter(|s| s.stage != "seeded") {
        assert!(s.converged_iterations_max <= FAST_MAX_ITERATIONS, "{s:?}");
    }
    assert!(profile.stages[0].reached > 0 && profile.stages[1].ik_queries > 0);
}

/// The joint-4 map at l = 2 m, Δ = 72°: every pair the numerical map reaches the
/// analytic map reaches (no false positive), and the numerical map misses at most
/// [`COARSE_FALSE_NEGATIVE_RATE`] of the analytic map's pairs.
#[test]
fn the_numeric_joint4_map_misses_few_pairs_and_adds_none() {
    let model = joint4();
    let analytic = dexterity::build(&model, &settings(2.0, "euler:72", 200_000, IkMethod::Auto), &NoProgress).unwrap();
    assert_eq!(analytic.header().ik, IkMethod::Analytic);
    let (numeric, profile) = dexterity::build_profiled(
        &model,
        &settings(2.0, "euler:72", 200_000, IkMethod::Numeric),
        &NoProgress,
    )
    .unwrap();
    assert_eq!(numeric.header().ik, IkMethod::Numeric);
    let (both, analytic_only, numeric_only) = compare(&analytic, &numeric);
    assert_eq!(
        numeric_only, 0,
        "pairs the numeric map reaches and the analytic map does not"
    );
    let truly = both + analytic_only;
    assert!(truly > 10_000, "the analytic map reaches {truly} pairs");
    let rate = analytic_only as f64 / truly as f64;
    assert!(
        rate <= COARSE_FALSE_NEGATIVE_RATE,
        "the numeric map misses {analytic_only} of {truly} reachable pairs ({:.3} %); stages {:?}",
        100.0 * rate,
        profile.stages
    );
}
