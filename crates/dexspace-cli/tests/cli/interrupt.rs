//! SIGINT and SIGKILL during a map build and during a save: the old output stays
//! intact, with no old output nothing appears at the path, and the temporary file
//! a killed save leaves behind is removed by the next run.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Marker of the output policy's temporary file names.
const TEMP_MARKER: &str = dexspace::io::policy::TEMP_MARKER;
/// How long to wait for a save to begin before giving up.
const SAVE_WAIT: Duration = Duration::from_secs(120);

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_dexspace"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the dexspace binary runs")
}

fn signal(child: &mut Child, name: &str) {
    let status = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let exit = child.wait().unwrap();
    assert!(!exit.success(), "the run was stopped by SIG{name}");
}

pub(crate) fn temps(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.to_string_lossy().contains(TEMP_MARKER))
        .collect()
}

/// Waits until `child` has a temporary file with content in `dir` (its save has
/// begun; the output policy's early writability probe is an empty temporary file that
/// is removed at once, so it does not count). `false` if it finished or the wait
/// timed out first.
fn wait_for_save(child: &mut Child, dir: &Path) -> bool {
    let started = Instant::now();
    while started.elapsed() < SAVE_WAIT {
        let writing = temps(dir)
            .iter()
            .any(|p| std::fs::metadata(p).is_ok_and(|m| m.len() > 0));
        if writing {
            return true;
        }
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    false
}

/// A map build of several seconds (the default 200 000 samples, 125 attitudes, LM:
/// `auto`'s 1-D search over joint 7 can end within the wait).
fn map_args(out: &Path) -> Vec<String> {
    ["map", "--quiet", "--ik", "numeric", "--out", out.to_str().unwrap()]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

pub(crate) fn run_to_end(args: &[String]) {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let status = spawn(&args).wait().unwrap();
    assert!(status.success(), "{args:?}");
}

#[test]
fn a_signal_during_a_map_build_leaves_nothing_or_the_old_map() {
    for sig in ["INT", "KILL"] {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("m.dexmap");
        let args = map_args(&out);
        let argv: Vec<&str> = args.iter().map(String::as_str).collect();
        let mut child = spawn(&argv);
        std::thread::sleep(Duration::from_millis(700));
        assert!(child.try_wait().unwrap().is_none(), "the build is still running");
        signal(&mut child, sig);
        assert!(!out.exists(), "SIG{sig}: nothing at the path");

        // With an old map in place (any map bytes will do: the policy compares kinds).
        let old = b"DEXMAP\r\nold map bytes".to_vec();
        std::fs::write(&out, &old).unwrap();
        let mut child = spawn(&argv);
        std::thread::sleep(Duration::from_millis(700));
        signal(&mut child, sig);
        assert_eq!(std::fs::read(&out).unwrap(), old, "SIG{sig}: the old map is intact");
    }
}

/// A large table: its CSV save takes long enough to be caught in the act.
fn big_save_args(out: &Path) -> Vec<String> {
    ["workspace", "--samples", "3000000", "--out", out.to_str().unwrap()]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

#[test]
fn a_signal_during_a_save_leaves_nothing_or_the_old_file_and_the_next_run_cleans_up() {
    for sig in ["INT", "KILL"] {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("cloud.csv");
        let args = big_save_args(&out);
        let argv: Vec<&str> = args.iter().map(String::as_str).collect();

        let mut child = spawn(&argv);
        assert!(wait_for_save(&mut child, d.path()), "SIG{sig}: the save began");
        signal(&mut child, sig);
        assert!(!out.exists(), "SIG{sig}: nothing at the path");
        assert!(!temps(d.path()).is_empty(), "the killed save left its temporary file");

        let old = "x,y,z\n1,2,3\n";
        std::fs::write(&out, old).unwrap();
        let mut child = spawn(&argv);
        assert!(wait_for_save(&mut child, d.path()), "SIG{sig}: the save began");
        signal(&mut child, sig);
        assert_eq!(
            std::fs::read_to_string(&out).unwrap(),
            old,
            "SIG{sig}: the old file is intact"
        );

        // The next run to the same path removes the dead runs' temporary files.
        let small: Vec<String> = ["workspace", "--samples", "10", "--out", out.to_str().unwrap()]
            .iter()
            .map(|s| s.to_string())
            .collect();
        run_to_end(&small);
        assert!(
            temps(d.path()).is_empty(),
            "stale temporaries removed: {:?}",
            temps(d.path())
        );
        let text = std::fs::read_to_string(&out).unwrap();
        assert_eq!(text.lines().count(), 11, "the new file is complete");
    }
}

/// `args` as owned strings.
/// How long a long run is left to work before it is signalled.
const MID_RUN: Duration = Duration::from_millis(1500);

/// Runs `args` twice, stopping it mid-run by SIGINT, then by SIGKILL; `check(sig)`
/// asserts what each leaves behind.
pub(crate) fn interrupted_mid_run(args: &[&str], check: impl Fn(&str)) {
    interrupted_when(args, |_| std::thread::sleep(MID_RUN), check);
}

/// [`interrupted_mid_run`], each run signalled once `ready(sig)` returns (it waits
/// for what the run must have done by then, e.g. a checkpoint block saved).
pub(crate) fn interrupted_when(args: &[&str], ready: impl Fn(&str), check: impl Fn(&str)) {
    for sig in ["INT", "KILL"] {
        let mut child = spawn(args);
        ready(sig);
        assert!(child.try_wait().unwrap().is_none(), "the run is still going");
        signal(&mut child, sig);
        check(sig);
    }
}

pub(crate) fn owned(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

/// The healthy arm's trajectory of 1221 rows in `dir` (`recover`'s answer: joint 6
/// fails at the initial configuration, goal (0, −3, 1) m).
pub(crate) fn recovered_trajectory(dir: &std::path::Path) -> std::path::PathBuf {
    let traj = dir.join("traj.csv");
    run_to_end(&owned(&[
        "recover",
        "--q",
        "0,90,0,0,0,90,0",
        "--fail",
        "6",
        "--goal",
        "0,-3,1",
        "--out",
        traj.to_str().unwrap(),
    ]));
    traj
}

#[test]
fn a_signal_during_a_tolerance_scan_leaves_no_output() {
    let d = tempfile::tempdir().unwrap();
    let traj = recovered_trajectory(d.path());
    let traj_arg = traj.to_str().unwrap();
    let out = d.path().join("cells.csv");
    let figs = d.path().join("figs");
    // Every row of a 1221-row trajectory, joints 3 and 5 (1-D-search chains): minutes.
    let args = [
        "tolerance",
        "--trajectory",
        traj_arg,
        "--every",
        "1",
        "--joints",
        "3,5",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--plot",
        figs.to_str().unwrap(),
    ];
    interrupted_mid_run(&args, |sig| {
        assert!(!out.exists(), "SIG{sig}: no cells table");
        assert!(!figs.join("tolerance.png").exists(), "SIG{sig}: no heat map");
        assert!(
            temps(d.path()).is_empty(),
            "SIG{sig}: no temporary file: the outputs are written at the end"
        );
    });
}

#[test]
fn a_signal_during_a_tolerant_space_build_leaves_no_output() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("ftw.dexmap");
    let figs = d.path().join("figs");
    // The paper arm's failure-tolerant space at l = 1 m: minutes of lock-range scans.
    let args = [
        "tolerant",
        "--robot",
        "paper-7r",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--plot",
        figs.to_str().unwrap(),
    ];
    interrupted_mid_run(&args, |sig| {
        assert!(!out.exists(), "SIG{sig}: no map");
        assert!(
            !figs.exists() || std::fs::read_dir(&figs).unwrap().next().is_none(),
            "SIG{sig}: no figure"
        );
        assert!(temps(d.path()).is_empty(), "SIG{sig}: no temporary file");
    });
}
