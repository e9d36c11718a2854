//! `bench sweep` on a tiny sweep: the paper arm's joint 6 at every 90° on a coarse
//! grid. Expected facts come from the arm, not the code: joint 6 at 0° or 180° lines
//! joints 5 and 7 up (collinear axes, the paper's degenerate lock: D = 0 everywhere),
//! at ±90° it does not. The reference round trip and its failures are checked too.
use crate::common;

use common::{json_of, rejects, s, succeeds};
use serde_json::Value;

/// A coarse sweep of joint 6: 2 m cubes, 27 attitudes, 20 000 samples.
const TINY: [&str; 10] = [
    "bench",
    "sweep",
    "--joints",
    "6",
    "--voxel",
    "2",
    "--samples",
    "20000",
    "--attitudes",
    "euler:120",
];

fn tiny(extra: &[&str]) -> Vec<String> {
    TINY.iter().chain(extra).map(|a| a.to_string()).collect()
}

fn strs(args: &[String]) -> Vec<&str> {
    args.iter().map(String::as_str).collect()
}

#[test]
fn a_tiny_sweep_times_every_lock_and_decides_the_degenerate_ones_by_rank() {
    let json: Value = json_of(&strs(&tiny(&["--every", "90", "--quiet", "--json"])));
    let maps = json["maps"].as_array().unwrap();
    let angles: Vec<f64> = maps.iter().map(|m| m["angle_deg"].as_f64().unwrap()).collect();
    assert_eq!(angles, [0.0, 90.0, 180.0, 270.0]);
    for m in maps {
        let angle = m["angle_deg"].as_f64().unwrap();
        let degenerate = angle == 0.0 || angle == 180.0;
        assert_eq!(m["joint"], 6);
        assert_eq!(m["solver"] == "rank", degenerate, "{m}");
        assert_eq!(m["mean_d"].as_f64().unwrap() == 0.0, degenerate, "{m}");
        assert!(
            m["cubes"].as_u64().unwrap() > 0 && m["seconds"].as_f64().unwrap() > 0.0,
            "{m}"
        );
    }
    let seconds: Vec<f64> = maps.iter().map(|m| m["seconds"].as_f64().unwrap()).collect();
    let total = json["total_seconds"].as_f64().unwrap();
    assert!((total - seconds.iter().sum::<f64>()).abs() < 1e-9, "{json}");
    let worst = json["worst"]["seconds"].as_f64().unwrap();
    assert_eq!(worst, seconds.iter().copied().fold(0.0, f64::max));
    assert_eq!(json["degenerate_checked"], 2);
    assert_eq!(json["failures"].as_array().unwrap().len(), 0);
}

#[test]
fn a_reference_is_checked_map_by_map_and_a_difference_fails() {
    let dir = common::temp_dir();
    let reference = dir.path().join("sweep.csv");
    let said = succeeds(&strs(&tiny(&["--every", "180", "--quiet", "--out", s(&reference)])));
    assert!(said.contains("worst: joint 6 at") && said.contains("total"), "{said}");
    // A sweep of some of the reference's angles agrees with it.
    let again = succeeds(&strs(&tiny(&[
        "--every",
        "360",
        "--quiet",
        "--reference",
        s(&reference),
    ])));
    assert!(again.contains("1 maps against the reference; all passed"), "{again}");
    // One reached-pairs count changed: the map no longer agrees (exit 1, "no result").
    let text = std::fs::read_to_string(&reference).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    let mut fields: Vec<String> = rows[2].split(',').map(str::to_string).collect();
    fields[6] = "7".into();
    let tampered = dir.path().join("tampered.csv");
    let changed = [rows[0], rows[1], &fields.join(",")].join("\n");
    std::fs::write(&tampered, changed + "\n").unwrap();
    let out = common::dexspace(&strs(&tiny(&[
        "--every",
        "360",
        "--quiet",
        "--reference",
        s(&tampered),
    ])));
    assert_eq!(out.status.code(), Some(1));
    let stdout = common::stdout_of(&out);
    assert!(
        stdout.contains("failed     joint 6 at 0°") && stdout.contains("the reference has"),
        "{stdout}"
    );
    // A reference of other settings is bad input.
    rejects(
        &[
            "bench",
            "sweep",
            "--joints",
            "6",
            "--every",
            "360",
            "--reference",
            s(&reference),
        ],
        &["--reference", "written for"],
    );
}

#[test]
fn bad_sweeps_are_refused_on_one_line() {
    rejects(&strs(&tiny(&["--every", "0"])), &["--every 0"]);
    rejects(&strs(&tiny(&["--every", "nan"])), &["--every"]);
    rejects(
        &["bench", "sweep", "--joints", "9"],
        &["--joints 9", "not a free joint"],
    );
    rejects(&["bench", "sweep", "--joints", "6", "--lock", "6=10"], &["--joints 6"]);
}

/// The shipped reference (docs/bench-sweep-paper-7r.csv, a full default sweep) still
/// holds for two cheap maps: joint 1 at 0° (closed form) and joint 6 at 0° (rank).
/// After a change that moves the maps on purpose, regenerate it with
/// `dexspace bench sweep --out docs/bench-sweep-paper-7r.csv`.
#[test]
fn the_shipped_reference_holds_for_two_cheap_maps() {
    let reference = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/bench-sweep-paper-7r.csv");
    let said = succeeds(&[
        "bench",
        "sweep",
        "--joints",
        "1,6",
        "--every",
        "360",
        "--quiet",
        "--reference",
        reference,
    ]);
    assert!(said.contains("2 maps against the reference; all passed"), "{said}");
    assert!(said.contains("1 degenerate locks at D = 0 decided by rank"), "{said}");
}
