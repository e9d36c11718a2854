//! The `dexspace` binary (issues "foundation" and "IK engine"): bad input exits 2 with
//! one line on stderr that names the offending value; results print and exit 0, or 1
//! for "no solution"; nothing ever panics.

use crate::common;

use common::{dexspace, json_of, rejects, stdout_of, succeeds, temp_dir, write_file, write_file as write};
use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

const Q_ZERO: &str = "0,0,0,0,0,0,0";

#[test]
fn unknown_joint_in_lock() {
    rejects(
        &["fk", "--q", "0,0,0,0,0,0", "--lock", "j9=10"],
        &["j9", "unknown joint"],
    );
    rejects(
        &["fk", "--q", "0,0,0,0,0,0", "--lock", "8=10"],
        &["`8`", "unknown joint"],
    );
    rejects(&["robot", "--lock", "0=10"], &["`0`", "unknown joint"]);
    rejects(&["robot", "--lock", "6"], &["`6`", "J=ANGLE"]);
    rejects(&["robot", "--lock", "6=10", "--lock", "j6=20"], &["j6", "twice"]);
}

#[test]
fn wrong_number_of_joint_values() {
    rejects(&["fk", "--q", "1,2,3"], &["1,2,3", "expected 7", "got 3"]);
    rejects(&["fk", "--q", "0,0,0,0,0,0,0,0"], &["expected 7", "got 8"]);
    // On a locked model: the free joints, or every joint with the locked one at its value.
    rejects(
        &["fk", "--q", "0,0,0,0,0", "--lock", "6=149"],
        &["expected 6", "or 7 (every joint", "got 5"],
    );
    rejects(
        &["fk", "--q", Q_ZERO, "--lock", "6=149"],
        &["joint 6 `j6` is locked at 149°", "gives 0°"],
    );
    rejects(
        &["fk", "--q", "0,0,0,0,0,149.01,0", "--lock", "6=149"],
        &["joint 6 `j6`", "149.01°"],
    );
    let full = json_of(&["fk", "--q", "0,0,0,0,0,149,0", "--lock", "6=149", "--json"]);
    let free = json_of(&["fk", "--q", "0,0,0,0,0,0", "--lock", "6=149", "--json"]);
    assert_eq!(full["position"], free["position"]);
    assert_eq!(full["q"], free["q"]);
}

#[test]
fn non_finite_or_non_numeric_joint_values() {
    rejects(&["fk", "--q", "0,nan,0,0,0,0,0"], &["`nan`", "not finite", "j2"]);
    rejects(&["fk", "--q", "0,0,inf,0,0,0,0"], &["`inf`", "not finite", "j3"]);
    rejects(&["fk", "--q", "0,0,0,0,0,0,-inf"], &["`-inf`", "not finite", "j7"]);
    rejects(&["fk", "--q", "0,0,0,abc,0,0,0"], &["`abc`", "not a number", "j4"]);
    rejects(&["fk", "--q", Q_ZERO, "--lock", "6=nan"], &["6=nan", "not finite"]);
}

#[test]
fn lock_angle_or_joint_value_outside_limits() {
    rejects(
        &["robot", "--lock", "6=200"],
        &["6=200", "200", "j6", "outside its limits"],
    );
    rejects(
        &["robot", "--lock", "j4=-181deg"],
        &["-181", "j4", "outside its limits"],
    );
    rejects(&["fk", "--q", "0,0,0,0,0,0,270"], &["270", "j7", "outside its limits"]);
}

#[test]
fn unknown_robot_name() {
    rejects(
        &["robot", "--robot", "no-such-robot"],
        &["unknown robot `no-such-robot`", "paper-7r"],
    );
    rejects(&["fk", "--robot", "paper7r", "--q", Q_ZERO], &["paper7r"]);
}

#[test]
fn unreadable_robot_files() {
    let dir = temp_dir();
    for name in ["missing.toml", "missing.urdf"] {
        let path = dir.path().join(name);
        let path = path.to_str().unwrap();
        rejects(&["robot", "--robot", path], &[path, "cannot read"]);
    }
}

#[test]
fn malformed_toml_robot_file() {
    let dir = temp_dir();
    let path = write_file(
        dir.path(),
        "broken.toml",
        "name = \"broken\"\nconvention = \"modified-dh\"\n[[joints]\na = 1\n",
    );
    rejects(&["robot", "--robot", &path], &[&path, "malformed", "line 3"]);
    let path = write_file(
        dir.path(),
        "typo.toml",
        "convention = \"modified-dh\"\n[[joints]]\na = 0\nalpha = 0\nd = 0\ntheta = 0\nlenght = 3\n",
    );
    rejects(&["robot", "--robot", &path], &[&path, "lenght"]);
}

#[test]
fn toml_robot_file_with_min_above_max() {
    let dir = temp_dir();
    let text = "name = \"bad-limits\"\nconvention = \"standard-dh\"\n\
                [[joints]]\na = 1\nalpha = 0\nd = 0\ntheta = 0\nlimits = [-90, 90]\n\
                [[joints]]\na = 1\nalpha = 0\nd = 0\ntheta = 0\nlimits = [90, -90]\n";
    let path = write_file(dir.path(), "bad_limits.toml", text);
    rejects(
        &["robot", "--robot", &path],
        &[&path, "joints[2].limits", "min 90 > max -90"],
    );
}

#[test]
fn urdf_that_is_not_a_serial_chain() {
    let path = common::fixture("fork.urdf").to_str().unwrap().to_string();
    rejects(
        &["robot", "--robot", &path],
        &[&path, "not a serial chain", "left", "right"],
    );
    // Naming a tip makes it a chain: base -> left.
    let out = succeeds(&["robot", "--robot", &path, "--tip-link", "left", "--json"]);
    let robot: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(robot["dof"], 1);
    assert_eq!(robot["joints"][0]["name"], "to_left");
    rejects(&["robot", "--robot", &path, "--tip-link", "elbow"], &[&path, "elbow"]);
}

#[test]
fn ik_pose_must_be_six_finite_numbers() {
    rejects(
        &["ik", "--pose", "1,2,3"],
        &["--pose", "`1,2,3`", "expected 6 numbers, got 3"],
    );
    rejects(&["ik", "--pose", "1,2,3,4,5,6,7"], &["--pose", "got 7"]);
    rejects(&["ik", "--pose", "1,2,3,nan,0,0"], &["--pose", "`nan`", "not finite"]);
    rejects(&["ik", "--pose", "1,2,3,0,0,inf"], &["--pose", "`inf`", "not finite"]);
    rejects(&["ik", "--pose", "1,2,x,0,0,0"], &["--pose", "`x`", "not a number"]);
}

#[test]
fn ik_options_are_validated() {
    let pose = "1.5,0,11.2,0,0,0";
    rejects(
        &["ik", "--pose", pose, "--tol-position", "0"],
        &["position_tolerance", "0"],
    );
    rejects(
        &["ik", "--pose", pose, "--tol-orientation=-1"],
        &["orientation_tolerance", "-1"],
    );
    rejects(&["ik", "--pose", pose, "--max-iterations", "0"], &["max_iterations"]);
    rejects(&["bench", "ik", "--targets", "0"], &["--targets 0"]);
}

#[test]
fn fk_of_the_initial_configuration_is_the_straight_arm() {
    // docs/conventions.md §1 check value: tool at (1.5, 0, 11.2) m with the identity orientation.
    let pose = json_of(&["fk", "--robot", "paper-7r", "--q", "0,90,0,0,0,90,0", "--json"]);
    let p: Vec<f64> = pose["position"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(p.len(), 3);
    for (got, expected) in p.iter().zip([1.5, 0.0, 11.2]) {
        assert!((got - expected).abs() < 1e-9, "position {p:?}");
    }
    let rotation = pose["rotation"].as_array().unwrap();
    for (i, row) in rotation.iter().enumerate() {
        for (j, v) in row.as_array().unwrap().iter().enumerate() {
            let expected = if i == j { 1.0 } else { 0.0 };
            assert!((v.as_f64().unwrap() - expected).abs() < 1e-9, "rotation {rotation:?}");
        }
    }
    // The named configuration is the same joint vector.
    let named = json_of(&["fk", "--q", "initial", "--json"]);
    assert_eq!(named["position"], pose["position"]);
}

#[test]
fn robot_lists_seven_joints() {
    let text = succeeds(&["robot", "--robot", "paper-7r"]);
    for j in 1..=7 {
        assert!(text.lines().any(|l| {
            l.split_whitespace()
                .take(2)
                .eq([j.to_string().as_str(), &format!("j{j}")])
        }));
    }
    assert!(!text.contains("j8"));
    let robot = json_of(&["robot", "--json"]);
    assert_eq!(robot["dof"], 7);
    assert_eq!(robot["joints"].as_array().unwrap().len(), 7);
    let locked = json_of(&["robot", "--lock", "6=149", "--json"]);
    assert_eq!(locked["dof"], 6);
    assert_eq!(locked["source_dof"], 7);
    assert_eq!(locked["locks"][0]["joint"], 6);
    assert!(locked["ik_axis"].is_null(), "the axis line is for 5-joint chains");
}

/// `robot` says how the axis task of a 5-joint chain is solved. UR5 with the last
/// joint locked: axes 2, 3, 4 are parallel (shoulder, elbow, wrist 1) and the
/// tool z axis, the virtual roll (numbered 7), meets axis 5: the three-parallel
/// closed form. With the base joint locked the parallel triple is the chain's
/// first three axes, a place none of the decompositions takes it: numeric.
#[test]
fn robot_reports_the_axis_task_solver_of_five_joint_chains() {
    let wrist = succeeds(&["robot", "--robot", "ur5", "--lock", "6=0"]);
    let line = wrist
        .lines()
        .find(|l| l.starts_with("ik axis"))
        .expect("an ik axis line");
    assert!(
        line.contains("three parallel axes 2, 3, 4, axes 5 and 7 intersect, closed form")
            && line.contains("axis 7: the virtual tool roll"),
        "{line}"
    );
    let base = json_of(&["robot", "--robot", "ur5", "--lock", "1=0", "--json"]);
    assert!(
        base["ik_axis"].as_str().unwrap().starts_with("numeric"),
        "{}",
        base["ik_axis"]
    );
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn ik_round_trip_through_the_binary() {
    // Issue check value: FK at (10, 110, 30, 40, 50, 150, 70)° is (1.164517, -8.129561, 7.232651) m.
    let pose = json_of(&["fk", "--q", "10,110,30,40,50,150,70", "--json"]);
    let p = numbers(&pose["position"]);
    for (got, expected) in p.iter().zip([1.164517, -8.129561, 7.232651]) {
        assert!((got - expected).abs() < 2e-6, "{p:?}");
    }
    let e = numbers(&pose["euler_zyx_deg"]);
    let target = format!("{},{},{},{},{},{}", p[0], p[1], p[2], e[0], e[1], e[2]);
    let sol = json_of(&["ik", "--pose", &target, "--json"]);
    assert_eq!(sol["converged"], true);
    assert!(sol["position_error"].as_f64().unwrap() <= 1e-6);
    assert!(sol["orientation_error"].as_f64().unwrap() <= 1e-6);
    // FK of the returned joints (degrees) reproduces the target.
    let q_deg: Vec<String> = numbers(&sol["q_deg"]).iter().map(|v| format!("{v:.12}")).collect();
    assert_eq!(q_deg.len(), 7);
    let back = json_of(&["fk", "--q", &q_deg.join(","), "--json"]);
    for (a, b) in numbers(&back["position"]).iter().zip(&p) {
        assert!((a - b).abs() < 1e-5, "{a} vs {b}");
    }
    let (r0, r1) = (&pose["rotation"], &back["rotation"]);
    for i in 0..3 {
        for (a, b) in numbers(&r0[i]).iter().zip(numbers(&r1[i])) {
            assert!((a - b).abs() < 1e-5, "rotation {r0} vs {r1}");
        }
    }

    // Locked: a pose of the arm with joint 6 at 149° is solved by the locked arm.
    let locked_pose = json_of(&["fk", "--q", "10,110,30,40,50,70", "--lock", "6=149", "--json"]);
    let (p, e) = (
        numbers(&locked_pose["position"]),
        numbers(&locked_pose["euler_zyx_deg"]),
    );
    let target = format!("{},{},{},{},{},{}", p[0], p[1], p[2], e[0], e[1], e[2]);
    let sol = json_of(&["ik", "--pose", &target, "--lock", "6=149", "--json"]);
    assert_eq!(sol["converged"], true);
    // Every joint of the robot file, by name, joint 6 at the lock value given above.
    let full = numbers(&sol["q"]);
    assert_eq!(full.len(), 7);
    assert_eq!(numbers(&sol["q_free"]).len(), 6);
    assert!((full[5] - 149f64.to_radians()).abs() < 1e-12, "{full:?}");
    let joints = sol["joints"].as_array().unwrap();
    let names: Vec<&str> = joints.iter().map(|j| j["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["j1", "j2", "j3", "j4", "j5", "j6", "j7"]);
    let locked: Vec<bool> = joints.iter().map(|j| j["locked"].as_bool().unwrap()).collect();
    assert_eq!(locked, [false, false, false, false, false, true, false]);
    assert!((joints[5]["lock_value"].as_f64().unwrap() - 149f64.to_radians()).abs() < 1e-12);
    // The full vector in degrees goes back into `fk` on the locked model and gives the
    // pose of the free vector; so does the healthy robot at the same seven values.
    let q_deg: Vec<String> = numbers(&sol["q_deg"]).iter().map(|v| format!("{v:.12}")).collect();
    assert_eq!(q_deg.len(), 7);
    let locked_back = json_of(&["fk", "--q", &q_deg.join(","), "--lock", "6=149", "--json"]);
    let healthy_back = json_of(&["fk", "--q", &q_deg.join(","), "--json"]);
    for back in [&locked_back, &healthy_back] {
        for (a, b) in numbers(&back["position"]).iter().zip(&p) {
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
    }
    assert_eq!(numbers(&locked_back["q"]).len(), 7);
    assert_eq!(locked_back["joints"][5]["locked"], true);
    // The default `--ik auto` takes the analytic solver on this chain.
    assert_eq!(sol["method"], "analytic");

    // Numeric: zero restarts still make one search (which may or may not converge).
    let out = dexspace(&[
        "ik",
        "--pose",
        &target,
        "--lock",
        "6=149",
        "--ik",
        "numeric",
        "--restarts",
        "0",
        "--json",
    ]);
    let sol: Value = serde_json::from_str(&stdout_of(&out)).unwrap();
    assert_eq!(out.status.code(), Some(if sol["converged"] == true { 0 } else { 1 }));
    assert_eq!(sol["searches"], 1);
}

#[test]
fn unreachable_ik_exits_1() {
    // 100 m away; the arm's links add up to about 13 m.
    let out = dexspace(&["ik", "--pose", "100,0,0,0,0,0", "--restarts", "3"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout_of(&out).starts_with("no solution"), "{}", stdout_of(&out));
    let out = dexspace(&["ik", "--pose", "-100,0,0,0,0,0", "--restarts", "3", "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let sol: Value = serde_json::from_str(&stdout_of(&out)).unwrap();
    assert_eq!(sol["converged"], false);
    assert!(sol["position_error"].as_f64().unwrap() > 80.0);
    assert_eq!(sol["searches"], 3);
}

#[test]
fn bench_ik_prints_the_documented_keys() {
    let summary = json_of(&["bench", "ik", "--targets", "50", "--unreachable", "2", "--json"]);
    for key in [
        "targets",
        "success_rate",
        "median_us",
        "p90_us",
        "mean_iterations",
        "mean_searches",
    ] {
        assert!(
            summary[key].as_f64().is_some_and(f64::is_finite),
            "`{key}` missing or not a number: {summary}"
        );
    }
    assert_eq!(summary["targets"], 50);
    let rate = summary["success_rate"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&rate) && rate >= 0.96, "success rate {rate}");
    assert!(summary["median_us"].as_f64().unwrap() <= summary["p90_us"].as_f64().unwrap());
    assert!(summary["mean_searches"].as_f64().unwrap() >= 1.0);
    assert!(summary["unreachable_median_us"].as_f64().is_some_and(|t| t > 0.0));
    // Without unreachable queries there is no such median: no line, JSON null.
    let text = succeeds(&["bench", "ik", "--targets", "20", "--unreachable", "0"]);
    assert!(!text.contains("unreachable") && !text.contains("NaN"), "{text}");
    let none = json_of(&["bench", "ik", "--targets", "20", "--unreachable", "0", "--json"]);
    assert!(none["unreachable_median_us"].is_null(), "{none}");
    let locked = json_of(&[
        "bench",
        "ik",
        "--targets",
        "50",
        "--unreachable",
        "2",
        "--lock",
        "6=149",
        "--json",
    ]);
    assert_eq!(locked["targets"], 50);
}

#[test]
fn digit_joint_names_need_the_unambiguous_lock_form() {
    let robot = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/digit_names.toml");
    let robot = robot.to_str().unwrap();
    rejects(
        &["robot", "--robot", robot, "--lock", "1=10"],
        &["ambiguous", "#1", "name:1"],
    );
    // `#1` is the first joint (named "2"); `name:1` the joint named "1" (the second).
    let by_index = json_of(&["robot", "--robot", robot, "--lock", "#1=10", "--json"]);
    let by_name = json_of(&["robot", "--robot", robot, "--lock", "name:1=10", "--json"]);
    assert_eq!(by_index["locks"][0]["joint"], 1);
    assert_eq!(by_index["locks"][0]["name"], "2");
    assert_eq!(by_name["locks"][0]["joint"], 2);
    assert_eq!(by_name["locks"][0]["name"], "1");
}

#[test]
fn outputs_never_replace_inputs_or_other_files_without_force() {
    let d = tempfile::tempdir().unwrap();
    let robot = write(
        d.path(),
        "arm.toml",
        &std::fs::read_to_string("robots/paper-7r.toml").unwrap(),
    );
    let before = std::fs::read_to_string(&robot).unwrap();
    // The robot file as the map output: refused, the TOML untouched.
    let map_over_robot = ["map", "--robot", &robot, "--samples", "100", "--quiet", "--out", &robot];
    rejects(&map_over_robot, &["arm.toml", "refusing to overwrite"]);
    assert_eq!(std::fs::read_to_string(&robot).unwrap(), before);
    // A text file of another kind as a CSV output: refused; with --force replaced.
    let notes = write(d.path(), "notes.csv", "dear diary\n");
    rejects(
        &["workspace", "--samples", "10", "--out", &notes],
        &["notes.csv", "--force"],
    );
    succeeds(&["workspace", "--samples", "10", "--out", &notes, "--force"]);
    assert!(std::fs::read_to_string(&notes).unwrap().starts_with("x,y,z\n"));
}

#[test]
fn a_symlinked_output_writes_its_target_and_a_device_is_written_through() {
    let d = tempfile::tempdir().unwrap();
    let target = write(d.path(), "real.csv", "x,y,z\n0,0,0\n");
    let link = d.path().join("link.csv");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    succeeds(&["workspace", "--samples", "10", "--out", link.to_str().unwrap()]);
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    assert_eq!(std::fs::read_to_string(&target).unwrap().lines().count(), 11);
    let out = dexspace(&["workspace", "--samples", "10", "--out", "/dev/full"]);
    assert_eq!(out.status.code(), Some(2));
}

/// Runs `args` with stdout a stream whose reader is gone before the process
/// starts (a socket pair, closed at one end: writes fail with EPIPE as on a
/// pipe, and no race with a child that writes before the reader is dropped).
fn with_closed_stdout(args: &[&str]) -> Output {
    let (writer, reader) = std::os::unix::net::UnixStream::pair().unwrap();
    drop(reader);
    Command::new(env!("CARGO_BIN_EXE_dexspace"))
        .args(args)
        .env_remove("RUST_BACKTRACE")
        .stdout(std::process::Stdio::from(std::os::fd::OwnedFd::from(writer)))
        .stderr(std::process::Stdio::piped())
        .output()
        .unwrap()
}

fn with_full_stdout(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dexspace"))
        .args(args)
        .env_remove("RUST_BACKTRACE")
        .stdout(std::fs::File::create("/dev/full").unwrap())
        .output()
        .unwrap()
}

#[test]
fn help_to_a_closed_or_full_stdout_ends_cleanly() {
    let out = with_closed_stdout(&["--help"]);
    assert!(out.stderr.is_empty(), "quiet: {}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(
        out.status.code(),
        Some(141),
        "128 + SIGPIPE, as a shell reports coreutils"
    );
    let out = with_full_stdout(&["--help"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("No space left"), "{stderr}");
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn commands_to_a_closed_or_full_stdout_end_cleanly() {
    for args in [&["robot"][..], &["fk", "--q", Q_ZERO], &["robot", "--json"]] {
        let out = with_closed_stdout(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.is_empty(), "{args:?}: {stderr}");
        assert_eq!(out.status.code(), Some(141), "{args:?}");
        let out = with_full_stdout(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(
            stderr.starts_with("dexspace: error: ") && stderr.contains("No space left"),
            "{stderr}"
        );
        assert_ne!(out.status.code(), Some(0), "{args:?}");
    }
}

#[test]
fn new_outputs_honour_the_umask() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("cloud.csv");
    // Under umask 077 the file is private (the old code gave every result 0644).
    let script = format!(
        "umask 077 && exec '{}' workspace --samples 10 --out '{}'",
        env!("CARGO_BIN_EXE_dexspace"),
        out.display()
    );
    let status = Command::new("sh")
        .args(["-c", &script])
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    use std::os::unix::fs::PermissionsExt;
    assert_eq!(std::fs::metadata(&out).unwrap().permissions().mode() & 0o777, 0o600);
}

#[test]
fn an_unusable_output_fails_before_the_build() {
    let d = tempfile::tempdir().unwrap();
    let folder = d.path().join("maps.dexmap");
    std::fs::create_dir(&folder).unwrap();
    // Two billion samples would run for hours: the check must come first.
    rejects(
        &[
            "map",
            "--samples",
            "2000000000",
            "--quiet",
            "--out",
            folder.to_str().unwrap(),
        ],
        &["--out", "is a directory"],
    );
    let robot = write(
        d.path(),
        "arm.toml",
        &std::fs::read_to_string("robots/paper-7r.toml").unwrap(),
    );
    rejects(
        &[
            "map",
            "--robot",
            &robot,
            "--samples",
            "2000000000",
            "--quiet",
            "--out",
            &robot,
        ],
        &["input of this command"],
    );
}

/// `fk --json` carries the fault-tolerance measures on the rows asked for: the
/// optimally fault-tolerant planar 3R (links √3, √3, 1 at 0°, −120°, −150°, rows
/// x, y) has w = 3/2, ρ_i = 1/√3 and k = 1/√2 (derived by hand in tests/kinematics.rs).
#[test]
fn fk_json_gives_the_measures_on_the_chosen_rows() {
    let dir = temp_dir();
    let joint = |a: &str| format!("[[joints]]\na = {a}\nalpha = 0.0\nd = 0.0\ntheta = 0.0\nlimits = [-180, 180]\n");
    let s3 = "1.7320508075688772";
    let text = format!(
        "name = \"planar-3r\"\nconvention = \"modified-dh\"\n{}{}{}[tool]\nxyz = [1, 0, 0]\n",
        joint("0.0"),
        joint(s3),
        joint(s3)
    );
    let robot = write(dir.path(), "planar3r.toml", &text);
    let json = json_of(&["fk", "--robot", &robot, "--q", "0,-120,-150", "--rows", "x,y", "--json"]);
    assert_eq!(json["rows"], "x,y");
    assert!((json["manipulability"].as_f64().unwrap() - 1.5).abs() < 1e-12, "{json}");
    let rho = json["relative_manipulability"].as_array().unwrap();
    assert_eq!(rho.len(), 3);
    for r in rho {
        assert!((r.as_f64().unwrap() - 1.0 / 3f64.sqrt()).abs() < 1e-12, "{json}");
    }
    assert!(
        (json["fault_tolerance"].as_f64().unwrap() - 0.5f64.sqrt()).abs() < 1e-12,
        "{json}"
    );
    // All six rows of a 3-joint arm: more rows than joints, w = 0 and ρ undefined (null).
    let json = json_of(&["fk", "--robot", &robot, "--q", "0,-120,-150", "--json"]);
    assert_eq!(json["manipulability"], 0.0);
    assert!(
        json["relative_manipulability"]
            .as_array()
            .unwrap()
            .iter()
            .all(Value::is_null),
        "{json}"
    );
    rejects(
        &["fk", "--robot", &robot, "--q", "0,0,0", "--rows", "x,q"],
        &["--rows", "x,q", "unknown row `q`"],
    );
}

/// A lock that lines up axes is named before any map is built. By the paper arm's DH
/// table (robots/paper-7r.toml): α4 = α5 = 0 makes z3 ∥ z4 ∥ z5, and α6 = α7 = 90° turn
/// z7 by 180° about x from z5 when θ6 = 0, so joint 6 at 0° leaves 3∥4∥5∥7, four
/// parallel revolute joints with 3 independent tool motions: 6 free joints act as 5.
/// Joint 2 at 0° lines up z1 and z3 the same way (α2 = α3 = 90°).
#[test]
fn a_lock_that_lines_up_axes_is_named() {
    let text = succeeds(&["robot", "--lock", "6=0"]);
    let line = text.lines().find(|l| l.starts_with("warning")).expect("a warning line");
    assert!(
        line.contains("3∥4∥5∥7") && line.contains("act as 5") && line.contains("position"),
        "{line}"
    );
    let text = succeeds(&["robot", "--lock", "2=0"]);
    assert!(text.contains("1∥3∥4∥5"), "{text}");
    let text = succeeds(&["robot", "--lock", "6=149"]);
    assert!(!text.contains("warning"), "{text}");
    assert!(json_of(&["robot", "--lock", "6=149", "--json"])["warning"].is_null());
    assert!(
        json_of(&["robot", "--lock", "6=0", "--json"])["warning"]
            .as_str()
            .unwrap()
            .contains("3∥4∥5∥7")
    );
    let dir = temp_dir();
    let out = dexspace(&[
        "map",
        "--lock",
        "6=0",
        "--voxel",
        "3",
        "--samples",
        "500",
        "--quiet",
        "--out",
        &dir.path().join("m.dexmap").to_string_lossy(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("3∥4∥5∥7"), "{out:?}");
}
