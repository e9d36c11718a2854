//! The memory estimate of a map build (issue 27): refused before anything is
//! allocated past the limit (`--max-memory`, default the available memory), the
//! estimate an upper bound of the cube count and of the measured peak.
//!
//! Expected values by hand: the paper arm with joint 6 locked reaches at most
//! R = 12.431 m: the sum of its DH lengths, 0.6, 0.5, 0.5, twice √(5² + 0.5²), 0.5 and
//! 0.6 m (12.75 m), with joint 6's and 7's offsets of 0.5 and 0.6 m folded by the lock
//! at 149° into one translation of √(0.5² + 0.6²) m (d₇ lies along z₇ ⟂ z₆). A ball of
//! radius R holds about 4/3·π·(R/l)³ cubes of side l; the bound the estimate states
//! is the ball grown by a cube diagonal, 4/3·π·(R/l + √3)³.

use crate::common::{self, dexspace, rejects, rejects_leaving, s, words};
use serde_json::Value;
use std::f64::consts::PI;
use std::process::Command;
use std::time::{Duration, Instant};

/// The locked paper arm's reach by hand (see the module docs), m.
fn locked_reach() -> f64 {
    let link = (5.0f64 * 5.0 + 0.5 * 0.5).sqrt();
    0.6 + 0.5 + 0.5 + 2.0 * link + (0.5f64 * 0.5 + 0.6 * 0.6).sqrt()
}

fn ball_cubes(radius: f64, voxel: f64) -> f64 {
    4.0 / 3.0 * PI * (radius / voxel).powi(3)
}

/// `at most N cubes` of a refusal line.
fn cubes_in(line: &str) -> f64 {
    let after = line
        .split("at most ")
        .nth(1)
        .unwrap_or_else(|| panic!("no count in {line}"));
    after
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap_or_else(|_| panic!("{line}"))
}

/// The one stderr line of a refused command, checked for exit 2.
fn refusal(args: &[&str]) -> String {
    let out = dexspace(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    stderr
}

#[test]
fn a_fine_voxel_on_the_paper_arm_is_refused_within_seconds_with_its_estimate() {
    let dir = common::temp_dir();
    let out = dir.path().join("fine.dexmap");
    // The machine reached 16 GB before the build was killed; the compact
    // build needs about 5.4 GiB, so a 4 GiB limit refuses it.
    let args = words("map --robot paper-7r --lock 6=149 --voxel 0.0625 --max-memory 4G --out");
    let args: Vec<&str> = args.iter().copied().chain([s(&out)]).collect();
    let started = Instant::now();
    rejects_leaving(
        &args,
        &[
            "--max-memory",
            "--voxel",
            "GiB",
            "voxel 0.0625 m",
            "reach 12.431 m",
            "4.0 GiB (given)",
        ],
        &[&out],
    );
    assert!(started.elapsed() < Duration::from_secs(10), "{:?}", started.elapsed());
    let line = refusal(&args);
    let n = cubes_in(&line);
    let (r, l) = (locked_reach(), 0.0625);
    assert!((r - 12.431).abs() < 5e-4, "{r}");
    assert!(
        n >= ball_cubes(r, l),
        "{n} cubes, under the reach ball's {}",
        ball_cubes(r, l)
    );
    assert!(n <= ball_cubes(r + 3f64.sqrt() * l, l) + 1.0, "{line}");
    // 0.05 m: (0.0625 / 0.05)³ ≈ 1.95 times as many cubes.
    let args = words("map --robot paper-7r --lock 6=149 --voxel 0.05 --max-memory 4G --out");
    let args: Vec<&str> = args.iter().copied().chain([s(&out)]).collect();
    let finer = cubes_in(&refusal(&args));
    assert!((finer / n / 1.953_125 - 1.0).abs() < 0.02, "{finer} vs {n}");
}

#[test]
fn max_memory_lowers_and_lifts_the_limit() {
    let dir = common::temp_dir();
    let out = dir.path().join("small.dexmap");
    let small = "map --robot paper-7r --lock 6=149 --voxel 2 --samples 20000 --quiet --json --out";
    let with = |limit: &str| {
        let mut args = words(small);
        args.push(s(&out));
        args.extend(["--max-memory", limit]);
        args.into_iter().map(str::to_string).collect::<Vec<_>>()
    };
    let refused = with("1M");
    let refused: Vec<&str> = refused.iter().map(String::as_str).collect();
    rejects_leaving(&refused, &["--max-memory", "1.0 MiB (given)", "needs about"], &[&out]);
    let lifted = with("64G");
    let lifted: Vec<&str> = lifted.iter().map(String::as_str).collect();
    let json: Value = serde_json::from_str(&common::succeeds(&lifted)).unwrap();
    assert_eq!(json["estimate"]["limit_bytes"], 64u64 << 30);
    assert!(out.exists());
}

#[test]
fn the_estimate_bounds_the_cubes_of_a_small_map() {
    let dir = common::temp_dir();
    let (_, json) = common::map_json("--robot paper-7r --lock 6=149 --voxel 1", &dir.path().join("a.dexmap"));
    let voxels = json["voxels"].as_f64().unwrap();
    let estimate = json["estimate"]["cubes"].as_f64().unwrap();
    assert!(estimate >= voxels, "{estimate} < {voxels}");
    // The workspace nearly fills the reach ball: the bound's factor is the grown
    // ball's volume over the workspace's, under 2.
    assert!(estimate <= 2.0 * voxels, "{estimate} vs {voxels}");
    assert!(
        estimate <= ball_cubes(locked_reach() + 3f64.sqrt(), 1.0) + 1.0,
        "{estimate}"
    );
    assert_eq!(json["estimate"]["pairs"].as_f64().unwrap(), estimate * 125.0);
    // The sampled workspace has at most one cube per sample.
    let (_, json) = common::map_json(
        "--robot paper-7r --lock 6=149 --voxel 0.5 --samples 3000 --workspace sampled",
        &dir.path().join("b.dexmap"),
    );
    assert_eq!(json["estimate"]["cubes"], 3000);
    assert!(json["voxels"].as_u64().unwrap() <= 3000);
}

/// The child's peak resident memory (kB): `VmHWM` of `/proc/PID/status`, read until
/// the process has let go of its memory (the line disappears when it exits).
fn peak_rss_kb(args: &[&str]) -> u64 {
    let mut child = Command::new(env!("CARGO_BIN_EXE_dexspace"))
        .args(args)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let status = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    loop {
        let text = std::fs::read_to_string(&status).unwrap_or_default();
        let Some(kb) = text.lines().find_map(|l| l.strip_prefix("VmHWM:")) else {
            break;
        };
        peak = kb.trim().trim_end_matches("kB").trim().parse().unwrap();
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(child.wait().unwrap().success(), "{args:?}");
    peak
}

#[test]
fn the_estimate_bounds_the_measured_peak_within_a_factor_of_three() {
    let dir = common::temp_dir();
    let out = dir.path().join("peak.dexmap");
    let line = format!("map --robot paper-7r --lock 6=149 --voxel 1 --quiet --out {}", s(&out));
    let args = words(&line);
    let measured = peak_rss_kb(&args) * 1024;
    let json: Value = serde_json::from_str(&common::succeeds(&[&args[..], &["--json", "--force"]].concat())).unwrap();
    let estimate = json["estimate"]["peak_bytes"].as_u64().unwrap();
    assert!(
        estimate >= measured,
        "estimate {estimate} under the measured peak {measured}"
    );
    assert!(
        estimate <= 3 * measured,
        "estimate {estimate} over 3 × the measured {measured}"
    );
    // Every byte it maps for data, not only what stays resident, fits the estimate:
    // the build succeeds with its data segment limited to it (`ulimit -d`, KiB).
    let limited = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -d {} && exec \"$0\" \"$@\"", estimate / 1024))
        .arg(env!("CARGO_BIN_EXE_dexspace"))
        .args(&args)
        .arg("--force")
        .output()
        .unwrap();
    assert!(limited.status.success(), "{}", String::from_utf8_lossy(&limited.stderr));
}

#[test]
fn bad_max_memory_values_exit_2_naming_the_flag() {
    for bad in ["2GB", "0", "-1G", "abc", "1.5.5G", "", "1e9", "99999999999T"] {
        let flag = format!("--max-memory={bad}");
        rejects(
            &["map", "--lock", "6=149", "--voxel", "2", "--out", "x.dexmap", &flag],
            &["--max-memory"],
        );
    }
    rejects(&["survey", "--voxel", "4", "--max-memory", "2GB"], &["--max-memory"]);
}

#[test]
fn a_survey_past_the_limit_is_refused_before_it_creates_its_folder() {
    let dir = common::temp_dir();
    let out = dir.path().join("survey");
    rejects_leaving(
        &[
            "survey",
            "--angles",
            "1",
            "--voxel",
            "4",
            "--attitudes",
            "uniform:8",
            "--samples",
            "2000",
            "--max-memory",
            "1M",
            "--out",
            s(&out),
        ],
        &["--max-memory", "1.0 MiB (given)", "needs about"],
        &[&out],
    );
}
