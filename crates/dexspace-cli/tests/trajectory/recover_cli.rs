//! `dexspace recover` on the command line: its outputs (the trajectory table read back
//! and checked by the reference FK, the ROS JSON), a "no" answer (exit 1, nothing
//! written), `--from` a table `follow` wrote, and bad input (one line, exit 2, nothing
//! written).

use crate::common;

use common::{args_of, deg, exits, json_of, rejects_leaving, s, succeeds, temp_dir, write_file};
use dexspace::kinematics::tool_pose_reference;
use dexspace::math::Real;
use dexspace::model::builtin;
use std::path::Path;

/// The paper's failure from the `initial` configuration, to the paper's goal.
const RECOVER: &str = "recover --robot paper-7r --q 0,90,0,0,0,90,0 --fail 6 --goal 0,-3,1";

/// The rows of a CSV file: the header's names, then the numbers.
fn read_table(path: &Path) -> (Vec<String>, Vec<Vec<Real>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(str::to_string).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn recover_writes_a_table_that_starts_at_q_and_ends_at_the_goal() {
    let dir = temp_dir();
    let out = dir.path().join("recovered.csv");
    let text = succeeds(&args_of(RECOVER, &["--out", s(&out)]));
    assert!(text.contains("locked at 90°") && text.contains("recovered:"), "{text}");
    let (header, rows) = read_table(&out);
    assert_eq!(
        header,
        [
            "s",
            "t",
            "x",
            "y",
            "z",
            "alpha",
            "beta",
            "gamma",
            "j1",
            "j2",
            "j3",
            "j4",
            "j5",
            "j6 (locked)",
            "j7"
        ]
    );
    let arm = builtin::paper_7r();
    assert_eq!(
        &rows[0][8..],
        &[0.0, 90.0, 0.0, 0.0, 0.0, 90.0, 0.0],
        "the first row is q"
    );
    for row in &rows {
        assert_eq!(row[13], 90.0, "joint 6 holds 90°");
        // The table's position is where the reference FK puts the tool at its joints.
        let tool = tool_pose_reference(&arm, &deg(&row[8..]));
        let p = tool.translation.vector;
        let err = ((p.x - row[2]).powi(2) + (p.y - row[3]).powi(2) + (p.z - row[4]).powi(2)).sqrt();
        assert!(err < 1e-8, "row at s = {}: {err} m", row[0]);
    }
    let last = rows.last().unwrap();
    let end = tool_pose_reference(&arm, &deg(&last[8..])).translation.vector;
    assert!((end - nalgebra::Vector3::new(0.0, -3.0, 1.0)).norm() <= 1e-6);
    assert!(rows.windows(2).all(|w| w[1][1] > w[0][1]), "times increase");
}

#[test]
fn recover_json_and_the_ros_trajectory() {
    let dir = temp_dir();
    let out = dir.path().join("recovered.json");
    let summary = json_of(&args_of(RECOVER, &["--out", s(&out), "--json"]));
    assert_eq!(summary["recovered"], true);
    assert_eq!(summary["failed_joint"]["joint"], 6);
    assert_eq!(summary["plan"]["auto_k"], true);
    assert!(summary["cubes_decided"].as_u64().unwrap() > 0);
    let ros: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let first = &ros["points"][0]["positions"];
    let want = deg(&[0.0, 90.0, 0.0, 0.0, 0.0, 90.0, 0.0]);
    for (got, want) in first.as_array().unwrap().iter().zip(&want) {
        assert!((got.as_f64().unwrap() - want).abs() < 1e-12);
    }
}

#[test]
fn an_unrecoverable_failure_exits_1_with_its_reason_and_writes_nothing() {
    let dir = temp_dir();
    let out = dir.path().join("never.csv");
    let line = "recover --q 0,90,0,0,0,90,0 --fail 4 --goal 0,-3,1";
    let text = exits(&args_of(line, &["--out", s(&out)]), 1);
    assert!(text.contains("outside the degraded workspace"), "{text}");
    assert!(!out.exists());
    let json = common::dexspace(&args_of(line, &["--json"]));
    let value: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(value["reason"], "goal-outside-workspace");
}

#[test]
fn recover_reads_the_configuration_from_a_row_of_a_follow_table() {
    let dir = temp_dir();
    // A table with the paper arm's joint columns, as `follow --out` writes them, row 1
    // holding the `initial` configuration.
    let table = write_file(
        dir.path(),
        "healthy.csv",
        "s,t,x,y,z,alpha,beta,gamma,j1,j2,j3,j4,j5,j6,j7\n\
         0,0,0,0,0,0,0,0,10,80,0,0,0,90,0\n\
         0.01,0.1,0,0,0,0,0,0,0,90,0,0,0,90,0\n",
    );
    let out = dir.path().join("from_row.csv");
    succeeds(&args_of(
        "recover --fail 6 --goal 0,-3,1 --row 1",
        &["--from", &table, "--out", s(&out)],
    ));
    let (_, rows) = read_table(&out);
    assert_eq!(&rows[0][8..], &[0.0, 90.0, 0.0, 0.0, 0.0, 90.0, 0.0]);
    // The table is an input: --out may not replace it.
    let before = std::fs::read(&table).unwrap();
    let args = args_of(
        "recover --fail 6 --goal 0,-3,1 --row 1",
        &["--from", &table, "--out", &table],
    );
    let out = common::dexspace(&args);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read(&table).unwrap(), before);
}

#[test]
fn bad_input_is_one_line_naming_the_flag_and_writes_nothing() {
    let dir = temp_dir();
    let out = dir.path().join("bad.csv");
    let o = s(&out);
    let rejects = |line: &str, needles: &[&str]| rejects_leaving(&args_of(line, &["--out", o]), needles, &[&out]);
    rejects(
        "recover --q 0,90,0,0,0,90 --fail 6 --goal 0,-3,1",
        &["--q", "expected 7"],
    );
    rejects(
        "recover --q 0,90,0,0,0,190,0 --fail 6 --goal 0,-3,1",
        &["--q", "j6", "limits"],
    );
    rejects(
        "recover --lock 6=90 --q 0,90,0,0,0,90,0 --fail 6 --goal 0,-3,1",
        &["--fail", "already locked"],
    );
    rejects("recover --q 0,90,0,0,0,90,0 --fail j9 --goal 0,-3,1", &["--fail", "j9"]);
    rejects("recover --q 0,90,0,0,0,90,0 --fail 6 --goal 0,-3", &["--goal"]);
    rejects(
        "recover --q 0,90,0,0,0,90,0 --fail 6 --goal 0,-3,1 --attitudes position",
        &["--attitudes", "pose task"],
    );
    let no_joints = write_file(dir.path(), "plan.csv", "x,y,z,D\n0,6,-3,0.5\n");
    rejects_leaving(
        &args_of(
            "recover --fail 6 --goal 0,-3,1 --row 0",
            &["--from", &no_joints, "--out", o],
        ),
        &["--from", "plan.csv", "no column for joint"],
        &[&out],
    );
    let table = write_file(dir.path(), "one_row.csv", "s,j1,j2,j3,j4,j5,j6,j7\n0,0,90,0,0,0,90,0\n");
    rejects_leaving(
        &args_of(
            "recover --fail 6 --goal 0,-3,1 --row 3",
            &["--from", &table, "--out", o],
        ),
        &["--from", "row 3", "1 data rows"],
        &[&out],
    );
}
