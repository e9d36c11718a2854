//! Tolerant lock ranges and `follow --tolerant` (issue #22 item 3): R_J checked against
//! Levenberg–Marquardt with many restarts on the locked chain, the tolerant trajectory
//! checked by reference FK and its tolerant fraction recounted here.

use crate::common::{self, deg, dexspace, rejects, s};
use dexspace::fault::lock_one;
use dexspace::ik::lock_range::LockScanOptions;
use dexspace::ik::{IkOptions, IkSolver};
use dexspace::kinematics::{tool_pose, tool_pose_reference};
use dexspace::math::{Pose, Real, rotation_distance};
use dexspace::model::builtin;
use dexspace::trajectory::tolerant::{self, TolerantRange};
use dexspace::trajectory::{self, AttitudePolicy, FollowOptions};
use std::path::Path;

/// LM restarts of the independent reachability check.
const RESTARTS: usize = 200;
/// Values closer than this (rad) to a range's end are not probed (the end's own
/// tolerance and LM's are far smaller).
const END_MARGIN: Real = 1e-3;

/// The paper arm's start configuration of the test path (deg).
const START_DEG: [Real; 7] = [20.0, 60.0, -30.0, 100.0, 40.0, 50.0, 10.0];

/// The test task: the healthy paper arm from START_DEG along a 1 m line, its attitude held.
fn task() -> (dexspace::model::Model, Vec<[Real; 3]>, AttitudePolicy, FollowOptions) {
    let arm = builtin::paper_7r();
    let q0 = deg(&START_DEG);
    let start = tool_pose(&arm, &q0);
    let p = start.translation.vector;
    let waypoints = vec![[p.x, p.y, p.z], [p.x + 0.6, p.y - 0.6, p.z + 0.5]];
    let options = FollowOptions {
        initial_q: Some(q0),
        ..FollowOptions::default()
    };
    (arm, waypoints, AttitudePolicy::Fixed(start.rotation), options)
}

fn reachable(model: &dexspace::model::Model, joint: usize, value: Real, goal: &Pose) -> bool {
    let locked = lock_one(model, joint, value).unwrap();
    let options = IkOptions {
        random_restarts: RESTARTS,
        ..IkOptions::default()
    };
    IkSolver::new(&locked)
        .solve_seeded(goal, &[], &options, 11)
        .unwrap()
        .converged
}

/// The midpoints of every range and of every gap (limits included) of `r`.
fn probes(r: &TolerantRange, lower: Real, upper: Real) -> (Vec<Real>, Vec<Real>) {
    let inside = r.ranges.iter().map(|[a, b]| (a + b) / 2.0).collect();
    let mut ends = vec![lower];
    ends.extend(r.ranges.iter().flat_map(|[a, b]| [*a, *b]));
    ends.push(upper);
    let gaps = ends
        .chunks(2)
        .filter(|g| g[1] - g[0] > 2.0 * END_MARGIN)
        .map(|g| (g[0] + g[1]) / 2.0)
        .collect();
    (inside, gaps)
}

#[test]
fn tolerant_ranges_agree_with_lm_from_many_restarts() {
    let (arm, waypoints, policy, options) = task();
    let default = trajectory::follow(&arm, &waypoints, policy, &options).unwrap();
    assert!(default.followed(), "{:?}", default.outcome);
    let goal = tolerant::goal_of(&default).unwrap();
    let ranges = tolerant::tolerant_ranges(&arm, &goal, &LockScanOptions::default()).unwrap();
    assert_eq!(ranges.len(), 7);
    let (mut inside_checked, mut gaps_checked) = (0, 0);
    for (r, j) in ranges.iter().zip(arm.joints()) {
        assert_eq!(r.joint, j.source_index + 1);
        for pair in r.ranges.windows(2) {
            assert!(pair[0][1] < pair[1][0], "joint {}: ranges sorted and disjoint", r.joint);
        }
        let (inside, gaps) = probes(r, j.limits.lower, j.limits.upper);
        for v in inside {
            assert!(
                reachable(&arm, j.source_index, v, &goal),
                "joint {} at {v}: inside R_J",
                r.joint
            );
            inside_checked += 1;
        }
        for v in gaps {
            assert!(
                !reachable(&arm, j.source_index, v, &goal),
                "joint {} at {v}: outside R_J",
                r.joint
            );
            gaps_checked += 1;
        }
    }
    // The goal is reached by the healthy arm, so each joint's own value there is in R_J.
    let q_goal = &default.samples.last().unwrap().q;
    for (r, v) in ranges.iter().zip(q_goal) {
        assert!(
            r.contains(*v),
            "joint {}: its value at the goal, {v}, is in R_J",
            r.joint
        );
    }
    assert!(
        inside_checked >= 7 && gaps_checked >= 1,
        "{inside_checked} ranges, {gaps_checked} gaps probed"
    );
}

#[test]
fn the_tolerant_trajectory_is_exact_and_at_least_as_tolerant_as_the_default() {
    let (arm, waypoints, policy, options) = task();
    let default = trajectory::follow(&arm, &waypoints, policy.clone(), &options).unwrap();
    let goal = tolerant::goal_of(&default).unwrap();
    let ranges = tolerant::tolerant_ranges(&arm, &goal, &LockScanOptions::default()).unwrap();
    let chosen = tolerant::follow_tolerant(&arm, &waypoints, policy, &options, default.clone(), &ranges, None).unwrap();
    assert_eq!(chosen.default, default);
    let t = &chosen.tolerant;
    assert!(t.followed());
    // Counted here: the share of (joint, sample) pairs inside R_J.
    let recount = |samples: &[trajectory::TrajectorySample]| {
        let inside: usize = samples
            .iter()
            .map(|smp| {
                smp.q
                    .iter()
                    .zip(&ranges)
                    .filter(|(v, r)| r.ranges.iter().any(|[a, b]| a <= *v && *v <= b))
                    .count()
            })
            .sum();
        inside as Real / (samples.len() * ranges.len()) as Real
    };
    assert!((chosen.default_fraction.overall - recount(&default.samples)).abs() < 1e-12);
    assert!((chosen.tolerant_fraction.overall - recount(&t.samples)).abs() < 1e-12);
    assert!(chosen.tolerant_fraction.overall >= chosen.default_fraction.overall);
    // Every sample by reference FK; joint steps bounded; the same goal.
    for (k, smp) in t.samples.iter().enumerate() {
        let reached = tool_pose_reference(&arm, &smp.q);
        assert!((reached.translation.vector - smp.position).norm() < 1e-6, "sample {k}");
        assert!(rotation_distance(&reached.rotation, &smp.attitude) < 1e-6, "sample {k}");
        if k > 0 {
            let step = smp
                .q
                .iter()
                .zip(&t.samples[k - 1].q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, Real::max);
            assert!(
                step <= options.max_joint_jump + 1e-12,
                "sample {k}: a joint moved {step} rad"
            );
        }
    }
    let end = tolerant::goal_of(t).unwrap();
    assert!((end.translation.vector - goal.translation.vector).norm() < 1e-9);
    assert!(rotation_distance(&end.rotation, &goal.rotation) < 1e-9);
}

/// `tolerance` of the trajectory `follow args` writes reports each joint's R_J and the
/// share of rows inside it: recounted here from the trajectory's own joint columns (deg).
fn tolerance_matches_a_recount(dir: &Path, args: &[&str]) {
    let traj = dir.join("traj.csv");
    common::succeeds(&[args, &["--out", s(&traj)]].concat());
    let figs = dir.join("figs");
    let t = common::json_of(&[
        "tolerance",
        "--robot",
        "ur5",
        "--trajectory",
        s(&traj),
        "--every",
        "50",
        "--plot",
        s(&figs),
        "--json",
    ]);
    let text = std::fs::read_to_string(&traj).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    for j in t["joints"].as_array().unwrap() {
        let column = header.iter().position(|h| *h == j["name"].as_str().unwrap()).unwrap();
        let ranges: Vec<(f64, f64)> = j["tolerant_range"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| (r[0].as_f64().unwrap().to_degrees(), r[1].as_f64().unwrap().to_degrees()))
            .collect();
        // Degrees as written: 1e-9° of rounding either way.
        let inside = rows
            .iter()
            .filter(|r| {
                ranges
                    .iter()
                    .any(|(a, b)| a - 1e-9 <= r[column] && r[column] <= b + 1e-9)
            })
            .count();
        let want = inside as f64 / rows.len() as f64;
        assert!(
            (j["inside_tolerant_range"].as_f64().unwrap() - want).abs() < 1e-12,
            "{j}"
        );
    }
    assert!(figs.join("tolerant_ranges.png").is_file() && figs.join("tolerance.png").is_file());
}

#[test]
fn follow_tolerant_reports_ranges_and_fractions_and_draws_the_bands() {
    let dir = common::temp_dir();
    let map = dir.path().join("ur5.dexmap");
    let build = common::words("map --robot ur5 --voxel 0.5 --samples 500 --step 120 --quiet --out");
    assert!(dexspace(&[&build[..], &[s(&map)]].concat()).status.success());
    let (a, b) = common::dexterous_pair(&dexspace::dexterity::mapfile::load(&map).unwrap());
    let start = format!("{},{},{}", a[0], a[1], a[2]);
    let goal = format!("{},{},{}", b[0], b[1], b[2]);
    let plot = dir.path().join("joints.png");
    let args = [
        "follow",
        "--map",
        s(&map),
        "--start",
        &start,
        "--goal",
        &goal,
        "--tolerant",
    ];
    let json = common::json_of(&[&args[..], &["--plot", s(&plot), "--json"]].concat());
    assert_eq!(json["followed"], true, "{json}");
    let t = &json["tolerant"];
    assert_eq!(t["ranges"].as_array().unwrap().len(), 6, "{t}");
    // The default, the random starts and every IK branch at the first pose (the UR5's
    // closed form: at most 8 modulo whole turns, at least the default's own).
    let candidates = t["candidates"].as_u64().unwrap() as usize;
    let random = tolerant::TOLERANT_STARTS + 1;
    assert!((random + 1..=random + 8).contains(&candidates), "{t}");
    let (d, best) = (
        t["default_fraction"]["overall"].as_f64().unwrap(),
        t["tolerant_fraction"]["overall"].as_f64().unwrap(),
    );
    assert!((0.0..=1.0).contains(&d) && d <= best && best <= 1.0, "{t}");
    // One panel per joint of the file: 6 × 260 px and the title.
    let png = std::fs::read(&plot).unwrap();
    let height = u32::from_be_bytes(png[20..24].try_into().unwrap());
    assert!(height > 6 * 260, "{height}");
    let text = common::succeeds(&args);
    assert!(
        text.contains("tolerant lock ranges R_J") && text.contains("tolerant fraction"),
        "{text}"
    );
    tolerance_matches_a_recount(dir.path(), &args);
    // A position-task map has no goal pose: bad input.
    let position = dir.path().join("pos.dexmap");
    let build = common::words("map --robot ur5 --voxel 0.5 --samples 500 --attitudes position --quiet --out");
    assert!(dexspace(&[&build[..], &[s(&position)]].concat()).status.success());
    rejects(
        &[
            "follow",
            "--map",
            s(&position),
            "--start",
            &start,
            "--goal",
            &goal,
            "--tolerant",
        ],
        &["--tolerant", "pose task"],
    );
}
