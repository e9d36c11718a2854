//! Singular wrists and double roots of the analytic IK (issue 25 item 4), on the
//! Unimation PUMA 560 shipped in robots/puma560.toml: FK against the pose published
//! for the toolbox's named configurations (derived by hand from the DH table),
//! every reachable target reached (FK of random in-limit q, many with q5 near 0),
//! a double root reported once, `singular: true` at q5 = 0 targets, and the two
//! rates of `bench ik`. Expected values come from the reference FK of the
//! generating q, never from the solver.

use crate::common;

use common::{deg, dexspace, random_q};
use dexspace::ik::analytic::{AnalyticIk, DUPLICATE_TOLERANCE, SolutionSet};
use dexspace::kinematics::tool_pose_reference;
use dexspace::math::{Pose, Real, UnitQuaternion, wrap_angle};
use dexspace::model::Model;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::path::Path;

/// The success tolerances (m, rad): the solver's defaults.
const TOLERANCE: Real = 1e-6;
/// PUMA 560 DH lengths (m), Corke's `mdl_puma560`: a2, a3, d3, d4.
const A2: Real = 0.4318;
const A3: Real = 0.0203;
const D3: Real = 0.15005;
const D4: Real = 0.4318;

fn puma_path() -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/puma560.toml");
    p.to_str().expect("UTF-8 path").to_string()
}

fn puma() -> Model {
    Model::load(&puma_path()).expect("robots/puma560.toml loads")
}

/// Position (m) and orientation (rad, from a quaternion) error by the reference FK.
fn reference_errors(model: &Model, q: &[Real], target: &Pose) -> (Real, Real) {
    let reached = tool_pose_reference(model, q);
    let position = (target.translation.vector - reached.translation.vector).norm();
    let relative = UnitQuaternion::from_rotation_matrix(&(target.rotation * reached.rotation.inverse()));
    (position, 2.0 * relative.imag().norm().atan2(relative.w.abs()))
}

fn reaches(model: &Model, q: &[Real], target: &Pose) -> bool {
    let (p, o) = reference_errors(model, q, target);
    p <= TOLERANCE && o <= TOLERANCE
}

/// Standard DH by hand: at qz = 0 the frames give Rx(90)·Tx(a2)·Tz(d3)Tx(a3)Rx(-90)·
/// Tz(d4)Rx(90)·Rx(-90): the tool at (a2 + a3, -d3, d4), attitude the identity (the
/// toolbox's fkine(qz)); at qr = (0, 90, -90, 0, 0, 0) the arm points up: (a3, -d3, a2 + d4).
#[test]
fn puma_fk_matches_the_published_poses() {
    let m = puma();
    assert_eq!(m.dof(), 6);
    let cases = [
        ([0.0; 6], [A2 + A3, -D3, D4]),
        ([0.0, 90.0, -90.0, 0.0, 0.0, 0.0], [A3, -D3, A2 + D4]),
    ];
    for (q, p) in cases {
        let pose = tool_pose_reference(&m, &deg(&q));
        let t = pose.translation.vector;
        for i in 0..3 {
            assert!((t[i] - p[i]).abs() < 1e-12, "q {q:?}: {t:?} vs {p:?}");
        }
        assert!(pose.rotation.angle() < 1e-12, "q {q:?}: attitude {:?}", pose.rotation);
    }
    // A spherical wrist with axes 2 and 3 parallel: closed form.
    let ik = AnalyticIk::new(&m).expect("the PUMA decomposes");
    assert!(ik.describe().contains("spherical wrist"), "{}", ik.describe());
}

/// Random in-limit q, one in three with q5 replaced by a value near 0 (down to exactly 0).
fn puma_targets(m: &Model, count: usize) -> Vec<Vec<Real>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(25);
    let near = [0.0, 1e-12, -1e-9, 1e-8, -1e-7, 1e-6, -1e-5, 1e-4, -1e-3, 1e-2];
    (0..count)
        .map(|i| {
            let mut q = random_q(m, &mut rng);
            if i % 3 == 0 {
                q[4] = near[rng.random_range(0..near.len())];
            }
            q
        })
        .collect()
}

#[test]
fn puma_reaches_every_reachable_target() {
    let m = puma();
    let ik = AnalyticIk::new(&m).unwrap();
    let mut set = SolutionSet::new();
    let targets = puma_targets(&m, 1500);
    let mut reached = 0;
    for q in &targets {
        let target = tool_pose_reference(&m, q);
        ik.solve_all_near(&target, None, &mut set);
        for s in set.solutions() {
            assert!(reaches(&m, s, &target), "q {q:?}: solution {s:?} misses the target");
        }
        reached += set.solutions().iter().any(|s| reaches(&m, s, &target)) as usize;
    }
    assert_eq!(reached, targets.len(), "reached {reached} of {}", targets.len());
}

/// No two solutions within `DUPLICATE_TOLERANCE` of each other in every joint.
fn assert_no_repeats(set: &SolutionSet, what: &str) {
    let s = set.solutions();
    for i in 0..s.len() {
        for j in i + 1..s.len() {
            let d = s[i].iter().zip(&s[j]).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(
                d > DUPLICATE_TOLERANCE,
                "{what}: solutions {i} and {j} are {d:e} rad apart"
            );
        }
    }
}

/// Asserts that the target of `q` (built at a double root) is reached, without
/// repeated solutions.
fn assert_double_root_once(m: &Model, ik: &AnalyticIk, q: &[Real]) {
    let mut set = SolutionSet::new();
    let target = tool_pose_reference(m, q);
    ik.solve_all_near(&target, None, &mut set);
    assert!(
        set.solutions().iter().any(|s| reaches(m, s, &target)),
        "q {q:?}: not reached"
    );
    assert_no_repeats(&set, &format!("q {q:?}"));
}

/// Joint 1's double root: the wrist centre (the tool: no tool offset) at the
/// shoulder offset d3 from axis 1, where `h2ᵀR1ᵀw = d` has one double root. In the
/// arm plane the wrist's distance from axis 1 is `a2 cos q2 + L cos(q2 + q3 + φ)`
/// (forearm `L = |(a3, d4)|` at `φ = atan2(d4, a3)` from the upper arm), zero for
/// `q3 = acos(-a2 cos q2 / L) - q2 - φ`; the reference FK confirms it.
#[test]
fn a_shoulder_double_root_is_reported_once() {
    let m = puma();
    let ik = AnalyticIk::new(&m).unwrap();
    let (l, phi) = (A3.hypot(D4), D4.atan2(A3));
    for q2 in [30.0f64, 60.0, 100.0] {
        let q2 = q2.to_radians();
        let q3 = (-A2 * q2.cos() / l).acos() - q2 - phi;
        for [q1, q4, q5, q6] in [
            [10.0, 20.0, 30.0, 40.0],
            [-70.0, -45.0, 60.0, 100.0],
            [120.0, 5.0, -80.0, -150.0],
        ] {
            let mut q = deg(&[q1, 0.0, 0.0, q4, q5, q6]);
            (q[1], q[2]) = (q2, q3);
            let w = tool_pose_reference(&m, &q).translation.vector;
            assert!(
                (w.x.hypot(w.y) - D3).abs() < 1e-12,
                "the construction: |w_xy| = {}",
                w.x.hypot(w.y)
            );
            assert_double_root_once(&m, &ik, &q);
        }
    }
}

/// The elbow's double root: q3 = -φ lines the forearm up with the upper arm (the
/// reach boundary, `|w|` at its largest, where the elbow's subproblem 3 has one root).
#[test]
fn an_elbow_double_root_is_reported_once() {
    let m = puma();
    let ik = AnalyticIk::new(&m).unwrap();
    let phi = D4.atan2(A3);
    for q2 in [0.0, 30.0, -30.0, 60.0] {
        for [q1, q4, q5, q6] in [[40.0, 20.0, 30.0, 40.0], [40.0, -45.0, 60.0, 100.0]] {
            let mut q = deg(&[q1, q2, 0.0, q4, q5, q6]);
            q[2] = -phi;
            // Stretched: the wrist centre at a2 + L from axis 2 (the world y axis at q1 = 0
            // turned by q1), measured off the arm plane's normal.
            let w = tool_pose_reference(&m, &q).translation.vector;
            let normal = dexspace::math::Vector3::new(-q[0].sin(), q[0].cos(), 0.0);
            let off_axis = (w - normal * w.dot(&normal)).norm();
            assert!((off_axis - (A2 + A3.hypot(D4))).abs() < 1e-12, "stretched: {off_axis}");
            assert_double_root_once(&m, &ik, &q);
        }
    }
}

#[test]
fn random_targets_have_no_repeated_solutions() {
    let m = puma();
    let ik = AnalyticIk::new(&m).unwrap();
    let mut set = SolutionSet::new();
    for q in puma_targets(&m, 600) {
        ik.solve_all_near(&tool_pose_reference(&m, &q), None, &mut set);
        assert_no_repeats(&set, &format!("q {q:?}"));
    }
}

/// `ik --all --json` at q5 = 0: the wrist solutions are flagged singular, reach the
/// target by FK, and are the continuum's point nearest q = 0. At this PUMA's q5 = 0
/// z4 = z6 (alpha4 = 90°, alpha5 = -90°), so only q4 + q6 is fixed and the point
/// nearest 0 has q4 = q6.
#[test]
fn singular_wrist_is_flagged_and_centred() {
    let m = puma();
    let q = deg(&[30.0, 60.0, -120.0, 30.0, 0.0, 50.0]);
    let pose = tool_pose_reference(&m, &q);
    let (a, b, g) = pose.rotation.euler_angles();
    let t = pose.translation.vector;
    let arg = format!(
        "{},{},{},{},{},{}",
        t.x,
        t.y,
        t.z,
        g.to_degrees(),
        b.to_degrees(),
        a.to_degrees()
    );
    let puma = puma_path();
    let out = dexspace(&[
        "ik", "--robot", &puma, "--pose", &arg, "--ik", "analytic", "--all", "--json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let all: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let all = all.as_array().unwrap();
    let singular: Vec<_> = all.iter().filter(|s| s["singular"] == true).collect();
    assert!(!singular.is_empty(), "{all:?}");
    for s in &singular {
        let qs: Vec<Real> = s["q"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        assert!(reaches(&m, &qs, &pose), "{s}");
        assert!(wrap_angle(qs[3] - qs[5]).abs() < 1e-9, "not centred: {qs:?}");
    }
    // The generating wrist sums to 80°: that arm's representative has q4 = q6 = 40°.
    assert!(
        singular.iter().any(|s| {
            let v = |i: usize| s["q_deg"][i].as_f64().unwrap();
            (v(0) - 30.0).abs() < 1e-6 && (v(3) - 40.0).abs() < 1e-6 && (v(5) - 40.0).abs() < 1e-6
        }),
        "{singular:?}"
    );
    // Away from the singularity nothing is flagged.
    let q = deg(&[30.0, 60.0, -120.0, 30.0, 40.0, 50.0]);
    let pose = tool_pose_reference(&m, &q);
    let (a, b, g) = pose.rotation.euler_angles();
    let t = pose.translation.vector;
    let arg = format!(
        "{},{},{},{},{},{}",
        t.x,
        t.y,
        t.z,
        g.to_degrees(),
        b.to_degrees(),
        a.to_degrees()
    );
    let out = dexspace(&[
        "ik", "--robot", &puma, "--pose", &arg, "--ik", "analytic", "--all", "--json",
    ]);
    let all: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(all.as_array().unwrap().iter().all(|s| s["singular"] == false), "{all}");
}

#[test]
fn bench_ik_reports_both_rates() {
    let puma = puma_path();
    let out = dexspace(&[
        "bench",
        "ik",
        "--robot",
        &puma,
        "--ik",
        "analytic",
        "--targets",
        "300",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let bench: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(bench["reached_rate"], 1.0, "{bench}");
    let generating = bench["generating_rate"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&generating), "{bench}");
    assert_eq!(bench["success_rate"], bench["generating_rate"]);
}
