//! Healthy 7R maps decided by the 1-D search over an end joint (issue 25, item 2):
//! the paper arm, and the KUKA iiwa and Franka Panda as pybullet_data ships them
//! (tests/fixtures/pybullet_*.urdf), against the exhaustive numerical map (LM with
//! the reference budget, every solution checked by FK): no pair the reference
//! reaches is missed.

use crate::common;

use common::{fixture, fixture_robot, s, succeeds};
use dexspace::attitude::AttitudeSet;
use dexspace::dexterity::{self, DexterityMap, MapEffort, MapSettings, NoProgress, WorkspaceMode};
use dexspace::grid::VoxelSize;
use dexspace::ik::IkMethod;
use dexspace::model::{Model, builtin};

fn settings(voxel: f64, effort: MapEffort, method: IkMethod) -> MapSettings {
    MapSettings {
        voxel: VoxelSize::new(voxel).unwrap(),
        attitudes: AttitudeSet::parse("euler:120").unwrap(),
        samples: 20_000,
        workspace: WorkspaceMode::Sampled,
        seed: 3,
        effort,
        ik: MapSettings::default_ik(),
        method,
        collision: None,
    }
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

/// `robot` names the searched joint and the closed form inside; `--ik numeric` and
/// `auto` keep LM.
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
            line.contains("1-D search over joint 7") && line.contains(inside),
            "{robot}: {line}"
        );
    }
    let expected =
        |method| dexterity::MapHeader::expected(&builtin::paper_7r(), &settings(2.5, MapEffort::Fast, method)).ik;
    assert_eq!(expected(IkMethod::Numeric), IkMethod::Numeric);
    // The search is asked for: `auto` keeps LM (the search is faster on the paper arm, the
    // Panda and the iiwa, but slower where no rejection applies: docs/performance.md).
    assert_eq!(expected(IkMethod::Auto), IkMethod::Numeric);
    assert_eq!(expected(IkMethod::Analytic), IkMethod::Analytic);
}
