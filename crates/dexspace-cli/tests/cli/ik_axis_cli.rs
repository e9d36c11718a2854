//! `ik --mask axis` and `bench ik --mask axis`: the axis task (tool position and z
//! axis, the roll free) from the command line, analytic on a 5-joint chain whose
//! chain with a virtual roll decomposes, numeric elsewhere.
//!
//! Targets are FK poses of random configurations rolled about their own z axis, so
//! the full pose is out of reach of the 5 joints and only the axis task is solvable.
//! Every returned solution is checked by the slow reference FK, not by the solver.

use crate::common;

use common::{exits, json_of, locked, random_q, rejects};
use dexspace::kinematics::tool_pose_reference;
use dexspace::math::{Pose, Real, Rotation3, Vector3, wrap_angle};
use dexspace::model::{Model, builtin};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde_json::Value;

/// Tolerances of the FK checks of returned solutions (m, rad): the solvers' 1e-6,
/// the pose passing through text with 12 decimals.
const POSITION_CHECK: Real = 1e-6;
const AXIS_CHECK: Real = 1e-6;

/// The UR5 with joint 6 (the tool roll) locked at 0.
fn ur5_roll_locked() -> Model {
    locked(&builtin::ur5(), 5, 0.0)
}

/// `x,y,z,alpha,beta,gamma` (m, deg) of `pose` for `--pose`.
fn pose_arg(pose: &Pose) -> String {
    let (gamma, beta, alpha) = pose.rotation.euler_angles();
    let t = pose.translation.vector;
    format!(
        "--pose={:.12},{:.12},{:.12},{:.12},{:.12},{:.12}",
        t.x,
        t.y,
        t.z,
        alpha.to_degrees(),
        beta.to_degrees(),
        gamma.to_degrees()
    )
}

/// A reachable axis target: FK at a random configuration, rolled by 0.9 rad about
/// its z axis; returns the configuration too.
fn rolled_target(model: &Model, seed: u64) -> (Vec<Real>, Pose) {
    let q = random_q(model, &mut Xoshiro256PlusPlus::seed_from_u64(seed));
    let pose = tool_pose_reference(model, &q);
    let rotation = pose.rotation * Rotation3::from_axis_angle(&Vector3::z_axis(), 0.9);
    (q, Pose::from_parts(pose.translation, rotation))
}

/// Position error (m) and angle between the tool z axes (rad) of `q` at `target`.
fn axis_errors(model: &Model, q: &[Real], target: &Pose) -> (Real, Real) {
    let reached = tool_pose_reference(model, q);
    let (z, d) = (reached.rotation * Vector3::z(), target.rotation * Vector3::z());
    (
        (reached.translation.vector - target.translation.vector).norm(),
        z.cross(&d).norm().atan2(z.dot(&d)),
    )
}

fn free_joints(solution: &Value) -> Vec<Real> {
    solution["q_free"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

#[test]
fn every_analytic_axis_solution_reaches_the_target_and_the_generating_one_is_among_them() {
    let model = ur5_roll_locked();
    for seed in 0..4 {
        let (q, target) = rolled_target(&model, seed);
        let pose = pose_arg(&target);
        let args = ["ik", "--robot", "ur5", "--lock", "6=0", &pose, "--mask", "axis"];
        let all = json_of(&[&args[..], &["--ik", "analytic", "--all"]].concat());
        let solutions = all.as_array().unwrap();
        assert!(!solutions.is_empty(), "seed {seed}: no solution");
        for s in solutions {
            let free = free_joints(s);
            assert_eq!(free.len(), 5);
            let (dp, dz) = axis_errors(&model, &free, &target);
            assert!(
                dp <= POSITION_CHECK && dz <= AXIS_CHECK,
                "seed {seed}: {free:?} misses by {dp:e} m, {dz:e} rad"
            );
            assert!(s["orientation_error"].as_f64().unwrap() <= AXIS_CHECK, "{s}");
        }
        let generating = solutions.iter().any(|s| {
            free_joints(s)
                .iter()
                .zip(&q)
                .all(|(a, b)| wrap_angle(a - b).abs() < 1e-6)
        });
        assert!(generating, "seed {seed}: the generating configuration is missing");
        // The numeric solver reaches the same target from random starts.
        let numeric = json_of(&[&args[..], &["--ik", "numeric", "--json"]].concat());
        assert_eq!(numeric["converged"], true, "{numeric}");
        let (dp, dz) = axis_errors(&model, &free_joints(&numeric), &target);
        assert!(
            dp <= POSITION_CHECK && dz <= AXIS_CHECK,
            "numeric misses by {dp:e} m, {dz:e} rad"
        );
        // Auto takes the analytic solver here; the full pose is out of reach.
        let auto = json_of(&[&args[..], &["--json"]].concat());
        assert_eq!(
            (auto["method"].as_str(), auto["solutions"].as_u64()),
            (Some("analytic"), Some(solutions.len() as u64))
        );
        exits(&["ik", "--robot", "ur5", "--lock", "6=0", &pose, "--restarts", "3"], 1);
    }
}

#[test]
fn the_text_answer_names_the_axis_error_and_the_virtual_roll() {
    let (_, target) = rolled_target(&ur5_roll_locked(), 9);
    let pose = pose_arg(&target);
    let text = exits(&["ik", "--robot", "ur5", "--lock", "6=0", &pose, "--mask", "axis"], 0);
    assert!(text.contains("axis 7: the virtual tool roll"), "{text}");
    assert!(text.contains("tool z axis error"), "{text}");
}

#[test]
fn the_analytic_axis_solver_needs_five_joints_that_decompose() {
    rejects(
        &[
            "ik",
            "--robot",
            "paper-7r",
            "--pose=1,1,1,0,0,0",
            "--mask",
            "axis",
            "--ik",
            "analytic",
        ],
        &["--mask axis", "5 revolute joints", "--ik numeric"],
    );
    // Numeric answers for any arm (here with a redundant joint).
    let (_, target) = rolled_target(&builtin::ur5(), 3);
    let pose = pose_arg(&target);
    let out = json_of(&["ik", "--robot", "ur5", &pose, "--mask", "axis", "--json"]);
    assert_eq!(
        (out["method"].as_str(), out["converged"].as_bool()),
        (Some("numeric"), Some(true))
    );
}

#[test]
fn bench_ik_times_the_axis_task_with_both_solvers() {
    let base = [
        "bench",
        "ik",
        "--robot",
        "ur5",
        "--lock",
        "6=0",
        "--mask",
        "axis",
        "--targets",
        "40",
        "--unreachable",
        "3",
        "--json",
    ];
    let analytic = json_of(&[&base[..], &["--ik", "analytic"]].concat());
    assert_eq!(analytic["method"], "analytic");
    assert_eq!(analytic["success_rate"], 1.0, "{analytic}");
    assert!(
        analytic["classification"]
            .as_str()
            .unwrap()
            .contains("virtual tool roll"),
        "{analytic}"
    );
    let numeric = json_of(&base);
    assert_eq!(numeric["method"], "numeric");
    assert!(numeric["success_rate"].as_f64().unwrap() >= 0.95, "{numeric}");
}
