//! Attitude sets (docs/conventions.md §4): the paper's Euler grid and the uniform super-Fibonacci set.
use crate::common;

use common::fnv1a;
use dexspace::attitude::{AttitudeError, AttitudeKind, AttitudeSet, dexterity_standard_error};
use nalgebra::{Matrix3, Rotation3, Vector3};
use std::f64::consts::PI;

/// Rz(a)·Ry(b)·Rx(c) written out entry by entry (textbook rotation matrices).
fn zyx_by_hand(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    let (sa, ca) = a.sin_cos();
    let (sb, cb) = b.sin_cos();
    let (sc, cc) = c.sin_cos();
    let rz = Matrix3::new(ca, -sa, 0.0, sa, ca, 0.0, 0.0, 0.0, 1.0);
    let ry = Matrix3::new(cb, 0.0, sb, 0.0, 1.0, 0.0, -sb, 0.0, cb);
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cc, -sc, 0.0, sc, cc);
    let mut out = Matrix3::<f64>::zeros();
    // Explicit triple loop so the test does not rely on nalgebra's product either.
    let mut zy = Matrix3::<f64>::zeros();
    for r in 0..3 {
        for col in 0..3 {
            zy[(r, col)] = (0..3).map(|k| rz[(r, k)] * ry[(k, col)]).sum::<f64>();
        }
    }
    for r in 0..3 {
        for col in 0..3 {
            out[(r, col)] = (0..3).map(|k| zy[(r, k)] * rx[(k, col)]).sum::<f64>();
        }
    }
    out
}

#[test]
fn euler_grid_72_has_125_attitudes_in_documented_order() {
    let set = AttitudeSet::euler_grid(72.0).unwrap();
    assert_eq!(set.len(), 125);
    assert!(!set.is_empty());
    let step = 72f64.to_radians();
    assert_eq!(set.euler(0), Some((0.0, 0.0, 0.0)));
    // gamma innermost: the second attitude only moves gamma.
    let (a1, b1, g1) = set.euler(1).unwrap();
    assert_eq!((a1, b1), (0.0, 0.0));
    assert!((g1 - step).abs() < 1e-15);
    // alpha outermost: index 25 is the first with alpha = Δ.
    let (a25, b25, g25) = set.euler(25).unwrap();
    assert!((a25 - step).abs() < 1e-15 && b25 == 0.0 && g25 == 0.0);
    let last = set.euler(124).unwrap();
    let v = 288f64.to_radians();
    assert!((last.0 - v).abs() < 1e-12 && (last.1 - v).abs() < 1e-12 && (last.2 - v).abs() < 1e-12);
    assert_eq!(set.euler(125), None);
    assert!(set.rotation(125).is_none());
    let mut seen = 0;
    for (i, r) in set.iter().enumerate() {
        let (a, b, g) = set.euler(i).unwrap();
        // Angles are multiples of Δ in [0, 2π).
        for x in [a, b, g] {
            let k = x / step;
            assert!((k - k.round()).abs() < 1e-9 && (0.0..2.0 * PI - 1e-9).contains(&x));
        }
        let expected = zyx_by_hand(a, b, g);
        assert!((r.matrix() - expected).norm() < 1e-12, "attitude {i}");
        seen += 1;
    }
    assert_eq!(seen, 125);
}

#[test]
fn euler_grid_duplicates_are_counted() {
    // Δ = 72° does not divide 180°: (a, b, c) ≡ (a+π, π-b, c+π) never maps onto the
    // grid and b = ±90° never occurs, so all 125 are distinct.
    assert_eq!(AttitudeSet::euler_grid(72.0).unwrap().quality().distinct, 125);
    // Δ = 90°: the 64 triples are rotations by multiples of 90° about the axes, i.e.
    // the 24 rotations of the cube (b ∈ {0, 180}: 16; b = 90: depends on a-c only, 4;
    // b = 270: a+c only, 4).
    let q90 = AttitudeSet::euler_grid(90.0).unwrap().quality();
    assert_eq!(q90.distinct, 24);
    assert!(q90.distinct < 64);
    // Δ = 60°: no gimbal lock, every rotation appears exactly twice: 216 / 2.
    assert_eq!(AttitudeSet::euler_grid(60.0).unwrap().quality().distinct, 108);
    // Δ = 45°: b ∈ {0,45,135,180,225,315} pair up: 3 pairs × 64 = 192; b = 90 and
    // b = 270 give 8 rotations each: 208.
    assert_eq!(AttitudeSet::euler_grid(45.0).unwrap().quality().distinct, 208);
    // The cube group's nearest neighbours are all 90° apart.
    assert!((q90.nn_min - PI / 2.0).abs() < 1e-9 && (q90.nn_max - PI / 2.0).abs() < 1e-9);
}

#[test]
fn euler_grid_rejects_bad_steps() {
    assert_eq!(
        AttitudeSet::euler_grid(0.0).unwrap_err(),
        AttitudeError::InvalidStep(0.0)
    );
    assert!(matches!(
        AttitudeSet::euler_grid(-5.0),
        Err(AttitudeError::InvalidStep(_))
    ));
    assert!(matches!(
        AttitudeSet::euler_grid(f64::NAN),
        Err(AttitudeError::InvalidStep(_))
    ));
    assert!(matches!(
        AttitudeSet::euler_grid(f64::INFINITY),
        Err(AttitudeError::InvalidStep(_))
    ));
    let err = AttitudeSet::euler_grid(7.0).unwrap_err();
    assert!(matches!(err, AttitudeError::StepDoesNotDivide360 { .. }));
    assert!(err.to_string().contains("7"), "{err}");
    assert!(matches!(
        AttitudeSet::euler_grid(400.0),
        Err(AttitudeError::StepDoesNotDivide360 { .. })
    ));
    // A step so small that the grid would be enormous.
    let err = AttitudeSet::euler_grid(0.1).unwrap_err();
    assert!(matches!(err, AttitudeError::TooMany { .. }), "{err}");
    assert!(err.to_string().contains("46656000000"), "{err}");
    // Δ = 360° is the identity alone.
    let one = AttitudeSet::euler_grid(360.0).unwrap();
    assert_eq!(one.len(), 1);
    assert!(one.quality().nn_mean.is_nan());
}

#[test]
fn uniform_set_basic_properties() {
    assert_eq!(AttitudeSet::uniform(0).unwrap_err(), AttitudeError::ZeroCount);
    let set = AttitudeSet::uniform(500).unwrap();
    assert_eq!(set.len(), 500);
    assert_eq!(set.kind(), AttitudeKind::Uniform { count: 500 });
    assert!(set.euler(0).is_none());
    for r in &set {
        let m = r.matrix();
        assert!((m.transpose() * m - Matrix3::identity()).norm() < 1e-12);
        assert!((m.determinant() - 1.0).abs() < 1e-12);
    }
    // Deterministic.
    let again = AttitudeSet::uniform(500).unwrap();
    assert_eq!(set.rotations(), again.rotations());
    assert_eq!(set.quality().distinct, 500);
}

#[test]
fn uniform_set_is_far_more_even_than_euler_grid() {
    let uniform = AttitudeSet::uniform(500).unwrap().quality();
    let ratio_uniform = uniform.nn_max / uniform.nn_min;
    assert!(ratio_uniform < 3.0, "uniform nn max/min = {ratio_uniform}: {uniform:?}");
    // Euler grids without duplicates against uniform sets of the same size: the grid
    // crowds rotations near gimbal lock (beta = 72° or 80°), so its nearest-neighbour
    // spread is at least twice as wide.
    for (step, count) in [(72.0, 125), (40.0, 729)] {
        let euler = AttitudeSet::euler_grid(step).unwrap().quality();
        let uniform = AttitudeSet::uniform(count).unwrap().quality();
        assert_eq!(euler.distinct, count);
        let (ratio_euler, ratio_uniform) = (euler.nn_max / euler.nn_min, uniform.nn_max / uniform.nn_min);
        assert!(
            ratio_euler > 1.8 * ratio_uniform,
            "euler {euler:?} vs uniform {uniform:?}"
        );
        assert!(
            uniform.nn_min > 1.5 * euler.nn_min,
            "euler {euler:?} vs uniform {uniform:?}"
        );
    }
    // With duplicates (Δ = 45°) 304 of the 512 triples are wasted.
    assert_eq!(AttitudeSet::euler_grid(45.0).unwrap().quality().distinct, 208);
}

#[test]
fn uniform_set_matches_haar_measure() {
    let n = 500;
    let set = AttitudeSet::uniform(n).unwrap();
    // Rotation vectors of a Haar-distributed rotation have mean 0; each component
    // has variance E[θ²]/3 = (π²/3 + 2)/3 (θ has density (1 - cos θ)/π on [0, π]).
    let sigma = ((PI * PI / 3.0 + 2.0) / 3.0).sqrt();
    let mean: Vector3<f64> = set.iter().map(|r| r.scaled_axis()).sum::<Vector3<f64>>() / n as f64;
    for c in mean.iter() {
        assert!(c.abs() < 3.0 * sigma / (n as f64).sqrt(), "mean rotation vector {mean}");
    }
    // Fraction of rotations within θ of the identity vs the Haar CDF (θ - sin θ)/π.
    for theta in [0.5, 1.0, 1.5, 2.0, 2.5, 3.0] {
        let p = (theta - f64::sin(theta)) / PI;
        let inside = set.iter().filter(|r| r.angle() <= theta).count() as f64 / n as f64;
        let three_sigma = 3.0 * (p * (1.0 - p) / n as f64).sqrt();
        assert!(
            (inside - p).abs() <= three_sigma,
            "θ = {theta}: {inside} vs {p} ± {three_sigma}"
        );
    }
}

#[test]
fn quality_matches_brute_force() {
    let set = AttitudeSet::uniform(200).unwrap();
    let q = set.quality();
    let nn: Vec<f64> = (0..set.len())
        .map(|i| {
            (0..set.len())
                .filter(|&j| j != i)
                .map(|j| {
                    let d = set.rotation(i).unwrap().transpose() * set.rotation(j).unwrap();
                    d.angle()
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let min = nn.iter().copied().fold(f64::INFINITY, f64::min);
    let max = nn.iter().copied().fold(0.0, f64::max);
    let mean = nn.iter().sum::<f64>() / nn.len() as f64;
    assert!(
        (q.nn_min - min).abs() < 1e-7 && (q.nn_max - max).abs() < 1e-7,
        "{q:?} vs {min} {max}"
    );
    assert!((q.nn_mean - mean).abs() < 1e-7);
}

#[test]
fn nearest_finds_members_and_neighbours() {
    let set = AttitudeSet::uniform(300).unwrap();
    for i in [0, 17, 299] {
        let (j, angle) = set.nearest(set.rotation(i).unwrap());
        assert_eq!(j, i);
        assert!(angle < 1e-7);
    }
    // A small perturbation of a member stays nearest to it, at the perturbation angle.
    let base = *set.rotation(42).unwrap();
    let perturbed = base * Rotation3::from_axis_angle(&Vector3::y_axis(), 1e-3);
    let (j, angle) = set.nearest(&perturbed);
    assert_eq!(j, 42);
    assert!((angle - 1e-3).abs() < 1e-12, "{angle}");
    // Euler grid: identity is member 0.
    let grid = AttitudeSet::euler_grid(72.0).unwrap();
    assert_eq!(grid.nearest(&Rotation3::identity()).0, 0);
}

#[test]
fn parse_and_spec_string_round_trip() {
    for (text, spec, len) in [
        ("euler:72", "euler:72", 125),
        ("72", "euler:72", 125),
        (" euler:90 ", "euler:90", 64),
        ("uniform:500", "uniform:500", 500),
        ("euler:22.5", "euler:22.5", 16 * 16 * 16),
    ] {
        let set = AttitudeSet::parse(text).unwrap();
        assert_eq!(set.spec_string(), spec);
        assert_eq!(set.len(), len);
        let again = AttitudeSet::parse(&set.spec_string()).unwrap();
        assert_eq!(again.fingerprint(), set.fingerprint());
    }
    for (text, needle) in [
        ("euler:abc", "abc"),
        ("uniform:many", "many"),
        ("uniform:-3", "-3"),
        ("hopf:100", "hopf"),
        ("euler:7", "7"),
        ("", "``"),
    ] {
        let err = AttitudeSet::parse(text).unwrap_err();
        assert!(err.to_string().contains(needle), "{text}: {err}");
    }
    assert_eq!(AttitudeSet::parse("uniform:0").unwrap_err(), AttitudeError::ZeroCount);
}

#[test]
fn fingerprint_is_stable_and_distinguishes_sets() {
    let e72 = AttitudeSet::euler_grid(72.0).unwrap();
    let u125 = AttitudeSet::uniform(125).unwrap();
    assert_eq!(e72.fingerprint(), fnv1a(b"dexspace-attitudes-v1:euler:72"));
    assert_eq!(u125.fingerprint(), fnv1a(b"dexspace-attitudes-v1:uniform:125"));
    assert_ne!(e72.fingerprint(), u125.fingerprint());
    assert_ne!(
        AttitudeSet::euler_grid(90.0).unwrap().fingerprint(),
        AttitudeSet::euler_grid(45.0).unwrap().fingerprint()
    );
}

#[test]
fn standard_error_of_dexterity() {
    // docs/conventions.md §4: about 0.045 at N = 125 for D = 0.5.
    assert!((dexterity_standard_error(0.5, 125) - (0.25f64 / 125.0).sqrt()).abs() < 1e-15);
    assert!((dexterity_standard_error(0.5, 125) - 0.0447).abs() < 1e-4);
    assert_eq!(dexterity_standard_error(0.0, 125), 0.0);
    assert_eq!(dexterity_standard_error(1.0, 125), 0.0);
    assert!(dexterity_standard_error(0.3, 0).is_infinite());
}
