//! `--checkpoint` of the long scans: a tolerance scan and a tolerant-space build,
//! interrupted mid-run (SIGINT, then SIGKILL) and run again with the same checkpoint,
//! give the uninterrupted run's bytes; a checkpoint of other inputs is refused.

use super::interrupt::{interrupted_when, recovered_trajectory, temps};
use crate::common::{rejects_leaving, s, succeeds, temp_dir};
use dexspace::dexterity::checkpoint::finished_files;
use std::path::Path;
use std::time::{Duration, Instant, SystemTime};

/// Longest wait for a checkpoint block.
const BLOCK_WAIT: Duration = Duration::from_secs(300);

/// Waits until `dir` holds more `prefix` blocks than it did when called.
fn wait_for_one_more(dir: &Path, prefix: &str) {
    let before = finished_files(dir, prefix).len();
    let started = Instant::now();
    while finished_files(dir, prefix).len() <= before {
        assert!(started.elapsed() < BLOCK_WAIT, "no new block in {BLOCK_WAIT:?}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn modified(path: &Path) -> SystemTime {
    std::fs::metadata(path).and_then(|m| m.modified()).expect("mtime")
}

fn tolerance_args<'a>(traj: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "tolerance",
        "--trajectory",
        s(traj),
        "--joints",
        "3,5",
        "--quiet",
        "--out",
        s(out),
    ];
    args.extend(extra);
    args
}

#[test]
fn an_interrupted_tolerance_scan_resumes_from_its_checkpoint_to_the_same_bytes() {
    let d = temp_dir();
    let traj = recovered_trajectory(d.path());
    // 32 instants × joints 3 and 5 (1-D-search chains): 64 cells, 4 blocks of 16.
    let every = ["--every", "40"];
    let whole = d.path().join("whole.csv");
    succeeds(&tolerance_args(&traj, &whole, &every));
    let ck = d.path().join("ck");
    let out = d.path().join("resumed.csv");
    let mut extra = every.to_vec();
    extra.extend(["--checkpoint", s(&ck)]);
    let args = tolerance_args(&traj, &out, &extra);
    let total = 64usize.div_ceil(dexspace::recover::BLOCK_CELLS);
    interrupted_when(
        &args,
        |_| wait_for_one_more(&ck, "cells-"),
        |sig| {
            assert!(!out.exists(), "SIG{sig}: no cells table");
            assert!(temps(d.path()).is_empty(), "SIG{sig}: no temporary file");
        },
    );
    let saved = finished_files(&ck, "cells-").len();
    assert!((2..total).contains(&saved), "{saved} of {total} blocks saved");
    let first = ck.join("cells-00000.bin");
    let (before, when) = (std::fs::read(&first).expect("block 0"), modified(&first));
    succeeds(&args);
    assert!(
        std::fs::read(&out).unwrap() == std::fs::read(&whole).unwrap(),
        "resumed cells differ"
    );
    assert_eq!(modified(&first), when, "the saved block was reused, not rebuilt");
    assert_eq!(std::fs::read(&first).unwrap(), before);
    assert_eq!(finished_files(&ck, "cells-").len(), total);
}

#[test]
fn a_tolerance_checkpoint_of_other_inputs_is_refused() {
    let d = temp_dir();
    let traj = recovered_trajectory(d.path());
    let ck = d.path().join("ck");
    let (first, other) = (d.path().join("first.csv"), d.path().join("other.csv"));
    let small = ["--every", "1000", "--checkpoint", s(&ck)];
    let with = |out, extra: &[&'static str]| {
        let mut extra = extra.to_vec();
        extra.extend(small);
        tolerance_args(&traj, out, &extra)
    };
    succeeds(&with(&first, &[]));
    let refused = |extra: &[&'static str], needles: &[&str]| rejects_leaving(&with(&other, extra), needles, &[&other]);
    refused(&["--seed", "2"], &["checkpoint.json", "seed 1", "this build has 2"]);
    refused(&["--voxel", "2"], &["checkpoint.json", "voxel"]);
    // Another trajectory: the same table without its last row.
    let text = std::fs::read_to_string(&traj).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    std::fs::write(&traj, lines[..lines.len() - 1].join("\n") + "\n").unwrap();
    refused(&[], &["checkpoint.json", "trajectory", "rows"]);
}

/// A tolerant build of about 12 s on a loaded machine (269 cubes, 34 blocks): the
/// paper arm within ranges that hold no degenerate lock (joints 2 and 6 at 0° or
/// ±180°, joint 4 at ±180°), so every cube is scanned.
fn tolerant_args<'a>(out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "tolerant",
        "--robot",
        "paper-7r",
        "--voxel",
        "3",
        "--attitudes",
        "uniform:64",
        "--samples",
        "20000",
        "--range",
        "2=20..80",
        "--range",
        "4=20..80",
        "--range",
        "6=20..80",
        "--quiet",
        "--out",
        s(out),
    ];
    args.extend(extra);
    args
}

#[test]
fn an_interrupted_tolerant_build_resumes_from_its_checkpoint_to_the_same_bytes() {
    let d = temp_dir();
    let whole = d.path().join("whole.dexmap");
    succeeds(&tolerant_args(&whole, &[]));
    let ck = d.path().join("ck");
    let out = d.path().join("resumed.dexmap");
    let args = tolerant_args(&out, &["--checkpoint", s(&ck)]);
    interrupted_when(
        &args,
        |_| wait_for_one_more(&ck, "cubes-"),
        |sig| {
            assert!(!out.exists(), "SIG{sig}: no map");
            assert!(temps(d.path()).is_empty(), "SIG{sig}: no temporary file");
        },
    );
    let saved = finished_files(&ck, "cubes-").len();
    assert!(saved >= 2, "{saved} blocks saved");
    assert!(
        !finished_files(&ck.join("pre"), "block-").is_empty(),
        "the pre-failure map's blocks"
    );
    let first = ck.join("cubes-00000.bin");
    let when = modified(&first);
    succeeds(&args);
    assert!(
        std::fs::read(&out).unwrap() == std::fs::read(&whole).unwrap(),
        "resumed map differs"
    );
    assert_eq!(modified(&first), when, "the saved block was reused, not rebuilt");
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn a_tolerant_checkpoint_of_other_inputs_is_refused() {
    let d = temp_dir();
    let ck = d.path().join("ck");
    let first = d.path().join("first.dexmap");
    let quick = [
        "--voxel",
        "4",
        "--samples",
        "2000",
        "--attitudes",
        "uniform:4",
        "--quiet",
    ];
    let with = |out: &Path, extra: &[&str]| -> Vec<String> {
        let mut args = vec!["tolerant", "--checkpoint", s(&ck), "--out", s(out)];
        args.extend(quick);
        args.extend(extra);
        args.into_iter().map(str::to_string).collect()
    };
    succeeds(&strs(&with(&first, &[])));
    let other = d.path().join("other.dexmap");
    // A map setting: the pre-failure map's checkpoint refuses it.
    let a = with(&other, &["--seed", "7"]);
    rejects_leaving(&strs(&a), &["checkpoint.json", "seed 1", "this build has 7"], &[&other]);
    // A setting of the tolerant stage alone.
    let a = with(&other, &["--scan-step", "5"]);
    rejects_leaving(&strs(&a), &["checkpoint.json", "scan_step"], &[&other]);
    let a = with(&other, &["--optimise-ranges"]);
    rejects_leaving(&strs(&a), &["--checkpoint", "--optimise-ranges"], &[&other]);
}
