//! `map --quality` (issue #23 item 2): a cube's stored quality against the best
//! measure recomputed from `ik --all`'s solutions at the cube centre; the optional
//! file section (absent without the flag, round-trips with it); `query`, `plot` and
//! `view` with it; bad input.

use crate::common;

use common::{dexspace, json_of, rejects, s, succeeds, temp_dir};
use dexspace::kinematics::measures::{Measures, TaskRows, measures};
use dexspace::model::builtin::paper_7r;
use serde_json::Value;
use std::path::Path;

/// The paper arm with joint 6 locked at 149° (decided by the analytic solver), 3 m
/// cubes and the 27 attitudes of the 120° Euler grid: a few hundred cubes, seconds.
const MAP: [&str; 12] = [
    "map",
    "--robot",
    "paper-7r",
    "--lock",
    "6=149",
    "--voxel",
    "3",
    "--attitudes",
    "euler:120",
    "--samples",
    "20000",
    "--quiet",
];

fn build(out: &Path, extra: &[&str]) -> Value {
    let mut args = MAP.to_vec();
    args.extend(["--json", "--out", s(out)]);
    args.extend(extra);
    json_of(&args)
}

/// The Z-Y-X Euler angles (deg) of attitude `index` of the 120° grid: index
/// (ia·3 + ib)·3 + ig, each angle k·120° (docs/conventions.md).
fn euler_120(index: usize) -> [f64; 3] {
    [index / 9, (index / 3) % 3, index % 3].map(|k| k as f64 * 120.0)
}

/// The best `pick` of the measures, on `rows`, over every `ik --all` solution of
/// every reached attitude at `centre`.
fn best_from_ik_all(centre: [f64; 3], reached: &[usize], rows: &str, pick: fn(&Measures) -> f64) -> f64 {
    // Joint 6 is index 5 (0-based).
    let arm = common::locked(&paper_7r(), 5, 149.0);
    let rows: TaskRows = rows.parse().unwrap();
    let mut best = f64::NAN;
    for &a in reached {
        let [al, be, ga] = euler_120(a);
        let pose = format!("{},{},{},{al},{be},{ga}", centre[0], centre[1], centre[2]);
        let out = dexspace(&[
            "ik", "--robot", "paper-7r", "--lock", "6=149", "--pose", &pose, "--all", "--json",
        ]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "attitude {a} is reached: ik --all must find it"
        );
        let solutions: Value = serde_json::from_slice(&out.stdout).unwrap();
        for sol in solutions.as_array().unwrap() {
            let q: Vec<f64> = sol["q_free"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            best = best.max(pick(&measures(&arm, &q, &rows)));
        }
    }
    best
}

/// Three cubes with D > 0 (the first, middle and last in `query` order of the map's
/// workspace), each with its `query --json` answer.
fn some_reached_cubes(map: &Path) -> Vec<Value> {
    let loaded = dexspace::dexterity::mapfile::load(map).unwrap();
    let reached: Vec<_> = loaded.cells().iter().filter(|c| c.reached > 0).collect();
    let n = reached.len();
    [0, n / 2, n - 1]
        .iter()
        .map(|&i| {
            let c = loaded.centre(reached[i].key);
            let point = format!("{},{},{}", c.x, c.y, c.z);
            json_of(&["query", "--map", s(map), "--point", &point, "--json"])
        })
        .collect()
}

fn check_against_ik_all(map: &Path, measure: &str, rows: &str, pick: fn(&Measures) -> f64) {
    for answer in some_reached_cubes(map) {
        let q = &answer["quality"];
        assert_eq!(q["measure"], measure);
        assert_eq!(q["rows"], rows);
        let stored = q["value"].as_f64().expect("a cube with D > 0 has a value");
        let centre: Vec<f64> = answer["centre"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let reached: Vec<usize> = answer["reached_attitudes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as usize)
            .collect();
        let want = best_from_ik_all([centre[0], centre[1], centre[2]], &reached, rows, pick);
        assert!(
            (stored - want).abs() <= 1e-9 * want.abs().max(1.0),
            "cube at {centre:?}: stored {stored}, from ik --all {want}"
        );
    }
}

#[test]
fn stored_manipulability_is_the_best_over_the_ik_all_solutions() {
    let dir = temp_dir();
    let map = dir.path().join("w.dexmap");
    let json = build(&map, &["--quality", "manipulability"]);
    assert_eq!(json["quality"]["measure"], "manipulability");
    assert_eq!(json["quality"]["rows"], "all");
    assert_eq!(
        json["quality"]["cubes"], json["reachable_voxels"],
        "every cube with D > 0 has a solution"
    );
    check_against_ik_all(&map, "manipulability", "all", |m| m.manipulability);
}

#[test]
fn stored_fault_tolerance_on_the_position_rows_is_the_best_over_the_ik_all_solutions() {
    let dir = temp_dir();
    let map = dir.path().join("k.dexmap");
    build(&map, &["--quality", "fault-tolerance", "--quality-rows", "position"]);
    check_against_ik_all(&map, "fault-tolerance", "position", |m| m.fault_tolerance);
    // A 6-joint arm on 3 rows keeps 5 columns after a lock: k > 0 somewhere.
    let loaded = dexspace::dexterity::mapfile::load(&map).unwrap();
    assert!(loaded.quality().unwrap().values.iter().any(|&v| v > 0.0));
}

/// Without `--quality` the file is exactly the documented layout of
/// crates/dexspace/src/dexterity/mapfile.rs (no quality key, no section); with it, one
/// f64 per cube follows the cells, cubes without a solution hold NaN, and `query`
/// says so.
#[test]
fn the_quality_section_is_optional_and_one_f64_per_cube() {
    let dir = temp_dir();
    let (plain, with) = (dir.path().join("plain.dexmap"), dir.path().join("with.dexmap"));
    let p = build(&plain, &[]);
    assert!(p.get("quality").is_none());
    build(&with, &["--quality", "manipulability"]);
    let layout = |path: &Path| {
        let bytes = std::fs::read(path).unwrap();
        let header_len = u64::from_le_bytes(bytes[12..20].try_into().unwrap()) as usize;
        let header: Value = serde_json::from_slice(&bytes[20..20 + header_len]).unwrap();
        let at = 20 + header_len;
        let cells = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
        let words = u32::from_le_bytes(bytes[at + 8..at + 12].try_into().unwrap()) as usize;
        let table_end = at + 12 + cells * (16 + 8 * words);
        (bytes, header, cells, table_end)
    };
    let (bytes, header, cells, end) = layout(&plain);
    assert!(header.get("quality").is_none(), "{header}");
    assert_eq!(bytes.len(), end + 8, "cells then the checksum, nothing else");
    let (qbytes, qheader, qcells, qend) = layout(&with);
    assert_eq!(
        qheader["quality"],
        serde_json::json!({"measure": "manipulability", "rows": "all"})
    );
    assert_eq!(qcells, cells);
    assert_eq!(qbytes.len(), qend + 8 * cells + 8);
    // The cell tables are the same bytes: the pass only reads the map.
    assert_eq!(&qbytes[qend - cells * 24..qend], &bytes[end - cells * 24..end]);
    let values: Vec<f64> = (0..cells)
        .map(|n| f64::from_le_bytes(qbytes[qend + 8 * n..qend + 8 * n + 8].try_into().unwrap()))
        .collect();
    let loaded = dexspace::dexterity::mapfile::load(&with).unwrap();
    for (n, c) in loaded.cells().iter().enumerate() {
        assert_eq!(
            values[n].is_nan(),
            c.reached == 0,
            "cube {}: D = 0 exactly where there is no value",
            c.key
        );
    }
    // A cube of D = 0: `query` prints no value.
    let empty = loaded
        .cells()
        .iter()
        .find(|c| c.reached == 0)
        .expect("the workspace has D = 0 cubes");
    let c = loaded.centre(empty.key);
    let point = format!("{},{},{}", c.x, c.y, c.z);
    let answer = json_of(&["query", "--map", s(&with), "--point", &point, "--json"]);
    assert_eq!(answer["quality"]["value"], Value::Null);
    assert!(succeeds(&["query", "--map", s(&with), "--point", &point]).contains("none (no IK solution"));
    let plain_answer = json_of(&["query", "--map", s(&plain), "--point", &point, "--json"]);
    assert!(plain_answer.get("quality").is_none());
}

#[test]
fn plot_and_view_colour_by_the_quality() {
    let dir = temp_dir();
    let (plain, with) = (dir.path().join("plain.dexmap"), dir.path().join("with.dexmap"));
    build(&plain, &[]);
    build(&with, &["--quality", "fault-tolerance", "--quality-rows", "position"]);
    let figs = dir.path().join("figs");
    let text = succeeds(&["plot", "--map", s(&with), "--out", s(&figs), "--colour-by", "quality"]);
    assert!(
        text.contains("colour range of fault-tolerance (rows position)"),
        "{text}"
    );
    for name in ["with_quality_space.png", "with_quality_section_x0.png"] {
        common::png::assert_default_figure(&figs.join(name));
    }
    assert!(
        !figs.join("with_dexterity_space.png").exists(),
        "quality figures have their own names"
    );
    let page = dir.path().join("v.html");
    succeeds(&["view", "--map", s(&with), "--out", s(&page), "--colour-by", "quality"]);
    assert!(std::fs::read_to_string(&page).unwrap().contains("\"symbol\":\"k\""));
    for cmd in [
        vec!["plot", "--map", s(&plain), "--out", s(&figs), "--colour-by", "quality"],
        vec!["view", "--map", s(&plain), "--out", s(&page), "--colour-by", "quality"],
    ] {
        rejects(&cmd, &["--colour-by quality", "no quality section"]);
    }
}

#[test]
fn bad_quality_input_is_one_line_and_exit_2() {
    let dir = temp_dir();
    let out = dir.path().join("bad.dexmap");
    let with = |extra: &[&str]| {
        let mut args = MAP.to_vec();
        args.extend(["--out", s(&out)]);
        args.extend(extra);
        args.iter().map(|a| a.to_string()).collect::<Vec<String>>()
    };
    for (extra, needles) in [
        (vec!["--quality", "dexterity"], vec!["--quality", "dexterity"]),
        (
            vec!["--quality", "manipulability", "--quality-rows", "x,q"],
            vec!["rows `x,q`", "unknown row `q`"],
        ),
        (vec!["--quality-rows", "position"], vec!["--quality"]),
        (
            vec!["--quality", "manipulability", "--shard", "1/2"],
            vec!["--quality needs the whole map"],
        ),
    ] {
        let args = with(&extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        rejects(&args, &needles);
        assert!(!out.exists());
    }
}

/// A numeric map (the planar 3R of docs/fault-tolerance.md, position task: LM decides):
/// every reached cube gets the best of its searches' solutions, which is at most the
/// largest k over the arm's configurations (sampled densely here: the joint-1 rotation
/// does not change k, so a 1° grid of joints 2 and 3 covers them).
#[test]
fn a_numeric_map_stores_the_best_of_its_searches() {
    let dir = temp_dir();
    let map = dir.path().join("planar.dexmap");
    let args = [
        "map",
        "--robot",
        "robots/planar3r-ft.toml",
        "--voxel",
        "0.5",
        "--attitudes",
        "position",
        "--samples",
        "20000",
        "--quality",
        "fault-tolerance",
        "--quality-rows",
        "x,y",
        "--quiet",
        "--json",
        "--out",
        s(&map),
    ];
    let json = json_of(&args);
    assert_eq!(json["ik"], "numeric");
    let loaded = dexspace::dexterity::mapfile::load(&map).unwrap();
    let arm = dexspace::model::Model::load("robots/planar3r-ft.toml").unwrap();
    let rows: TaskRows = "x,y".parse().unwrap();
    let mut sup: f64 = 0.0;
    for a in -180..180 {
        for b in -180..180 {
            let q = [0.0, (a as f64).to_radians(), (b as f64).to_radians()];
            sup = sup.max(measures(&arm, &q, &rows).fault_tolerance);
        }
    }
    let values = &loaded.quality().unwrap().values;
    let mut valued = 0;
    for (c, v) in loaded.cells().iter().zip(values) {
        if c.reached > 0 && v.is_finite() {
            valued += 1;
            assert!(
                *v >= 0.0 && *v <= sup * (1.0 + 1e-9),
                "cube {}: k = {v}, sup {sup}",
                c.key
            );
        }
    }
    assert!(valued > 10, "{valued} reached cubes with a value");
}
