//! Healthy 7R maps decided by the 1-D search over an end joint (issue 25, item 2):
//! the paper arm, and the KUKA iiwa and Franka Panda as pybullet_data ships them
//! (tests/fixtures/pybullet_*.urdf), against the exhaustive numerical map (LM with
//! the reference budget, every solution checked by FK): no pair the reference
//! reaches is missed.

use crate::common;

use common::{fixture, fixture_robot, s, succeeds};
use dexspace::attitude::AttitudeSet;
use dexspace::dexterity::{self, DexterityMap, MapEffort, MapSettings, NoProgress, WorkspaceMode};
use dexspace::ik::IkMethod;
use dexspace::ik::IkOptions;
use dexspace::ik::IkSolver;
use dexspace::ik::redundant::{RedundantChain, RedundantIk, RedundantScratch};
use dexspace::math::Pose;
use dexspace::model::{Model, builtin};

/// 120° Euler attitudes, 20 000 samples, seed 3.
fn settings(voxel: f64, effort: MapEffort, method: IkMethod) -> MapSettings {
    common::sampled_settings(voxel, "euler:120", 20_000, 3, effort, method)
}

/// Pairs `reference` reaches, and those of them `map` does not (same cubes).
fn missed(map: &DexterityMap, reference: &DexterityMap) -> (u32, u32) {
    assert_eq!(map.len(), reference.len(), "the same workspace cubes");
    let (mut reached, mut missing) = (0, 0);
    for n in 0..reference.len() {
        assert_eq!(reference.cells()[n].key, map.cells()[n].key);
        for (r, m) in reference.cell_bits(n).iter().zip(map.cell_bits(n)) {
            reached += r.count_ones();
            missing += (r & !m).count_ones();
        }
    }
    (reached, missing)
}

fn contains_the_exhaustive_numeric_map(model: &Model, voxel: f64) {
    let name = model.name();
    let search = dexterity::build(
        model,
        &settings(voxel, MapEffort::Fast, IkMethod::Analytic),
        &NoProgress,
    )
    .unwrap();
    assert_eq!(
        search.header().ik,
        IkMethod::Analytic,
        "{name}: analytic takes the search"
    );
    assert_eq!(search.stats().ik_queries, 0, "{name}: no numeric pose query");
    let pairs = (search.len() * search.attitude_count()) as u64;
    assert_eq!(search.stats().analytic_pairs, pairs);
    let reference = dexterity::build(
        model,
        &settings(voxel, MapEffort::Exhaustive, IkMethod::Numeric),
        &NoProgress,
    )
    .unwrap();
    let (reached, missing) = missed(&search, &reference);
    assert!(reached > 500, "{name}: the reference reaches {reached} pairs");
    assert_eq!(
        missing, 0,
        "{name}: pairs the reference reaches and the search does not"
    );
}

#[test]
fn the_healthy_paper_map_by_the_search_contains_the_exhaustive_numeric_map() {
    contains_the_exhaustive_numeric_map(&builtin::paper_7r(), 2.5);
}

#[test]
fn the_pybullet_iiwa_map_by_the_search_contains_the_exhaustive_numeric_map() {
    contains_the_exhaustive_numeric_map(&fixture_robot("pybullet_kuka_iiwa.urdf"), 0.3);
}

#[test]
fn the_pybullet_panda_map_by_the_search_contains_the_exhaustive_numeric_map() {
    contains_the_exhaustive_numeric_map(&fixture_robot("pybullet_franka_panda.urdf"), 0.3);
}

/// `robot` names the searched joint and the closed form inside, for `auto` and
/// `analytic`; `--ik numeric` keeps LM.
#[test]
fn robot_names_the_search_joint_and_numeric_keeps_lm() {
    for (robot, inside) in [
        ("paper-7r".to_string(), "three parallel axes"),
        (s(&fixture("pybullet_kuka_iiwa.urdf")).to_string(), "spherical wrist"),
        (s(&fixture("pybullet_franka_panda.urdf")).to_string(), "spherical wrist"),
    ] {
        let out = succeeds(&["robot", "--robot", &robot]);
        let line = out
            .lines()
            .find(|l| l.starts_with("map "))
            .unwrap_or_else(|| panic!("{out}"));
        assert!(
            line.contains("with --ik auto or analytic: 1-D search over joint 7") && line.contains(inside),
            "{robot}: {line}"
        );
    }
    let expected =
        |method| dexterity::MapHeader::expected(&builtin::paper_7r(), &settings(2.5, MapEffort::Fast, method)).ik;
    assert_eq!(expected(IkMethod::Numeric), IkMethod::Numeric);
    // `auto` takes the search where the chain has a rejection (the reach: every chain
    // here), where it is faster than LM: the paper arm, l = 1 m, 125 attitudes, 1.7–2.0
    // s CPU against LM's 12.4–14.9 s; the iiwa and the Panda, l = 0.25 m, 0.18–0.24
    // and 0.35–0.47 s against 0.79–1.12 and 1.07–1.28 s (docs/performance.md).
    assert_eq!(expected(IkMethod::Auto), IkMethod::Analytic);
    assert_eq!(expected(IkMethod::Analytic), IkMethod::Analytic);
    for model in [
        builtin::paper_7r(),
        fixture_robot("pybullet_kuka_iiwa.urdf"),
        fixture_robot("pybullet_franka_panda.urdf"),
    ] {
        let chain = dexspace::ik::redundant::RedundantChain::new(&model).unwrap();
        assert!(chain.reach().is_some() && chain.chosen_by_auto(), "{}", model.name());
    }
}

/// The default (`auto`) healthy map is the search's, bit for bit, so it contains the
/// exhaustive numeric map like the search's (tests above); the position task and
/// collision checks keep LM, which the search does not serve.
#[test]
fn auto_builds_the_searchs_map_and_keeps_lm_where_the_search_does_not_apply() {
    let model = builtin::paper_7r();
    let build = |method| dexterity::build(&model, &settings(2.5, MapEffort::Fast, method), &NoProgress).unwrap();
    let (auto, search) = (build(IkMethod::Auto), build(IkMethod::Analytic));
    assert_eq!(auto.header().ik, IkMethod::Analytic);
    assert_eq!(auto.stats().ik_queries, 0, "no numeric pose query");
    assert_eq!(auto.len(), search.len());
    for n in 0..auto.len() {
        assert_eq!(auto.cells()[n].key, search.cells()[n].key);
        assert_eq!(auto.cell_bits(n), search.cell_bits(n), "cube {n}");
    }
    let position = MapSettings {
        attitudes: AttitudeSet::parse("position").unwrap(),
        ..settings(2.5, MapEffort::Fast, IkMethod::Auto)
    };
    assert_eq!(dexterity::MapHeader::expected(&model, &position).ik, IkMethod::Numeric);
}

/// Every pair the default (`auto`) map reaches and LM's map does not is reached by a
/// configuration within the joint limits whose forward kinematics meets the target
/// within the map's tolerances; returns how many such pairs there are.
fn gained_pairs_are_fk_verified(model: &Model, voxel: f64, attitudes: &str) -> usize {
    let name = model.name();
    let build = |method| {
        let settings = MapSettings {
            attitudes: AttitudeSet::parse(attitudes).unwrap(),
            samples: 200_000,
            workspace: WorkspaceMode::Filled,
            seed: 1,
            ..settings(voxel, MapEffort::Fast, method)
        };
        dexterity::build(model, &settings, &NoProgress).unwrap()
    };
    let (auto, lm) = (build(IkMethod::Auto), build(IkMethod::Numeric));
    assert_eq!(
        (auto.header().ik, lm.header().ik),
        (IkMethod::Analytic, IkMethod::Numeric)
    );
    let ik_options = MapSettings::default_ik();
    let chain = RedundantChain::new(model).unwrap();
    let ik = chain
        .solver(ik_options.position_tolerance, ik_options.orientation_tolerance)
        .unwrap();
    let mut scratch = RedundantScratch::new();
    let rotations = auto.attitudes().rotations();
    let mut gained = 0;
    for n in 0..auto.len() {
        let key = auto.cells()[n].key;
        for (a, rotation) in rotations.iter().enumerate() {
            if auto.reached(key, a) != Some(true) || lm.reached(key, a) != Some(false) {
                continue;
            }
            gained += 1;
            let target = dexspace::math::Pose::from_parts(nalgebra::Translation3::from(auto.centre(key)), *rotation);
            let label = format!("{name} cube {n} attitude {a}");
            assert_search_reaches_by_fk(model, &ik, &target, &mut scratch, &label);
        }
    }
    gained
}

/// The search's lock value for `target` gives a configuration within the joint
/// limits whose forward kinematics meets the target within the map's tolerances.
fn assert_search_reaches_by_fk(
    model: &Model,
    ik: &RedundantIk<'_>,
    target: &Pose,
    scratch: &mut RedundantScratch,
    label: &str,
) {
    let ik_options = MapSettings::default_ik();
    let (pos_tol, rot_tol) = (ik_options.position_tolerance, ik_options.orientation_tolerance);
    let value = ik.lock_value(target, scratch).expect("a lock value");
    let q = ik.configuration(target, value, scratch).expect("a configuration");
    for (j, v) in model.joints().iter().zip(&q) {
        assert!(j.limits.contains(*v, 1e-9), "{label}: {v} outside {:?}", j.limits);
    }
    let reached = dexspace::kinematics::tool_pose(model, &q);
    let dp = (reached.translation.vector - target.translation.vector).norm();
    // The angle from the trace, clamped: `acos` of a rounded 1 + ε is NaN.
    let trace = (reached.rotation.inverse() * target.rotation).matrix().trace();
    let dr = ((trace - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
    assert!(dp <= pos_tol && dr <= rot_tol, "{label}: {dp} m, {dr} rad");
}

/// The six pairs of the paper arm's default map (l = 1 m, euler:72) that LM's map
/// reached and the grid of lock values alone missed (issue 25): cube centre (m)
/// and attitude index. Each reaching interval of joint 7 is 0.10°–0.51° wide and
/// lies between two grid values (0.70° apart), next to the stretched elbow.
const SUB_GRID_PAIRS: [([f64; 3], usize); 6] = [
    ([-2.0, 0.0, -10.0], 89),
    ([2.0, 0.0, -10.0], 69),
    ([-10.0, 0.0, -4.0], 11),
    ([-10.0, 0.0, -4.0], 14),
    ([10.0, 0.0, -4.0], 16),
    ([10.0, 0.0, -4.0], 19),
];

/// LM (the independent reference, from random starts) reaches each of the six
/// pairs; no value of the grid (joint 7's limits in 512 equal steps) has a
/// closed-form solution there, and the search (its refinement between grid values)
/// reaches every one, checked by FK.
#[test]
fn the_search_reaches_the_pairs_lm_reaches_between_grid_values() {
    let model = builtin::paper_7r();
    let ik_options = MapSettings::default_ik();
    let chain = RedundantChain::new(&model).unwrap();
    let ik = chain
        .solver(ik_options.position_tolerance, ik_options.orientation_tolerance)
        .unwrap();
    let mut scratch = RedundantScratch::new();
    let rotations = AttitudeSet::parse("euler:72").unwrap().rotations().to_vec();
    let limits = model.joints()[6].limits;
    let lm_options = IkOptions {
        random_restarts: 200,
        ..MapSettings::reference_ik(&ik_options)
    };
    let mut lm = IkSolver::new(&model);
    for (centre, a) in SUB_GRID_PAIRS {
        let target = Pose::from_parts(
            nalgebra::Translation3::from(nalgebra::Vector3::from(centre)),
            rotations[a],
        );
        let label = format!("{centre:?} attitude {a}");
        let sol = lm.solve_seeded(&target, &[], &lm_options, 1).unwrap();
        assert!(sol.converged, "{label}: LM reaches it");
        for i in 0..=512 {
            let value = limits.lower + (limits.upper - limits.lower) * i as f64 / 512.0;
            scratch.forget_hint();
            assert!(
                ik.configuration(&target, value, &mut scratch).is_none(),
                "{label}: grid value {i} reaches"
            );
        }
        scratch.forget_hint();
        assert!(ik.reachable(&target, &mut scratch), "{label}: the search reaches it");
        scratch.forget_hint();
        assert_search_reaches_by_fk(&model, &ik, &target, &mut scratch, &label);
    }
}

#[test]
fn pairs_the_default_map_gains_over_lm_are_fk_verified() {
    // The paper arm at l = 1 m (64 pairs gained there) takes LM's 14 s CPU: l = 2 m.
    let gained = [
        gained_pairs_are_fk_verified(&builtin::paper_7r(), 2.0, "euler:72"),
        gained_pairs_are_fk_verified(&fixture_robot("pybullet_kuka_iiwa.urdf"), 0.25, "euler:72"),
        gained_pairs_are_fk_verified(&fixture_robot("pybullet_franka_panda.urdf"), 0.25, "euler:72"),
    ];
    // LM misses some pairs on these grids (3, 0 and 3 when written), so the check
    // is not vacuous.
    assert!(gained.iter().sum::<usize>() > 0, "pairs gained: {gained:?}");
}
