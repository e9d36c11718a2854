//! Shape distances (issue 24, "Must show"): every pair of shape kinds on random
//! cases against coal 3.0.3, an independent implementation (the successor of FCL),
//! to 1e-9 m. tests/collision_check.py runs coal from the test venv (`.venv-test`,
//! made by `scripts/install-test-deps.sh coal`).
//!
//! Without the venv the test fails; only `scripts/test` skips it, by
//! `DEXSPACE_SKIP_COAL=1`, where it cannot make the venv (never under `CI=true`).
use crate::common;

use dexspace::collision::{Shape, distance, intersects};
use dexspace::math::{Pose, Real, Translation3, UnitQuaternion, Vector3};
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

/// Agreement required with coal (m).
const TOLERANCE: Real = 1e-9;
/// Random cases per pair of kinds.
const CASES: usize = 100;
/// Cases nearer than this to contact (m) are not compared (rounding decides them).
const NEAR_CONTACT: Real = 1e-6;

/// splitmix64: a seeded generator without a dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> Real {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as Real / (1u64 << 53) as Real
    }
    fn range(&mut self, lo: Real, hi: Real) -> Real {
        lo + (hi - lo) * self.next()
    }
    fn pose(&mut self, spread: Real) -> Pose {
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
        ));
        let t = Vector3::new(
            self.range(-spread, spread),
            self.range(-spread, spread),
            self.range(-spread, spread),
        );
        Pose::from_parts(Translation3::from(t), q.to_rotation_matrix())
    }
}

/// A random shape of `kind` and its JSON for the oracle.
fn random_shape(kind: &str, rng: &mut Rng) -> (Shape, String) {
    let r = rng.range(0.05, 0.4);
    let l = rng.range(0.1, 0.8);
    match kind {
        "sphere" => (
            Shape::sphere(r).unwrap(),
            format!(r#"{{"kind":"sphere","radius":{r:?}}}"#),
        ),
        "capsule" => (
            Shape::capsule(r, l).unwrap(),
            format!(r#"{{"kind":"capsule","radius":{r:?},"length":{l:?}}}"#),
        ),
        "cylinder" => (
            Shape::cylinder(r, l).unwrap(),
            format!(r#"{{"kind":"cylinder","radius":{r:?},"length":{l:?}}}"#),
        ),
        "box" => {
            let s = Vector3::new(rng.range(0.1, 0.8), rng.range(0.1, 0.8), rng.range(0.1, 0.8));
            (
                Shape::cuboid(s).unwrap(),
                format!(r#"{{"kind":"box","size":[{:?},{:?},{:?}]}}"#, s.x, s.y, s.z),
            )
        }
        "convex" => {
            let pts: Vec<Vector3<Real>> = (0..12)
                .map(|_| Vector3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(-0.3, 0.3)))
                .collect();
            let json: Vec<String> = pts.iter().map(|p| format!("[{:?},{:?},{:?}]", p.x, p.y, p.z)).collect();
            (
                Shape::convex(&pts).unwrap(),
                format!(r#"{{"kind":"convex","points":[{}]}}"#, json.join(",")),
            )
        }
        "halfspace" => (Shape::HalfSpace, r#"{"kind":"halfspace"}"#.to_string()),
        other => panic!("kind {other}"),
    }
}

fn pose_json(p: &Pose) -> String {
    let m = p.rotation.matrix();
    let t = p.translation.vector;
    let mut v: Vec<String> = (0..3)
        .flat_map(|i| (0..3).map(move |j| format!("{:?}", m[(i, j)])))
        .collect();
    v.extend([t.x, t.y, t.z].iter().map(|x| format!("{x:?}")));
    format!("[{}]", v.join(","))
}

/// Runs the oracle on the JSON lines; returns its signed distances.
fn oracle(lines: &[String]) -> Vec<Real> {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/collision_check.py");
    let mut child = Command::new(common::test_venv_python("coal"))
        .arg(&script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python runs");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(lines.join("\n").as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "oracle failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap_or_else(|_| panic!("oracle line {l}")))
        .collect()
}

#[test]
fn every_shape_pair_matches_coal_to_1e_9_on_random_cases() {
    if crate::skipped(crate::SKIP_COAL, "coal in the test venv") {
        return;
    }
    const KINDS: [&str; 6] = ["sphere", "capsule", "box", "cylinder", "convex", "halfspace"];
    let mut rng = Rng(24);
    let mut cases = Vec::new();
    let mut lines = Vec::new();
    for (i, ka) in KINDS.iter().enumerate() {
        // Two half-spaces: coal has no distance for them (tests/model/collision_shapes.rs).
        for kb in KINDS[i..]
            .iter()
            .filter(|kb| !(*ka == "halfspace" && **kb == "halfspace"))
        {
            for _ in 0..CASES {
                let (a, ja) = random_shape(ka, &mut rng);
                let (b, jb) = random_shape(kb, &mut rng);
                let (pa, pb) = (rng.pose(0.8), rng.pose(0.8));
                lines.push(format!(
                    r#"{{"a":{ja},"pa":{},"b":{jb},"pb":{}}}"#,
                    pose_json(&pa),
                    pose_json(&pb)
                ));
                cases.push((format!("{ka}-{kb}"), a, pa, b, pb));
            }
        }
    }
    let want = oracle(&lines);
    assert_eq!(want.len(), cases.len());
    let mut compared = std::collections::BTreeMap::<String, (usize, usize)>::new();
    let mut wrong = Vec::new();
    for (((name, a, pa, b, pb), w), line) in cases.iter().zip(&want).zip(&lines) {
        let got = distance(a, pa, b, pb);
        let entry = compared.entry(name.clone()).or_default();
        if w.abs() < NEAR_CONTACT {
            continue;
        }
        assert_eq!(
            intersects(a, pa, b, pb),
            *w < 0.0,
            "{name}: coal says {w}, we say {got}"
        );
        if *w > 0.0 {
            if (got - w).abs() > TOLERANCE {
                wrong.push(format!("{name}: distance {got} against coal's {w} (case {line})"));
            }
            entry.0 += 1;
        } else {
            entry.1 += 1;
        }
    }
    assert!(
        wrong.is_empty(),
        "{} of {} cases differ:\n{}",
        wrong.len(),
        cases.len(),
        wrong.join("\n")
    );
    for (name, (apart, overlapping)) in &compared {
        assert!(
            *apart >= 5 && *overlapping >= 1,
            "{name}: {apart} apart, {overlapping} overlapping cases"
        );
    }
}
