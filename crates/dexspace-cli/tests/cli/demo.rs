//! `dexspace demo` writes one self-contained viewer page next to its report. (2000 samples
//! per map are too few: the paper's start cube is then outside the sampled workspace.)

use crate::common;

use common::{exits, temp_dir};

#[test]
#[ignore = "runs the whole demo (about 3 CPU minutes): cargo test --release --test cli demo:: -- --ignored"]
fn demo_writes_a_self_contained_viewer_listed_in_its_summary() {
    let dir = temp_dir();
    let out = dir.path().join("demo");
    exits(
        &["demo", "--samples", "20000", "--quiet", "--out", out.to_str().unwrap()],
        0,
    );
    let page = std::fs::read_to_string(out.join("viewer.html")).unwrap();
    assert!(page.to_ascii_lowercase().starts_with("<!doctype html"));
    // Self-contained: no script, style or image is fetched from the network.
    let lower = page.to_ascii_lowercase();
    for fetch in [
        "src=\"http://",
        "src=\"https://",
        "src='http",
        "href=\"http://",
        "href=\"https://",
    ] {
        assert!(!lower.contains(fetch), "the page loads `{fetch}…`");
    }
    // three.js and the data are embedded.
    assert!(page.contains("THREE") && page.len() > 100_000, "{} bytes", page.len());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["viewer"], "viewer.html");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("(viewer.html)"), "report.md does not link the viewer");
    // The failure section (issue 22) in files of its own: the healthy path, joint 6
    // failing half-way and recovered, the path's tolerance heat map.
    let failure = std::fs::read_to_string(out.join("failure.md")).unwrap();
    assert!(failure.starts_with("# A joint failing mid-task"), "{failure}");
    if out.join("trajectory_healthy.csv").exists() {
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("failure.json")).unwrap()).unwrap();
        assert_eq!(json["halfway"]["joint"], 6);
        let t = &json["tolerance"];
        assert_eq!(t["cells"].as_u64().unwrap(), 7 * t["instants"].as_u64().unwrap());
        common::png::assert_default_figure(&out.join("tolerance.png"));
        assert!(failure.contains("(tolerance.png)"));
    }
    // The trajectory file (written when the follow has samples) carries every joint.
    if let Ok(csv) = std::fs::read_to_string(out.join("trajectory_improved.csv")) {
        assert_eq!(
            csv.lines().next(),
            Some("s,t,x,y,z,alpha,beta,gamma,j1,j2,j3,j4,j5,j6 (locked),j7")
        );
    }
}
