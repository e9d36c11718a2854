//! `recover --cache DIR`: the degraded space's decided cubes kept for later runs. The
//! oracle is always the same recovery without a cache: its bytes must come back,
//! whether the cache is empty, full, filled by two processes at once, or damaged.

use crate::common::{dexspace, s, temp_dir};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// A recovery whose lazy space is decided by LM (about a second of cubes): joint 6
/// of the paper arm fails on the way to the goal.
const RECOVER: [&str; 9] = [
    "recover",
    "--q",
    "0,90,0,0,0,90,0",
    "--fail",
    "6",
    "--goal",
    "0,-3,1",
    "--ik",
    "numeric",
];

fn args<'a>(out: &'a Path, cache: Option<&'a Path>) -> Vec<&'a str> {
    let mut args = RECOVER.to_vec();
    args.extend(["--out", s(out)]);
    if let Some(c) = cache {
        args.extend(["--cache", s(c)]);
    }
    args
}

fn run(out: &Path, cache: Option<&Path>) -> String {
    let o = dexspace(&args(out, cache));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn entries(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().flatten().map(|e| e.path()).collect();
    files.sort();
    files
}

/// The trajectory without a cache: the oracle.
fn plain(dir: &Path) -> Vec<u8> {
    let out = dir.join("plain.csv");
    run(&out, None);
    std::fs::read(out).unwrap()
}

#[test]
fn two_processes_filling_one_cache_at_once_both_give_the_uncached_bytes() {
    let d = temp_dir();
    let expected = plain(d.path());
    let cache = d.path().join("cache");
    let outs = [d.path().join("a.csv"), d.path().join("b.csv")];
    let children: Vec<_> = outs
        .iter()
        .map(|out| {
            Command::new(env!("CARGO_BIN_EXE_dexspace"))
                .args(args(out, Some(&cache)))
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .expect("dexspace starts")
        })
        .collect();
    let results: Vec<Output> = children.into_iter().map(|c| c.wait_with_output().unwrap()).collect();
    for (out, r) in outs.iter().zip(&results) {
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert!(r.status.success(), "{stderr}");
        assert!(
            !stderr.contains("warning"),
            "a half-written entry was never read: {stderr}"
        );
        assert!(std::fs::read(out).unwrap() == expected, "{} differs", out.display());
    }
    // One complete entry, no temporary file left; a third run finds every cube in it.
    let files = entries(&cache);
    assert_eq!(files.len(), 1, "{files:?}");
    assert!(files[0].extension().is_some_and(|e| e == "dexcubes"), "{files:?}");
    let out = d.path().join("c.csv");
    let stderr = run(&out, Some(&cache));
    assert!(stderr.contains(" 0 decided"), "{stderr}");
    assert!(!stderr.contains("warning"), "{stderr}");
    assert!(std::fs::read(&out).unwrap() == expected);
}

#[test]
fn a_truncated_foreign_or_special_cache_entry_is_rebuilt_with_a_warning_never_trusted() {
    let d = temp_dir();
    let expected = plain(d.path());
    let cache = d.path().join("cache");
    let out = d.path().join("a.csv");
    run(&out, Some(&cache));
    let entry = entries(&cache).pop().expect("an entry");
    let full = std::fs::read(&entry).unwrap();
    let again = |what: &str, needle: &str| {
        let stderr = run(&out, Some(&cache));
        assert!(
            stderr.contains("warning") && stderr.contains(needle),
            "{what}: {stderr}"
        );
        assert!(
            std::fs::read(&out).unwrap() == expected,
            "{what}: the trajectory differs"
        );
    };

    // Truncated: the cubes are decided again and the entry is written whole again.
    std::fs::write(&entry, &full[..full.len() / 2]).unwrap();
    again("truncated", "truncated");
    assert_eq!(std::fs::read(&entry).unwrap(), full, "the entry is rebuilt");
    let stderr = run(&out, Some(&cache));
    assert!(stderr.contains(" 0 decided") && !stderr.contains("warning"), "{stderr}");

    // One flipped bit in a cube: the checksum catches it.
    let mut flipped = full.clone();
    let at = flipped.len() - 20;
    flipped[at] ^= 1;
    std::fs::write(&entry, &flipped).unwrap();
    again("flipped", "truncated or edited");

    // The entry of another locked arm under this name.
    let other = d.path().join("other");
    let other_out = d.path().join("o.csv");
    let mut fail_5 = args(&other_out, Some(&other));
    fail_5[4] = "5";
    assert!(dexspace(&fail_5).status.success());
    let foreign = entries(&other).pop().expect("an entry");
    std::fs::copy(&foreign, &entry).unwrap();
    again("foreign", "another space");
    assert_eq!(std::fs::read(&entry).unwrap(), full);

    // A FIFO at the entry: neither read (it would block) nor written through.
    std::fs::remove_file(&entry).unwrap();
    let status = Command::new("mkfifo").arg(&entry).status().unwrap();
    assert!(status.success());
    again("fifo", "not a regular file");
}
