//! `survey --angles N` (issue #23 item 4): the lock values against hand-computed
//! lists, the paper arm's degenerate locks (joint 6 at 0° lines up joints 5 and 7:
//! D = 0 by rank) marked in the JSON, the Markdown, stderr and the curve figure, the
//! bound on N, the memory estimate at the largest N, and shards with N.

use crate::common;

use common::png::assert_default_figure;
use common::{dexspace, planar_2r, rejects, s, succeeds, temp_dir};
use dexspace::attitude::AttitudeSet;
use dexspace::dexterity::NoProgress;
use dexspace::model::builtin::paper_7r;
use dexspace::survey::{self, MAX_ANGLES, SurveyError, SurveyRequest, SurveySettings};
use serde_json::Value;
use std::num::NonZeroUsize;
use std::path::PathBuf;

/// The coarse paper-arm survey of these tests: 3 lock values per joint (−120°, 0°,
/// 120° on its ±180° joints), 4 m cubes, 8 attitudes: 22 cases in about a second.
const PAPER_SURVEY: [&str; 11] = [
    "survey",
    "--robot",
    "paper-7r",
    "--angles",
    "3",
    "--voxel",
    "4",
    "--attitudes",
    "uniform:8",
    "--samples",
    "20000",
];

fn request(angles: usize) -> SurveyRequest {
    SurveyRequest {
        angles: NonZeroUsize::new(angles).unwrap(),
        ..SurveyRequest::default()
    }
}

fn assert_degrees(got: &[f64], want: &[f64]) {
    let got: Vec<f64> = got.iter().map(|v| v.to_degrees()).collect();
    assert_eq!(got.len(), want.len(), "{got:?}");
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-9, "{got:?} against {want:?}");
    }
}

#[test]
fn lock_values_are_the_hand_computed_bin_midpoints() {
    // Joint 1 in [-90°, 150°]: bins of 240°/N; joint 2 a full turn.
    let arm = planar_2r(3.0, 2.0, [[-90.0, 150.0], [-180.0, 180.0]]);
    let four = request(4).lock_values(&arm);
    assert_degrees(&four[0], &[-60.0, 0.0, 60.0, 120.0]);
    assert_degrees(&four[1], &[-135.0, -45.0, 45.0, 135.0]);
    let three = request(3).lock_values(&arm);
    assert_degrees(&three[0], &[-50.0, 30.0, 110.0]);
    assert_degrees(&three[1], &[-120.0, 0.0, 120.0]);
    assert_degrees(&request(1).lock_values(&arm)[0], &[30.0]);
    // 36 values on a full turn: -175°, -165°, …, 175° (never both ends, the same pose).
    let want: Vec<f64> = (0..36).map(|k| -175.0 + 10.0 * k as f64).collect();
    assert_degrees(&request(36).lock_values(&arm)[1], &want);
    // The survey's cases lock exactly these values, joint by joint.
    let plan = survey::plan(&arm, &request(4).settings()).unwrap();
    let planned: Vec<f64> = plan.iter().map(|l| l.value).collect();
    assert_eq!(planned, [four[0].clone(), four[1].clone()].concat());
}

#[test]
fn the_library_marks_the_paper_arm_at_0_degrees_degenerate() {
    // N = 1 locks every ±180° joint at 0°: joints 2 and 6 line up axes there.
    let settings = SurveySettings {
        angles: 1,
        voxel: 4.0,
        attitudes: AttitudeSet::parse("uniform:8").unwrap(),
        samples: 20_000,
        seed: 1,
        max_memory: dexspace::memory::MemoryLimit::Available,
    };
    let result = survey::survey(&paper_7r(), &settings, &NoProgress).unwrap();
    let degenerate: Vec<usize> = result
        .degenerate_cases()
        .map(|c| c.lock.as_ref().unwrap().number)
        .collect();
    assert_eq!(degenerate, [2, 6]);
    let j6 = result.case(5, 0).unwrap();
    assert_eq!(j6.lock.as_ref().unwrap().value, 0.0);
    assert_eq!(j6.mean_dexterity, 0.0);
    assert!(
        j6.degenerate.as_deref().unwrap().contains("3∥4∥5∥7"),
        "{:?}",
        j6.degenerate
    );
    // A lock that lines nothing up is searched as usual and keeps dexterity.
    assert!(result.case(0, 0).unwrap().degenerate.is_none());
    assert!(result.case(0, 0).unwrap().mean_dexterity > 0.0);
}

fn case_at(json: &Value, joint: u64, degrees: f64) -> &Value {
    json["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["lock"]["joint"] == joint && (c["lock"]["degrees"].as_f64().unwrap() - degrees).abs() < 1e-9)
        .unwrap_or_else(|| panic!("no case of joint {joint} at {degrees}°"))
}

#[test]
fn cli_survey_marks_degenerate_locks_in_json_markdown_stderr_and_curve() {
    let dir = temp_dir();
    let out = dir.path().join("out");
    let mut args = PAPER_SURVEY.to_vec();
    args.extend(["--out", s(&out), "--json"]);
    let run = dexspace(&args);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{stderr}");
    let json: Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(json["angles"], 3);
    assert_eq!(json["cases"].as_array().unwrap().len(), 7 * 3);

    let j6 = case_at(&json, 6, 0.0);
    assert_eq!(j6["mean_dexterity"], 0.0);
    assert!(j6["degenerate"].as_str().unwrap().contains("3∥4∥5∥7"), "{j6}");
    assert!(case_at(&json, 6, 120.0)["degenerate"].is_null());
    assert!(case_at(&json, 6, 120.0)["mean_dexterity"].as_f64().unwrap() > 0.0);
    let listed: Vec<(u64, f64)> = json["degenerate"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["lock"]["joint"].as_u64().unwrap(),
                c["lock"]["degrees"].as_f64().unwrap(),
            )
        })
        .collect();
    assert_eq!(listed, [(2, 0.0), (6, 0.0)]);

    let warning = stderr
        .lines()
        .find(|l| l.starts_with("warning: joint 6 locked at 0.00°"))
        .unwrap_or_else(|| panic!("no joint-6 warning in {stderr}"));
    assert!(warning.contains("3∥4∥5∥7") && warning.contains("D = 0"), "{warning}");
    let md = std::fs::read_to_string(out.join("survey.md")).unwrap();
    assert!(md.contains("## Degenerate locks"), "{md}");
    assert!(md.contains("- joint 6 locked at 0.00°: warning: "), "{md}");
    assert_default_figure(&out.join("survey_curve.png"));
    let files: Vec<&str> = json["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    assert!(files.iter().any(|f| f.ends_with("survey_curve.png")), "{files:?}");
}

#[test]
fn bad_angles_exit_2_naming_the_flag() {
    let dir = temp_dir();
    let out = dir.path().join("out");
    let too_many = (MAX_ANGLES + 1).to_string();
    for (value, needle) in [
        ("0", "at least one"),
        (too_many.as_str(), "at most 360"),
        ("x", "whole number"),
    ] {
        let args = ["survey", "--robot", "paper-7r", "--angles", value, "--out", s(&out)];
        rejects(&args, &[&format!("--angles {value}"), needle]);
    }
    assert!(!out.exists());
    // The library refuses the same bound.
    let settings = SurveySettings {
        angles: MAX_ANGLES + 1,
        ..request(4).settings()
    };
    assert!(matches!(
        survey::plan(&paper_7r(), &settings),
        Err(SurveyError::Settings { field: "angles", .. })
    ));
}

#[test]
fn the_memory_estimate_runs_at_the_largest_n() {
    let arm = paper_7r();
    let started = std::time::Instant::now();
    let largest = request(MAX_ANGLES).estimate(&arm).unwrap();
    let default = request(4).estimate(&arm).unwrap();
    // 7 · 360 cases keep more cells than 7 · 4, and the estimate stays cheap.
    assert!(largest.peak_bytes > default.peak_bytes);
    assert!(started.elapsed().as_secs() < 60, "{:?}", started.elapsed());
    // The CLI refuses it in one line before any case runs or any file is made.
    let dir = temp_dir();
    let out = dir.path().join("out");
    let args = [
        "survey",
        "--robot",
        "paper-7r",
        "--angles",
        "360",
        "--voxel",
        "1",
        "--max-memory",
        "1M",
        "--out",
        s(&out),
    ];
    rejects(&args, &["--max-memory"]);
    assert!(!out.exists());
}

#[test]
fn shards_of_a_survey_with_angles_merge_into_the_unsharded_files() {
    let dir = temp_dir();
    let run = |extra: &[&str]| {
        let mut args = PAPER_SURVEY.to_vec();
        args.push("--quiet");
        args.extend(extra);
        succeeds(&args);
    };
    let whole = dir.path().join("whole");
    run(&["--out", s(&whole)]);
    // 22 tasks in 5 strided shards: the degenerate cases (tasks 5 and 17: joints 2 and
    // 6 at 0°) land in shards 0 and 2, so both travel through part files.
    let parts: Vec<PathBuf> = (0..5).map(|i| dir.path().join(format!("part{i}"))).collect();
    for (i, p) in parts.iter().enumerate() {
        run(&["--shard", &format!("{i}/5"), "--out", s(p)]);
    }
    let merged = dir.path().join("merged");
    let mut args = vec!["merge", "--out", s(&merged), "--json"];
    args.extend(parts.iter().map(|p| s(p)));
    let json: Value = serde_json::from_str(&succeeds(&args)).unwrap();
    assert_eq!(
        json["degenerate"].as_array().unwrap().len(),
        2,
        "{}",
        json["degenerate"]
    );
    for file in ["survey.csv", "survey.md", "survey_curve.png", "survey_dexterity.png"] {
        let a = std::fs::read(whole.join(file)).expect("unsharded file");
        let b = std::fs::read(merged.join(file)).expect("merged file");
        assert!(a == b, "{file} differs");
    }
}
