//! `robot --collision` and `bench collision` (issue 24 items 3 and 4), and their bad
//! input: one error line, exit 2.
use crate::common;

use common::{json_of, rejects, succeeds, temp_dir, write_file};

const UR5: &str = "robots/ur5-collision.toml";

#[test]
fn robot_collision_prints_each_pair_with_its_rule() {
    let text = succeeds(&["robot", "--robot", UR5, "--collision", "--acm-samples", "300"]);
    assert!(text.contains("links      6 with collision geometry"), "{text}");
    assert!(text.contains("matrix     15 pairs"), "{text}");
    let adjacent = text
        .lines()
        .find(|l| l.contains("link1") && l.contains("link2 "))
        .unwrap();
    assert!(adjacent.contains("disabled: adjacent"), "{adjacent}");
    let json = json_of(&["robot", "--robot", UR5, "--collision", "--acm-samples", "300", "--json"]);
    let pairs = json["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 15);
    let enabled = pairs.iter().filter(|p| p["rule"] == "enabled").count();
    assert_eq!(json["enabled"].as_u64().unwrap() as usize, enabled);
    // The wrist folds into the base column: link1–link4 is in contact in some samples
    // and never at the default configuration, so it stays checked.
    let p14 = pairs
        .iter()
        .find(|p| p["link1"] == "link1" && p["link2"] == "link4")
        .unwrap();
    assert_eq!(p14["rule"], "enabled", "{p14}");
}

#[test]
fn robot_collision_reads_an_srdf() {
    let dir = temp_dir();
    let srdf = write_file(
        dir.path(),
        "ur5.srdf",
        r#"<robot name="ur5"><disable_collisions link1="link1" link2="link4" reason="User"/></robot>"#,
    );
    let json = json_of(&[
        "robot",
        "--robot",
        UR5,
        "--collision",
        "--acm-samples",
        "0",
        "--srdf",
        &srdf,
        "--json",
    ]);
    let pairs = json["pairs"].as_array().unwrap();
    let p14 = pairs
        .iter()
        .find(|p| p["link1"] == "link1" && p["link2"] == "link4")
        .unwrap();
    assert_eq!(p14["rule"], "srdf");
    let bad = write_file(
        dir.path(),
        "bad.srdf",
        r#"<robot><disable_collisions link1="a"/></robot>"#,
    );
    rejects(
        &["robot", "--robot", UR5, "--collision", "--srdf", &bad],
        &["bad.srdf", "needs link1 and link2"],
    );
    rejects(
        &["robot", "--robot", UR5, "--collision", "--srdf", "/nonexistent.srdf"],
        &["/nonexistent.srdf"],
    );
}

#[test]
fn collision_bad_input_is_one_line_and_exit_2() {
    rejects(
        &["robot", "--robot", "robots/ur5.toml", "--collision"],
        &["has no collision geometry"],
    );
    let dir = temp_dir();
    let urdf = write_file(
        dir.path(),
        "r.urdf",
        r#"<robot name="r"><link name="base"/><joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="1" effort="1"/></joint>
<link name="l1"><collision><geometry><mesh filename="package://pkg/../../x.stl"/></geometry></collision></link></robot>"#,
    );
    let pkg = dir.path().join("pkg");
    std::fs::create_dir_all(&pkg).unwrap();
    let package = format!("pkg={}", pkg.display());
    rejects(
        &["robot", "--robot", &urdf, "--collision", "--package", &package],
        &["r.urdf", "link `l1` collision 1", "escapes package `pkg`"],
    );
    rejects(
        &["bench", "collision", "--robot", UR5, "--configs", "0"],
        &["--configs 0"],
    );
}

#[test]
fn bench_collision_checks_the_broad_phase_while_timing() {
    let json = json_of(&[
        "bench",
        "collision",
        "--robot",
        UR5,
        "--configs",
        "300",
        "--acm-samples",
        "200",
        "--json",
    ]);
    assert_eq!(json["mismatches"], 0);
    assert_eq!(json["configs"], 300);
    assert!(json["in_collision"].as_u64().unwrap() > 0, "{json}");
    assert!(json["narrow_ns_per_pair"].as_f64().unwrap() > 0.0);
    for s in json["shape_pairs"].as_array().unwrap() {
        assert_eq!(s["asymmetric"], 0, "{s}");
    }
}
