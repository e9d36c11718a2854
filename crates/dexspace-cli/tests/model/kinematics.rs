//! Kinematics of the shipped robots against independent expectations: poses derived
//! by hand from the published DH tables, central finite differences of FK for the
//! Jacobian, the slow homogeneous-matrix FK, the Panda written twice (TOML and URDF),
//! and locking checked against the full robot with the joint held.
use crate::common;

use common::{deg, random_q};
use dexspace::fault::{self, LockedJoint};
use dexspace::kinematics::{
    Data, FkPlan, forward_kinematics, forward_kinematics_with_jacobian, jacobian_from_frames, tool_pose,
    tool_pose_reference,
};
use dexspace::math::{Matrix3, Pose, Real, Vector3};
use dexspace::model::{Model, builtin};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::path::Path;
use std::sync::LazyLock;

fn panda_urdf() -> Model {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/panda.urdf");
    Model::load(path.to_str().unwrap()).unwrap()
}

/// Every shipped robot (the Panda once per file format), plus a URDF fixture with
/// prismatic and non-z-axis joints that the DH robots do not exercise.
static ROBOTS: LazyLock<Vec<Model>> = LazyLock::new(|| {
    let mut robots: Vec<Model> = builtin::NAMES.iter().map(|n| Model::load(n).unwrap()).collect();
    robots.push(panda_urdf());
    let general = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/general_axes.urdf");
    robots.push(Model::load(general.to_str().unwrap()).unwrap());
    robots
});

/// Maps `unit[i] ∈ [0, 1]` onto joint `i`'s limits.
fn q_from_unit(model: &Model, unit: &[Real]) -> Vec<Real> {
    model
        .joints()
        .iter()
        .zip(unit)
        .map(|(j, u)| j.limits.lower + u * j.limits.span())
        .collect()
}

fn pose_distance(a: &Pose, b: &Pose) -> Real {
    (a.to_homogeneous() - b.to_homogeneous()).norm()
}

fn assert_pose(p: &Pose, position: Vector3<Real>, rotation: Matrix3<Real>, tol: Real) {
    assert!(
        (p.translation.vector - position).norm() < tol,
        "position {} != expected {}",
        p.translation.vector,
        position
    );
    assert!(
        (p.rotation.matrix() - rotation).norm() < tol,
        "rotation {} != expected {}",
        p.rotation.matrix(),
        rotation
    );
}

// UR5 published standard DH (robots/SOURCES.md), in metres.
const D1: Real = 0.089159;
const A2: Real = -0.425;
const A3: Real = -0.39225;
const D4: Real = 0.10915;
const D5: Real = 0.09465;
const D6: Real = 0.0823;

#[test]
fn ur5_zero_pose_by_hand() {
    // Standard DH: frame_i = frame_{i-1} · Rz(q_i) · Tz(d_i) · Tx(a_i) · Rx(alpha_i). At q = 0
    // walk the frame axes (x, y, z in world) and the origin o:
    //  1: o = (0, 0, d1); Rx(90°): y1 = z0 = (0,0,1), z1 = -y0 = (0,-1,0), x1 = (1,0,0).
    //  2: o += a2·x1 = (a2, 0, d1).             3: o += a3·x1 = (a2+a3, 0, d1).
    //  4: o += d4·z3 = (a2+a3, -d4, d1); Rx(90°): y4 = z3 = (0,-1,0), z4 = -y3 = (0,0,-1).
    //  5: o += d5·z4 = (a2+a3, -d4, d1-d5); Rx(-90°): y5 = -z4 = (0,0,1), z5 = y4 = (0,-1,0).
    //  6: o += d6·z5 = (a2+a3, -(d4+d6), d1-d5); axes x = (1,0,0), y = (0,0,1), z = (0,-1,0).
    // So p = (-0.81725, -0.19145, -0.005491) and R has columns x, y, z: R = Rx(90°).
    let m = builtin::ur5();
    let p = tool_pose(&m, m.configuration("zero").unwrap());
    let r = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0);
    assert_pose(&p, Vector3::new(A2 + A3, -(D4 + D6), D1 - D5), r, 1e-12);
    assert!((p.translation.vector - Vector3::new(-0.81725, -0.19145, -0.005491)).norm() < 1e-12);
}

#[test]
fn ur5_bent_pose_by_hand() {
    // q = (90, -90, 0, -90, 90, 0)°. Rz(q) turns x' = cos q·x + sin q·y, y' = -sin q·x + cos q·y.
    //  1: q=90°: x' = (0,1,0), y' = (-1,0,0); o = (0,0,d1); Rx(90°): y1 = z0 = (0,0,1),
    //     z1 = -y' = (1,0,0); x1 = (0,1,0).
    //  2: q=-90°: x2 = -y1 = (0,0,-1), y2 = x1 = (0,1,0), z2 = (1,0,0); o += a2·x2 = (0,0,d1-a2).
    //  3: q=0: o += a3·x3 = (0, 0, d1-a2-a3) (the arm points straight up, a2, a3 < 0).
    //  4: q=-90°: x' = -y3 = (0,-1,0), y' = x3 = (0,0,-1); o += d4·z3 = (d4, 0, d1-a2-a3);
    //     Rx(90°): y4 = z3 = (1,0,0), z4 = -y' = (0,0,1).
    //  5: q=90°: x' = y4 = (1,0,0), y' = -x4 = (0,1,0); o += d5·z4 = (d4, 0, d1-a2-a3+d5);
    //     Rx(-90°): y5 = -z4 = (0,0,-1), z5 = y' = (0,1,0).
    //  6: q=0: o += d6·z5 = (d4, d6, d1-a2-a3+d5); x = (1,0,0), y = (0,0,-1), z = (0,1,0).
    // So p = (0.10915, 0.0823, 1.001059) and R = Rx(-90°).
    let m = builtin::ur5();
    let p = tool_pose(&m, &deg(&[90.0, -90.0, 0.0, -90.0, 90.0, 0.0]));
    let r = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0);
    assert_pose(&p, Vector3::new(D4, D6, D1 - A2 - A3 + D5), r, 1e-12);
    assert!((p.translation.vector - Vector3::new(0.10915, 0.0823, 1.001059)).norm() < 1e-12);
}

#[test]
fn panda_zero_pose_by_hand() {
    // Modified DH: frame_i = frame_{i-1} · Rx(alpha_{i-1}) · Tx(a_{i-1}) · Rz(q_i) · Tz(d_i).
    //  1: o = (0,0,0.333).  2: Rx(-90°): y = (0,0,-1), z = (0,1,0).
    //  3: Rx(90°) undoes it (identity axes); o += 0.316·z = (0,0,0.649).
    //  4: Rx(90°): y = (0,0,1), z = (0,-1,0); o += 0.0825·x = (0.0825,0,0.649).
    //  5: Rx(-90°): identity axes again; o += -0.0825·x + 0.384·z = (0,0,1.033).
    //  6: Rx(90°): y = (0,0,1), z = (0,-1,0).
    //  7: Rx(90°): y = (0,-1,0), z = (0,0,-1); o += 0.088·x = (0.088,0,1.033).
    //  flange: o += 0.107·z = (0.088, 0, 0.926); R = diag(1,-1,-1) (pointing down).
    let expected_r = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
    for m in [builtin::panda(), panda_urdf()] {
        let p = tool_pose(&m, &[0.0; 7]);
        assert_pose(&p, Vector3::new(0.088, 0.0, 0.926), expected_r, 1e-12);
    }
}

#[test]
fn named_configurations_are_present() {
    let ur5 = builtin::ur5();
    assert_eq!(
        ur5.configuration("home").unwrap(),
        deg(&[0.0, -90.0, 0.0, -90.0, 0.0, 0.0]).as_slice()
    );
    assert_eq!(ur5.configuration("zero").unwrap(), [0.0; 6].as_slice());
    let panda = builtin::panda();
    let ready = panda.configuration("ready").unwrap();
    assert_eq!(ready, deg(&[0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0]).as_slice());
    assert!(panda.check_configuration(ready, 0.0).is_ok());
    assert_eq!(panda.configuration("zero").unwrap(), [0.0; 7].as_slice());
}

#[test]
fn panda_toml_and_urdf_agree() {
    let (toml, urdf) = (builtin::panda(), panda_urdf());
    assert_eq!(toml.dof(), urdf.dof());
    for (a, b) in toml.joints().iter().zip(urdf.joints()) {
        assert_eq!(a.name, b.name);
        assert!((a.limits.lower - b.limits.lower).abs() < 1e-15, "{}", a.name);
        assert!((a.limits.upper - b.limits.upper).abs() < 1e-15, "{}", a.name);
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    for _ in 0..500 {
        let q = random_q(&toml, &mut rng);
        let d = pose_distance(&tool_pose(&toml, &q), &tool_pose(&urdf, &q));
        assert!(d < 1e-9, "q = {q:?}: TOML and URDF Panda differ by {d}");
    }
    let ready = toml.configuration("ready").unwrap();
    assert!(pose_distance(&tool_pose(&toml, ready), &tool_pose(&urdf, ready)) < 1e-9);
}

/// The angle-axis vector of a rotation with angle below π. Written out with atan2 of
/// the skew part because `acos` of the trace loses half the digits at the tiny angles
/// (≈ 2e-6 rad) a finite difference produces.
fn angle_axis(r: &Matrix3<Real>) -> Vector3<Real> {
    let skew = Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]) / 2.0;
    let sin = skew.norm();
    if sin == 0.0 {
        return Vector3::zeros();
    }
    let cos = (r.trace() - 1.0) / 2.0;
    skew * (sin.atan2(cos) / sin)
}

/// Central finite differences of FK: linear part d p / d q_i, angular part the
/// angle-axis vector of R(q + h e_i) · R(q - h e_i)ᵀ divided by 2h.
pub(crate) fn finite_difference_jacobian(model: &Model, q: &[Real], h: Real) -> Vec<[Real; 6]> {
    let mut columns = Vec::with_capacity(q.len());
    let mut plus = q.to_vec();
    let mut minus = q.to_vec();
    for i in 0..q.len() {
        plus[i] = q[i] + h;
        minus[i] = q[i] - h;
        let (a, b) = (tool_pose_reference(model, &plus), tool_pose_reference(model, &minus));
        let dp = (a.translation.vector - b.translation.vector) / (2.0 * h);
        let w = angle_axis(&(a.rotation.matrix() * b.rotation.matrix().transpose())) / (2.0 * h);
        columns.push([dp.x, dp.y, dp.z, w.x, w.y, w.z]);
        plus[i] = q[i];
        minus[i] = q[i];
    }
    columns
}

/// Largest |analytic - finite difference| entry of the Jacobian at `q`, relative to
/// the arm's scale (position entries grow with reach).
fn jacobian_error(model: &Model, data: &mut Data, q: &[Real]) -> Real {
    forward_kinematics_with_jacobian(model, data, q);
    let fd = finite_difference_jacobian(model, q, 1e-6);
    let mut worst: Real = 0.0;
    for (i, col) in fd.iter().enumerate() {
        for (r, v) in col.iter().enumerate() {
            let scale = 1.0 + data.jacobian[(r, i)].abs().max(v.abs());
            worst = worst.max((data.jacobian[(r, i)] - v).abs() / scale);
        }
    }
    worst
}

/// Lock sets used throughout: first, middle and last joint alone, and two multiple locks.
fn lock_sets(dof: usize) -> Vec<Vec<usize>> {
    let mut three = vec![1, dof / 2, dof - 2];
    three.dedup();
    vec![vec![0], vec![dof / 2], vec![dof - 1], vec![0, dof - 1], three]
}

fn random_locks(model: &Model, joints: &[usize], rng: &mut Xoshiro256PlusPlus) -> Vec<LockedJoint> {
    joints
        .iter()
        .map(|&j| {
            let l = model.joints()[j].limits;
            LockedJoint::new(model, j, rng.random_range(l.lower..=l.upper)).unwrap()
        })
        .collect()
}

/// The full joint vector: the free values in order with the lock values inserted.
fn with_locks_held(dof: usize, locks: &[LockedJoint], free: &[Real]) -> Vec<Real> {
    let mut free = free.iter();
    (0..dof)
        .map(|i| match locks.iter().find(|l| l.source_index() == i) {
            Some(l) => l.value(),
            None => *free.next().unwrap(),
        })
        .collect()
}

/// `robot` and one random locked model for every lock set of [`lock_sets`].
fn healthy_and_locked(robot: &Model, rng: &mut Xoshiro256PlusPlus) -> Vec<Model> {
    let mut models = vec![robot.clone()];
    for set in lock_sets(robot.dof()) {
        let locks = random_locks(robot, &set, rng);
        models.push(fault::lock(robot, &locks).unwrap());
    }
    models
}

#[test]
fn jacobian_matches_finite_differences_healthy_and_locked() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    for robot in ROBOTS.iter() {
        let models = healthy_and_locked(robot, &mut rng);
        for m in &models {
            let mut data = Data::new(m);
            for _ in 0..20 {
                let q = random_q(m, &mut rng);
                let e = jacobian_error(m, &mut data, &q);
                assert!(
                    e < 1e-6,
                    "{} ({} locks) at {q:?}: Jacobian off by {e}",
                    m.name(),
                    m.locks().len()
                );
            }
        }
    }
}

/// The solver's FK ([`FkPlan`]: inlined sines and cosines, origins sorted by kind) against the slow homogeneous-matrix
/// FK, its joint frames against the ordinary FK's, and the Jacobian built from its
/// frames against finite differences, healthy and locked, including angles far
/// outside the limits.
#[test]
fn fast_fk_matches_the_reference_fk_and_its_frames_give_the_jacobian() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(8);
    for robot in ROBOTS.iter() {
        let models = healthy_and_locked(robot, &mut rng);
        for m in &models {
            let plan = FkPlan::new(m);
            let mut fast = Data::new(m);
            let mut plain = Data::new(m);
            for trial in 0..50 {
                let mut q = random_q(m, &mut rng);
                if trial % 5 == 0 {
                    q.iter_mut().for_each(|v| *v += 40.0 * (rng.random::<Real>() - 0.5));
                }
                let pose = plan.forward(&mut fast, &q);
                let reference = tool_pose_reference(m, &q);
                let d = pose_distance(&pose, &reference);
                assert!(d < 1e-12, "{} at {q:?}: fast FK off by {d}", m.name());
                forward_kinematics(m, &mut plain, &q);
                for (a, b) in fast.joint_frames.iter().zip(&plain.joint_frames) {
                    assert!(pose_distance(a, b) < 1e-12, "{}: joint frame off", m.name());
                }
                let mut planned = fast.clone();
                plan.jacobian(&mut planned);
                jacobian_from_frames(m, &mut fast);
                assert_eq!(planned.jacobian, fast.jacobian, "{}: the plan's Jacobian", m.name());
                let fd = finite_difference_jacobian(m, &q, 1e-6);
                for (i, col) in fd.iter().enumerate() {
                    for (r, v) in col.iter().enumerate() {
                        let j = fast.jacobian[(r, i)];
                        assert!(
                            (j - v).abs() < 1e-6 * (1.0 + j.abs().max(v.abs())),
                            "{} column {i} row {r}",
                            m.name()
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn locked_fk_equals_full_fk_with_the_joints_held() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
    for robot in ROBOTS.iter() {
        for set in lock_sets(robot.dof()) {
            let locks = random_locks(robot, &set, &mut rng);
            let locked = fault::lock(robot, &locks).unwrap();
            assert_eq!(locked.dof(), robot.dof() - set.len());
            assert_eq!(locked.source_dof(), robot.dof());
            for _ in 0..50 {
                let free = random_q(&locked, &mut rng);
                let full = with_locks_held(robot.dof(), &locks, &free);
                let d = pose_distance(&tool_pose(&locked, &free), &tool_pose(robot, &full));
                assert!(
                    d < 1e-12,
                    "{} locked {set:?}: differs from the full arm by {d}",
                    robot.name()
                );
            }
        }
    }
}

#[test]
fn lock_values_at_the_limits_are_accepted() {
    let robot = builtin::panda();
    for j in [0, 3, 6] {
        for value in [robot.joints()[j].limits.lower, robot.joints()[j].limits.upper] {
            let lock = [LockedJoint::new(&robot, j, value).unwrap()];
            let locked = fault::lock(&robot, &lock).unwrap();
            let q = locked.configuration("ready").unwrap();
            let full = with_locks_held(7, &lock, q);
            assert!(pose_distance(&tool_pose(&locked, q), &tool_pose(&robot, &full)) < 1e-12);
        }
    }
}

#[test]
fn expand_configuration_round_trip() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    for robot in ROBOTS.iter() {
        for set in lock_sets(robot.dof()) {
            let locks = random_locks(robot, &set, &mut rng);
            let locked = fault::lock(robot, &locks).unwrap();
            let free = random_q(&locked, &mut rng);
            let full = fault::expand_configuration(&locked, &free);
            // Exactly the free values in order, with the lock values in their places.
            assert_eq!(full, with_locks_held(robot.dof(), &locks, &free));
            // Dropping the locked entries gives the free vector back.
            let back: Vec<Real> = full
                .iter()
                .enumerate()
                .filter(|(i, _)| !set.contains(i))
                .map(|(_, v)| *v)
                .collect();
            assert_eq!(back, free);
        }
    }
}

#[test]
fn locking_a_locked_model_keeps_source_numbering() {
    // Lock UR5 joint 2 (index 1), then joint index 2 of the 5-DOF result, which is the
    // robot's joint 4 (index 3).
    let robot = builtin::ur5();
    let first = fault::lock_one(&robot, 1, 0.3).unwrap();
    assert_eq!(first.joints()[2].source_index, 3);
    // Joint 4 (source index 3) is the 3rd free joint of `first`: locks name source indices.
    let second = fault::lock_one(&first, 3, -1.1).unwrap();
    assert_eq!(second.dof(), 4);
    let sources: Vec<usize> = second.joints().iter().map(|j| j.source_index).collect();
    assert_eq!(sources, [0, 2, 4, 5]);
    let locked: Vec<(usize, Real)> = second.locks().iter().map(|l| (l.source_index(), l.value())).collect();
    assert_eq!(locked, [(1, 0.3), (3, -1.1)]);
    let free = [0.5, -0.7, 1.9, 2.5];
    let full = fault::expand_configuration(&second, &free);
    assert_eq!(full, vec![0.5, 0.3, -0.7, -1.1, 1.9, 2.5]);
    let d = pose_distance(&tool_pose(&second, &free), &tool_pose(&robot, &full));
    assert!(d < 1e-12, "{d}");
    // Named configurations lose the locked entries.
    assert_eq!(
        second.configuration("home").unwrap(),
        deg(&[0.0, 0.0, 0.0, 0.0]).as_slice()
    );
}

#[test]
fn fk_variants_agree_on_the_shipped_robots() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(6);
    for m in ROBOTS.iter() {
        let mut data = Data::new(m);
        for _ in 0..100 {
            let q = random_q(m, &mut rng);
            let fast = tool_pose(m, &q);
            assert!(pose_distance(&fast, &tool_pose_reference(m, &q)) < 1e-12);
            assert!(pose_distance(&fast, &forward_kinematics(m, &mut data, &q)) < 1e-15);
            assert!(pose_distance(&fast, &forward_kinematics_with_jacobian(m, &mut data, &q)) < 1e-15);
            // The rotation stays orthonormal.
            let r = fast.rotation.matrix();
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
            assert!((r.determinant() - 1.0).abs() < 1e-12);
        }
    }
}

fn proptest_config() -> Config {
    Config {
        cases: 128,
        rng_seed: RngSeed::Fixed(0x00de_c0de),
        failure_persistence: None,
        ..Config::default()
    }
}

/// A robot index and a point of the unit cube (mapped onto that robot's limits).
fn robot_and_unit() -> impl Strategy<Value = (usize, Vec<Real>)> {
    (0..ROBOTS.len(), prop::collection::vec(0.0..=1.0f64, 7))
}

proptest! {
    #![proptest_config(proptest_config())]

    #[test]
    fn prop_fast_fk_equals_reference((r, unit) in robot_and_unit()) {
        let m = &ROBOTS[r];
        let q = q_from_unit(m, &unit[..m.dof()]);
        let d = pose_distance(&tool_pose(m, &q), &tool_pose_reference(m, &q));
        prop_assert!(d < 1e-12, "{}: {}", m.name(), d);
    }

    #[test]
    fn prop_jacobian_matches_finite_differences((r, unit) in robot_and_unit()) {
        let m = &ROBOTS[r];
        let q = q_from_unit(m, &unit[..m.dof()]);
        let e = jacobian_error(m, &mut Data::new(m), &q);
        prop_assert!(e < 1e-6, "{}: {}", m.name(), e);
    }

    #[test]
    fn prop_locked_fk_equals_full_fk(
        (r, unit) in robot_and_unit(),
        joint_pick in 0usize..7,
        lock_unit in 0.0..=1.0f64,
    ) {
        let robot = &ROBOTS[r];
        let joint = joint_pick % robot.dof();
        let limits = robot.joints()[joint].limits;
        let locks = [LockedJoint::new(robot, joint, limits.lower + lock_unit * limits.span()).unwrap()];
        let locked = fault::lock(robot, &locks).unwrap();
        let free = q_from_unit(&locked, &unit[..locked.dof()]);
        let full = with_locks_held(robot.dof(), &locks, &free);
        prop_assert_eq!(&fault::expand_configuration(&locked, &free), &full);
        let d = pose_distance(&tool_pose(&locked, &free), &tool_pose(robot, &full));
        prop_assert!(d < 1e-12, "{} joint {}: {}", robot.name(), joint, d);
    }
}
