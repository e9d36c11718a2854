//! `dexspace export --format mcap` (issue #26 item 2): the file is read back by an
//! independent reader, Foxglove's `mcap` and `mcap-ros2-support` Python packages in the
//! test venv (`.venv-test`, made by `scripts/install-test-deps.sh mcap`), which decode
//! every message from the schemas embedded in the file; tests/mcap_check.py compares
//! them with the map's CSV export, the plan CSVs and the trajectory CSV.
//!
//! Without the venv the test fails (it does not skip): run scripts/install-test-deps.sh.
//! Only `scripts/test` skips it, by `DEXSPACE_SKIP_MCAP=1`, where it cannot make the
//! venv (never under `CI=true`).
use crate::common;

use common::{rejects_leaving, s, shared_small_j6_map, succeeds, temp_dir};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The cube side of [`shared_small_j6_map`] (m).
const J6_VOXEL: &str = "2";
/// The frame of a robot given as a DH table (paper-7r).
const DH_FRAME: &str = "world";

/// The test venv's Python, with the packages of install part `mcap`.
fn python() -> PathBuf {
    common::test_venv_python("mcap")
}

/// What a file should hold besides its messages' sources.
struct Expected<'a> {
    frame: &'a str,
    voxel: &'a str,
    /// `fixed` (0..1) or `fit` (the map's D range).
    colour_range: &'a str,
}

/// Runs tests/mcap_check.py on `run` against `cubes` (the map's CSV export), `traj`
/// (or none) and `plans`; returns its `ok:` line.
fn check(run: &Path, cubes: &Path, traj: Option<&Path>, want: &Expected<'_>, plans: &[&Path]) -> String {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/mcap_check.py");
    let out = Command::new(python())
        .arg(&script)
        .args([run, cubes])
        .arg(traj.unwrap_or(Path::new("-")))
        .args([want.frame, want.voxel, want.colour_range])
        .args(plans)
        .output()
        .expect("python runs");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "mcap check failed:\n{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.starts_with("ok: "), "{text}");
    text
}

#[test]
fn mcap_export_decodes_in_foxglove_s_reader_with_every_message() {
    if crate::skipped(crate::SKIP_MCAP, "the mcap venv") {
        return;
    }
    let dir = temp_dir();
    let p = |name: &str| dir.path().join(name);
    let map = shared_small_j6_map();
    let (cubes, improved, plain, traj, run) = (
        p("cubes.csv"),
        p("improved.csv"),
        p("plain.csv"),
        p("traj.csv"),
        p("run.mcap"),
    );
    succeeds(&["export", "--map", s(map), "--out", s(&cubes)]);
    // The view test's path, which the locked arm follows to the end.
    let ends = ["--start", "0,6,-4", "--goal", "0,-4,2"];
    let plan = |out: &Path, cost: &str| {
        let mut args = vec!["plan", "--map", s(map), "--cost", cost, "--out", s(out)];
        args.extend(ends);
        succeeds(&args);
    };
    plan(&improved, "paper-a");
    plan(&plain, "plain");
    succeeds(&["follow", "--map", s(map), "--plan", s(&improved), "--out", s(&traj)]);
    let said = succeeds(&[
        "export",
        "--format",
        "mcap",
        "--map",
        s(map),
        "--plan",
        s(&improved),
        "--plan",
        s(&plain),
        "--trajectory",
        s(&traj),
        "--out",
        s(&run),
    ]);
    assert!(said.contains("ROS 2 MCAP, frame `world`"), "{said}");
    let want = Expected {
        frame: DH_FRAME,
        voxel: J6_VOXEL,
        colour_range: "fixed",
    };
    let ok = check(&run, &cubes, Some(&traj), &want, &[&improved, &plain]);
    assert!(ok.contains("2 plans"), "{ok}");
    eprintln!("{ok}");
}

/// The base link of a URDF's chain, read from the file itself: the one link that is
/// no joint's child (the shipped arms are unbranched at the root).
fn urdf_root_link(urdf: &str) -> String {
    let attr = |tag: &str, text: &str| -> Vec<String> {
        text.split(&format!("<{tag} link=\""))
            .skip(1)
            .map(|rest| rest.split('"').next().unwrap().to_string())
            .collect()
    };
    let links: Vec<String> = urdf
        .split("<link name=\"")
        .skip(1)
        .map(|rest| rest.split('"').next().unwrap().to_string())
        .collect();
    let children = attr("child", urdf);
    let roots: Vec<&String> = links.iter().filter(|l| !children.contains(l)).collect();
    assert_eq!(roots.len(), 1, "{roots:?}");
    roots[0].clone()
}

#[test]
fn a_urdf_robot_s_markers_are_in_its_base_link_and_a_map_alone_is_one_message() {
    if crate::skipped(crate::SKIP_MCAP, "the mcap venv") {
        return;
    }
    let dir = temp_dir();
    let p = |name: &str| dir.path().join(name);
    let (map, cubes, run) = (p("abb.dexmap"), p("abb.csv"), p("abb.mcap"));
    let voxel = "0.2";
    succeeds(&[
        "map",
        "--robot",
        "abb-irb120",
        "--voxel",
        voxel,
        "--attitudes",
        "euler:120",
        "--samples",
        "5000",
        "--quiet",
        "--out",
        s(&map),
    ]);
    succeeds(&["export", "--map", s(&map), "--out", s(&cubes)]);
    succeeds(&["export", "--format", "mcap", "--map", s(&map), "--out", s(&run)]);
    let urdf = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/abb_irb120.urdf")).unwrap();
    let frame = urdf_root_link(&urdf);
    let want = Expected {
        frame: &frame,
        voxel,
        colour_range: "fixed",
    };
    check(&run, &cubes, None, &want, &[]);
    // --frame-id names another frame; --colour-range fit spans the map's D.
    let run2 = p("tool.mcap");
    succeeds(&[
        "export",
        "--format",
        "mcap",
        "--map",
        s(&map),
        "--frame-id",
        "odom",
        "--colour-range",
        "fit",
        "--out",
        s(&run2),
    ]);
    let want = Expected {
        frame: "odom",
        voxel,
        colour_range: "fit",
    };
    let ok = check(&run2, &cubes, None, &want, &[]);
    assert!(ok.contains("frame odom, colour range fit"), "{ok}");
}

/// A plan and the trajectory that follows it on [`shared_small_j6_map`], in `dir`.
fn plan_and_trajectory(dir: &Path) -> (PathBuf, PathBuf) {
    let map = shared_small_j6_map();
    let (plan, traj) = (dir.join("plan.csv"), dir.join("traj.csv"));
    let ends = ["--start", "0,6,-4", "--goal", "0,-4,2"];
    let mut args = vec!["plan", "--map", s(map), "--out", s(&plan)];
    args.extend(ends);
    succeeds(&args);
    succeeds(&["follow", "--map", s(map), "--plan", s(&plan), "--out", s(&traj)]);
    (plan, traj)
}

/// `export --format mcap` with `rest` must exit 2 with one line holding `needles`,
/// leaving none of `no_files`.
fn refuse(rest: &[&str], needles: &[&str], no_files: &[&Path]) {
    let mut args = vec!["export", "--format", "mcap"];
    args.extend(rest);
    rejects_leaving(&args, needles, no_files);
}

#[test]
fn an_mcap_out_over_an_input_is_refused_and_leaves_it_as_it_was() {
    let dir = temp_dir();
    let map = shared_small_j6_map();
    let (plan, traj) = plan_and_trajectory(dir.path());
    for input in [map, plan.as_path(), traj.as_path()] {
        let before = std::fs::read(input).unwrap();
        refuse(
            &[
                "--map",
                s(map),
                "--plan",
                s(&plan),
                "--trajectory",
                s(&traj),
                "--out",
                s(input),
            ],
            &[s(input), "input"],
            &[],
        );
        assert_eq!(std::fs::read(input).unwrap(), before, "{} changed", input.display());
    }
}

#[test]
fn bad_mcap_input_is_one_line_and_exit_2_without_a_file() {
    let dir = temp_dir();
    let p = |name: &str| dir.path().join(name);
    let map = shared_small_j6_map();
    let (plan, traj) = plan_and_trajectory(dir.path());
    let run = p("run.mcap");
    // No --map.
    refuse(&["--out", s(&run)], &["--map"], &[&run]);
    // A trajectory CSV without joint columns: its header is named, and the one expected.
    let bare = p("bare.csv");
    std::fs::write(&bare, "s,t,x,y,z,alpha,beta,gamma\n0,0,0,6,-2,0,0,0\n").unwrap();
    refuse(
        &["--map", s(map), "--trajectory", s(&bare), "--out", s(&run)],
        &["bare.csv", "line 1", "header", "j6 (locked)"],
        &[&run],
    );
    // A time before the previous row's.
    let text = std::fs::read_to_string(&traj).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut fields: Vec<String> = lines[2].split(',').map(str::to_string).collect();
    fields[1] = "-1".into();
    lines[2] = fields.join(",");
    let back = p("back.csv");
    std::fs::write(&back, lines.join("\n")).unwrap();
    refuse(
        &["--map", s(map), "--trajectory", s(&back), "--out", s(&run)],
        &["back.csv", "line 3", "t = -1"],
        &[&run],
    );
    // The MCAP-only options with another format.
    let csv = p("cubes.csv");
    rejects_leaving(
        &["export", "--map", s(map), "--plan", s(&plan), "--out", s(&csv)],
        &["--plan", "--format mcap"],
        &[&csv],
    );
    // A missing map is named; an empty frame is refused.
    refuse(
        &["--map", s(&p("missing.dexmap")), "--out", s(&run)],
        &["missing.dexmap"],
        &[&run],
    );
    refuse(
        &["--map", s(map), "--frame-id", "", "--out", s(&run)],
        &["--frame-id"],
        &[&run],
    );
}
