//! `dexspace tolerant` (issue 23 item 1): the failure-tolerant space of the planar
//! 3R with unit links against the closed-form oracle (the lock annuli of
//! docs/fault-tolerance.md, computed here), the full-range space ≈ ∅, bad input,
//! the map read by `query` and `plan`, thread-count independence, and
//! `--optimise-ranges`.

use crate::common;

use common::{fixture, fixture_robot, in_pool, json_of, rejects, s, succeeds, temp_dir};
use dexspace::attitude::AttitudeSet;
use dexspace::dexterity::{MapRequest, NoProgress, mapfile};
use dexspace::grid::VoxelSize;
use dexspace::tolerant::{self, JointRange, TolerantRequest};
use serde_json::Value;
use std::f64::consts::PI;

/// Cube side of the oracle tests (m): no cube centre lies on a boundary the
/// oracle's sampling could misjudge (the nearest, radius 2 cos 22.5° − 1 ≈ 0.8478 m of
/// the joint-2/3 annuli, misses the centre at √0.72 m by 7e-4 m).
pub(super) const VOXEL: f64 = 0.3;
/// θ1 samples of the oracle's pre-failure sweep over A_1.
pub(super) const SWEEP: usize = 20_000;

/// The artificial ranges of the oracle test (degrees).
pub(super) const A: [[f64; 2]; 3] = [[-90.0, 90.0], [45.0, 135.0], [45.0, 135.0]];

pub(super) fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

fn inside(v: f64, r: [f64; 2]) -> bool {
    let v = wrap(v);
    v >= r[0] - 1e-9 && v <= r[1] + 1e-9
}

/// Pre-failure reach: θ1 swept over A_1, the 2R beyond solved in closed form for
/// θ2 ∈ A_2, θ3 ∈ A_3.
pub(super) fn pre_failure(x: [f64; 2], a: &[[f64; 2]; 3]) -> bool {
    (0..=SWEEP).any(|i| {
        let t1 = a[0][0] + (a[0][1] - a[0][0]) * i as f64 / SWEEP as f64;
        let (dx, dy) = (x[0] - t1.cos(), x[1] - t1.sin());
        let c3 = (dx * dx + dy * dy - 2.0) / 2.0;
        if c3.abs() > 1.0 {
            return false;
        }
        [c3.acos(), -c3.acos()].into_iter().any(|t3| {
            let t2 = dy.atan2(dx) - t1 - t3.sin().atan2(1.0 + t3.cos());
            inside(t2, a[1]) && inside(t3, a[2])
        })
    })
}

/// Every lock of joint 1 at c ∈ A_1 keeps x: |x − (cos c, sin c)| ≤ 2, worst at the
/// c farthest from x's angle φ (an end, or φ + π inside the range).
fn lock_1_keeps(x: [f64; 2], r: [f64; 2]) -> bool {
    let phi = x[1].atan2(x[0]);
    let opposite = wrap(phi + PI);
    let mut worst = [r[0], r[1]].to_vec();
    if opposite >= r[0] && opposite <= r[1] {
        worst.push(opposite);
    }
    worst
        .iter()
        .all(|c| ((x[0] - c.cos()).powi(2) + (x[1] - c.sin()).powi(2)).sqrt() <= 2.0)
}

/// Every lock of joint 2 (or 3) at c ∈ r keeps x: |x| ∈ [|L − 1|, L + 1] with
/// L = |1 + e^{ic}| = 2|cos(c/2)|, smallest at the end farthest from 0, largest at
/// the value nearest 0.
fn annulus_keeps(x: [f64; 2], r: [f64; 2]) -> bool {
    let radius = x[0].hypot(x[1]);
    let l = |c: f64| 2.0 * (c / 2.0).cos().abs();
    let nearest = if r[0] <= 0.0 && r[1] >= 0.0 {
        0.0
    } else {
        r[0].abs().min(r[1].abs())
    };
    let l_min = l(r[0].abs().max(r[1].abs()));
    let l_max = l(nearest);
    l_min >= (1.0 - radius).abs() && l_max <= 1.0 + radius
}

/// The oracle's cube counts (pre-failure, tolerant) on the grid of side `VOXEL`.
fn oracle(a_deg: &[[f64; 2]; 3]) -> (usize, usize) {
    let a = a_deg.map(|r| r.map(f64::to_radians));
    let n = (3.0 / VOXEL).ceil() as i64 + 1;
    let (mut before, mut tolerant) = (0, 0);
    for i in -n..=n {
        for j in -n..=n {
            let x = [i as f64 * VOXEL, j as f64 * VOXEL];
            if !pre_failure(x, &a) {
                continue;
            }
            before += 1;
            if lock_1_keeps(x, a[0]) && annulus_keeps(x, a[1]) && annulus_keeps(x, a[2]) {
                tolerant += 1;
            }
        }
    }
    (before, tolerant)
}

pub(super) fn range_args(a: &[[f64; 2]; 3]) -> Vec<String> {
    a.iter()
        .enumerate()
        .flat_map(|(i, r)| ["--range".to_string(), format!("{}={}..{}", i + 1, r[0], r[1])])
        .collect()
}

pub(super) fn planar_json(extra: &[String], out: &std::path::Path) -> Value {
    let robot = fixture("planar_3r_unit.toml");
    let mut args = vec![
        "tolerant",
        "--robot",
        s(&robot),
        "--attitudes",
        "position",
        "--voxel",
        "0.3",
        "--samples",
        "20000",
        "--out",
        s(out),
        "--json",
        "--quiet",
    ];
    args.extend(extra.iter().map(String::as_str));
    json_of(&args)
}

#[test]
fn planar_3r_tolerant_area_matches_the_closed_form_oracle() {
    let dir = temp_dir();
    let json = planar_json(&range_args(&A), &dir.path().join("a.dexmap"));
    let (before, tolerant) = oracle(&A);
    assert!(
        tolerant > 5 && tolerant < before,
        "a non-trivial oracle: {tolerant} of {before}"
    );
    assert_eq!(json["cubes_before"], before, "{json}");
    assert_eq!(json["tolerant_cubes"], tolerant, "{json}");
    let area = json["tolerant_area"].as_f64().unwrap();
    assert!((area - tolerant as f64 * VOXEL * VOXEL).abs() < 1e-12, "{json}");
    let mean = json["mean_dexterity"].as_f64().unwrap();
    let cubes = json["workspace_cubes"].as_f64().unwrap();
    assert!((mean * cubes - tolerant as f64).abs() < 1e-9, "D_FT ∈ {{0, 1}}: {json}");
}

#[test]
fn planar_3r_full_ranges_keep_almost_nothing() {
    let dir = temp_dir();
    let json = planar_json(&[], &dir.path().join("full.dexmap"));
    // Joint 2 or 3 at 180° leaves the unit circle, which no cube centre of this grid meets.
    assert_eq!(json["tolerant_cubes"], 0, "{json}");
    assert_eq!(json["tolerant_area"], 0.0, "{json}");
    assert!(json["cubes_before"].as_u64().unwrap() > 200, "{json}");
    let worst: u64 = json["worst_failures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["cubes"].as_u64().unwrap())
        .sum();
    assert_eq!(
        worst,
        json["cubes_before"].as_u64().unwrap(),
        "every reached cube has a worst failure: {json}"
    );
}

#[test]
fn bad_ranges_are_one_line_and_exit_2() {
    let dir = temp_dir();
    let out = dir.path().join("bad.dexmap");
    let run = |range: &str, needles: &[&str]| {
        rejects(
            &["tolerant", "--range", range, "--voxel", "4", "--out", s(&out)],
            needles,
        );
    };
    run("2=10..10", &["--range", "empty"]);
    run("2=..", &["--range `2=..`", "empty"]);
    run("2=30..-30", &["--range `2=30..-30`", "LO > HI"]);
    run("2=-200..0", &["--range `2=-200..0`", "limits"]);
    run("9=0..10", &["--range `9=0..10`"]);
    run("j9=0..10", &["--range `j9=0..10`"]);
    run("2=0", &["--range `2=0`", "LO..HI"]);
    rejects(
        &[
            "tolerant",
            "--range",
            "2=0..10",
            "--range",
            "#2=0..20",
            "--voxel",
            "4",
            "--out",
            s(&out),
        ],
        &["--range", "two ranges"],
    );
    rejects(
        &["tolerant", "--voxel", "4", "--max-memory", "1K", "--out", s(&out)],
        &["--max-memory"],
    );
    assert!(!out.exists());
}

#[test]
fn a_tolerant_map_is_read_by_query_and_plan() {
    let dir = temp_dir();
    let map = dir.path().join("ftw.dexmap");
    let json = planar_json(&range_args(&A), &map);
    let loaded = mapfile::load(&map).unwrap();
    let spec = loaded.header().tolerant.clone().expect("marked tolerant");
    assert_eq!(spec.ranges.len(), 3);
    assert!((spec.ranges[1].lower - A[1][0].to_radians()).abs() < 1e-12, "{spec:?}");
    assert_eq!(
        loaded.reachable_cells(),
        json["tolerant_cubes"].as_u64().unwrap() as usize
    );
    // Two tolerant cubes: a plan between them stays in F(A).
    let cells: Vec<[f64; 3]> = loaded.points().filter(|(_, d)| *d > 0.0).map(|(p, _)| p).collect();
    let (a, b) = (cells[0], cells[cells.len() - 1]);
    let point = |p: [f64; 3]| format!("{},{},{}", p[0], p[1], p[2]);
    let q = json_of(&["query", "--map", s(&map), "--point", &point(a), "--json"]);
    assert_eq!(q["dexterity"], 1.0, "{q}");
    let plan = dir.path().join("plan.csv");
    succeeds(&[
        "plan",
        "--map",
        s(&map),
        "--start",
        &point(a),
        "--goal",
        &point(b),
        "--out",
        s(&plan),
    ]);
    assert!(plan.exists());
}

#[test]
fn the_map_does_not_depend_on_the_thread_count() {
    let arm = fixture_robot("planar_3r_unit.toml");
    let request = TolerantRequest {
        map: MapRequest {
            voxel: VoxelSize::new(VOXEL).unwrap(),
            attitudes: AttitudeSet::new("position".parse().unwrap()).unwrap(),
            samples: std::num::NonZeroUsize::new(20_000).unwrap(),
            ..MapRequest::default()
        },
        ranges: vec![JointRange {
            joint: 1,
            lower: -1.0,
            upper: 0.5,
        }],
        ..TolerantRequest::default()
    };
    let build = |threads| in_pool(threads, || tolerant::build(&arm, &request, &NoProgress).unwrap());
    let (one, two) = (build(1), build(2));
    assert_eq!(one.summary, two.summary);
    assert_eq!(one.worst, two.worst);
    let bits = |t: &tolerant::Tolerant| {
        (0..t.map.len())
            .flat_map(|n| t.map.cell_bits(n).to_vec())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&one), bits(&two));
}

#[test]
fn optimise_ranges_climbs_and_reports_its_history() {
    let dir = temp_dir();
    let extra = ["--optimise-ranges", "--iterations", "3"].map(String::from);
    let json = planar_json(&extra, &dir.path().join("opt.dexmap"));
    let o = &json["optimise"];
    let history = o["history"].as_array().unwrap();
    assert_eq!(history[0]["action"], "start", "{o}");
    assert!(history.len() <= 4, "{o}");
    let objectives: Vec<f64> = history.iter().map(|h| h["objective"].as_f64().unwrap()).collect();
    assert!(objectives.windows(2).all(|w| w[1] >= w[0]), "{objectives:?}");
    assert_eq!(o["objective"].as_f64().unwrap(), *objectives.last().unwrap());
    assert_eq!(o["planar"], true);
    assert_eq!(json["tolerant_area"], o["objective"], "the map is the best ranges'");
}

#[test]
fn a_degenerate_lock_in_a_range_leaves_nothing_and_is_the_worst_failure() {
    // The paper arm's full ranges hold joint 2 at ±180° (axes 1∥3∥4∥5), joint 4 at
    // ±180° (3∥5) and joint 6 at ±180° (3∥4∥5∥7): each lock leaves 5 effective joints
    // for the pose task (the DH table's α), so every attitude of every cube is lost.
    let dir = temp_dir();
    let out = dir.path().join("ftw.dexmap");
    let j = json_of(&[
        "tolerant",
        "--robot",
        "paper-7r",
        "--voxel",
        "3",
        "--attitudes",
        "uniform:8",
        "--samples",
        "20000",
        "--quiet",
        "--json",
        "--out",
        s(&out),
    ]);
    assert_eq!(j["tolerant_cubes"], 0, "{j}");
    let before = j["cubes_before"].as_u64().unwrap();
    assert!(before > 100, "{j}");
    // Every cube's worst failure removes all its attitudes: the degenerate joint 2, or
    // joint 1 where it removes as many (a tie goes to the lower joint); never a joint
    // numbered above 2.
    let worst = j["worst_failures"].as_array().unwrap();
    assert!(worst.iter().all(|w| w["joint"] == 1 || w["joint"] == 2), "{j}");
    let counted: u64 = worst.iter().map(|w| w["cubes"].as_u64().unwrap()).sum();
    assert_eq!(counted, before, "{j}");
    let degenerate: Vec<&str> = j["degenerate"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_str().unwrap())
        .collect();
    for joint in ["joint 2 ", "joint 4 ", "joint 6 "] {
        assert!(
            degenerate.iter().any(|d| d.starts_with(joint)),
            "{joint}: {degenerate:?}"
        );
    }
}
