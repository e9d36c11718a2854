//! `follow` with the analytic solver (issue 11, item 4): every IK solution at each
//! sample, the one nearest the previous sample kept. Checked against the numeric
//! tracker (warm-started LM, a second implementation) on the same branch, against the
//! reference FK, and for the start branches it tries.

use crate::common;

use common::{dexspace, rejects, s, temp_dir};
use dexspace::ik::IkMethod;
use dexspace::ik::analytic::{AnalyticIk, SolutionSet};
use dexspace::kinematics::tool_pose_reference;
use dexspace::math::{Real, Vector3, wrap_angle};
use dexspace::model::{Model, builtin};
use dexspace::trajectory::{AttitudePolicy, FollowOptions, FollowResult, follow};
use std::path::Path;

/// A generic UR5 configuration (rad): away from the wrist (θ5 = 0), elbow (θ3 = 0)
/// and shoulder singularities.
const UR5_Q0: [Real; 6] = [0.4, -1.2, 1.4, -1.6, -1.5, 0.3];

fn follow_line(model: &Model, q0: &[Real], offset: Vector3<Real>, method: IkMethod) -> FollowResult {
    let start = tool_pose_reference(model, q0);
    let a = start.translation.vector;
    let b = a + offset;
    let options = FollowOptions {
        initial_q: Some(q0.to_vec()),
        method,
        ..FollowOptions::default()
    };
    follow(
        model,
        &[[a.x, a.y, a.z], [b.x, b.y, b.z]],
        AttitudePolicy::Fixed(start.rotation),
        &options,
    )
    .unwrap()
}

#[test]
fn the_analytic_tracker_agrees_with_the_numeric_one_on_the_same_branch() {
    let ur5 = builtin::ur5();
    let offset = Vector3::new(0.05, 0.15, -0.1);
    let exact = follow_line(&ur5, &UR5_Q0, offset, IkMethod::Auto);
    let lm = follow_line(&ur5, &UR5_Q0, offset, IkMethod::Numeric);
    assert_eq!(exact.solver, IkMethod::Analytic, "auto takes the UR5's closed form");
    assert_eq!(lm.solver, IkMethod::Numeric);
    assert!(
        exact.followed() && lm.followed(),
        "{:?} {:?}",
        exact.outcome,
        lm.outcome
    );
    assert_eq!(exact.samples.len(), lm.samples.len());
    // The start is q0 itself (the nearest of the start pose's solutions).
    for (x, y) in exact.samples[0].q.iter().zip(&UR5_Q0) {
        assert!((x - y).abs() < 1e-9, "{:?}", exact.samples[0].q);
    }
    for (e, n) in exact.samples.iter().zip(&lm.samples) {
        // Exact IK: the reference FK meets the sample to rounding.
        let tool = tool_pose_reference(&ur5, &e.q);
        assert!((tool.translation.vector - e.position).norm() < 1e-12);
        assert!((tool.rotation.matrix() - e.attitude.matrix()).norm() < 1e-12);
        // The LM tracker (tolerance 1e-9) is on the same branch.
        for (x, y) in e.q.iter().zip(&n.q) {
            assert!(wrap_angle(x - y).abs() < 1e-6, "s = {}: {:?} vs {:?}", e.s, e.q, n.q);
        }
    }
    assert!(exact.max_position_error < 1e-12 && exact.within_limits);
}

#[test]
fn without_a_start_the_tracker_starts_from_the_poses_distinct_branches() {
    let ur5 = builtin::ur5();
    let start = tool_pose_reference(&ur5, &UR5_Q0);
    let ik = AnalyticIk::new(&ur5).unwrap();
    let mut set = SolutionSet::new();
    ik.solve_all(&start, &mut set);
    assert_eq!(set.branches().len(), 8, "a generic UR5 pose has 8 solutions");
    let a = start.translation.vector;
    let options = FollowOptions {
        start_branches: 8,
        ..FollowOptions::default()
    };
    let result = follow(
        &ur5,
        &[[a.x, a.y, a.z], [a.x, a.y + 0.05, a.z]],
        AttitudePolicy::Fixed(start.rotation),
        &options,
    )
    .unwrap();
    assert!(result.followed(), "{:?}", result.outcome);
    // The first branch the solver lists gets through this short segment.
    let first = &result.samples[0].q;
    assert!(
        first
            .iter()
            .zip(&set.branches()[0])
            .all(|(x, y)| wrap_angle(x - y).abs() < 1e-12),
        "{first:?} is not the first branch {:?}",
        set.branches()[0]
    );
}

/// `follow --json --ik IK` between the most dexterous cube of the map at `path` and
/// its best neighbour; "followed" or not (exit 0 or 1), the JSON summary.
fn follow_json(path: &Path, ik: &str) -> serde_json::Value {
    let (a, b) = common::dexterous_pair(&dexspace::dexterity::mapfile::load(path).unwrap());
    let text = |p: [Real; 3]| format!("{},{},{}", p[0], p[1], p[2]);
    let (start, goal) = (text(a), text(b));
    let args = [
        "follow",
        "--map",
        s(path),
        "--start",
        &start,
        "--goal",
        &goal,
        "--ik",
        ik,
        "--json",
    ];
    let out = dexspace(&args);
    assert!(
        out.status.code().is_some_and(|c| c <= 1),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn cli_follow_reports_its_solver_and_refuses_analytic_where_there_is_none() {
    let dir = temp_dir();
    let j6 = dir.path().join("j6.dexmap");
    common::build_small_j6_map(&j6, &[]);
    let auto = follow_json(&j6, "auto");
    assert_eq!(auto["ik"], "analytic");
    assert_eq!(auto["followed"], true);
    assert!(auto["max_position_error"].as_f64().unwrap() < 1e-12);
    assert_eq!(follow_json(&j6, "numeric")["ik"], "numeric");
    // Joint 4 locked: only the 1-D search solves the chain, and `auto` tracks with the
    // (far cheaper per sample) warm-started LM; `--ik analytic` takes the search.
    let j4 = dir.path().join("j4.dexmap");
    let map = common::words("map --lock 4=75 --voxel 2 --samples 20000 --step 120 --quiet --out");
    assert!(dexspace(&[&map[..], &[s(&j4)]].concat()).status.success());
    assert_eq!(follow_json(&j4, "auto")["ik"], "numeric");
    assert_eq!(follow_json(&j4, "analytic")["ik"], "analytic");
    let five = dir.path().join("ur5.dexmap");
    let args = [
        "map",
        "--robot",
        "ur5",
        "--lock",
        "2=10",
        "--voxel",
        "0.5",
        "--samples",
        "500",
        "--step",
        "120",
        "--quiet",
        "--out",
    ];
    assert!(dexspace(&[&args[..], &[s(&five)]].concat()).status.success());
    rejects(
        &[
            "follow",
            "--map",
            s(&five),
            "--start",
            "0.3,0,0.3",
            "--goal",
            "0,0.3,0.3",
            "--ik",
            "analytic",
        ],
        &["--ik analytic", "ur5", "no analytic decomposition"],
    );
}
