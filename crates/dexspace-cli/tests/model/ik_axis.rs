//! The numeric IK's axis task (`TaskMask::Axis`): tool position plus tool z axis,
//! the roll free. Every converged answer is re-checked here by FK.
use crate::common;

use common::{GANTRY_WRIST_PITCH_DEG, gantry_wrist, random_q};
use dexspace::fault::lock_one;
use dexspace::ik::{IkOptions, IkSolver, TaskMask};
use dexspace::kinematics::tool_pose;
use dexspace::math::{Pose, Real, Rotation3, Translation3, Vector3};
use dexspace::model::{Model, builtin};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Slack on the tolerances for rounding in the reference FK.
const FK_SLACK: Real = 1e-9;

fn axis_options() -> IkOptions {
    IkOptions {
        mask: TaskMask::Axis,
        ..IkOptions::default()
    }
}

/// Angle (rad) between two unit vectors, from the cross and dot products.
fn angle(a: &Vector3<Real>, b: &Vector3<Real>) -> Real {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Position error (m) and z-axis angle (rad) of `q` for `target`, by FK.
fn axis_errors(model: &Model, q: &[Real], target: &Pose) -> (Real, Real) {
    let pose = tool_pose(model, q);
    let z = pose.rotation.matrix().column(2).into_owned();
    let d = target.rotation.matrix().column(2).into_owned();
    (
        (pose.translation.vector - target.translation.vector).norm(),
        angle(&z, &d),
    )
}

/// Reachable axis targets of `model`: FK of random configurations with the roll
/// about the tool z axis turned by a random angle (so the full pose is, for a
/// 5-joint arm, generally not reachable); solved with the axis mask.
fn round_trip(model: &Model, label: &str, seed: u64) -> usize {
    const TARGETS: usize = 30;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut solver = IkSolver::new(model);
    let options = axis_options();
    let mut converged = 0;
    for i in 0..TARGETS {
        let q = random_q(model, &mut rng);
        let pose = tool_pose(model, &q);
        let roll: Real = rng.random_range(-3.0..3.0);
        let rotation = pose.rotation * Rotation3::from_axis_angle(&Vector3::z_axis(), roll);
        let target = Pose::from_parts(pose.translation, rotation);
        let sol = solver.solve_seeded(&target, &[], &options, seed + i as u64).unwrap();
        if sol.converged {
            converged += 1;
            let (p, a) = axis_errors(model, &sol.q, &target);
            assert!(
                p <= options.position_tolerance + FK_SLACK,
                "{label} {i}: position {p:e}"
            );
            assert!(
                a <= options.orientation_tolerance + FK_SLACK,
                "{label} {i}: axis angle {a:e}"
            );
            assert!((a - sol.orientation_error).abs() < 1e-9, "{label} {i}: reported angle");
            for (j, v) in model.joints().iter().zip(&sol.q) {
                assert!(j.limits.contains(*v, 0.0), "{label} {i}: {} outside its limits", j.name);
            }
        }
    }
    assert!(
        converged * 10 >= TARGETS * 9,
        "{label}: {converged} of {TARGETS} converged"
    );
    converged
}

#[test]
fn five_joint_arms_reach_rolled_axis_targets_by_the_axis_task() {
    let ur5 = builtin::ur5();
    let ur5_locked = lock_one(&ur5, 2, 45f64.to_radians()).unwrap();
    round_trip(&ur5_locked, "ur5 joint 3 at 45°", 11);
    let abb = builtin::abb_irb120();
    for joint in 0..abb.dof() {
        let locked = lock_one(&abb, joint, 0.0).unwrap();
        round_trip(
            &locked,
            &format!("abb-irb120 joint {} at 0", joint + 1),
            20 + joint as u64,
        );
    }
    // Six joints: the axis task is redundant by one and still converges.
    round_trip(&ur5, "ur5 healthy", 31);
}

/// The same rolled targets asked as full poses mostly fail on a 5-joint arm whose
/// roll joint is locked: the UR5's joint 6 turns about the tool z axis, so with it
/// held the roll the axis task leaves free is out of reach. (With another joint
/// locked, joint 6 takes up any roll and the full pose is as reachable as the axis.)
#[test]
fn the_full_pose_of_a_rolled_target_is_out_of_reach_of_five_joints() {
    let locked = lock_one(&builtin::ur5(), 5, 0.0).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let mut solver = IkSolver::new(&locked);
    let full = IkOptions {
        random_restarts: 5,
        ..IkOptions::default()
    };
    let (mut axis_ok, mut full_ok) = (0, 0);
    for i in 0..10 {
        let q = random_q(&locked, &mut rng);
        let pose = tool_pose(&locked, &q);
        let rotation = pose.rotation * Rotation3::from_axis_angle(&Vector3::z_axis(), 1.0);
        let target = Pose::from_parts(pose.translation, rotation);
        axis_ok += solver.solve_seeded(&target, &[], &axis_options(), i).unwrap().converged as usize;
        full_ok += solver.solve_seeded(&target, &[], &full, i).unwrap().converged as usize;
    }
    assert!(axis_ok >= 9, "axis task: {axis_ok} of 10");
    assert!(full_ok <= 2, "full pose: {full_ok} of 10");
}

/// The gantry with a wrist reaches exactly the directions within 60° of +z (by
/// hand, see `gantry_wrist_urdf`), whatever the roll of the target rotation.
#[test]
fn the_gantry_wrist_reaches_directions_within_its_pitch_limit_only() {
    let model = gantry_wrist();
    let mut solver = IkSolver::new(&model);
    let options = axis_options();
    let point = Translation3::new(0.4, -0.7, 1.1);
    for (k, polar_deg) in [5.0, 30.0, 55.0, 59.0, 61.0, 65.0, 90.0, 150.0].into_iter().enumerate() {
        for azimuth_deg in [0.0, 100.0, -170.0] {
            let (p, a): (Real, Real) = (Real::to_radians(polar_deg), Real::to_radians(azimuth_deg));
            let d = Vector3::new(p.sin() * a.cos(), p.sin() * a.sin(), p.cos());
            // Any rotation with z along d: the roll of the target must not matter.
            let helper = if d.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
            let x = (helper - d * helper.dot(&d)).normalize();
            let r = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x, d.cross(&x), d]));
            let target = Pose::from_parts(point, r);
            let sol = solver.solve_seeded(&target, &[], &options, k as u64).unwrap();
            let expected = polar_deg <= GANTRY_WRIST_PITCH_DEG;
            assert_eq!(sol.converged, expected, "polar {polar_deg}°, azimuth {azimuth_deg}°");
            if expected {
                let (pe, ae) = axis_errors(&model, &sol.q, &target);
                assert!(pe <= 1e-6 + FK_SLACK && ae <= 1e-6 + FK_SLACK);
            } else {
                // The best answer sits at the pitch limit: θ ≥ polar − 60°.
                let shortfall = Real::to_radians(polar_deg - GANTRY_WRIST_PITCH_DEG);
                assert!(
                    sol.orientation_error >= shortfall - 1e-6,
                    "{polar_deg}°: {}",
                    sol.orientation_error
                );
            }
        }
    }
}
