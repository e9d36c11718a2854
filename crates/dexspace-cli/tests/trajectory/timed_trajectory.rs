//! Full joint vectors and timed trajectories (`follow --max-joint-speed`, `--out traj.json`).
//!
//! Oracles: velocity limits read from the URDF text itself, FK of the healthy robot at the
//! full vector against FK of the locked arm at the free one, lock values from the command
//! line, and finite differences of the written positions over the written times.

use crate::common;

use common::{dexterous_pair, exits, rejects_leaving, s, temp_dir};
use dexspace::dexterity::mapfile;
use dexspace::fault::{LockedJoint, lock};
use dexspace::kinematics::tool_pose;
use dexspace::math::{Real, rotation_distance};
use dexspace::model::{ConfigurationError, LOCK_VALUE_TOLERANCE, Model, builtin};
use dexspace::trajectory::{JointRateLimits, timing};
use rand::{Rng, SeedableRng};
use serde_json::Value;
use std::path::Path;

#[test]
fn urdf_velocity_limits_reach_the_model() {
    // robots/abb_irb120.urdf: <limit … velocity="4.36332"/> on joints 1-3, 5.58505 on 4-5,
    // 7.33038 on 6 (rad/s), as written in the file.
    let text = std::fs::read_to_string("robots/abb_irb120.urdf").unwrap();
    let from_text: Vec<Real> = text
        .match_indices("velocity=\"")
        .map(|(i, m)| {
            let rest = &text[i + m.len()..];
            rest[..rest.find('"').unwrap()].parse().unwrap()
        })
        .collect();
    assert_eq!(from_text, [4.36332, 4.36332, 4.36332, 5.58505, 5.58505, 7.33038]);
    let model = Model::load("robots/abb_irb120.urdf").unwrap();
    let parsed: Vec<Real> = model.joints().iter().map(|j| j.max_velocity.unwrap()).collect();
    assert_eq!(parsed, from_text);
    // The limits follow, unless the command line sets one value for every joint.
    let limits = JointRateLimits::of_model(&model, None, None);
    assert_eq!(limits.velocity, from_text);
    assert_eq!(limits.acceleration, vec![timing::DEFAULT_MAX_JOINT_ACCELERATION; 6]);
    assert_eq!(
        JointRateLimits::of_model(&model, Some(0.5), None).velocity,
        vec![0.5; 6]
    );
    // A DH robot file has no velocity limits: the documented default.
    let paper = builtin::paper_7r();
    assert!(paper.joints().iter().all(|j| j.max_velocity.is_none()));
    let limits = JointRateLimits::of_model(&paper, None, Some(2.0));
    assert_eq!(limits.velocity, vec![timing::DEFAULT_MAX_JOINT_SPEED; 7]);
    assert_eq!(limits.acceleration, vec![2.0; 7]);
}

/// A TOML arm with rate limits on its revolute joint (deg/s, deg/s²) and its prismatic
/// joint (m/s), as written; joint 3 gives none.
const RATED_TOML: &str = r#"
name = "rated"
convention = "modified-dh"
[[joints]]
a = 0.0
alpha = 0.0
d = 0.5
theta = 0.0
max_velocity = 90
max_acceleration = 270
[[joints]]
type = "prismatic"
a = 0.3
alpha = 90
d = 0.0
theta = 0.0
limits = [0, 0.8]
max_velocity = 0.25
[[joints]]
a = 0.0
alpha = -90
d = 0.2
theta = 0.0
"#;

#[test]
fn toml_rate_limits_reach_the_model_in_si_units() {
    let model = dexspace::model::file::parse_toml(RATED_TOML, "rated.toml").unwrap();
    let speeds: Vec<Option<Real>> = model.joints().iter().map(|j| j.max_velocity).collect();
    assert_eq!(speeds, [Some(std::f64::consts::FRAC_PI_2), Some(0.25), None]);
    let accels: Vec<Option<Real>> = model.joints().iter().map(|j| j.max_acceleration).collect();
    assert_eq!(accels, [Some(1.5 * std::f64::consts::PI), None, None]);
    let limits = JointRateLimits::of_model(&model, None, None);
    assert_eq!(
        limits.velocity,
        [std::f64::consts::FRAC_PI_2, 0.25, timing::DEFAULT_MAX_JOINT_SPEED]
    );
    // A bad value is one line naming the joint's field and the value as written.
    let d = temp_dir();
    for (from, to) in [
        ("max_velocity = 0.25", "max_velocity = -3"),
        ("max_acceleration = 270", "max_acceleration = nan"),
    ] {
        let path = d.path().join("bad.toml");
        std::fs::write(&path, RATED_TOML.replace(from, to)).unwrap();
        let field = if from.starts_with("max_velocity") {
            "joints[2].max_velocity"
        } else {
            "joints[1].max_acceleration"
        };
        let value = if to.ends_with("nan") { "NaN" } else { "-3" };
        common::rejects(
            &["robot", "--robot", s(&path)],
            &[field, value, "must be finite and > 0"],
        );
    }
}

#[test]
fn full_vector_fk_equals_free_vector_fk_and_maps_back() {
    let ur5 = Model::load("ur5").unwrap();
    // Joints 2 and 5 (0-based 1 and 4) locked at values given here.
    let (v2, v5) = (-0.7, 1.1);
    let locked = lock(
        &ur5,
        &[
            LockedJoint::new(&ur5, 4, v5).unwrap(),
            LockedJoint::new(&ur5, 1, v2).unwrap(),
        ],
    )
    .unwrap();
    let names: Vec<String> = locked.source_joints().iter().map(|j| j.name.clone()).collect();
    let file_names: Vec<String> = ur5.joints().iter().map(|j| j.name.clone()).collect();
    assert_eq!(names, file_names);
    let flags: Vec<bool> = locked.source_joints().iter().map(|j| j.locked).collect();
    assert_eq!(flags, [false, true, false, false, true, false]);
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
    for _ in 0..50 {
        let free: Vec<Real> = (0..4).map(|_| rng.random_range(-3.0..3.0)).collect();
        let full = locked.full_configuration(&free);
        assert_eq!(full, [free[0], v2, free[1], free[2], v5, free[3]]);
        let (a, b) = (tool_pose(&ur5, &full), tool_pose(&locked, &free));
        assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
        assert!(rotation_distance(&a.rotation, &b.rotation) < 1e-12);
        assert_eq!(locked.free_configuration(&full, LOCK_VALUE_TOLERANCE).unwrap(), free);
    }
    let mut off = locked.full_configuration(&[0.0; 4]);
    off[4] += 1e-3;
    let err = locked.free_configuration(&off, LOCK_VALUE_TOLERANCE).unwrap_err();
    assert!(matches!(err, ConfigurationError::Locked { number: 5, .. }), "{err}");
    assert!(err.to_string().contains("joint 5 `"), "{err}");
    let err = locked.free_configuration(&[0.0; 4], LOCK_VALUE_TOLERANCE).unwrap_err();
    assert!(
        matches!(err, ConfigurationError::FullLength { source_dof: 6, got: 4 }),
        "{err}"
    );
}

/// Finite-difference speed and acceleration of every joint of a ROS `JointTrajectory`
/// JSON, as ratios of `vmax`, `amax` (rad/s, rad/s²): the largest of each.
fn worst_ratios(message: &Value, vmax: Real, amax: Real) -> (Real, Real) {
    let points = message["points"].as_array().unwrap();
    let time = |p: &Value| {
        let t = &p["time_from_start"];
        t["sec"].as_f64().unwrap() + t["nanosec"].as_f64().unwrap() * 1e-9
    };
    let q = |p: &Value| -> Vec<Real> {
        p["positions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let t: Vec<Real> = points.iter().map(time).collect();
    let q: Vec<Vec<Real>> = points.iter().map(q).collect();
    assert_eq!(t[0], 0.0);
    let n = q[0].len();
    // Segment velocities, with the arm at rest before the first and after the last sample.
    let mut v: Vec<Vec<Real>> = vec![vec![0.0; n]];
    for k in 0..q.len() - 1 {
        let dt = t[k + 1] - t[k];
        assert!(dt > 0.0, "times must increase");
        v.push((0..n).map(|j| (q[k + 1][j] - q[k][j]) / dt).collect());
    }
    v.push(vec![0.0; n]);
    let (mut worst_v, mut worst_a) = (0.0f64, 0.0f64);
    for k in 0..q.len() {
        // Node k sits between segment k-1 (v[k]) and segment k (v[k+1]).
        let before = if k > 0 { t[k] - t[k - 1] } else { 0.0 };
        let after = if k + 1 < q.len() { t[k + 1] - t[k] } else { 0.0 };
        // At the ends the whole first (last) segment ramps from (to) rest.
        let h = if k == 0 || k + 1 == q.len() {
            before + after
        } else {
            (before + after) / 2.0
        };
        for (after_v, before_v) in v[k + 1].iter().zip(&v[k]) {
            worst_v = worst_v.max(after_v.abs() / vmax);
            worst_a = worst_a.max((after_v - before_v).abs() / h / amax);
        }
    }
    (worst_v, worst_a)
}

/// A timed trajectory of paper-7r with joint 6 locked at 149° (the small j6 map's lock):
/// the seven joints named, more than ten points of seven positions and velocities,
/// and joint 6 fixed at its lock with zero velocity at every point.
fn check_points_of_paper_7r_with_j6_locked(trajectory: &Value) {
    let names: Vec<&str> = trajectory["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(names, ["j1", "j2", "j3", "j4", "j5", "j6", "j7"]);
    let points = trajectory["points"].as_array().unwrap();
    assert!(points.len() > 10);
    for p in points {
        assert_eq!(p["positions"].as_array().unwrap().len(), 7);
        assert_eq!(p["velocities"].as_array().unwrap().len(), 7);
        assert!(p["time_from_start"]["nanosec"].as_u64().unwrap() < 1_000_000_000);
        // The locked joint stays at the command line's 149° and does not move.
        assert!((p["positions"][5].as_f64().unwrap() - 149f64.to_radians()).abs() < 1e-12);
        assert_eq!(p["velocities"][5], 0.0);
    }
}

#[test]
fn follow_writes_a_timed_ros_trajectory_within_the_limits() {
    let dir = temp_dir();
    let map = dir.path().join("j6.dexmap");
    let m = map.to_str().unwrap();
    common::build_small_j6_map(&map, &[]);
    let (a, b) = dexterous_pair(&mapfile::load(&map).unwrap());
    let (start, goal) = (
        format!("{},{},{}", a[0], a[1], a[2]),
        format!("{},{},{}", b[0], b[1], b[2]),
    );
    let follow = ["follow", "--map", m, "--start", &start, "--goal", &goal];
    let run = |out: &Path, extra: &[&str]| -> Value {
        let mut args = [&follow[..], &["--json", "--out", s(out)]].concat();
        args.extend(extra);
        let summary: Value = serde_json::from_str(&exits(&args, 0)).unwrap();
        assert_eq!(summary["followed"], true);
        serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
    };
    // Defaults: paper-7r's robot file has no velocity limits, so 60°/s and 180°/s².
    let default = run(&dir.path().join("traj.json"), &[]);
    check_points_of_paper_7r_with_j6_locked(&default);
    // Finite differences within the limits (1e-6 slack for the nanosecond rounding), and the
    // profile is not padded: some joint uses at least half a limit.
    let (v, a) = worst_ratios(&default, 60f64.to_radians(), 180f64.to_radians());
    assert!(
        v <= 1.0 + 1e-6 && a <= 1.0 + 1e-6,
        "speed {v}, acceleration {a} of the limits"
    );
    assert!(v.max(a) >= 0.5, "speed {v}, acceleration {a} of the limits");
    // Slower limits from the command line: they hold, and the motion takes longer.
    let slow = run(
        &dir.path().join("slow.json"),
        &["--max-joint-speed", "20", "--max-joint-accel", "40"],
    );
    let (v, a) = worst_ratios(&slow, 20f64.to_radians(), 40f64.to_radians());
    assert!(
        v <= 1.0 + 1e-6 && a <= 1.0 + 1e-6,
        "speed {v}, acceleration {a} of the limits"
    );
    let end = |m: &Value| {
        let t = &m["points"].as_array().unwrap().last().unwrap()["time_from_start"];
        t["sec"].as_f64().unwrap() + t["nanosec"].as_f64().unwrap() * 1e-9
    };
    assert!(
        end(&slow) > 2.0 * end(&default),
        "{} s vs {} s",
        end(&slow),
        end(&default)
    );
    // The same positions as the CSV's joint columns (degrees there).
    let csv = dir.path().join("traj.csv");
    let summary = exits(&[&follow[..], &["--out", s(&csv)]].concat(), 0);
    assert!(summary.contains("timed:"), "{summary}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let row: Vec<Real> = text
        .lines()
        .nth(2)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    for (j, q) in default["points"][1]["positions"].as_array().unwrap().iter().enumerate() {
        assert!((row[8 + j].to_radians() - q.as_f64().unwrap()).abs() < 1e-9);
    }
    // Bad limits and an unknown output type: one line, exit 2, nothing written.
    let bad = dir.path().join("bad.json");
    for (flag, value) in [
        ("--max-joint-speed", "0"),
        ("--max-joint-accel", "-3"),
        ("--max-joint-speed", "inf"),
    ] {
        let args = [&follow[..], &["--out", s(&bad), flag, value]].concat();
        rejects_leaving(&args, &[flag, value], &[&bad]);
    }
    let txt = dir.path().join("traj.txt");
    let args = [&follow[..], &["--out", s(&txt)]].concat();
    rejects_leaving(&args, &["traj.txt", ".json"], &[&txt]);
}
