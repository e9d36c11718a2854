use super::*;
use crate::kinematics::tool_pose;
use crate::model::builtin;
use crate::model::file::parse_toml;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;

/// The planar 3R with unit links, no limits (±180°: a full turn).
fn unit_planar_3r() -> Model {
    let joint = "[[joints]]\na = 1.0\nalpha = 0.0\nd = 0.0\ntheta = 0.0\n";
    let text = format!("name = \"unit-3r\"\nconvention = \"standard-dh\"\n{joint}{joint}{joint}");
    parse_toml(&text, "unit-3r").unwrap()
}

fn position_scan(model: &Model, joint: usize, target: Vector3<Real>) -> Vec<[Real; 2]> {
    let family = LockFamily::new(model, joint, -PI, PI, &LockScanOptions::default()).unwrap();
    let scanner = family.scanner(TaskMask::Position).unwrap();
    let mut scratch = scanner.scratch();
    scanner.ranges(&LockTarget::Position(target), &mut scratch)
}

/// The oracle's set for a lock of joint 2 or 3 of the unit planar 3R, the tool at
/// radius `r`: `|x| ∈ [|L − 1|, L + 1]` with `L = |1 + e^{ic}| = 2|cos(c/2)|`, so
/// `α ≤ |c| ≤ β` with `α = 2 acos(min(1, (1 + r)/2))`, `β = 2 acos(|1 − r|/2)`.
fn annulus_oracle(r: Real) -> Vec<[Real; 2]> {
    let alpha = 2.0 * ((1.0 + r) / 2.0).min(1.0).acos();
    let beta = 2.0 * ((1.0 - r).abs() / 2.0).acos();
    if alpha == 0.0 {
        vec![[-beta, beta]]
    } else {
        vec![[-beta, -alpha], [alpha, beta]]
    }
}

fn assert_ranges(got: &[[Real; 2]], want: &[[Real; 2]], tolerance: Real, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: {got:?} against {want:?}");
    for (g, w) in got.iter().zip(want) {
        assert!(
            (g[0] - w[0]).abs() <= tolerance && (g[1] - w[1]).abs() <= tolerance,
            "{what}: {got:?} against {want:?}"
        );
    }
}

#[test]
fn planar_3r_lock_ranges_match_the_annuli() {
    let arm = unit_planar_3r();
    // Ends from LM at 1e-6 m: |dL/dc| = |sin(c/2)| ≥ 0.2 at these radii, so ≤ 1e-5 rad.
    for r in [0.3, 0.8, 1.5, 2.7] {
        let target = Vector3::new(r * 0.6, r * 0.8, 0.0);
        for joint in [1, 2] {
            let got = position_scan(&arm, joint, target);
            assert_ranges(
                &got,
                &annulus_oracle(r),
                1e-5,
                &format!("joint {} at r = {r}", joint + 1),
            );
        }
    }
}

#[test]
fn planar_3r_joint_1_lock_range_is_the_disc_window() {
    let arm = unit_planar_3r();
    // |x − (cos c, sin c)| ≤ 2 ⇔ cos(c − φ) ≥ (r² − 3) / (2r): a window around φ,
    // everything for r ≤ 1. φ = 2.8 puts the window across ±π (two intervals).
    let (r, phi): (Real, Real) = (2.5, 2.8);
    let half = ((r * r - 3.0) / (2.0 * r)).acos();
    let want = [[-PI, phi + half - 2.0 * PI], [phi - half, PI]];
    let got = position_scan(&arm, 0, Vector3::new(r * phi.cos(), r * phi.sin(), 0.0));
    assert_ranges(&got, &want, 1e-5, "joint 1");
    let inside = position_scan(&arm, 0, Vector3::new(0.5, 0.2, 0.0));
    assert_ranges(&inside, &[[-PI, PI]], 0.0, "joint 1, r ≤ 1");
    let outside = position_scan(&arm, 1, Vector3::new(3.5, 0.0, 0.0));
    assert!(outside.is_empty(), "{outside:?}");
}

/// Whether `c` lies in one of `ranges`, with slack `slack`.
fn covered(ranges: &[[Real; 2]], c: Real, slack: Real) -> bool {
    ranges.iter().any(|r| c >= r[0] - slack && c <= r[1] + slack)
}

/// The slow second implementation: lock at each of `n + 1` values and ask the
/// analytic solver afresh.
fn brute_force(arm: &Model, joint: usize, pose: &Pose, n: usize) -> Vec<(Real, bool)> {
    (0..=n)
        .map(|i| {
            let c = -PI + 2.0 * PI * i as Real / n as Real;
            let locked = fault::lock_one(arm, joint, c).unwrap();
            let reached = AnalyticIk::new(&locked).is_some_and(|ik| ik.reachable(pose));
            (c, reached)
        })
        .collect()
}

#[test]
fn paper_arm_lock_ranges_agree_with_a_dense_brute_force_scan() {
    let arm = builtin::paper_7r();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(23);
    let options = LockScanOptions::default();
    let dense = 1024;
    let spacing = 2.0 * PI / dense as Real;
    for trial in 0..4 {
        let q: Vec<Real> = (0..7).map(|_| rng.random_range(-PI..PI)).collect();
        let pose = tool_pose(&arm, &q);
        for (joint, &qj) in q.iter().enumerate() {
            let family = LockFamily::new(&arm, joint, -PI, PI, &options).unwrap();
            let scanner = family.scanner(TaskMask::Full).unwrap();
            let mut scratch = scanner.scratch();
            let target = LockTarget::Pose(pose);
            let ranges = scanner.ranges(&target, &mut scratch);
            let what = format!("trial {trial}, joint {}: {ranges:?}", joint + 1);
            // The generating value is reached.
            assert!(covered(&ranges, qj, 1e-6), "{what}: q = {qj}");
            let truth = brute_force(&arm, joint, &pose, dense);
            for (i, &(c, reached)) in truth.iter().enumerate() {
                if reached {
                    assert!(covered(&ranges, c, 1e-6), "{what}: {c} reached but not covered");
                } else if covered(&ranges, c, -1e-6) {
                    // Only a gap narrower than the coarse step may hide inside a range.
                    let run = truth[..i].iter().rev().take_while(|t| !t.1).count()
                        + truth[i..].iter().take_while(|t| !t.1).count();
                    assert!((run as Real) * spacing < options.step, "{what}: {c} unreached inside");
                }
            }
            let exists = scanner.exists(&target, &mut scratch);
            assert_eq!(exists.is_some(), !ranges.is_empty(), "{what}");
            let full = ranges.len() == 1 && ranges[0] == [-PI, PI];
            assert_eq!(scanner.forall(&target, &mut scratch).is_ok(), full, "{what}");
        }
    }
}

#[test]
fn ranges_are_sorted_disjoint_and_inside_the_interval() {
    let arm = builtin::paper_7r();
    let q = [0.3, 1.2, -0.4, 0.9, 0.2, 1.4, -0.7];
    let pose = tool_pose(&arm, &q);
    let family = LockFamily::new(&arm, 3, -1.0, 2.0, &LockScanOptions::default()).unwrap();
    let scanner = family.scanner(TaskMask::Full).unwrap();
    let ranges = scanner.ranges(&LockTarget::Pose(pose), &mut scanner.scratch());
    assert!(covered(&ranges, q[3], 1e-6), "{ranges:?}");
    for w in ranges.windows(2) {
        assert!(w[0][1] < w[1][0], "{ranges:?}");
    }
    assert!(
        ranges.iter().all(|r| r[0] <= r[1] && r[0] >= -1.0 && r[1] <= 2.0),
        "{ranges:?}"
    );
}

#[test]
fn bad_ranges_are_refused() {
    let arm = builtin::paper_7r();
    let o = LockScanOptions::default();
    assert!(matches!(
        LockFamily::new(&arm, 1, 1.0, 0.5, &o),
        Err(LockScanError::Range { joint: 2, .. })
    ));
    assert!(matches!(
        LockFamily::new(&arm, 1, -4.0, 0.5, &o),
        Err(LockScanError::Range { .. })
    ));
    assert!(matches!(
        LockFamily::new(&arm, 9, 0.0, 0.5, &o),
        Err(LockScanError::Lock(_))
    ));
    let single = LockFamily::new(&arm, 1, 0.5, 0.5, &o).unwrap();
    assert_eq!(single.values(), [0.5]);
}

#[test]
fn coarse_to_fine_visits_every_sample_once() {
    for n in [1, 2, 3, 5, 9, 129] {
        let mut seen: Vec<usize> = coarse_to_fine(n).collect();
        assert_eq!(seen[0], 0);
        seen.sort_unstable();
        assert_eq!(seen, (0..n).collect::<Vec<_>>(), "n = {n}");
    }
}
