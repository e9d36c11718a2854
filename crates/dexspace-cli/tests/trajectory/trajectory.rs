//! Following a planned path in joint space (issue "Beyond the paper", part 1): the library's
//! `trajectory::follow` and the `dexspace follow` command.
//!
//! Expected values come from outside the code under test: target poses from the line and
//! attitude the test itself defines, FK errors from an independent `tool_pose` call, the
//! reachability boundary from plain IK with many random restarts and bisection, joint
//! limits from the model file.

use dexspace::fault;
use dexspace::ik::{IkOptions, IkSolver};
use dexspace::kinematics::tool_pose;
use dexspace::math::{Pose, Real, Rotation3, Vector3, pose, rot_x, rot_z, rotation_distance};
use dexspace::model::{JointLimits, Model, ModelSpec, builtin};
use dexspace::trajectory::{
    AttitudePolicy, DEFAULT_MAX_JOINT_JUMP, FailureReason, FollowOptions, FollowOutcome, FollowResult, TrajectoryError,
    follow,
};

pub(super) fn locked_paper_arm() -> Model {
    fault::lock_one(&builtin::paper_7r(), 5, 149f64.to_radians()).unwrap()
}

/// `follow` with the default options from the joint vector `q0` (rad).
pub(super) fn follow_from(model: &Model, points: &[[Real; 3]], policy: AttitudePolicy, q0: &[Real]) -> FollowResult {
    let options = FollowOptions {
        initial_q: Some(q0.to_vec()),
        ..FollowOptions::default()
    };
    follow(model, points, policy, &options).unwrap()
}

pub(super) fn point(v: &Vector3<Real>) -> [Real; 3] {
    [v.x, v.y, v.z]
}

/// Checks every sample against the straight line `a → b` with the fixed attitude `r`,
/// using the test's own parametrisation and an independent FK call.
pub(super) fn check_straight_tracking(
    model: &Model,
    result: &FollowResult,
    a: Vector3<Real>,
    b: Vector3<Real>,
    r: &Rotation3<Real>,
) {
    let length = (b - a).norm();
    let step = FollowOptions::default().step;
    assert!(result.followed(), "{:?}", result.outcome);
    assert_eq!(result.samples.first().unwrap().s, 0.0);
    assert!((result.samples.last().unwrap().s - length).abs() < 1e-12);
    assert!(result.samples.len() as Real >= length / step);
    for (i, sample) in result.samples.iter().enumerate() {
        let expected = a + (b - a) * (sample.s / length);
        assert!(
            (sample.position - expected).norm() < 1e-12,
            "sample {i}: target off the line"
        );
        let tool = tool_pose(model, &sample.q);
        let position_error = (tool.translation.vector - expected).norm();
        let orientation_error = rotation_distance(&tool.rotation, r);
        assert!(
            position_error <= 1e-6 && orientation_error <= 1e-6,
            "sample {i}: {position_error} m, {orientation_error} rad"
        );
        assert!(
            model.check_configuration(&sample.q, 0.0).is_ok(),
            "sample {i} outside the limits"
        );
        if i > 0 {
            let previous = &result.samples[i - 1];
            assert!(
                sample.s - previous.s <= step + 1e-12,
                "sample {i}: spacing {}",
                sample.s - previous.s
            );
            let jump = sample
                .q
                .iter()
                .zip(&previous.q)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, Real::max);
            assert!(jump <= DEFAULT_MAX_JOINT_JUMP, "sample {i}: joint jump {jump} rad");
        }
    }
    assert!(result.max_position_error <= 1e-6 && result.max_orientation_error <= 1e-6);
    assert!(result.within_limits);
}

#[test]
fn healthy_paper_arm_follows_a_straight_segment_within_1e_6() {
    let arm = builtin::paper_7r();
    let q0 = [0.2, 1.3, 0.1, 0.9, -0.6, 1.2, 0.4];
    let start = tool_pose(&arm, &q0);
    let a = start.translation.vector;
    let b = a + Vector3::new(-1.2, 0.8, -0.5);
    let result = follow_from(
        &arm,
        &[point(&a), point(&b)],
        AttitudePolicy::Fixed(start.rotation),
        &q0,
    );
    check_straight_tracking(&arm, &result, a, b, &start.rotation);
    assert_eq!(result.waypoint_samples, vec![0, result.samples.len() - 1]);
}

#[test]
fn ur5_follows_a_segment_from_searched_start_configurations() {
    let arm = builtin::ur5();
    let q0 = [0.4, -1.2, 1.4, -1.6, -1.5, 0.3];
    let start = tool_pose(&arm, &q0);
    let a = start.translation.vector;
    let b = a + Vector3::new(0.05, 0.15, 0.1);
    let result = follow(
        &arm,
        &[point(&a), point(&b)],
        AttitudePolicy::Fixed(start.rotation),
        &FollowOptions::default(),
    )
    .unwrap();
    check_straight_tracking(&arm, &result, a, b, &start.rotation);
}

/// Plain IK with many random restarts: is the pose reachable at all?
pub(super) fn reachable(solver: &mut IkSolver, target: &Pose) -> bool {
    let options = IkOptions {
        random_restarts: 300,
        ..FollowOptions::default().ik
    };
    solver.solve_seeded(target, &[], &options, 11).unwrap().converged
}

#[test]
fn locked_arm_losing_a_fixed_attitude_is_reported_where_ik_stops_working() {
    // The locked arm holds the attitude of q0 while the tool moves straight away from
    // the shoulder: the arm must stretch, and at some distance the attitude is lost.
    let model = locked_paper_arm();
    let q0 = [0.3, 1.2, -0.4, 1.0, 0.8, 0.5];
    let start = tool_pose(&model, &q0);
    let a = start.translation.vector;
    let shoulder = Vector3::new(0.0, 0.0, 0.6);
    let u = (a - shoulder).normalize();
    // 16 m from the shoulder is beyond the sum of all link lengths (13.7 m from the base).
    let b = a + u * (16.0 - (a - shoulder).norm());
    let options = FollowOptions::default();
    let result = follow(
        &model,
        &[point(&a), point(&b)],
        AttitudePolicy::Fixed(start.rotation),
        &options,
    )
    .unwrap();
    let FollowOutcome::Failed {
        s,
        segment,
        point: at,
        reason,
        ..
    } = &result.outcome
    else {
        panic!("the arm cannot reach 16 m: {:?}", result.outcome)
    };
    assert_eq!(*segment, 0);
    assert!(
        (Vector3::from(*at) - (a + u * *s)).norm() < 1e-9,
        "failure point not at s along the line"
    );
    assert!(matches!(reason, FailureReason::Unreachable { .. }), "{reason}");
    // Independent boundary: scan with plain IK, then bisect to 1 mm.
    let mut solver = IkSolver::new(&model);
    let length = (b - a).norm();
    let at_s = |t: Real| pose(a + u * t, start.rotation);
    let coarse = 0.25;
    let mut reached = 0.0;
    while reached + coarse < length && reachable(&mut solver, &at_s(reached + coarse)) {
        reached += coarse;
    }
    let mut lost = reached + coarse;
    assert!(!reachable(&mut solver, &at_s(lost)));
    while lost - reached > 1e-3 {
        let mid = 0.5 * (reached + lost);
        if reachable(&mut solver, &at_s(mid)) {
            reached = mid;
        } else {
            lost = mid;
        }
    }
    // The reported sample is the first one past the boundary.
    assert!(
        *s >= reached - 1e-3 && *s - options.step <= lost + 1e-3,
        "failure at s = {s} m, IK boundary in [{reached}, {lost}] m"
    );
    // Every sample before it was followed and verified.
    assert!(result.samples.last().unwrap().s < *s);
    assert!(result.max_position_error <= 1e-6 && result.max_orientation_error <= 1e-6);
}

#[test]
fn joint_limit_on_the_way_is_reported_as_such() {
    // UR5 with its base joint limited to ±30°: moving the tool sideways at a fixed
    // attitude turns the base joint until it meets +30°.
    let ur5 = builtin::ur5();
    let mut joints = ur5.joints().to_vec();
    let limit = 30f64.to_radians();
    joints[0].limits = JointLimits {
        lower: -limit,
        upper: limit,
    };
    let spec = ModelSpec {
        name: "ur5-narrow-base".into(),
        source: ur5.source().clone(),
        base: *ur5.base(),
        joints,
        tool: *ur5.tool(),
        configurations: Vec::new(),
    };
    let model = Model::new(spec, "test").unwrap();
    let q0 = [0.0, -1.2, 1.4, -1.6, -1.5, 0.3];
    let start = tool_pose(&model, &q0);
    let a = start.translation.vector;
    // Sideways, the way +q1 turns the arm: ż of the tool point for +q1 is z × p.
    let sideways = Vector3::z().cross(&a).normalize();
    let b = a + sideways * 0.6;
    let result = follow_from(
        &model,
        &[point(&a), point(&b)],
        AttitudePolicy::Fixed(start.rotation),
        &q0,
    );
    let FollowOutcome::Failed { reason, .. } = &result.outcome else {
        panic!("q1 must pass 30°: {:?}", result.outcome)
    };
    let FailureReason::JointLimit {
        joint, value, upper, ..
    } = reason
    else {
        panic!("{reason}")
    };
    assert_eq!(*joint, 1);
    assert_eq!(*upper, limit);
    assert!(*value > limit && *value < limit + DEFAULT_MAX_JOINT_JUMP, "{value}");
    // The last accepted sample is just short of the limit.
    let last = result.samples.last().unwrap();
    let per_sample = result.max_joint_jump.max(1e-6);
    assert!(
        last.q[0] <= limit && last.q[0] > limit - 2.0 * per_sample,
        "q1 = {}",
        last.q[0]
    );
}

/// Waypoints and attitudes from FK of a few nearby configurations of the locked arm:
/// every listed `R_i` is reachable at its waypoint.
pub(super) fn nearby_poses(model: &Model) -> (Vec<[Real; 3]>, Vec<Rotation3<Real>>, Vec<Real>) {
    let q0 = vec![0.3, 1.2, -0.4, 1.0, 0.8, 0.5];
    let mut points = Vec::new();
    let mut attitudes = Vec::new();
    for k in 0..4 {
        let q: Vec<Real> = q0
            .iter()
            .enumerate()
            .map(|(i, v)| v + 0.04 * k as Real * (1.0 + 0.3 * i as Real))
            .collect();
        let p = tool_pose(model, &q);
        points.push(point(&p.translation.vector));
        attitudes.push(p.rotation);
    }
    (points, attitudes, q0)
}

#[test]
fn best_policy_uses_only_candidates_and_the_nearest_that_works() {
    let model = locked_paper_arm();
    let (points, attitudes, q0) = nearby_poses(&model);
    // At each waypoint: a decoy half a turn away from the previous reachable attitude,
    // the reachable attitude, and a decoy 1.5 rad away.
    let candidates: Vec<Vec<Rotation3<Real>>> = attitudes
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let previous = if k == 0 { *r } else { attitudes[k - 1] };
            vec![previous * rot_x(std::f64::consts::PI), *r, *r * rot_z(1.5)]
        })
        .collect();
    let policy = AttitudePolicy::Best {
        per_waypoint_candidates: candidates.clone(),
    };
    let result = follow_from(&model, &points, policy, &q0);
    assert!(result.followed(), "{:?}", result.outcome);
    assert_eq!(result.waypoint_samples.len(), points.len());
    for (w, &i) in result.waypoint_samples.iter().enumerate() {
        let sample = &result.samples[i];
        assert!((sample.position - Vector3::from(points[w])).norm() < 1e-12);
        assert!(
            candidates[w].contains(&sample.attitude),
            "waypoint {w}: attitude not a candidate"
        );
        if w > 0 {
            // From R_{w-1} the reachable R_w (about 0.1 rad away) is nearer than both decoys.
            assert_eq!(sample.attitude, attitudes[w], "waypoint {w}");
        }
    }
    // Between waypoints the attitude turns steadily from one choice to the next.
    for pair in result.samples.windows(2) {
        assert!(
            rotation_distance(&pair[0].attitude, &pair[1].attitude)
                <= FollowOptions::default().max_rotation_step + 1e-12
        );
    }
    assert!(result.max_position_error <= 1e-6 && result.max_orientation_error <= 1e-6 && result.within_limits);
}

#[test]
fn best_policy_keeps_the_attitude_when_it_stays_a_candidate() {
    let model = locked_paper_arm();
    let (points, attitudes, q0) = nearby_poses(&model);
    let points = &points[..2];
    // R_0 is a candidate at both waypoints, next to R_1: it is kept (angle 0).
    let candidates = vec![vec![attitudes[0]], vec![attitudes[1], attitudes[0]]];
    let result = follow_from(
        &model,
        points,
        AttitudePolicy::Best {
            per_waypoint_candidates: candidates,
        },
        &q0,
    );
    assert!(result.followed(), "{:?}", result.outcome);
    assert!(result.samples.iter().all(|s| s.attitude == attitudes[0]));
}

#[test]
fn best_policy_reports_a_waypoint_without_candidates() {
    let model = locked_paper_arm();
    let (points, attitudes, q0) = nearby_poses(&model);
    let candidates = vec![vec![attitudes[0]], vec![], vec![attitudes[2]], vec![attitudes[3]]];
    let result = follow_from(
        &model,
        &points,
        AttitudePolicy::Best {
            per_waypoint_candidates: candidates,
        },
        &q0,
    );
    let FollowOutcome::Failed {
        s,
        segment,
        point,
        attitude,
        reason,
    } = &result.outcome
    else {
        panic!()
    };
    let first = (Vector3::from(points[1]) - Vector3::from(points[0])).norm();
    assert!((s - first).abs() < 1e-12);
    assert_eq!((*segment, *point, *attitude), (0, points[1], None));
    assert_eq!(*reason, FailureReason::NoAttitude { waypoint: 1 });
    assert_eq!(result.samples.len(), 1);
}

#[test]
fn bad_input_is_an_error_not_a_result() {
    let model = locked_paper_arm();
    let fixed = AttitudePolicy::Fixed(Rotation3::identity());
    let ok = FollowOptions::default();
    assert_eq!(
        follow(&model, &[], fixed.clone(), &ok),
        Err(TrajectoryError::NoWaypoints)
    );
    assert!(matches!(
        follow(&model, &[[0.0, 1.0, 2.0], [Real::NAN, 0.0, 0.0]], fixed.clone(), &ok),
        Err(TrajectoryError::Waypoint { index: 1, .. })
    ));
    for bad in [0.0, -0.01, Real::INFINITY, Real::NAN] {
        let options = FollowOptions {
            step: bad,
            ..FollowOptions::default()
        };
        assert!(matches!(
            follow(&model, &[[0.0; 3]], fixed.clone(), &options),
            Err(TrajectoryError::Option { field: "step", .. })
        ));
        let options = FollowOptions {
            max_joint_jump: bad,
            ..FollowOptions::default()
        };
        assert!(matches!(
            follow(&model, &[[0.0; 3]], fixed.clone(), &options),
            Err(TrajectoryError::Option {
                field: "max_joint_jump",
                ..
            })
        ));
    }
    let best = AttitudePolicy::Best {
        per_waypoint_candidates: vec![vec![]],
    };
    assert_eq!(
        follow(&model, &[[0.0; 3], [1.0, 0.0, 0.0]], best, &ok),
        Err(TrajectoryError::CandidateCount { lists: 1, waypoints: 2 })
    );
    let skewed = Rotation3::from_matrix_unchecked(Rotation3::identity().matrix() * 2.0);
    assert!(matches!(
        follow(&model, &[[0.0; 3]], AttitudePolicy::Fixed(skewed), &ok),
        Err(TrajectoryError::Rotation { .. })
    ));
    let options = FollowOptions {
        initial_q: Some(vec![0.0; 7]),
        ..FollowOptions::default()
    };
    assert!(matches!(
        follow(&model, &[[0.0; 3]], fixed.clone(), &options),
        Err(TrajectoryError::InitialConfiguration(_))
    ));
    let options = FollowOptions {
        step: 1e-9,
        ..FollowOptions::default()
    };
    assert!(matches!(
        follow(&model, &[[0.0; 3], [100.0, 0.0, 0.0]], fixed, &options),
        Err(TrajectoryError::TooManySamples { .. })
    ));
}

#[test]
fn same_seed_same_trajectory() {
    let model = locked_paper_arm();
    let (points, attitudes, _) = nearby_poses(&model);
    let run = || {
        follow(
            &model,
            &points,
            AttitudePolicy::Fixed(attitudes[0]),
            &FollowOptions::default(),
        )
        .unwrap()
    };
    assert_eq!(run(), run());
}
