//! The map builder's solvers (issue 11): analytic decisions against the exhaustive
//! numerical reference (zero false negatives), the unreachability certificates
//! against FK of random configurations (never a reachable pose rejected), and
//! cancellation through `Progress::cancelled`.

use crate::common;

use common::{in_pool, locked, planar_2r, random_q};
use dexspace::dexterity::{self, Certificate, MapEffort, MapError, MapSettings, NoProgress, Progress, WorkspaceMode};
use dexspace::ik::IkMethod;
use dexspace::kinematics::tool_pose_reference;
use dexspace::math::{Pose, Real, Rotation3, Translation3, Vector3};
use dexspace::model::{Model, builtin};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::sync::atomic::{AtomicU64, Ordering};

/// The IK tolerances of the map (m, rad), which the certificates allow.
const POSITION_TOLERANCE: Real = 1e-6;
const ORIENTATION_TOLERANCE: Real = 1e-6;

/// Seed 3.
fn settings(voxel: Real, attitudes: &str, samples: usize, effort: MapEffort, method: IkMethod) -> MapSettings {
    common::sampled_settings(voxel, attitudes, samples, 3, effort, method)
}

/// An analytic map (filled workspace, so the fill's numeric IK runs too) is the same
/// file, byte for byte, on one thread and on three.
#[test]
fn an_analytic_map_is_byte_identical_whatever_the_thread_count() {
    let model = locked(&builtin::paper_7r(), 5, 149.0);
    let mut s = settings(2.5, "euler:120", 20_000, MapEffort::Fast, IkMethod::Auto);
    s.workspace = WorkspaceMode::Filled;
    let bytes = |threads| {
        in_pool(threads, || {
            let map = dexterity::build(&model, &s, &NoProgress).unwrap();
            assert_eq!(map.header().ik, IkMethod::Analytic);
            dexspace::dexterity::mapfile::to_bytes(&map)
        })
    };
    assert!(bytes(1) == bytes(3), "the analytic map depends on the thread count");
}

/// Every pair the exhaustive numerical reference reaches (each solution checked by
/// FK inside the solver), the analytic map reaches too: no false negatives. The
/// fast numerical map is a subset as well.
#[test]
fn analytic_map_contains_the_exhaustive_numeric_map_on_the_paper_arm() {
    let model = locked(&builtin::paper_7r(), 5, 149.0);
    let analytic = dexterity::build(
        &model,
        &settings(2.5, "euler:120", 20_000, MapEffort::Fast, IkMethod::Auto),
        &NoProgress,
    )
    .unwrap();
    assert_eq!(analytic.header().ik, IkMethod::Analytic);
    assert_eq!(analytic.stats().ik_queries, 0, "no numeric pose query");
    let pairs = (analytic.len() * analytic.attitude_count()) as u64;
    assert_eq!(analytic.stats().analytic_pairs, pairs);
    for (effort, what) in [(MapEffort::Exhaustive, "exhaustive"), (MapEffort::Fast, "fast")] {
        let numeric = dexterity::build(
            &model,
            &settings(2.5, "euler:120", 20_000, effort, IkMethod::Numeric),
            &NoProgress,
        )
        .unwrap();
        assert_eq!(numeric.header().ik, IkMethod::Numeric);
        assert_eq!(numeric.len(), analytic.len(), "{what}: the same workspace cubes");
        let (mut reached, mut missing) = (0u32, 0u32);
        for n in 0..numeric.len() {
            assert_eq!(numeric.cells()[n].key, analytic.cells()[n].key);
            for (b, a) in numeric.cell_bits(n).iter().zip(analytic.cell_bits(n)) {
                reached += b.count_ones();
                missing += (b & !a).count_ones();
            }
        }
        assert!(reached > 100, "{what}: the reference reaches {reached} pairs");
        assert_eq!(
            missing, 0,
            "{what}: pairs the numeric map reaches and the analytic map does not"
        );
    }
}

/// A 7R arm with skew consecutive axes: no decomposition, healthy or with an end
/// joint locked (the Panda, with joint 7 fixed, has a closed form).
fn skew_7r() -> Model {
    let rows = [
        (0.3, 40.0, 0.2),
        (0.25, -65.0, 0.1),
        (0.35, 50.0, 0.15),
        (0.2, 75.0, 0.1),
        (0.3, -45.0, 0.2),
        (0.15, 60.0, 0.1),
        (0.1, 35.0, 0.1),
    ];
    let joints: String = rows
        .iter()
        .map(|(a, alpha, d)| format!("[[joints]]\na = {a}\nalpha = {alpha}\nd = {d}\ntheta = 0.0\n"))
        .collect();
    let text = format!("name = \"skew-7r\"\nconvention = \"standard-dh\"\n{joints}");
    dexspace::model::file::parse_toml(&text, "skew-7r").unwrap()
}

/// `--ik analytic` where the chain does not decompose is a settings error.
#[test]
fn analytic_on_a_chain_without_decomposition_is_an_error() {
    let model = skew_7r();
    let err = dexterity::build(
        &model,
        &settings(1.0, "euler:120", 1000, MapEffort::Fast, IkMethod::Analytic),
        &NoProgress,
    )
    .unwrap_err();
    assert!(matches!(err, MapError::Settings { field: "ik", .. }), "{err}");
    // Auto falls back to numeric and says so in the header.
    let expected = dexterity::MapHeader::expected(
        &model,
        &settings(1.0, "euler:120", 1000, MapEffort::Fast, IkMethod::Auto),
    );
    assert_eq!(expected.ik, IkMethod::Numeric);
}

/// The arms of the certificate property test: the paper arm with each joint
/// locked, the healthy arms and a planar 2R arm.
fn certificate_arms() -> Vec<(String, Model)> {
    let paper = builtin::paper_7r();
    let mut arms: Vec<(String, Model)> = (0..7)
        .map(|j| {
            (
                format!("paper-7r lock {}", j + 1),
                locked(&paper, j, 40.0 + 20.0 * j as Real),
            )
        })
        .collect();
    arms.push(("paper-7r".into(), paper.clone()));
    arms.push(("ur5".into(), builtin::ur5()));
    arms.push(("panda".into(), builtin::panda()));
    arms.push(("panda lock 4".into(), locked(&builtin::panda(), 3, -90.0)));
    arms.push(("abb-irb120".into(), builtin::abb_irb120()));
    arms.push((
        "planar 2r".into(),
        planar_2r(0.7, 0.4, [[-170.0, 170.0], [-150.0, 150.0]]),
    ));
    arms
}

proptest! {
    #![proptest_config(Config { cases: 64, rng_seed: RngSeed::Fixed(11), ..Config::default() })]

    /// FK of any configuration is reachable, so no certificate may reject it, nor
    /// a pose within the IK tolerances of it.
    #[test]
    fn certificates_never_reject_a_reachable_pose(seed in any::<u64>()) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        for (name, model) in certificate_arms() {
            let Some(cert) = Certificate::new(&model) else {
                panic!("{name}: no certificate");
            };
            for _ in 0..20 {
                let q = random_q(&model, &mut rng);
                let pose = tool_pose_reference(&model, &q);
                prop_assert!(cert.admits(&pose, POSITION_TOLERANCE, ORIENTATION_TOLERANCE), "{name}: q {q:?} rejected");
                // Moved by just under the tolerances.
                let nudged = Pose::from_parts(
                    Translation3::from(pose.translation.vector + Vector3::new(0.9e-6, 0.0, 0.0)),
                    Rotation3::from_scaled_axis(Vector3::new(0.0, 0.9e-6, 0.0)) * pose.rotation,
                );
                prop_assert!(cert.admits(&nudged, POSITION_TOLERANCE, ORIENTATION_TOLERANCE), "{name}: nudged q {q:?} rejected");
            }
        }
    }
}

/// The certificates are not vacuous: a pose far beyond the arm's reach and, on the
/// planar arm (axes all along z), a tool tilted out of the plane fail them.
#[test]
fn certificates_reject_poses_out_of_reach() {
    for (name, model) in certificate_arms() {
        let cert = Certificate::new(&model).unwrap();
        let far = Pose::from_parts(Translation3::new(100.0, 0.0, 0.0), Rotation3::identity());
        assert!(
            !cert.admits(&far, POSITION_TOLERANCE, ORIENTATION_TOLERANCE),
            "{name}: 100 m admitted"
        );
    }
    let planar = planar_2r(0.7, 0.4, [[-170.0, 170.0], [-150.0, 150.0]]);
    let cert = Certificate::new(&planar).unwrap();
    // Every planar pose keeps the tool z along the base z: the cone is the point 0.
    assert!(cert.cone_interval().1 < 1e-12, "{:?}", cert.cone_interval());
    // The wrist point (on the last axis) must lie on the circle of radius 0.7 m
    // about the base axis: the tool 0.9 m out along x with the identity attitude
    // puts it at 0.5 m (by hand: 0.7·cos q1 = 0.5 leaves y = 0.7·sin q1 ≠ 0).
    let short = Pose::from_parts(Translation3::new(0.9, 0.0, 0.0), Rotation3::identity());
    assert!(!cert.admits(&short, POSITION_TOLERANCE, ORIENTATION_TOLERANCE));
    let on_circle = Pose::from_parts(Translation3::new(1.1, 0.0, 0.0), Rotation3::identity());
    assert!(cert.admits(&on_circle, POSITION_TOLERANCE, ORIENTATION_TOLERANCE));
    let tilted = Pose::from_parts(
        Translation3::new(0.9, 0.0, 0.0),
        Rotation3::from_scaled_axis(Vector3::new(0.1, 0.0, 0.0)),
    );
    assert!(!cert.admits(&tilted, POSITION_TOLERANCE, ORIENTATION_TOLERANCE));
}

/// A progress hook that asks to stop after `after` items of the build's stages
/// (after the workspace sampling, which reports in chunks).
struct StopAfter {
    after: u64,
    stage: std::sync::Mutex<String>,
    items: AtomicU64,
}

impl Progress for StopAfter {
    fn start(&self, stage: &str, _: u64) {
        *self.stage.lock().unwrap() = stage.to_string();
    }
    fn advance(&self, n: u64) {
        if *self.stage.lock().unwrap() != "workspace samples" {
            self.items.fetch_add(n, Ordering::Relaxed);
        }
    }
    fn finish(&self) {}
    fn cancelled(&self) -> bool {
        self.items.load(Ordering::Relaxed) >= self.after
    }
}

/// A cancelled build stops with `MapError::Cancelled` (numeric and analytic),
/// having finished at most one item per worker thread after the request.
#[test]
fn cancelled_builds_stop_promptly() {
    const AFTER: u64 = 50;
    let model = locked(&builtin::paper_7r(), 5, 149.0);
    for method in [IkMethod::Numeric, IkMethod::Analytic] {
        let stop = StopAfter {
            after: AFTER,
            stage: Default::default(),
            items: AtomicU64::new(0),
        };
        let err = dexterity::build(
            &model,
            &settings(1.0, "euler:120", 20_000, MapEffort::Fast, method),
            &stop,
        )
        .unwrap_err();
        assert!(matches!(err, MapError::Cancelled), "{method}: {err}");
        let items = stop.items.load(Ordering::Relaxed);
        let threads = rayon::current_num_threads() as u64;
        assert!(
            (AFTER..AFTER + threads).contains(&items),
            "{method}: {items} items, asked to stop after {AFTER} ({threads} threads)"
        );
    }
}

/// A degenerate lock is decided by the rank, with no search (issue 23, item 3): the
/// paper arm with joint 6 at 0° lines up joints 5 and 7 (joints 3, 4, 5 and 7
/// parallel), so its pose map is all zero and every pair counts as rank-decided. An
/// independent decision agrees: LM with many restarts reaches none of a sample of
/// the map's (cube centre, attitude) targets, while the same search reaches poses
/// of the locked arm's own reference FK (it can succeed on this chain).
#[test]
fn a_degenerate_lock_is_decided_by_the_rank_without_search() {
    let paper = builtin::paper_7r();
    let model = locked(&paper, 5, 0.0);
    let s = settings(1.0, "euler:72", 20_000, MapEffort::Fast, IkMethod::Auto);
    let map = dexterity::build(&model, &s, &NoProgress).unwrap();
    assert!(map.len() > 100, "{} cubes", map.len());
    let pairs = (map.len() * map.attitude_count()) as u64;
    assert_eq!(map.stats().rank_decided, pairs);
    assert_eq!(map.stats().ik_queries, 0, "no IK query (sampled workspace: no fill)");
    assert_eq!(map.reachable_cells(), 0);
    assert!(dexterity::rank_decides(&model, dexspace::attitude::Task::Pose));
    assert!(!dexterity::rank_decides(&model, dexspace::attitude::Task::Position));

    // At 149° nothing lines up: the map is searched (analytically) as before.
    let searched = locked(&paper, 5, 149.0);
    let map149 = dexterity::build(
        &searched,
        &settings(2.5, "euler:120", 5_000, MapEffort::Fast, IkMethod::Auto),
        &NoProgress,
    )
    .unwrap();
    assert_eq!(map149.stats().rank_decided, 0);
    assert!(map149.reachable_cells() > 0);

    let options = dexspace::ik::IkOptions {
        random_restarts: 300,
        ..dexspace::ik::IkOptions::default()
    };
    let mut solver = dexspace::ik::IkSolver::new(&model);
    let rotations = s.attitudes.rotations();
    let step = (map.len() / 6).max(1);
    for (n, cell) in map.cells().iter().enumerate().step_by(step) {
        let centre = map.centre(cell.key);
        for a in [0, rotations.len() / 3, rotations.len() - 1] {
            let target = Pose::from_parts(Translation3::from(centre), rotations[a]);
            let sol = solver.solve_seeded(&target, &[], &options, n as u64).unwrap();
            assert!(!sol.converged, "cube {n}, attitude {a}: LM reached {sol:?}");
        }
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(23);
    for i in 0..5 {
        let q = random_q(&model, &mut rng);
        let target = tool_pose_reference(&model, &q);
        let sol = solver.solve_seeded(&target, &[], &options, i).unwrap();
        assert!(sol.converged, "a pose of the arm's own FK: {sol:?}");
    }
}
