//! The fault-tolerance survey (issue "Beyond the paper", part 3): workspace cube
//! counts of a planar 2R arm against counts derived from its known geometry, the
//! invariants of the kept fraction and of dexterity under locking, determinism, and
//! the `dexspace survey` command.

use crate::common;

use common::png::assert_default_figure;
use common::{dexspace, in_pool, planar_2r, planar_2r_text, temp_dir, write_file};
use dexspace::attitude::AttitudeSet;
use dexspace::dexterity::{self, DexterityMap, NoProgress};
use dexspace::fault::lock_one;
use dexspace::model::builtin::paper_7r;
use dexspace::report::markdown;
use dexspace::survey::{Survey, SurveyError, SurveySettings, survey};
use std::collections::{HashMap, HashSet};
use std::f64::consts::{PI, TAU};

/// Upper arm and forearm of the planar test arm (m).
const L1: f64 = 3.0;
const L2: f64 = 2.0;

/// The planar 2R arm of `common::planar_2r_text` with these links: joint 1 at the
/// origin, joint 2 at (L1, 0, 0) of link 1, the tool L2 beyond joint 2; both axes along
/// z. Tool position `L1·e^{iθ1} + L2·e^{i(θ1+θ2)}` in the plane z = 0.
const FULL_TURNS: [[f64; 2]; 2] = [[-180.0, 180.0], [-180.0, 180.0]];

fn settings(angles: usize, voxel: f64, attitudes: &str, samples: usize) -> SurveySettings {
    SurveySettings {
        angles,
        voxel,
        attitudes: AttitudeSet::parse(attitudes).unwrap(),
        samples,
        seed: 7,
        max_memory: dexspace::memory::MemoryLimit::Available,
    }
}

/// The 2R survey used by several tests: 3 lock angles (−120°, 0°, 120°), 1 m cubes.
fn planar_survey() -> Survey {
    survey(
        &planar_2r(L1, L2, FULL_TURNS),
        &settings(3, 1.0, "uniform:4", 50_000),
        &NoProgress,
    )
    .unwrap()
}

/// Distance range `[near, far]` from `c` to the closed square of side 1 centred at
/// `(i, j)`.
fn square_distances(c: [f64; 2], i: i32, j: i32) -> (f64, f64) {
    let (lo, hi) = ([i as f64 - 0.5, j as f64 - 0.5], [i as f64 + 0.5, j as f64 + 0.5]);
    let mut near = 0.0;
    let mut far = 0.0;
    for a in 0..2 {
        let n = (lo[a] - c[a]).max(0.0).max(c[a] - hi[a]);
        let f = (c[a] - lo[a]).abs().max((hi[a] - c[a]).abs());
        near += n * n;
        far += f * f;
    }
    (near.sqrt(), far.sqrt())
}

fn squares_around(c: [f64; 2], reach: f64) -> impl Iterator<Item = (i32, i32)> {
    let r = reach.ceil() as i32 + 1;
    let (ci, cj) = (c[0].round() as i32, c[1].round() as i32);
    (ci - r..=ci + r).flat_map(move |i| (cj - r..=cj + r).map(move |j| (i, j)))
}

/// Bounds on the cube count of a circle of radius `r` about `c` (1 m cubes, z = 0)
/// sampled at `n` uniform angles: `upper` counts every square the circle touches
/// (analytic: nearest distance ≤ r ≤ farthest distance); `lower` counts those holding
/// at least 0.1 % of the circle, measured by 200 000 evenly spaced points. A square
/// with fraction f is missed by n uniform samples with probability (1 − f)^n ≤ e^−50.
fn circle_bounds(c: [f64; 2], r: f64) -> (usize, usize) {
    let upper = squares_around(c, r)
        .filter(|&(i, j)| {
            let (near, far) = square_distances(c, i, j);
            near <= r && r <= far
        })
        .count();
    let k = 200_000;
    let mut counts: HashMap<(i64, i64), usize> = HashMap::new();
    for n in 0..k {
        let t = TAU * (n as f64 + 0.5) / k as f64;
        let (x, y) = (c[0] + r * t.cos(), c[1] + r * t.sin());
        *counts
            .entry(((x + 0.5).floor() as i64, (y + 0.5).floor() as i64))
            .or_default() += 1;
    }
    let lower = counts.values().filter(|&&n| n as f64 / k as f64 >= 1e-3).count();
    (lower, upper)
}

/// Bounds on the cube count of the annulus `r_in ≤ r ≤ r_out` (1 m cubes): `upper`
/// counts every square the closed annulus touches; `lower` those whose overlap with
/// it is ≥ 0.1 m² by a 200 × 200 midpoint rule. The 2R arm's sample density is at
/// least 1/(2π²·L1·L2) per m² per sample, so 50 000 samples put ≥ 36 expected
/// samples in such a square.
fn annulus_bounds(r_in: f64, r_out: f64) -> (usize, usize) {
    let mut lower = 0;
    let mut upper = 0;
    let m = 200;
    for (i, j) in squares_around([0.0, 0.0], r_out) {
        let (near, far) = square_distances([0.0, 0.0], i, j);
        if !(near <= r_out && far >= r_in) {
            continue;
        }
        upper += 1;
        let mut inside = 0;
        for a in 0..m {
            for b in 0..m {
                let x = i as f64 - 0.5 + (a as f64 + 0.5) / m as f64;
                let y = j as f64 - 0.5 + (b as f64 + 0.5) / m as f64;
                let r = x.hypot(y);
                inside += (r >= r_in && r <= r_out) as usize;
            }
        }
        if inside as f64 / (m * m) as f64 >= 0.1 {
            lower += 1;
        }
    }
    (lower, upper)
}

#[test]
fn planar_2r_cube_counts_match_the_annulus_and_the_circles() {
    let s = planar_survey();
    let (lower, upper) = annulus_bounds(L1 - L2, L1 + L2);
    let h = &s.healthy;
    assert!(
        lower <= h.cubes && h.cubes <= upper,
        "healthy annulus: {} cubes, expected {lower}..={upper}",
        h.cubes
    );
    assert_eq!(h.volume, h.cubes as f64, "1 m cubes: volume = cube count");
    // The annulus has area π(r_out² − r_in²) = 24π ≈ 75.4 m²: the cubes it touches cover more.
    assert!(
        lower as f64 > 0.8 * 24.0 * PI && upper as f64 > 24.0 * PI,
        "{lower}..={upper}"
    );

    assert_eq!(s.cases.len(), 6);
    for c in &s.cases {
        let l = c.lock.as_ref().unwrap();
        let phi = l.value;
        let (centre, radius) = match l.number {
            // Joint 1 held at φ: joint 2 sweeps a circle of radius L2 about L1·e^{iφ}.
            1 => ([L1 * phi.cos(), L1 * phi.sin()], L2),
            // Joint 2 held at φ: the rigid arm sweeps a circle of radius |L1 + L2·e^{iφ}|.
            2 => ([0.0, 0.0], (L1 * L1 + L2 * L2 + 2.0 * L1 * L2 * phi.cos()).sqrt()),
            n => panic!("joint {n}"),
        };
        let (lower, upper) = circle_bounds(centre, radius);
        assert!(
            lower <= c.cubes && c.cubes <= upper,
            "{} at {}: {} cubes, expected {lower}..={upper}",
            l.label(),
            l.value_text(),
            c.cubes
        );
        assert_eq!(c.volume, c.cubes as f64);
        // Every point of the circle is a healthy workspace point: nearly every ring cube
        // is a healthy cube (Monte Carlo may miss a thin corner of the healthy sampling).
        assert!(c.shared_cubes <= c.cubes);
        assert!(c.shared_cubes as f64 >= 0.9 * c.cubes as f64, "{c:?}");
        assert!((c.workspace_kept - c.shared_cubes as f64 / h.cubes as f64).abs() < 1e-15);
    }
}

#[test]
fn planar_2r_lock_values_are_bin_midpoints() {
    let s = planar_survey();
    for (n, c) in s.cases.iter().enumerate() {
        let l = c.lock.as_ref().unwrap();
        assert_eq!(l.number, n / 3 + 1);
        assert_eq!(l.angle_index, n % 3);
        let want = [-120.0, 0.0, 120.0][n % 3];
        assert!((l.degrees().unwrap() - want).abs() < 1e-9, "{l:?}");
    }
    // Asymmetric limits: [−90°, 30°] in 3 bins of 40° → −70°, −30°, 10°; joint 1 over
    // [0°, 90°] in 3 bins → 15°, 45°, 75°.
    let arm = planar_2r(L1, L2, [[0.0, 90.0], [-90.0, 30.0]]);
    let s = survey(&arm, &settings(3, 1.0, "uniform:2", 2_000), &NoProgress).unwrap();
    let got: Vec<f64> = s
        .cases
        .iter()
        .map(|c| c.lock.as_ref().unwrap().degrees().unwrap())
        .collect();
    for (g, w) in got.iter().zip([15.0, 45.0, 75.0, -70.0, -30.0, 10.0]) {
        assert!((g - w).abs() < 1e-9, "{got:?}");
    }
}

#[test]
fn workspace_kept_is_at_most_one_and_one_for_the_healthy_arm() {
    let s = planar_survey();
    assert_eq!(s.healthy.workspace_kept, 1.0);
    assert_eq!(s.healthy.shared_cubes, s.healthy.cubes);
    assert!(s.healthy.lock.is_none());
    for c in &s.cases {
        assert!((0.0..=1.0).contains(&c.workspace_kept), "{c:?}");
        assert!((0.0..=1.0).contains(&c.mean_dexterity), "{c:?}");
    }
    // Summaries are the minimum and the mean over each joint's three cases.
    for j in &s.joints {
        let own: Vec<_> = s
            .cases
            .iter()
            .filter(|c| c.lock.as_ref().unwrap().joint == j.joint)
            .collect();
        assert_eq!(own.len(), 3);
        let min = own.iter().map(|c| c.workspace_kept).fold(f64::INFINITY, f64::min);
        let mean = own.iter().map(|c| c.volume).sum::<f64>() / 3.0;
        assert_eq!(j.worst_workspace_kept, min);
        assert!((j.mean_volume - mean).abs() < 1e-9);
    }
    let csv = s.csv_rows();
    assert_eq!(csv.len(), 7);
    assert_eq!(csv[0][0], 0.0, "the healthy row has joint 0");
    assert!(csv[0][1].is_nan());
    assert_eq!(csv[0][4], 1.0);
}

fn shared_means(locked: &DexterityMap, healthy: &DexterityMap) -> (usize, f64, f64) {
    let (mut n, mut a, mut b) = (0, 0.0, 0.0);
    for c in locked.cells() {
        if let (Some(dl), Some(dh)) = (locked.dexterity(c.key), healthy.dexterity(c.key)) {
            n += 1;
            a += dl;
            b += dh;
        }
    }
    (n, a / n as f64, b / n as f64)
}

#[test]
fn paper_7r_locking_never_raises_dexterity_on_shared_cubes() {
    let arm = paper_7r();
    // One lock angle per joint: the midpoint of ±180°, i.e. 0°.
    let st = settings(1, 2.0, "uniform:16", 20_000);
    let s = survey(&arm, &st, &NoProgress).unwrap();
    assert_eq!(s.cases.len(), 7);
    for c in &s.cases {
        assert!(c.shared_cubes > 0, "{c:?}");
        assert!(
            c.shared_mean_dexterity <= c.healthy_shared_mean_dexterity + 1e-12,
            "{}: {} > {} healthy on the same cubes",
            c.lock.as_ref().unwrap().label(),
            c.shared_mean_dexterity,
            c.healthy_shared_mean_dexterity
        );
    }
    // An independent recomputation for joint 4 held at 0°: build both maps directly and
    // compare them cube by cube.
    let ms = st.map_settings();
    let healthy = dexterity::build(&arm, &ms, &NoProgress).unwrap();
    let locked = dexterity::build(&lock_one(&arm, 3, 0.0).unwrap(), &ms, &NoProgress).unwrap();
    let (n, dl, dh) = shared_means(&locked, &healthy);
    let case = s.case(3, 0).unwrap();
    assert_eq!(case.lock.as_ref().unwrap().value, 0.0);
    assert_eq!(case.cubes, locked.len());
    assert_eq!(s.healthy.cubes, healthy.len());
    assert_eq!(case.shared_cubes, n);
    assert!((case.shared_mean_dexterity - dl).abs() < 1e-12);
    assert!((case.healthy_shared_mean_dexterity - dh).abs() < 1e-12);
    assert!((case.mean_dexterity - locked.mean_dexterity()).abs() < 1e-12);
    assert!(dl < dh, "locking joint 4 must cost dexterity: {dl} vs {dh}");
    // Per (cube, attitude): what the locked arm reaches the healthy arm reaches too,
    // up to the healthy map's IK false negatives (1.4 % of them at these settings).
    let (mut reached, mut not_in_healthy) = (0, 0);
    for c in locked.cells() {
        if healthy.cell_index(c.key).is_none() {
            continue;
        }
        for a in 0..locked.attitude_count() {
            if locked.reached(c.key, a) == Some(true) {
                reached += 1;
                not_in_healthy += (healthy.reached(c.key, a) == Some(false)) as usize;
            }
        }
    }
    assert!(reached > 0);
    assert!(
        (not_in_healthy as f64) < 0.04 * reached as f64,
        "{not_in_healthy} of {reached}"
    );
    // The costliest failure is the case with the lowest mean dexterity.
    let min = s.cases.iter().map(|c| c.mean_dexterity).fold(f64::INFINITY, f64::min);
    assert_eq!(s.costliest_case().mean_dexterity, min);
}

#[test]
fn same_seed_same_survey_whatever_the_thread_count() {
    let arm = planar_2r(L1, L2, FULL_TURNS);
    let st = settings(2, 0.5, "uniform:8", 8_000);
    let one = in_pool(1, || survey(&arm, &st, &NoProgress).unwrap());
    let two = in_pool(2, || survey(&arm, &st, &NoProgress).unwrap());
    let again = in_pool(3, || survey(&arm, &st, &NoProgress).unwrap());
    assert_eq!(one, two);
    assert_eq!(one, again);
    assert_eq!(markdown::survey(&one), markdown::survey(&two));
    let other = survey(&arm, &SurveySettings { seed: 8, ..st.clone() }, &NoProgress).unwrap();
    assert_eq!(other.seed, 8);
}

#[test]
fn bad_settings_are_refused_with_the_field_named() {
    let arm = planar_2r(L1, L2, FULL_TURNS);
    let good = settings(2, 1.0, "uniform:2", 1_000);
    let cases = [
        (
            SurveySettings {
                angles: 0,
                ..good.clone()
            },
            "angles",
        ),
        (
            SurveySettings {
                voxel: 0.0,
                ..good.clone()
            },
            "voxel",
        ),
        (
            SurveySettings {
                voxel: -1.0,
                ..good.clone()
            },
            "voxel",
        ),
        (
            SurveySettings {
                voxel: f64::NAN,
                ..good.clone()
            },
            "voxel",
        ),
        (
            SurveySettings {
                samples: 0,
                ..good.clone()
            },
            "samples",
        ),
    ];
    for (st, field) in cases {
        match survey(&arm, &st, &NoProgress) {
            Err(e @ SurveyError::Settings { .. }) => assert!(e.to_string().contains(field), "{e}"),
            other => panic!("{field}: {other:?}"),
        }
    }
    // One joint: locking it would leave nothing free.
    let one = lock_one(&arm, 0, 0.0).unwrap();
    assert!(matches!(
        survey(&one, &good, &NoProgress),
        Err(SurveyError::Settings { field: "model", .. })
    ));
}

#[test]
fn cli_survey_writes_csv_markdown_and_heat_maps() {
    let dir = temp_dir();
    let robot = write_file(dir.path(), "arm.toml", &planar_2r_text(L1, L2, FULL_TURNS));
    let out = dir.path().join("out");
    let args = [
        "survey",
        "--robot",
        &robot,
        "--angles",
        "2",
        "--voxel",
        "1",
        "--attitudes",
        "uniform:4",
        "--samples",
        "5000",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ];
    let run = dexspace(&args);
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    // One progress line per case on stderr.
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(stderr.lines().filter(|l| l.starts_with('[')).count(), 5, "{stderr}");
    let json: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(json["cases"].as_array().unwrap().len(), 4);
    assert_eq!(json["healthy"]["workspace_kept"], 1.0);

    let csv = std::fs::read_to_string(out.join("survey.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "joint,lock_deg,volume_m3,mean_dexterity,workspace_kept,cubes,lock_value"
    );
    assert_eq!(lines.len(), 1 + 1 + 2 * 2);
    assert!(lines[1].starts_with("0,NaN,"), "{}", lines[1]);
    let joint_2_first: Vec<&str> = lines[4].split(',').collect();
    assert_eq!(joint_2_first[0], "2");
    assert_eq!(joint_2_first[1].parse::<f64>().unwrap(), -90.0);
    assert_eq!(
        joint_2_first[5].parse::<usize>().unwrap() as u64,
        json["cases"][2]["cubes"].as_u64().unwrap()
    );

    let md = std::fs::read_to_string(out.join("survey.md")).unwrap();
    assert!(md.contains("# Fault-tolerance survey of `planar-2r`"));
    assert!(md.contains("## Costliest failure"));
    assert!(md.contains("| joint 2 | -90.00° |"), "{md}");
    for png in ["survey_dexterity.png", "survey_volume.png", "survey_curve.png"] {
        assert_default_figure(&out.join(png));
    }
    // No temporary files are left behind.
    let names: HashSet<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    // The four files of the demo's survey and the curve of mean D against the lock value.
    assert_eq!(names.len(), 5, "{names:?}");
}

#[test]
fn cli_survey_bad_input_exits_2() {
    let dir = temp_dir();
    let robot = write_file(dir.path(), "arm.toml", &planar_2r_text(L1, L2, FULL_TURNS));
    let out = dir.path().to_str().unwrap().to_string();
    for (extra, needle) in [
        (&["--angles", "0"][..], "--angles 0"),
        (&["--voxel", "0"][..], "--voxel 0"),
        (&["--voxel=-1"][..], "--voxel -1"),
        (&["--samples", "0"][..], "--samples 0"),
        (&["--attitudes", "uniform:0"][..], "--attitudes"),
        (&["--lock", "1=0"][..], "at least 2"),
    ] {
        let mut args = vec!["survey", "--robot", &robot, "--out", &out, "--quiet"];
        args.extend_from_slice(extra);
        let run = dexspace(&args);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(run.stdout.is_empty());
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(stderr.contains(needle), "{args:?}: `{needle}` not in {stderr}");
    }
    assert!(!dir.path().join("survey.csv").exists());
}
