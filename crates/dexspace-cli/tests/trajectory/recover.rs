//! `recover` (issue 22, part 1): a joint fails where the arm stands; the trajectory
//! starts at that configuration, holds the failed joint and reaches the goal. Every
//! sample is checked by the reference FK of the healthy arm at the full configuration
//! (so the lock transformation is checked too); the "no" answers against IK with many
//! restarts on the locked chain.

use crate::common;

use common::{deg, locked};
use dexspace::ik::analytic::{AnalyticIk, SolutionSet};
use dexspace::ik::{IkOptions, IkSolver, TaskMask};
use dexspace::kinematics::tool_pose_reference;
use dexspace::math::{Pose, Real, Rotation3, Vector3, euler_zyx};
use dexspace::model::{Model, builtin};
use dexspace::recover::{self, Failure, NotRecoverable, RecoverRequest, Recovery};
use dexspace::trajectory::{AttitudePolicy, DEFAULT_MAX_JOINT_JUMP, FollowOptions, follow};

/// The paper arm's `initial` configuration (deg): the tool at (1.5, 0, 11.2) m.
const INITIAL_DEG: [Real; 7] = [0.0, 90.0, 0.0, 0.0, 0.0, 90.0, 0.0];
/// A configuration away from the singularities of `initial` (deg), where the locked
/// arm's IK has several distinct branches.
const GENERIC_DEG: [Real; 7] = [20.0, 60.0, 30.0, -40.0, 50.0, 120.0, 10.0];
/// Joint 6 (0-based 5), the paper's failed joint.
const J6: usize = 5;
/// The tolerances of the goal (m, rad), as the issue states them.
const GOAL_TOLERANCE: Real = 1e-6;
/// Samples are exact IK: the reference FK meets each one far inside the goal tolerance.
const SAMPLE_TOLERANCE: Real = 1e-8;

/// `‖R₁ − R₂‖_F = 2√2·sin(θ/2)`: the angle (rad) between two attitudes, exact near 0.
fn angle(a: &Rotation3<Real>, b: &Rotation3<Real>) -> Real {
    2.0 * ((a.matrix() - b.matrix()).norm() / 8f64.sqrt()).min(1.0).asin()
}

fn recover_from(arm: &Model, q: &[Real], joint: usize, goal: [Real; 3], attitude: Option<Rotation3<Real>>) -> Recovery {
    let failure = Failure {
        q: q.to_vec(),
        joint,
        goal,
        goal_attitude: attitude,
    };
    recover::recover(arm, &failure, &RecoverRequest::default()).expect("valid input")
}

/// Every check of the issue on a recovered trajectory, by the healthy arm's reference
/// FK at each sample's full configuration: the first is `q` itself, the failed joint
/// keeps `q[joint]`, each sample's tool is at its claimed pose, the last at the goal
/// pose, and no joint moves more than the follower's jump limit between samples.
fn check_recovered(arm: &Model, q: &[Real], joint: usize, recovery: &Recovery, goal: &Pose) {
    let found = recovery
        .outcome
        .as_ref()
        .unwrap_or_else(|no| panic!("not recovered: {no}"));
    let samples = &found.follow.samples;
    let full: Vec<Vec<Real>> = samples
        .iter()
        .map(|s| recovery.failed.full_configuration(&s.q))
        .collect();
    assert_eq!(full[0], q, "the first sample is q exactly");
    for (f, sample) in full.iter().zip(samples) {
        assert_eq!(
            f[joint], q[joint],
            "the failed joint holds its value at s = {}",
            sample.s
        );
        let tool = tool_pose_reference(arm, f);
        assert!(
            (tool.translation.vector - sample.position).norm() < SAMPLE_TOLERANCE,
            "s = {}",
            sample.s
        );
        assert!(
            angle(&tool.rotation, &sample.attitude) < SAMPLE_TOLERANCE,
            "s = {}",
            sample.s
        );
    }
    let end = tool_pose_reference(arm, full.last().unwrap());
    assert!((end.translation.vector - goal.translation.vector).norm() <= GOAL_TOLERANCE);
    assert!(angle(&end.rotation, &goal.rotation) <= GOAL_TOLERANCE);
    for w in full.windows(2) {
        for (a, b) in w[0].iter().zip(&w[1]) {
            assert!(
                (a - b).abs() <= DEFAULT_MAX_JOINT_JUMP,
                "a joint step of {} rad",
                (a - b).abs()
            );
        }
    }
    assert!(found.timing.duration() > 0.0);
}

#[test]
fn the_paper_failure_recovers_from_q_to_the_paper_goal_keeping_the_attitude() {
    let arm = builtin::paper_7r();
    let q = deg(&INITIAL_DEG);
    let recovery = recover_from(&arm, &q, J6, [0.0, -3.0, 1.0], None);
    // The tool's attitude at `initial` is the identity (hand-derived: every DH rotation
    // cancels at q = (0, 90, 0, 0, 0, 90, 0)°), so the goal pose is (0, -3, 1) at I.
    let goal = Pose::from_parts(Vector3::new(0.0, -3.0, 1.0).into(), Rotation3::identity());
    check_recovered(&arm, &q, J6, &recovery, &goal);
    assert_eq!(recovery.lock.value(), 90f64.to_radians());
    // The lazy space decides a few hundred cubes, not the 6396 of the whole map.
    assert!(recovery.cubes_decided < 1000, "{} cubes", recovery.cubes_decided);
}

#[test]
fn a_given_goal_attitude_is_reached_within_a_microradian() {
    let arm = builtin::paper_7r();
    let q = deg(&INITIAL_DEG);
    // The goal pose is where the locked arm's tool is at another configuration (joint 6
    // at its lock value), by the reference FK: reachable by construction.
    let goal = tool_pose_reference(&arm, &deg(&[0.0, 60.0, 30.0, -20.0, 10.0, 90.0, 10.0]));
    let p = goal.translation.vector;
    let recovery = recover_from(&arm, &q, J6, [p.x, p.y, p.z], Some(goal.rotation));
    check_recovered(&arm, &q, J6, &recovery, &goal);
}

#[test]
fn recovery_leaves_q_on_its_own_branch_where_a_start_ik_picks_another() {
    let arm = builtin::paper_7r();
    let failed = locked(&arm, J6, GENERIC_DEG[J6]);
    let start = tool_pose_reference(&arm, &deg(&GENERIC_DEG));
    // Every branch of the locked arm's IK at the tool's pose is a configuration the arm
    // may stand in when joint 6 fails (each puts the tool at the same pose).
    let ik = AnalyticIk::new(&failed).expect("joint 6 locked has a closed form");
    let mut set = SolutionSet::new();
    ik.solve_all(&start, &mut set);
    assert!(set.branches().len() >= 2, "{} branches", set.branches().len());
    let p = start.translation.vector;
    // What follow does without a given start: IK at the first pose, a branch of its own.
    let own = follow(
        &failed,
        &[[p.x, p.y, p.z], [p.x, p.y - 0.1, p.z]],
        AttitudePolicy::Fixed(start.rotation),
        &FollowOptions::default(),
    )
    .unwrap();
    let default_start = own.samples[0].q.clone();
    let mut elsewhere = 0;
    for branch in set.branches() {
        let q = failed.full_configuration(branch);
        let recovery = recover_from(&arm, &q, J6, [0.0, -3.0, 1.0], None);
        let Ok(found) = &recovery.outcome else { continue };
        let goal = Pose::from_parts(Vector3::new(0.0, -3.0, 1.0).into(), start.rotation);
        check_recovered(&arm, &q, J6, &recovery, &goal);
        let samples = &found.follow.samples;
        let near = |a: &[Real], b: &[Real]| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= DEFAULT_MAX_JOINT_JUMP);
        assert!(near(&samples[1].q, branch), "the second sample stays on q's branch");
        if !near(&default_start, branch) {
            elsewhere += 1;
        }
    }
    assert!(elsewhere >= 1, "some recovered branch is not the one a start IK picks");
}

/// IK of the locked chain from `restarts` random starts, position only (any attitude).
fn position_reachable(failed: &Model, goal: [Real; 3], restarts: usize) -> bool {
    let options = IkOptions {
        random_restarts: restarts,
        mask: TaskMask::Position,
        ..IkOptions::default()
    };
    let target = Pose::from_parts(Vector3::from(goal).into(), Rotation3::identity());
    IkSolver::new(failed)
        .solve_seeded(&target, &[], &options, 7)
        .unwrap()
        .converged
}

#[test]
fn a_goal_outside_the_degraded_workspace_is_not_recoverable_and_ik_agrees() {
    let arm = builtin::paper_7r();
    let q = deg(&INITIAL_DEG);
    // Joint 4 (the elbow) locked at 0 fixes the shoulder-to-wrist distance.
    let recovery = recover_from(&arm, &q, 3, [0.0, -3.0, 1.0], None);
    let Err(no) = &recovery.outcome else {
        panic!("recovered")
    };
    assert!(matches!(no, NotRecoverable::GoalOutsideWorkspace { .. }), "{no}");
    assert_eq!(no.kind(), "goal-outside-workspace");
    // The independent decision: 2000 LM restarts on the locked chain (built by
    // `lock_one`, not by `recover`) never place the tool at the goal.
    assert!(!position_reachable(&locked(&arm, 3, 0.0), [0.0, -3.0, 1.0], 2000));
    // While the healthy arm reaches it, so the lock is what takes it away.
    assert!(position_reachable(&arm, [0.0, -3.0, 1.0], 200));
}

#[test]
fn an_unreachable_goal_attitude_is_told_from_an_unreachable_position() {
    let arm = builtin::paper_7r();
    let q = deg(&INITIAL_DEG);
    // Joint 7 (the tool roll) locked at 0: the goal position (0, -3, 1) stays
    // reachable, the tool pitched by 90° there does not.
    let attitude = euler_zyx(0.0, 90f64.to_radians(), 0.0);
    let recovery = recover_from(&arm, &q, 6, [0.0, -3.0, 1.0], Some(attitude));
    let Err(no) = &recovery.outcome else {
        panic!("recovered")
    };
    assert_eq!(no.kind(), "goal-attitude-unreachable", "{no}");
    // The independent decision: 2000 LM restarts on the locked chain miss the pose and
    // 200 find the position.
    let failed = locked(&arm, 6, 0.0);
    let options = IkOptions {
        random_restarts: 2000,
        ..IkOptions::default()
    };
    let target = Pose::from_parts(Vector3::new(0.0, -3.0, 1.0).into(), attitude);
    assert!(
        !IkSolver::new(&failed)
            .solve_seeded(&target, &[], &options, 3)
            .unwrap()
            .converged
    );
    assert!(position_reachable(&failed, [0.0, -3.0, 1.0], 200));
}

#[test]
fn bad_failures_are_errors_naming_what_is_wrong() {
    let arm = builtin::paper_7r();
    let goal = [0.0, -3.0, 1.0];
    let run = |q: Vec<Real>, joint| {
        let failure = Failure {
            q,
            joint,
            goal,
            goal_attitude: None,
        };
        recover::recover(&arm, &failure, &RecoverRequest::default())
            .err()
            .map(|e| e.to_string())
    };
    let short = run(deg(&[0.0; 6]), J6).expect("six values for seven joints");
    assert!(short.contains('7') && short.contains('6'), "{short}");
    let mut outside = deg(&INITIAL_DEG);
    outside[2] = 3.2;
    assert!(run(outside, J6).expect("j3 beyond 180°").contains("j3"));
    assert!(
        run(deg(&INITIAL_DEG), 7)
            .expect("there is no free joint 8")
            .contains("joint")
    );
}

#[test]
fn the_answer_does_not_depend_on_the_number_of_threads() {
    let arm = builtin::paper_7r();
    let q = deg(&GENERIC_DEG);
    // Joint 3 locked: a 1-D-search chain, whose cubes decide their attitudes in parallel.
    let run = |threads| {
        common::in_pool(threads, || {
            let recovery = recover_from(&arm, &q, 2, [0.0, -3.0, 1.0], None);
            let samples = recovery.outcome.map(|r| r.follow.samples);
            (recovery.cubes_decided, samples.map_err(|no| no.to_string()))
        })
    };
    let one = run(1);
    assert!(one.0 > 10, "{} cubes decided", one.0);
    assert_eq!(one, run(2));
}
