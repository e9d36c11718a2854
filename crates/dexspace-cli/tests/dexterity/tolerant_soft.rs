//! The soft tolerant volume (`tolerant --optimise-ranges --soft`,
//! `tolerant::build_soft`): on the planar 3R with unit links, against the closed
//! form of each lock's reach (docs/fault-tolerance.md) at the scan's coarse samples;
//! the map it builds is `build`'s; it is not flat where the area is 0; the CLI flags
//! `--soft` and `--from-given`.

use super::tolerant::{A, VOXEL, planar_json, pre_failure, range_args};
use crate::common;

use common::{fixture, fixture_robot, rejects, s, temp_dir};
use dexspace::attitude::AttitudeSet;
use dexspace::dexterity::{MapRequest, NoProgress};
use dexspace::grid::VoxelSize;
use dexspace::tolerant::{self, JointRange, TolerantRequest};
use std::f64::consts::{PI, TAU};

/// The scan's default coarse step (rad), restated: 128 samples a turn.
const STEP: f64 = TAU / 128.0;

/// The coarse lock samples of `[lo, hi]` (rad): `K + 1` evenly spaced values, `K`
/// the power of two with spacing at most `STEP`.
fn samples(r: [f64; 2]) -> Vec<f64> {
    let k = (((r[1] - r[0]) / STEP).ceil() as usize).next_power_of_two();
    (0..=k).map(|i| r[0] + (r[1] - r[0]) * i as f64 / k as f64).collect()
}

/// Joint `joint` (0-based) locked at `c` keeps `x`: joint 1, |x − (cos c, sin c)| ≤ 2;
/// joints 2 and 3, |x| ∈ [|L − 1|, L + 1] with L = 2|cos(c/2)|.
fn keeps(joint: usize, c: f64, x: [f64; 2]) -> bool {
    if joint == 0 {
        return (x[0] - c.cos()).hypot(x[1] - c.sin()) <= 2.0;
    }
    let (radius, l) = (x[0].hypot(x[1]), 2.0 * (c / 2.0).cos().abs());
    radius >= (l - 1.0).abs() && radius <= l + 1.0
}

/// The oracle's soft area (m²): over the cubes reached before a failure, the product
/// over joints of the share of the lock samples in A_i that keep the cube centre.
fn oracle_soft(a_deg: &[[f64; 2]; 3]) -> f64 {
    let a = a_deg.map(|r| r.map(f64::to_radians));
    let n = (3.0 / VOXEL).ceil() as i64 + 1;
    let mut sum = 0.0;
    for i in -n..=n {
        for j in -n..=n {
            let x = [i as f64 * VOXEL, j as f64 * VOXEL];
            if !pre_failure(x, &a) {
                continue;
            }
            sum += (0..3)
                .map(|p| {
                    let c = samples(a[p]);
                    c.iter().filter(|&&c| keeps(p, c, x)).count() as f64 / c.len() as f64
                })
                .product::<f64>();
        }
    }
    sum * VOXEL * VOXEL
}

fn request(a_deg: &[[f64; 2]; 3]) -> TolerantRequest {
    TolerantRequest {
        map: MapRequest {
            voxel: VoxelSize::new(VOXEL).unwrap(),
            attitudes: AttitudeSet::new("position".parse().unwrap()).unwrap(),
            samples: std::num::NonZeroUsize::new(20_000).unwrap(),
            ..MapRequest::default()
        },
        ranges: (0..3)
            .map(|j| JointRange {
                joint: j,
                lower: a_deg[j][0].to_radians(),
                upper: a_deg[j][1].to_radians(),
            })
            .collect(),
        ..TolerantRequest::default()
    }
}

#[test]
fn planar_3r_soft_area_matches_the_closed_form_at_the_lock_samples() {
    let arm = fixture_robot("planar_3r_unit.toml");
    let soft = tolerant::build_soft(&arm, &request(&A), &NoProgress).unwrap();
    let plain = tolerant::build(&arm, &request(&A), &NoProgress).unwrap();
    let expected = oracle_soft(&A);
    let got = soft.summary.soft_objective.unwrap();
    assert!(
        (got - expected).abs() < 1e-9,
        "soft area {got} m², oracle {expected} m²"
    );
    let area = plain.summary.tolerant_area.unwrap();
    let before = plain.summary.cubes_before as f64 * VOXEL * VOXEL;
    assert!(area < got && got < before, "{area} < {got} < {before}");
    // The soft score changes nothing else: the same map, worst failures and summary.
    assert_eq!(plain.summary.soft_objective, None);
    let summary = tolerant::TolerantSummary {
        soft_objective: None,
        ..soft.summary.clone()
    };
    assert_eq!(summary, plain.summary);
    assert_eq!(soft.worst, plain.worst);
    let bits = |t: &tolerant::Tolerant| {
        (0..t.map.len())
            .flat_map(|n| t.map.cell_bits(n).to_vec())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&soft), bits(&plain));
}

#[test]
fn the_soft_area_is_not_flat_where_the_area_is_0() {
    // The full turns: joint 2 or 3 at 180° leaves the unit circle, no cube centre, so
    // the area is 0; the soft area still counts the locks that keep each cube.
    let full = [[-180.0, 180.0]; 3];
    let arm = fixture_robot("planar_3r_unit.toml");
    let t = tolerant::build_soft(&arm, &request(&full), &NoProgress).unwrap();
    assert_eq!(t.summary.tolerant_cubes, 0);
    let expected = oracle_soft(&full);
    let got = t.summary.soft_objective.unwrap();
    assert!(expected > 1.0, "a non-trivial oracle: {expected} m²");
    assert!(
        (got - expected).abs() < 1e-9,
        "soft area {got} m², oracle {expected} m²"
    );
}

#[test]
fn optimise_ranges_with_the_soft_key_reports_it_and_climbs_lexicographically() {
    let dir = temp_dir();
    let extra = ["--optimise-ranges", "--soft", "--iterations", "3"].map(String::from);
    let json = planar_json(&extra, &dir.path().join("soft.dexmap"));
    let o = &json["optimise"];
    let history = o["history"].as_array().unwrap();
    let key = |h: &serde_json::Value| (h["objective"].as_f64().unwrap(), h["soft_objective"].as_f64().unwrap());
    let keys: Vec<(f64, f64)> = history.iter().map(key).collect();
    assert!(
        keys.windows(2).all(|w| w[1] >= w[0]),
        "(area, soft) never decreases: {keys:?}"
    );
    assert!(keys.iter().all(|k| k.1 >= k.0), "soft ≥ area: {keys:?}");
    assert_eq!(
        json["soft_objective"],
        history.last().unwrap()["soft_objective"],
        "{json}"
    );
    assert_eq!(json["tolerant_area"], o["objective"], "the map is the best ranges'");
}

#[test]
fn soft_needs_optimise_ranges() {
    let dir = temp_dir();
    let out = dir.path().join("x.dexmap");
    let robot = fixture("planar_3r_unit.toml");
    rejects(
        &[
            "tolerant",
            "--robot",
            s(&robot),
            "--attitudes",
            "position",
            "--soft",
            "--out",
            s(&out),
        ],
        &["--optimise-ranges"],
    );
}

#[test]
fn from_given_starts_at_the_given_ranges_and_searches_within_the_limits() {
    let dir = temp_dir();
    let given = [[-10.0, 30.0], [40.0, 120.0], [40.0, 120.0]];
    let mut extra = range_args(&given);
    extra.extend(["--optimise-ranges", "--from-given", "--iterations", "2"].map(String::from));
    let json = planar_json(&extra, &dir.path().join("given.dexmap"));
    let history = json["optimise"]["history"].as_array().unwrap();
    let start: Vec<[f64; 2]> = history[0]["ranges"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| [r[0].as_f64().unwrap().to_degrees(), r[1].as_f64().unwrap().to_degrees()])
        .collect();
    for (s, g) in start.iter().zip(&given) {
        assert!((s[0] - g[0]).abs() < 1e-9 && (s[1] - g[1]).abs() < 1e-9, "{start:?}");
    }
    // The steps are an eighth of each span: joint 1's 5°, joints 2 and 3's 10°, and
    // every move stays within the ±180° limits (not within the given ranges).
    for h in &history[1..] {
        for r in h["ranges"].as_array().unwrap() {
            let (lo, hi) = (r[0].as_f64().unwrap(), r[1].as_f64().unwrap());
            assert!(lo >= -PI - 1e-12 && hi <= PI + 1e-12 && lo < hi, "{h}");
        }
    }
}
