//! `dexspace tolerance` on the command line: the cells' CSV read back against the input
//! table, the JSON summary against the CSV, the heat map, the table `follow` writes as
//! input, and bad input (one line, exit 2, nothing written).

use crate::common;

use common::png::{assert_default_figure, read_image};
use common::{args_of, json_of, rejects_leaving, s, succeeds, temp_dir, write_file};
use dexspace::report::UNRECOVERABLE_COLOR;
use std::path::Path;

/// The columns of the cells' CSV, as docs/tolerance.md lists them.
const COLUMNS: &str = "joint,name,sample,s,lock_value,recoverable,reason,length,extra,min_dexterity";

/// A straight joint-space line of 21 rows (deg) from the paper arm's `initial`
/// configuration to (20, 60, 30, −40, 50, 120, 10)°, joint columns only.
fn line_table(dir: &Path) -> (String, Vec<Vec<f64>>) {
    let (from, to) = (
        [0.0, 90.0, 0.0, 0.0, 0.0, 90.0, 0.0],
        [20.0, 60.0, 30.0, -40.0, 50.0, 120.0, 10.0],
    );
    let rows: Vec<Vec<f64>> = (0..21)
        .map(|i| {
            let t = f64::from(i) / 20.0;
            from.iter().zip(&to).map(|(a, b)| a + t * (b - a)).collect::<Vec<f64>>()
        })
        .collect();
    let mut text = String::from("j1,j2,j3,j4,j5,j6,j7\n");
    for r in &rows {
        let cells: Vec<String> = r.iter().map(|v| v.to_string()).collect();
        text += &(cells.join(",") + "\n");
    }
    (write_file(dir, "line.csv", &text), rows)
}

#[test]
fn tolerance_writes_the_cells_the_heat_map_and_a_summary_that_agrees() {
    let dir = temp_dir();
    let (table, rows) = line_table(dir.path());
    let (out, figs) = (dir.path().join("cells.csv"), dir.path().join("figs"));
    let summary = json_of(&args_of(
        "tolerance --robot paper-7r --every 10 --joints 4,j6 --goal 0,-3,1 --json",
        &["--trajectory", &table, "--out", s(&out), "--plot", s(&figs)],
    ));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(COLUMNS));
    let cells: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(cells.len(), 2 * 3, "joints 4 and 6 × rows 0, 10, 20");
    for (n, c) in cells.iter().enumerate() {
        let (joint, sample) = ([4, 6][n / 3], [0, 10, 20][n % 3]);
        assert_eq!(
            (c[0], c[1], c[2]),
            (
                joint.to_string().as_str(),
                format!("j{joint}").as_str(),
                sample.to_string().as_str()
            )
        );
        // The lock value in degrees, the table's own value of the joint at that row.
        let lock: f64 = c[4].parse().unwrap();
        assert!((lock - rows[sample][joint - 1]).abs() < 1e-9, "{c:?}");
        let recoverable = c[5] == "1";
        assert_eq!(
            c[6].is_empty(),
            recoverable,
            "a reason exactly when not recoverable: {c:?}"
        );
        assert_eq!(c[7].is_empty(), !recoverable, "{c:?}");
    }
    // s: 0 at the first row, 1 at the last; the goal given.
    assert_eq!(summary["goal"], serde_json::json!([0.0, -3.0, 1.0]));
    assert_eq!(cells[0][3], "0");
    assert_eq!(cells[2][3], "1");
    let survived = cells.iter().filter(|c| c[5] == "1").count();
    assert_eq!(summary["cells"], 6);
    assert_eq!(summary["survived"], survived);
    let fraction = summary["surviving_fraction"].as_f64().unwrap();
    assert!((fraction - survived as f64 / 6.0).abs() < 1e-12);
    assert_eq!(summary["estimate"]["recoveries"], 6);
    assert_eq!(summary["joints"][0]["joint"], 4);
    let heat_map = figs.join("tolerance.png");
    assert_default_figure(&heat_map);
    // Joint 4 locked at 0 (row 0) cannot reach (0, −3, 1), as `recover` finds from
    // `initial`: red cells.
    assert!(cells.iter().any(|c| c[0] == "4" && c[6] == "goal-outside-workspace"));
    assert!(read_image(&heat_map).count_near(UNRECOVERABLE_COLOR, 4) > 1000);
}

#[test]
fn tolerance_reads_the_table_follow_writes_and_prints_a_summary() {
    let dir = temp_dir();
    // recover writes the table layout of follow (s,t,x,…, `j6 (locked)`).
    let traj = dir.path().join("recovered.csv");
    succeeds(&args_of(
        "recover --robot paper-7r --q 0,90,0,0,0,90,0 --fail 6 --goal 0,-3,1",
        &["--out", s(&traj)],
    ));
    let text = succeeds(&args_of(
        "tolerance --robot paper-7r --every 400 --joints 2",
        &["--trajectory", s(&traj)],
    ));
    assert!(text.contains("survived:") && text.contains("joint 2 (j2)"), "{text}");
    // The trajectory is an input: --out may not replace it.
    let before = std::fs::read(&traj).unwrap();
    let out = common::dexspace(&args_of(
        "tolerance --every 400 --joints 2",
        &["--trajectory", s(&traj), "--out", s(&traj)],
    ));
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read(&traj).unwrap(), before);
}

#[test]
fn bad_input_is_one_line_and_writes_nothing() {
    let dir = temp_dir();
    let (table, _) = line_table(dir.path());
    let out = dir.path().join("bad.csv");
    let figs = dir.path().join("bad_figs");
    let o = s(&out);
    let rejects = |line: &str, trajectory: &str, needles: &[&str]| {
        rejects_leaving(
            &args_of(line, &["--trajectory", trajectory, "--out", o, "--plot", s(&figs)]),
            needles,
            &[&out, &figs],
        )
    };
    let plan = write_file(dir.path(), "plan.csv", "x,y,z,D\n0,6,-3,0.5\n");
    rejects("tolerance", &plan, &["--trajectory", "plan.csv", "no column for joint"]);
    let empty = write_file(dir.path(), "empty.csv", "");
    rejects("tolerance", &empty, &["--trajectory", "empty.csv", "empty"]);
    let header = write_file(dir.path(), "header.csv", "j1,j2,j3,j4,j5,j6,j7\n");
    rejects("tolerance", &header, &["header.csv", "no data rows"]);
    rejects("tolerance --joints 2,j9", &table, &["--joints", "j9"]);
    rejects("tolerance --every 0", &table, &["--every 0"]);
    rejects(
        "tolerance --lock 6=90 --joints 6",
        &table,
        &["--joints", "already locked"],
    );
    let outside = write_file(dir.path(), "outside.csv", "j1,j2,j3,j4,j5,j6,j7\n0,90,0,0,0,190,0\n");
    rejects("tolerance", &outside, &["outside.csv", "row 0", "j6"]);
    rejects("tolerance --goal 0,-3", &table, &["--goal"]);
    rejects("tolerance --max-memory 1K", &table, &["--max-memory", "recoveries"]);
}
