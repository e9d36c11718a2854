//! `tolerance` in the library (issue 22, item 2): every joint failing at each instant of
//! a healthy trajectory, decided as `recover` decides it. The trajectory is made here, a
//! straight line in joint space between two configurations (no follower involved); the
//! goal, the path fractions and the healthy remainders come from the reference FK; each
//! recoverable cell's recovery is checked sample by sample by the reference FK, and the
//! goal-outside-workspace cells against IK with many restarts on the locked chain.

use crate::common;

use common::{deg, locked};
use dexspace::dexterity::NoProgress;
use dexspace::ik::{IkOptions, IkSolver, TaskMask};
use dexspace::kinematics::tool_pose_reference;
use dexspace::math::{Pose, Real, Rotation3, Vector3};
use dexspace::model::{Model, builtin};
use dexspace::recover::{self, Failure, Tolerance, ToleranceRequest, TrajectoryTable};
use dexspace::trajectory::DEFAULT_MAX_JOINT_JUMP;
use std::path::Path;

/// The paper arm's `initial` configuration (deg).
const FROM_DEG: [Real; 7] = [0.0, 90.0, 0.0, 0.0, 0.0, 90.0, 0.0];
/// A configuration away from the singularities (deg).
const TO_DEG: [Real; 7] = [20.0, 60.0, 30.0, -40.0, 50.0, 120.0, 10.0];
/// Rows of the test trajectory.
const ROWS: usize = 41;
/// Every how many rows an instant is taken: rows 0, 10, 20, 30, 40.
const EVERY: usize = 10;
/// The goal tolerances of the issue (m, rad).
const GOAL_TOLERANCE: Real = 1e-6;

/// The rows (deg) of the straight joint-space line from `FROM_DEG` to `TO_DEG`.
fn line_rows() -> Vec<Vec<Real>> {
    (0..ROWS)
        .map(|i| {
            let t = i as Real / (ROWS - 1) as Real;
            FROM_DEG.iter().zip(&TO_DEG).map(|(a, b)| a + t * (b - a)).collect()
        })
        .collect()
}

/// The rows as a CSV with the joint columns only, in an order of its own and with an
/// extra column, as a hand-made table may be.
fn line_csv() -> String {
    let mut text = String::from("note,j7,j6,j5,j4,j3,j2,j1\n");
    for row in line_rows() {
        let cells: Vec<String> = row.iter().rev().map(|v| format!("{v}")).collect();
        text += &format!("x,{}\n", cells.join(","));
    }
    text
}

fn table(arm: &Model) -> TrajectoryTable {
    TrajectoryTable::parse(&line_csv(), Path::new("line.csv"), arm).expect("the table parses")
}

fn scan(arm: &Model, request: &ToleranceRequest) -> Tolerance {
    recover::tolerance(arm, &table(arm), Path::new("line.csv"), request, &NoProgress).expect("valid input")
}

fn every_10() -> ToleranceRequest {
    ToleranceRequest {
        every: Some(EVERY),
        ..ToleranceRequest::default()
    }
}

/// `‖R₁ − R₂‖_F = 2√2·sin(θ/2)`: the angle (rad) between two attitudes.
fn angle(a: &Rotation3<Real>, b: &Rotation3<Real>) -> Real {
    2.0 * ((a.matrix() - b.matrix()).norm() / 8f64.sqrt()).min(1.0).asin()
}

/// The tool's arc length (m) at each row, by the reference FK.
fn reference_arc(arm: &Model) -> Vec<Real> {
    let points: Vec<Vector3<Real>> = line_rows()
        .iter()
        .map(|r| tool_pose_reference(arm, &deg(r)).translation.vector)
        .collect();
    let mut arc = vec![0.0];
    for w in points.windows(2) {
        arc.push(arc.last().unwrap() + (w[1] - w[0]).norm());
    }
    arc
}

/// The recovery's samples as full configurations, checked by the reference FK: the
/// first is `q`, joint `joint` holds its value, steps stay within the jump limit, the
/// last is at `goal` within the tolerances.
fn check_samples(
    arm: &Model,
    failed: &Model,
    samples: &[dexspace::trajectory::TrajectorySample],
    q: &[Real],
    joint: usize,
    goal: &Pose,
) -> Vec<Vec<Real>> {
    let full: Vec<Vec<Real>> = samples.iter().map(|s| failed.full_configuration(&s.q)).collect();
    assert_eq!(full[0], q, "the first sample is q(t)");
    assert!(full.iter().all(|f| f[joint] == q[joint]), "the locked joint holds");
    for w in full.windows(2) {
        assert!(
            w[0].iter()
                .zip(&w[1])
                .all(|(a, b)| (a - b).abs() <= DEFAULT_MAX_JOINT_JUMP)
        );
    }
    let end = tool_pose_reference(arm, full.last().unwrap());
    assert!((end.translation.vector - goal.translation.vector).norm() <= GOAL_TOLERANCE);
    assert!(angle(&end.rotation, &goal.rotation) <= GOAL_TOLERANCE);
    full
}

#[test]
fn every_cell_is_what_recover_decides_and_each_recovery_checks_by_reference_fk() {
    let arm = builtin::paper_7r();
    let (request, table) = (every_10(), table(&arm));
    let task = request.task(&arm, &table, Path::new("line.csv")).unwrap();
    let tolerance = task.run(&NoProgress).unwrap();
    let rows = line_rows();
    // The default goal is the last row's pose, by the reference FK.
    let goal = tool_pose_reference(&arm, &deg(rows.last().unwrap()));
    assert!((Vector3::from(task.goal.0) - goal.translation.vector).norm() < 1e-12);
    assert!(angle(&task.goal.1, &goal.rotation) < 1e-12);
    let (goal_point, goal_attitude) = task.goal;
    let arc = reference_arc(&arm);
    let total = *arc.last().unwrap();
    assert_eq!(tolerance.cells.len(), 7 * 5, "7 joints × rows 0, 10, 20, 30, 40");
    let mut recovered = 0;
    for (n, cell) in tolerance.cells.iter().enumerate() {
        // Joint-major order: joint 1 at every instant, then joint 2, …
        assert_eq!((cell.joint, cell.sample), (n / 5 + 1, (n % 5) * EVERY));
        let q = deg(&rows[cell.sample]);
        assert!((cell.lock_value - q[cell.joint - 1]).abs() < 1e-12);
        assert!((cell.s - arc[cell.sample] / total).abs() < 1e-9, "{cell:?}");
        let failure = Failure {
            q: q.clone(),
            joint: cell.joint - 1,
            goal: goal_point,
            goal_attitude: Some(goal_attitude),
        };
        let recovery = recover::recover(&arm, &failure, &ToleranceRequest::default().recover).unwrap();
        assert_eq!(recovery.recovered(), cell.recoverable, "{cell:?}");
        let Ok(found) = &recovery.outcome else {
            assert_eq!(cell.reason, recovery.outcome.as_ref().err().map(|no| no.kind()));
            continue;
        };
        recovered += 1;
        let full = check_samples(&arm, &recovery.failed, &found.follow.samples, &q, cell.joint - 1, &goal);
        // The recovered length is the tool path's, by the reference FK of the samples.
        let length: Real = full
            .windows(2)
            .map(|w| {
                (tool_pose_reference(&arm, &w[1]).translation.vector
                    - tool_pose_reference(&arm, &w[0]).translation.vector)
                    .norm()
            })
            .sum();
        assert!((cell.length.unwrap() - length).abs() < 1e-6, "{cell:?}: {length}");
        let extra = length - (total - arc[cell.sample]);
        assert!((cell.extra.unwrap() - extra).abs() < 1e-6, "{cell:?}: {extra}");
        assert!(cell.min_dexterity.is_some_and(|d| (0.0..=1.0).contains(&d)));
    }
    assert!(recovered >= 10, "{recovered} recoverable cells");
    // The last instant stands at the goal: nothing to recover, whichever joint fails.
    for cell in tolerance.cells.iter().filter(|c| c.sample == ROWS - 1) {
        assert!(cell.recoverable, "{cell:?}");
        assert!(cell.length.unwrap() < 1e-9 && cell.extra.unwrap().abs() < 1e-9);
    }
    let s = &tolerance.summary;
    assert_eq!(s.survived, recovered);
    assert!((s.surviving_fraction - recovered as Real / 35.0).abs() < 1e-12);
    assert!((s.length - total).abs() < 1e-9);
}

/// IK of the locked chain from `restarts` random starts: the pose, or its position only.
fn reachable(failed: &Model, goal: &Pose, mask: TaskMask, restarts: usize) -> bool {
    let options = IkOptions {
        random_restarts: restarts,
        mask,
        ..IkOptions::default()
    };
    IkSolver::new(failed)
        .solve_seeded(goal, &[], &options, 11)
        .unwrap()
        .converged
}

#[test]
fn unrecoverable_cells_agree_with_ik_of_many_restarts_on_the_locked_chain() {
    let arm = builtin::paper_7r();
    // Joint 4 (the elbow) fixes the shoulder-to-wrist distance: the paper's goal
    // (0, −3, 1) is out of reach with the elbow locked at 0 (as `recover` finds it from
    // `initial`, the line's first row).
    let request = ToleranceRequest {
        joints: Some(vec!["4".to_string(), "j6".to_string()]),
        goal: Some([0.0, -3.0, 1.0]),
        ..every_10()
    };
    let tolerance = scan(&arm, &request);
    let rows = line_rows();
    let goal = Pose::from_parts(Vector3::new(0.0, -3.0, 1.0).into(), Rotation3::identity());
    let outside: Vec<_> = tolerance
        .cells
        .iter()
        .filter(|c| c.reason == Some("goal-outside-workspace"))
        .collect();
    assert!(!outside.is_empty(), "{:?}", tolerance.cells);
    for cell in &outside {
        assert_eq!(cell.joint, 4);
        let failed = locked(&arm, cell.joint - 1, rows[cell.sample][cell.joint - 1]);
        assert!(!reachable(&failed, &goal, TaskMask::Position, 1000), "{cell:?}");
    }
    let s = &tolerance.summary;
    assert_eq!(s.joints.iter().map(|j| j.joint).collect::<Vec<_>>(), [4, 6]);
    assert!(s.worst_unrecoverable.iter().all(|c| !c.recoverable));
    assert!(s.worst_unrecoverable.windows(2).all(|w| w[0].sample <= w[1].sample));
    let extras: Vec<Real> = s.largest_extra.iter().map(|c| c.extra.unwrap()).collect();
    assert!(extras.windows(2).all(|w| w[0] >= w[1]), "{extras:?}");
}

#[test]
fn the_cells_do_not_depend_on_the_number_of_threads() {
    let arm = builtin::paper_7r();
    let request = ToleranceRequest {
        joints: Some(vec!["3".to_string(), "7".to_string()]),
        every: Some(20),
        ..ToleranceRequest::default()
    };
    let one = common::in_pool(1, || scan(&arm, &request));
    let two = common::in_pool(2, || scan(&arm, &request));
    assert_eq!(one, two);
}

#[test]
fn the_default_instants_are_at_most_100_evenly_spread_with_both_ends() {
    let arm = builtin::paper_7r();
    // 250 rows of the initial configuration.
    let mut text = String::from("j1,j2,j3,j4,j5,j6,j7\n");
    text += &"0,90,0,0,0,90,0\n".repeat(250);
    let table = TrajectoryTable::parse(&text, Path::new("still.csv"), &arm).unwrap();
    let request = ToleranceRequest::default();
    let task = request.task(&arm, &table, Path::new("still.csv")).unwrap();
    let t = &task.instants;
    assert_eq!(t.len(), 100);
    assert_eq!((t[0], t[99]), (0, 249));
    // 249 rows over 99 gaps: each gap 2 or 3 rows (249/99 ≈ 2.52).
    assert!(t.windows(2).all(|w| (2..=3).contains(&(w[1] - w[0]))), "{t:?}");
    assert_eq!(task.joints, (0..7).collect::<Vec<_>>());
    // A short table: every row. --every: rows 0, N, 2N, … and the last.
    let short = TrajectoryTable::parse(&line_csv(), Path::new("line.csv"), &arm).unwrap();
    let all = request.task(&arm, &short, Path::new("line.csv")).unwrap();
    assert_eq!(all.instants, (0..ROWS).collect::<Vec<_>>());
    let every = ToleranceRequest {
        every: Some(15),
        ..ToleranceRequest::default()
    };
    let task = every.task(&arm, &short, Path::new("line.csv")).unwrap();
    assert_eq!(task.instants, [0, 15, 30, 40]);
    assert_eq!(task.recoveries(), 28);
    assert!(task.estimate().peak_bytes > 0);
}

#[test]
fn bad_requests_name_the_field() {
    let arm = builtin::paper_7r();
    let table = table(&arm);
    let error = |request: ToleranceRequest| {
        request
            .task(&arm, &table, Path::new("line.csv"))
            .err()
            .map(|e| e.to_string())
            .expect("refused")
    };
    let e = error(ToleranceRequest {
        every: Some(0),
        ..ToleranceRequest::default()
    });
    assert!(e.contains("--every 0"), "{e}");
    let e = error(ToleranceRequest {
        joints: Some(vec!["j9".to_string()]),
        ..ToleranceRequest::default()
    });
    assert!(e.contains("--joints j9"), "{e}");
    let empty = TrajectoryTable::parse("j1,j2,j3,j4,j5,j6,j7\n", Path::new("empty.csv"), &arm).unwrap();
    let e = ToleranceRequest::default()
        .task(&arm, &empty, Path::new("empty.csv"))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("empty.csv") && e.contains("no data rows"), "{e}");
    let outside = TrajectoryTable::parse("j1,j2,j3,j4,j5,j6,j7\n0,90,0,0,0,190,0\n", Path::new("o.csv"), &arm).unwrap();
    let e = ToleranceRequest::default()
        .task(&arm, &outside, Path::new("o.csv"))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("row 0") && e.contains("j6"), "{e}");
}

#[test]
fn trajectory_tables_are_bounded_in_rows_and_columns() {
    let arm = builtin::paper_7r();
    let path = Path::new("big.csv");
    let mut wide = "j1,j2,j3,j4,j5,j6,j7".to_string();
    wide += &",c".repeat(recover::MAX_TABLE_COLUMNS);
    let e = TrajectoryTable::parse(&wide, path, &arm).unwrap_err().to_string();
    assert!(e.contains("big.csv") && e.contains("columns"), "{e}");
    let mut long = "j1,j2,j3,j4,j5,j6,j7\n".to_string();
    long += &"0,90,0,0,0,90,0\n".repeat(recover::MAX_TABLE_ROWS + 1);
    let e = TrajectoryTable::parse(&long, path, &arm).unwrap_err().to_string();
    assert!(e.contains("big.csv") && e.contains("rows"), "{e}");
    let just = TrajectoryTable::parse(&long[..long.len() - 16], path, &arm).unwrap();
    assert_eq!(just.rows.len(), recover::MAX_TABLE_ROWS);
}
