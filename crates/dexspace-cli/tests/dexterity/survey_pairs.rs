//! `survey --pairs` (issue #23 item 4, double failures): a pair survey's cells against
//! the maps `map --lock a=x --lock b=y` builds with the same settings, the case layout
//! of the CSV, JSON and figures, and bad input.

use crate::common;

use common::{json_of, rejects, s, temp_dir, write_file};
use serde_json::Value;

/// The coarse pair survey of these tests: the paper arm, 2 lock values per joint
/// (±90° on its ±180° joints), 4 m cubes, the position task (two locks leave 5 joints,
/// too few for the pose task, and joint 7 is a tool roll the axis task ignores).
const PAIRS: [&str; 14] = [
    "survey",
    "--robot",
    "paper-7r",
    "--pairs",
    "--angles",
    "2",
    "--voxel",
    "4",
    "--attitudes",
    "position",
    "--samples",
    "20000",
    "--quiet",
    "--json",
];

fn pair_survey(out: &std::path::Path) -> Value {
    let mut args = PAIRS.to_vec();
    args.extend(["--out", s(out)]);
    json_of(&args)
}

/// The mean D of `map` with joints `a` and `b` locked at `x` and `y` degrees, at the
/// survey's settings (its workspace definition is `sampled`; seed 1 in both).
fn map_mean_d(dir: &std::path::Path, (a, x): (u64, f64), (b, y): (u64, f64)) -> f64 {
    let out = dir.join(format!("m_{a}_{b}.dexmap"));
    let (la, lb) = (format!("{a}={x}"), format!("{b}={y}"));
    let args = [
        "map",
        "--robot",
        "paper-7r",
        "--lock",
        &la,
        "--lock",
        &lb,
        "--voxel",
        "4",
        "--attitudes",
        "position",
        "--samples",
        "20000",
        "--workspace",
        "sampled",
        "--quiet",
        "--json",
        "--out",
        s(&out),
    ];
    json_of(&args)["mean_dexterity"].as_f64().unwrap()
}

#[test]
fn a_pair_cell_is_the_mean_d_of_the_map_with_both_locks() {
    let dir = temp_dir();
    let json = pair_survey(&dir.path().join("pairs"));
    let pairs = json["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 21, "C(7, 2) joint pairs");
    // Joint pairs (1, 4), (2, 6) and (5, 7) at every combination of their ±90°.
    let mut largest: f64 = 0.0;
    for (a, b) in [(1, 4), (2, 6), (5, 7)] {
        let pair = pairs.iter().find(|p| p["joints"] == serde_json::json!([a, b])).unwrap();
        for (ka, x) in [-90.0, 90.0].into_iter().enumerate() {
            for (kb, y) in [-90.0, 90.0].into_iter().enumerate() {
                let cell = pair["mean_dexterity"][ka][kb].as_f64().unwrap();
                let want = map_mean_d(dir.path(), (a, x), (b, y));
                assert!(
                    (cell - want).abs() < 1e-12,
                    "joints {a} at {x}°, {b} at {y}°: survey {cell}, map {want}"
                );
                largest = largest.max(cell);
            }
        }
    }
    assert!(largest > 0.05, "some of these cells keep dexterity: {largest}");
}

#[test]
fn the_cases_are_laid_out_pair_by_pair_in_csv_json_and_figures() {
    let dir = temp_dir();
    let out = dir.path().join("pairs");
    let json = pair_survey(&out);
    let csv = std::fs::read_to_string(out.join("survey_pairs.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "joint_a,lock_a_deg,joint_b,lock_b_deg,mean_dexterity,volume_m3,cubes,lock_a_value,lock_b_value"
    );
    assert_eq!(lines.len(), 1 + 21 * 4);
    // Row order: pair (1, 2) first, a's value then b's, increasing.
    assert!(lines[1].starts_with("1,-90,2,-90,"), "{}", lines[1]);
    assert!(lines[2].starts_with("1,-90,2,90,"), "{}", lines[2]);
    assert!(lines[3].starts_with("1,90,2,-90,"), "{}", lines[3]);
    assert!(lines[84].starts_with("6,90,7,90,"), "{}", lines[84]);
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 84);
    for (n, case) in cases.iter().enumerate() {
        let fields: Vec<&str> = lines[n + 1].split(',').collect();
        let d: f64 = fields[4].parse().unwrap();
        assert_eq!(case["mean_dexterity"].as_f64().unwrap(), d, "row {n}");
    }
    let worst = json["worst"]["mean_dexterity"].as_f64().unwrap();
    let min = cases
        .iter()
        .map(|c| c["mean_dexterity"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(worst, min);
    for (a, b) in [(1, 2), (3, 5), (6, 7)] {
        common::png::assert_default_figure(&out.join(format!("survey_pairs_j{a}_j{b}.png")));
    }
    assert!(!out.join("survey.csv").exists(), "--pairs writes only its own files");
}

#[test]
fn pairs_need_three_free_joints_and_no_shard() {
    let dir = temp_dir();
    let one = write_file(
        dir.path(),
        "one.toml",
        "name = \"one\"\nconvention = \"modified-dh\"\n[[joints]]\na = 0.0\nalpha = 0.0\nd = 0.0\ntheta = 0.0\nlimits = [-180, 180]\n[tool]\nxyz = [1, 0, 0]\n",
    );
    let two = write_file(
        dir.path(),
        "two.toml",
        &common::planar_2r_text(1.0, 1.0, [[-180.0, 180.0]; 2]),
    );
    let out = dir.path().join("o");
    for robot in [&one, &two] {
        rejects(
            &["survey", "--robot", robot, "--pairs", "--out", s(&out)],
            &["--pairs", "free joint(s)", "3 or more"],
        );
    }
    rejects(
        &[
            "survey",
            "--robot",
            "paper-7r",
            "--pairs",
            "--shard",
            "0/2",
            "--out",
            s(&out),
        ],
        &["--pairs cannot be sharded"],
    );
}
