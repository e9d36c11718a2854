//! Following a planned path in joint space (issue "Beyond the paper", part 1): the library's
//! `trajectory::follow` and the `dexspace follow` command.
//!
//! Expected values come from outside the code under test: target poses from the line and
//! attitude the test itself defines, FK errors from an independent `tool_pose` call, the
//! reachability boundary from plain IK with many random restarts and bisection, joint
//! limits from the model file.

use crate::common;

use common::png::{assert_default_figure, read_image};
use common::{dexterous_pair, exits, rejects, temp_dir};
use dexspace::dexterity::DexterityMap;
use dexspace::dexterity::mapfile;
use dexspace::fault;
use dexspace::ik::{IkOptions, IkSolver};
use dexspace::kinematics::tool_pose;
use dexspace::math::{Pose, Real, Rotation3, Vector3, euler_zyx, pose, rot_x, rot_z, rotation_distance};
use dexspace::model::{JointLimits, Model, ModelSpec, builtin};
use dexspace::report::colormap::PALETTE;
use dexspace::trajectory::{
    self, AttitudePolicy, DEFAULT_MAX_JOINT_JUMP, FailureReason, FollowOptions, FollowOutcome, FollowResult,
    TrajectoryError, follow,
};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn locked_paper_arm() -> Model {
    fault::lock_one(&builtin::paper_7r(), 5, 149f64.to_radians()).unwrap()
}

/// `follow` with the default options from the joint vector `q0` (rad).
fn follow_from(model: &Model, points: &[[Real; 3]], policy: AttitudePolicy, q0: &[Real]) -> FollowResult {
    let options = FollowOptions {
        initial_q: Some(q0.to_vec()),
        ..FollowOptions::default()
    };
    follow(model, points, policy, &options).unwrap()
}

fn point(v: &Vector3<Real>) -> [Real; 3] {
    [v.x, v.y, v.z]
}

/// Checks every sample against the straight line `a → b` with the fixed attitude `r`,
/// using the test's own parametrisation and an independent FK call.
fn check_straight_tracking(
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
fn reachable(solver: &mut IkSolver, target: &Pose) -> bool {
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
fn nearby_poses(model: &Model) -> (Vec<[Real; 3]>, Vec<Rotation3<Real>>, Vec<Real>) {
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

// ---------------------------------------------------------------- the `follow` command

struct SmallMap {
    _dir: tempfile::TempDir,
    dir: PathBuf,
    path: String,
    map: DexterityMap,
}

impl SmallMap {
    /// `follow --map <this map> --start START --goal GOAL EXTRA…`.
    fn follow<'a>(&'a self, start: &'a str, goal: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
        [
            &["follow", "--map", &self.path, "--start", start, "--goal", goal][..],
            extra,
        ]
        .concat()
    }
}

/// One small map of the paper arm with joint 6 locked at 149°, shared by the CLI tests.
fn small_map() -> &'static SmallMap {
    static MAP: OnceLock<SmallMap> = OnceLock::new();
    MAP.get_or_init(|| {
        let dir = temp_dir();
        let path = dir.path().join("j6.dexmap");
        common::build_small_j6_map(&path, &[]);
        let map = mapfile::load(&path).unwrap();
        SmallMap {
            dir: dir.path().to_path_buf(),
            _dir: dir,
            path: path.to_str().unwrap().to_string(),
            map,
        }
    })
}

fn text_point(p: [Real; 3]) -> String {
    format!("{},{},{}", p[0], p[1], p[2])
}

fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

#[test]
fn cli_follows_a_planned_path_and_writes_the_trajectory() {
    let small = small_map();
    let (start, goal) = dexterous_pair(&small.map);
    let csv = small.dir.join("trajectory.csv");
    let png = small.dir.join("joints.png");
    let (start, goal) = (text_point(start), text_point(goal));
    let args = small.follow(
        &start,
        &goal,
        &[
            "--attitude",
            "best",
            "--out",
            csv.to_str().unwrap(),
            "--plot",
            png.to_str().unwrap(),
            "--json",
        ],
    );
    let summary = json(&exits(&args, 0));
    assert_eq!(summary["followed"], true);
    assert_eq!(summary["outcome"]["status"], "followed");
    assert!(summary["max_position_error"].as_f64().unwrap() <= 1e-6);
    assert!(summary["max_joint_jump"].as_f64().unwrap() <= DEFAULT_MAX_JOINT_JUMP);
    assert_eq!(summary["within_limits"], true);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    // Every joint of the robot file by name, the locked one marked (docs/conventions.md).
    assert_eq!(
        lines.next(),
        Some("s,t,x,y,z,alpha,beta,gamma,j1,j2,j3,j4,j5,j6 (locked),j7")
    );
    let rows: Vec<Vec<Real>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len() as u64, summary["samples"].as_u64().unwrap());
    assert!(rows.iter().all(|r| r.len() == 15));
    // The locked column holds the lock value of the command line (149°) on every row.
    assert!(rows.iter().all(|r| (r[13] - 149.0).abs() < 1e-9));
    // Times start at 0 and increase.
    assert_eq!(rows[0][1], 0.0);
    assert!(rows.windows(2).all(|w| w[1][1] > w[0][1]));
    // All seven angles in degrees, through FK of the healthy robot (which knows nothing of
    // the lock), reproduce the pose in the row; so do the six free ones on the locked arm.
    let (healthy, model) = (builtin::paper_7r(), locked_paper_arm());
    for row in [&rows[0], &rows[rows.len() / 2], &rows[rows.len() - 1]] {
        let full: Vec<Real> = row[8..].iter().map(|v| v.to_radians()).collect();
        let free: Vec<Real> = [&full[..5], &full[6..]].concat();
        for tool in [tool_pose(&healthy, &full), tool_pose(&model, &free)] {
            assert!((tool.translation.vector - Vector3::new(row[2], row[3], row[4])).norm() < 1e-6);
            let r = euler_zyx(row[5].to_radians(), row[6].to_radians(), row[7].to_radians());
            assert!(rotation_distance(&tool.rotation, &r) < 1e-6);
        }
    }
    // The JSON names every joint and gives the full start and end vectors.
    let joints = summary["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 7);
    assert_eq!(joints[5]["locked"], true);
    assert_eq!(summary["q_start"].as_array().unwrap().len(), 7);
    let end: Vec<Real> = summary["q_end"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!((end[5] - 149f64.to_radians()).abs() < 1e-12);
    assert!((rows.last().unwrap()[0] - summary["length"].as_f64().unwrap()).abs() < 1e-9);
    assert_default_figure(&png);
    // The plot draws every joint of the robot file, the locked one as a flat line:
    // seven series colours.
    let image = read_image(&png);
    for (k, colour) in PALETTE[..7].iter().enumerate() {
        assert!(image.count_near(*colour, 0) > 100, "joint {} is not drawn", k + 1);
    }
}

#[test]
fn cli_follows_a_plan_file_written_by_dexspace_plan() {
    let small = small_map();
    let (start, goal) = dexterous_pair(&small.map);
    let plan = small.dir.join("plan.csv");
    let (start, goal) = (text_point(start), text_point(goal));
    exits(
        &[
            "plan",
            "--map",
            &small.path,
            "--start",
            &start,
            "--goal",
            &goal,
            "--out",
            plan.to_str().unwrap(),
        ],
        0,
    );
    let from_file = json(&exits(
        &[
            "follow",
            "--map",
            &small.path,
            "--plan",
            plan.to_str().unwrap(),
            "--json",
        ],
        0,
    ));
    let planned = json(&exits(&small.follow(&start, &goal, &["--json"]), 0));
    for field in ["samples", "length", "max_joint_jump", "followed"] {
        assert_eq!(from_file[field], planned[field], "{field}");
    }
}

#[test]
fn cli_exits_1_where_the_map_reaches_no_attitude() {
    let small = small_map();
    let n = (0..small.map.len())
        .find(|&n| small.map.cell_dexterity(n) == 0.0)
        .expect("a boundary cube with D = 0");
    let at = text_point(point(&small.map.centre(small.map.cells()[n].key)));
    // Plain A* may start in a D = 0 cube; `best` has no attitude to choose there.
    let args = small.follow(&at, &at, &["--cost", "plain"]);
    let summary = json(&exits(&[&args[..], &["--json"]].concat(), 1));
    assert_eq!(summary["followed"], false);
    assert_eq!(summary["outcome"]["reason"]["kind"], "no-attitude");
    assert_eq!(summary["outcome"]["s"], 0.0);
    let text = exits(&args, 1);
    assert!(
        text.contains("cannot follow the path") && text.contains("no candidate attitude"),
        "{text}"
    );
}

#[test]
fn cli_rejects_a_plan_that_does_not_match_the_map() {
    // Errors name the file, the line (counted from 1, the header included) and the value.
    let small = small_map();
    let (start, _) = dexterous_pair(&small.map);
    let write = |name: &str, text: &str| {
        let path = small.dir.join(name);
        std::fs::write(&path, text).unwrap();
        path.to_str().unwrap().to_string()
    };
    let good = text_point(start);
    let off = write(
        "off.csv",
        &format!("x,y,z\n{good}\n{},{},{}\n", start[0] + 0.5, start[1], start[2]),
    );
    rejects(
        &["follow", "--map", &small.path, "--plan", &off],
        &["off.csv", "line 3", "not a cube centre", "0.5"],
    );
    let outside = write(
        "outside.csv",
        &format!(
            "x,y,z,D\n{good},{}\n100,100,100,0\n",
            small
                .map
                .dexterity(small.map.key_at_point(&Vector3::from(start)))
                .unwrap()
        ),
    );
    rejects(
        &["follow", "--map", &small.path, "--plan", &outside],
        &["outside.csv", "line 3", "not a workspace cube"],
    );
    // (file, content, what the one-line error names)
    let bad_plans: [(&str, String, &[&str]); 4] = [
        (
            "wrong_d.csv",
            format!("x,y,z,D\n{good},0.001\n"),
            &["line 2", "D = 0.001"],
        ),
        ("header.csv", format!("a,b,c\n{good}\n"), &["line 1", "a,b,c"]),
        ("text.csv", format!("x,y,z\n{good}\n1,two,3\n"), &["line 3", "two"]),
        ("empty.csv", "x,y,z\n".to_string(), &["no points"]),
    ];
    for (name, content, needles) in bad_plans {
        let plan = write(name, &content);
        rejects(
            &["follow", "--map", &small.path, "--plan", &plan],
            &[&[name][..], needles].concat(),
        );
    }
    rejects(
        &["follow", "--map", &small.path, "--plan", "/nonexistent/plan.csv"],
        &["/nonexistent/plan.csv"],
    );
}

#[test]
fn cli_rejects_bad_attitudes_and_options() {
    let small = small_map();
    let (start, goal) = dexterous_pair(&small.map);
    let (start, goal) = (text_point(start), text_point(goal));
    let base = [
        "follow",
        "--map",
        small.path.as_str(),
        "--start",
        start.as_str(),
        "--goal",
        goal.as_str(),
    ];
    fn with<'a>(base: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        base.iter().chain(extra).copied().collect()
    }
    rejects(&with(&base, &["--attitude", "10,20"]), &["--attitude", "10,20"]);
    rejects(&with(&base, &["--attitude", "a,b,c"]), &["--attitude", "`a`"]);
    rejects(&with(&base, &["--attitude", "nan,0,0"]), &["--attitude", "not finite"]);
    rejects(&with(&base, &["--attitude", "0,inf,0"]), &["--attitude", "not finite"]);
    rejects(&with(&base, &["--step", "0"]), &["--step"]);
    rejects(&with(&base, &["--step", "-0.01"]), &["--step"]);
    rejects(&with(&base, &["--max-jump", "-1"]), &["--max-jump"]);
    rejects(
        &with(&base, &["--out", "/nonexistent/dir/t.csv"]),
        &["--out", "/nonexistent/dir"],
    );
    rejects(
        &["follow", "--map", &small.path, "--start", "0,0", "--goal", &goal],
        &["--start"],
    );
}

#[test]
fn cli_rejects_a_map_built_for_another_model() {
    let small = small_map();
    let mut header = small.map.header().clone();
    header.model_fingerprint = "0123456789abcdef".into();
    let cells = small
        .map
        .cells()
        .iter()
        .enumerate()
        .map(|(n, c)| (*c, small.map.cell_bits(n).to_vec()))
        .collect();
    let forged = DexterityMap::from_parts(header, small.map.stats().clone(), cells).unwrap();
    let path = small.dir.join("forged.dexmap");
    mapfile::save(&forged, Path::new(&path)).unwrap();
    let (start, goal) = dexterous_pair(&small.map);
    rejects(
        &[
            "follow",
            "--map",
            path.to_str().unwrap(),
            "--start",
            &text_point(start),
            "--goal",
            &text_point(goal),
        ],
        &["map was built for a different robot model", "forged.dexmap"],
    );
}

#[test]
fn map_candidates_are_the_attitudes_the_map_reached_at_each_cube() {
    let small = small_map();
    let map = &small.map;
    let (a, b) = dexterous_pair(map);
    let waypoints = [a, b];
    let candidates = trajectory::map_candidates(map, &waypoints).unwrap();
    assert_eq!(candidates.len(), 2);
    // The set the map was built with (uniform attitudes, rebuilt from the header text).
    let set = map.attitudes();
    for (w, list) in waypoints.iter().zip(&candidates) {
        let key = map.key_at_point(&Vector3::new(w[0], w[1], w[2]));
        // D is the fraction of the set reached: the candidate count is D · |set|.
        let d = map.dexterity(key).unwrap();
        assert_eq!(list.len(), (d * set.len() as Real).round() as usize);
        assert!(!list.is_empty(), "the most dexterous cubes reach some attitude");
        // Each candidate is a distinct member of the set, in set order.
        let indices: Vec<usize> = list
            .iter()
            .map(|r| {
                set.rotations()
                    .iter()
                    .position(|s| s == r)
                    .expect("a member of the set")
            })
            .collect();
        assert!(indices.windows(2).all(|p| p[0] < p[1]), "{indices:?}");
    }
    // The policy wraps exactly these lists.
    assert_eq!(
        AttitudePolicy::best_on_map(map, &waypoints).unwrap(),
        AttitudePolicy::Best {
            per_waypoint_candidates: candidates
        }
    );
    // A waypoint outside every workspace cube is an error naming it.
    let far = [40.0, 0.0, 0.0];
    let err = trajectory::map_candidates(map, &[a, far]).unwrap_err();
    assert!(
        matches!(err, TrajectoryError::OutsideMap { index: 1, value } if value == far),
        "{err}"
    );
}
