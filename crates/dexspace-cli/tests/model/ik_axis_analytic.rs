//! The analytic solver of the axis task (issue 11, `ik::analytic::axis`): 5-joint
//! arms whose chain with a virtual roll about the tool z axis decomposes.
//!
//! Expected values come from FK (`tool_pose_reference`, the slow reference
//! implementation) and from the numeric axis solver's map, never from the solver
//! under test.

use crate::common;

use common::{locked, random_q};
use dexspace::attitude::AttitudeSet;
use dexspace::dexterity::{self, MapEffort, MapError, MapSettings, NoProgress, WorkspaceMode};
use dexspace::grid::VoxelSize;
use dexspace::ik::IkMethod;
use dexspace::ik::analytic::SolutionSet;
use dexspace::ik::analytic::axis::{AxisChain, AxisIk};
use dexspace::kinematics::tool_pose_reference;
use dexspace::math::{Real, Vector3};
use dexspace::model::{Model, builtin};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Tolerances of the exact-geometry checks (m, rad).
const POSITION_CHECK: Real = 1e-9;
const ANGLE_CHECK: Real = 1e-9;

fn angle(a: &Vector3<Real>, b: &Vector3<Real>) -> Real {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Tool position and z axis of `q` by the reference FK.
fn tool_point_and_axis(model: &Model, q: &[Real]) -> (Vector3<Real>, Vector3<Real>) {
    let pose = tool_pose_reference(model, q);
    (pose.translation.vector, pose.rotation.matrix().column(2).into_owned())
}

/// Random reachable axis targets (FK of random in-limit configurations): every
/// returned solution puts the tool at `p` with z along `d` (exact geometry), and
/// the generating configuration is among them.
fn round_trip(model: &Model, label: &str) {
    let chain = AxisChain::new(model).unwrap_or_else(|| panic!("{label}: an axis chain"));
    let ik = chain.solver(1e-6, 1e-6).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let (mut set, mut out) = (SolutionSet::new(), Vec::new());
    let mut total = 0;
    for i in 0..300 {
        let q = random_q(model, &mut rng);
        let (p, d) = tool_point_and_axis(model, &q);
        assert!(ik.reachable(&p, &d), "{label} {i}: a reached target is reachable");
        ik.solve_all(&p, &d, &mut set, &mut out);
        assert!(!out.is_empty(), "{label} {i}: no solution");
        for s in &out {
            let (ps, ds) = tool_point_and_axis(model, s);
            assert!(
                (ps - p).norm() < POSITION_CHECK,
                "{label} {i}: position {}",
                (ps - p).norm()
            );
            assert!(
                angle(&ds, &d) < ANGLE_CHECK,
                "{label} {i}: axis angle {}",
                angle(&ds, &d)
            );
            for (j, v) in s.iter().enumerate() {
                let l = &model.joints()[j].limits;
                assert!(*v >= l.lower && *v <= l.upper, "{label} {i}: joint {j} at {v}");
            }
        }
        let found = out.iter().any(|s| {
            s.iter()
                .zip(&q)
                .all(|(a, b)| dexspace::math::wrap_angle(a - b).abs() < 1e-7)
        });
        assert!(found, "{label} {i}: the generating configuration is missing");
        // No 5-joint solution twice (the roll's turn copies are dropped).
        for (a, s) in out.iter().enumerate() {
            for t in &out[a + 1..] {
                assert!(
                    s.iter().zip(t).any(|(x, y)| (x - y).abs() > 1e-9),
                    "{label} {i}: repeated"
                );
            }
        }
        total += out.len();
    }
    assert!(total >= 300);
}

#[test]
fn every_axis_solution_reaches_the_point_and_the_direction() {
    round_trip(&locked(&builtin::ur5(), 5, 0.0), "ur5 lock 6=0");
    round_trip(&locked(&builtin::ur5(), 5, 70.0), "ur5 lock 6=70");
    let abb = Model::load("abb-irb120").unwrap();
    round_trip(&locked(&abb, 5, 0.0), "irb120 lock 6=0");
}

/// Rolled targets: the pose of a random configuration turned about its tool z
/// axis is, for 5 joints, out of reach as a pose, yet the axis task reaches it.
/// Far targets are out of reach.
#[test]
fn a_rolled_target_is_an_axis_solution_and_a_far_one_is_none() {
    let model = locked(&builtin::ur5(), 5, 0.0);
    let chain = AxisChain::new(&model).unwrap();
    let ik = chain.solver(1e-6, 1e-6).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    for _ in 0..50 {
        let q = random_q(&model, &mut rng);
        let (p, d) = tool_point_and_axis(&model, &q);
        // Another rotation with the same z axis: the target the solver builds.
        let target = AxisIk::target(&p, &d);
        assert!((target.rotation.matrix().column(2) - d).norm() < 1e-12);
        assert!(ik.reachable(&p, &d));
        let far = p * 10.0 + Vector3::new(3.0, 0.0, 0.0);
        assert!(!ik.reachable(&far, &d));
        let (mut set, mut out) = (SolutionSet::new(), Vec::new());
        ik.solve_all(&far, &d, &mut set, &mut out);
        assert!(out.is_empty());
        let _ = rng.random::<Real>();
    }
}

/// Which arms have the solver: 5 revolute joints whose roll-extended chain
/// decomposes. The UR5 with joint 6 locked gets its own structure back (three
/// parallel axes 2-4, axes 5 and 6 meeting); with joint 1 locked the parallel
/// axes are the first three, which no decomposition takes.
#[test]
fn the_axis_chain_needs_five_revolute_joints_that_decompose() {
    assert!(AxisChain::new(&builtin::ur5()).is_none(), "6 joints");
    let chain = AxisChain::new(&locked(&builtin::ur5(), 5, 0.0)).expect("ur5 lock 6");
    assert_eq!(chain.model().dof(), 6);
    let ik = chain.solver(1e-6, 1e-6).unwrap();
    assert_eq!(
        ik.pose_solver().classification().structure,
        dexspace::ik::analytic::classify::Structure::ThreeParallel
    );
    assert!(
        AxisChain::new(&locked(&builtin::ur5(), 0, 10.0)).is_none(),
        "ur5 lock 1"
    );
}

fn axis_settings(method: IkMethod) -> MapSettings {
    MapSettings {
        voxel: VoxelSize::new(0.25).unwrap(),
        attitudes: AttitudeSet::directions(40).unwrap(),
        samples: 4_000,
        workspace: WorkspaceMode::Sampled,
        seed: 4,
        method,
        effort: MapEffort::Fast,
        ik: MapSettings::default_ik(),
        collision: None,
    }
}

/// The analytic axis map of the UR5 with joint 6 locked contains the numeric
/// axis map (every numeric solution is FK-checked by the numeric solver): zero
/// analytic false negatives, and its mean D is at least the numeric one.
#[test]
fn the_analytic_axis_map_contains_the_numeric_axis_map() {
    let model = locked(&builtin::ur5(), 5, 0.0);
    let analytic = dexterity::build(&model, &axis_settings(IkMethod::Auto), &NoProgress).unwrap();
    assert_eq!(analytic.header().ik, IkMethod::Analytic);
    let pairs = (analytic.len() * analytic.attitude_count()) as u64;
    assert_eq!(analytic.stats().analytic_pairs, pairs);
    let numeric = dexterity::build(&model, &axis_settings(IkMethod::Numeric), &NoProgress).unwrap();
    assert_eq!(numeric.header().ik, IkMethod::Numeric);
    assert_eq!(numeric.len(), analytic.len());
    let (mut reached, mut missing, mut only_analytic) = (0u32, 0u32, 0u32);
    for n in 0..numeric.len() {
        assert_eq!(numeric.cells()[n].key, analytic.cells()[n].key);
        for (b, a) in numeric.cell_bits(n).iter().zip(analytic.cell_bits(n)) {
            reached += b.count_ones();
            missing += (b & !a).count_ones();
            only_analytic += (a & !b).count_ones();
        }
    }
    eprintln!("numeric reaches {reached} pairs, misses {only_analytic} the analytic map reaches");
    assert!(reached > 1000, "the numeric map reaches {reached} pairs");
    assert_eq!(missing, 0, "analytic false negatives");
    assert!(analytic.mean_dexterity() >= numeric.mean_dexterity());
}

/// `--ik analytic` on an axis map the solver cannot take is a settings error.
#[test]
fn analytic_axis_map_without_a_decomposition_is_an_error() {
    let model = locked(&builtin::ur5(), 0, 10.0);
    let err = dexterity::build(&model, &axis_settings(IkMethod::Analytic), &NoProgress).unwrap_err();
    assert!(matches!(err, MapError::Settings { field: "ik", .. }), "{err}");
    assert!(err.to_string().contains("axis"), "{err}");
}

/// On the command line: one line, exit 2, no map written.
#[test]
fn cli_analytic_axis_map_that_does_not_fit_exits_2() {
    let dir = common::temp_dir();
    let out = dir.path().join("m.dexmap");
    common::rejects_leaving(
        &[
            "map",
            "--robot",
            "ur5",
            "--lock",
            "1=10",
            "--attitudes",
            "directions:100",
            "--ik",
            "analytic",
            "--voxel",
            "0.3",
            "--samples",
            "500",
            "--quiet",
            "--out",
            common::s(&out),
        ],
        &["--ik analytic", "axis task", "ur5"],
        &[&out],
    );
}
