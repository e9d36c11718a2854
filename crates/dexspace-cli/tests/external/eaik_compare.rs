//! `bench ik --write-targets` and scripts/compare-ik.py (issue #25 item 5): an
//! independent analytic solver, EAIK 1.2.2 (C++, subproblem decomposition; in the test
//! venv, scripts/install-test-deps.sh eaik), is built from the file's
//! product-of-exponentials chain and solves the same targets. Its solutions must reach
//! every target by its own FK, hold every generating configuration, and be the same
//! set as dexspace's analytic solutions, target by target (modulo 2π, within limits).

use crate::common::{self, s};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs compare-ik.py on `targets` and returns its JSON.
fn compare(targets: &Path) -> serde_json::Value {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scripts/compare-ik.py");
    let out = Command::new(common::test_venv_python("eaik"))
        .arg(&script)
        .arg(targets)
        .args(["--repeat", "1", "--json"])
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "compare-ik.py failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

fn write_targets(dir: &Path, name: &str, args: &[&str], count: usize) -> PathBuf {
    let path = dir.join(name);
    let n = count.to_string();
    let mut all = vec!["bench", "ik", "--ik", "analytic", "--targets", &n, "--unreachable", "0"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--write-targets", s(&path), "--json"]);
    common::succeeds(&all);
    path
}

#[test]
fn eaik_finds_the_same_solutions_as_dexspace_on_the_bench_targets() {
    if crate::skipped(crate::SKIP_EAIK, "EAIK in the test venv") {
        return;
    }
    let dir = common::temp_dir();
    // The paper's lock (closed form) and the UR5 (every 2π copy within ±360°).
    for (name, args, count) in [
        ("paper6.json", &["--lock", "6=149"][..], 300),
        ("ur5.json", &["--robot", "ur5"][..], 100),
    ] {
        let targets = write_targets(dir.path(), name, args, count);
        let r = compare(&targets);
        assert_eq!(r["known_decomposition"], true, "{name}: {r}");
        assert_eq!(r["targets"], count, "{name}: {r}");
        assert_eq!(r["reached"], count, "{name}: EAIK reaches every target: {r}");
        assert_eq!(r["generating"], count, "{name}: EAIK holds every generating q: {r}");
        assert_eq!(r["missing_in_eaik"], 0, "{name}: {r}");
        assert_eq!(r["missing_in_dexspace"], 0, "{name}: {r}");
    }
}

#[test]
fn a_lock_beyond_eaik_is_reported_and_the_file_holds_the_healthy_chain() {
    if crate::skipped(crate::SKIP_EAIK, "EAIK in the test venv") {
        return;
    }
    let dir = common::temp_dir();
    // Joint 4 locked: dexspace's 1-D search; EAIK knows no decomposition.
    let targets = write_targets(dir.path(), "paper4.json", &["--lock", "4=30"], 5);
    let r = compare(&targets);
    assert_eq!(r["known_decomposition"], false, "{r}");
    let f: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&targets).unwrap()).unwrap();
    // The paper arm's healthy chain: 7 axes, 8 offsets; joint 4 fixed at 30°.
    assert_eq!(f["healthy"]["h"].as_array().unwrap().len(), 7);
    assert_eq!(f["healthy"]["p"].as_array().unwrap().len(), 8);
    let fixed = &f["fixed_axes"][0];
    assert_eq!(fixed[0], 3);
    assert!((fixed[1].as_f64().unwrap() - 30f64.to_radians()).abs() < 1e-12);
    assert_eq!(f["free_joints"], serde_json::json!([0, 1, 2, 4, 5, 6]));
    assert_eq!(f["targets"].as_array().unwrap().len(), 5);
}
