//! Sharded builds, merges and checkpoints. The oracle is always the unsharded,
//! uninterrupted build with the same settings: its bytes must come back exactly.

use crate::common;

use common::{rejects_leaving, s, succeeds, temp_dir};
use dexspace::attitude::AttitudeSet;
use dexspace::dexterity::mapfile;
use dexspace::dexterity::shard::{self, MapShard};
use dexspace::dexterity::{self, MapEffort, MapSettings, NoProgress, Prepared, checkpoint};
use dexspace::fault;
use dexspace::grid::VoxelSize;
use dexspace::io::policy::Outputs;
use dexspace::memory::MemoryLimit;
use dexspace::model::Model;
use dexspace::shard::Shard;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A small map (a few seconds): the paper arm with joint 6 locked at 149°.
const MAP: [&str; 11] = [
    "--robot",
    "paper-7r",
    "--lock",
    "6=149",
    "--voxel",
    "3",
    "--samples",
    "5000",
    "--attitudes",
    "uniform:20",
    "--quiet",
];

fn locked_arm() -> Model {
    let arm = Model::load("paper-7r").expect("built-in");
    fault::lock_one(&arm, 5, 149f64.to_radians()).expect("a valid lock")
}

fn settings(attitudes: usize) -> MapSettings {
    MapSettings {
        voxel: VoxelSize::new(3.0).expect("valid"),
        attitudes: AttitudeSet::uniform(attitudes).expect("valid"),
        samples: 5000,
        workspace: dexspace::dexterity::WorkspaceMode::Filled,
        seed: 7,
        effort: MapEffort::Fast,
        ik: MapSettings::default_ik(),
        method: dexspace::ik::IkMethod::Numeric,
        collision: None,
    }
}

/// `dexspace map MAP… EXTRA…`.
fn map_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["map"];
    args.extend(MAP);
    args.extend(extra);
    args
}

fn unsharded(dir: &Path) -> (PathBuf, Vec<u8>) {
    let out = dir.join("whole.dexmap");
    succeeds(&map_args(&["--out", s(&out)]));
    let bytes = std::fs::read(&out).expect("the unsharded map");
    (out, bytes)
}

/// The shard files of an `n`-way split of [`MAP`], in `dir`.
fn shard_files(dir: &Path, n: usize) -> Vec<PathBuf> {
    (0..n)
        .map(|i| {
            let out = dir.join(format!("part-{i}-of-{n}.dexmap"));
            let spec = format!("{i}/{n}");
            succeeds(&map_args(&["--shard", &spec, "--out", s(&out)]));
            out
        })
        .collect()
}

#[test]
fn shards_merge_into_the_unsharded_map_for_any_shard_count() {
    let model = locked_arm();
    let settings = settings(13);
    let whole = mapfile::to_bytes(&dexterity::build(&model, &settings, &NoProgress).expect("a map"));
    // 13 attitudes: 4 shards own 4, 3, 3, 3; 13 shards own one each; 20 leave some empty.
    for n in [1, 2, 4, 13, 20] {
        let parts: Vec<(PathBuf, MapShard)> = (0..n)
            .map(|i| {
                let shard = Shard::new(i, n).expect("valid");
                let limit = MemoryLimit::Available;
                let share =
                    checkpoint::build_share(&model, &settings, shard, None, limit, &NoProgress, &Outputs::default())
                        .expect("a share");
                let path = PathBuf::from(format!("part-{i}"));
                // Through the file format, as a cluster would.
                let part =
                    MapShard::from_bytes(&MapShard::of_map(&share, shard).to_bytes(), &path).expect("reads back");
                (path, part)
            })
            .collect();
        // Merge order does not matter.
        let mut reversed = parts.clone();
        reversed.reverse();
        let merged = shard::merge(&reversed).expect("a complete set");
        assert!(
            mapfile::to_bytes(&merged) == whole,
            "{n} shards do not give the unsharded bytes"
        );
    }
}

#[test]
fn a_block_of_attitudes_gets_the_bits_it_has_in_the_whole_map() {
    let model = locked_arm();
    let settings = settings(13);
    let whole = dexterity::build(&model, &settings, &NoProgress).expect("a map");
    let prepared = Prepared::new(&model, &settings, &NoProgress).expect("prepared");
    let block = [2, 5, 11];
    let bits = prepared.build_block(&block, &NoProgress).expect("a block");
    let mut some_reached = 0;
    for (n, _) in whole.cells().iter().enumerate() {
        for (m, &a) in block.iter().enumerate() {
            let in_block = bits.bits[n] >> m & 1 == 1;
            let in_whole = whole.cell_bits(n)[0] >> a & 1 == 1;
            assert_eq!(in_block, in_whole, "cube {n} attitude {a}");
            some_reached += in_whole as usize;
        }
    }
    assert!(
        some_reached > 10,
        "the block must reach something to compare: {some_reached}"
    );
    assert!(bits.stats.ik_queries > 0);
    // A block that is not increasing, or past the set, is refused.
    assert!(prepared.build_block(&[5, 2], &NoProgress).is_err());
    assert!(prepared.build_block(&[13], &NoProgress).is_err());
}

#[test]
fn cli_shards_and_merge_give_the_unsharded_bytes() {
    let dir = temp_dir();
    let (_, whole) = unsharded(dir.path());
    let parts = shard_files(dir.path(), 3);
    let merged = dir.path().join("merged.dexmap");
    let mut args = vec!["merge", "--out", s(&merged)];
    args.extend(parts.iter().rev().map(|p| s(p)));
    succeeds(&args);
    assert!(std::fs::read(&merged).expect("merged") == whole);
    // A shard file is not a map: readers refuse it instead of misreading it.
    rejects_leaving(
        &["query", "--map", s(&parts[0]), "--point", "0,0,0"],
        &[s(&parts[0])],
        &[],
    );
}

#[test]
fn merge_names_a_missing_duplicated_or_mismatched_part() {
    let dir = temp_dir();
    let parts = shard_files(dir.path(), 3);
    let out = dir.path().join("merged.dexmap");
    let merge = |parts: &[&Path], needles: &[&str]| {
        let mut args = vec!["merge", "--out", s(&out)];
        args.extend(parts.iter().map(|p| s(p)));
        rejects_leaving(&args, needles, &[&out]);
    };
    let [p0, p1, p2] = [&parts[0], &parts[1], &parts[2]].map(|p| p.as_path());
    merge(&[p0, p2], &["shard 1/3 is missing"]);
    merge(&[p0, p1, p1, p2], &[s(p1), "again"]);
    // Other settings: a seed-2 part.
    let other = dir.path().join("seed2.dexmap");
    succeeds(&map_args(&["--seed", "2", "--shard", "1/3", "--out", s(&other)]));
    merge(&[p0, &other, p2], &[s(&other), "seed"]);
    // A part of another split.
    let halves = dir.path().join("halves");
    std::fs::create_dir(&halves).expect("a folder");
    let half = shard_files(&halves, 2);
    merge(&[p0, p1, p2, &half[1]], &[s(&half[1]), "1/2"]);
    // A damaged part.
    let damaged = dir.path().join("damaged.dexmap");
    let mut bytes = std::fs::read(p1).expect("a part");
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x10;
    std::fs::write(&damaged, bytes).expect("write");
    merge(&[p0, &damaged, p2], &[s(&damaged), "content hash"]);
    // A whole map is not a part; a missing file is named.
    let (whole, _) = unsharded(dir.path());
    merge(&[p0, &whole, p2], &[s(&whole), "not a shard"]);
    let absent = dir.path().join("absent.dexmap");
    merge(&[p0, p1, &absent], &[s(&absent)]);
}

/// Runs `dexspace ARGS` with exactly the given scheduler variables set.
fn with_env(args: &[&str], vars: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dexspace"));
    c.args(args);
    for v in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_COUNT",
        "JOB_COMPLETION_INDEX",
    ] {
        c.env_remove(v);
    }
    c.envs(vars.iter().copied());
    c.output().expect("dexspace runs")
}

#[test]
fn shard_auto_reads_the_scheduler_variables() {
    let dir = temp_dir();
    let out = dir.path().join("part.dexmap");
    let shard_of = |vars: &[(&str, &str)], extra: &[&str]| -> Output {
        let mut args = map_args(&["--shard", "auto", "--json", "--out", s(&out)]);
        args.extend(extra);
        with_env(&args, vars)
    };
    let shard_text = |o: &Output| -> String {
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
        v["shard"].as_str().expect("a shard").to_string()
    };
    let slurm = [("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_COUNT", "4")];
    assert_eq!(shard_text(&shard_of(&slurm, &[])), "3/4");
    // An array 1-4 is shards 0-3.
    let offset = [
        ("SLURM_ARRAY_TASK_ID", "2"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
    ];
    assert_eq!(shard_text(&shard_of(&offset, &[])), "1/4");
    let k8s = [("JOB_COMPLETION_INDEX", "1")];
    assert_eq!(shard_text(&shard_of(&k8s, &["--shards", "2"])), "1/2");

    let refused = |o: Output, needle: &str| {
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(needle), "`{needle}` not in {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
    };
    refused(shard_of(&[], &[]), "JOB_COMPLETION_INDEX");
    refused(shard_of(&k8s, &[]), "--shards");
    refused(
        shard_of(&[("JOB_COMPLETION_INDEX", "2")], &["--shards", "2"]),
        "2 shards",
    );
    refused(shard_of(&slurm, &["--shards", "3"]), "contradicts");
    refused(
        shard_of(&[("JOB_COMPLETION_INDEX", "x")], &["--shards", "2"]),
        "JOB_COMPLETION_INDEX",
    );
    refused(
        with_env(&map_args(&["--shard", "4/4", "--out", s(&out)]), &[]),
        "--shard 4/4",
    );
    refused(
        with_env(&map_args(&["--shard", "1/4", "--shards", "4", "--out", s(&out)]), &[]),
        "--shards",
    );
}

/// Starts a checkpointed build, waits until `blocks` blocks are saved, kills it with
/// SIGKILL and returns how many blocks were saved when it died.
fn kill_after_blocks(args: &[&str], dir: &Path, blocks: usize) -> usize {
    let mut child = Command::new(env!("CARGO_BIN_EXE_dexspace"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("dexspace starts");
    let started = Instant::now();
    while checkpoint::finished_blocks(dir).len() < blocks {
        assert!(
            child.try_wait().expect("a child").is_none(),
            "the build ended before it was killed"
        );
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "no checkpoint block after 300 s"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().expect("SIGKILL");
    child.wait().expect("reaped");
    checkpoint::finished_blocks(dir).len()
}

#[test]
fn a_killed_build_resumes_from_its_checkpoint_to_the_same_bytes() {
    let dir = temp_dir();
    // The numeric solver: the analytic one can finish all blocks between two polls.
    let whole_path = dir.path().join("whole.dexmap");
    succeeds(&map_args(&["--ik", "numeric", "--out", s(&whole_path)]));
    let whole = std::fs::read(&whole_path).expect("the unsharded map");
    let ck = dir.path().join("ck");
    let out = dir.path().join("resumed.dexmap");
    let args = map_args(&["--ik", "numeric", "--checkpoint", s(&ck), "--out", s(&out)]);
    // 20 attitudes in blocks of 8: three blocks; kill after the first.
    let total = 20usize.div_ceil(checkpoint::BLOCK_ATTITUDES);
    assert!(total >= 3);
    let saved = kill_after_blocks(&args, &ck, 1);
    assert!(
        (1..total).contains(&saved),
        "{saved} of {total} blocks saved at the kill"
    );
    assert!(!out.exists(), "a killed build leaves no map");
    let first = ck.join("block-00000.bin");
    let before = std::fs::read(&first).expect("block 0");
    let modified = std::fs::metadata(&first).and_then(|m| m.modified()).expect("mtime");
    succeeds(&args);
    assert!(
        std::fs::read(&out).expect("resumed map") == whole,
        "resumed map differs"
    );
    // The saved block was reused, not rebuilt.
    assert_eq!(
        std::fs::metadata(&first).and_then(|m| m.modified()).expect("mtime"),
        modified
    );
    assert_eq!(std::fs::read(&first).expect("block 0"), before);
    assert_eq!(checkpoint::finished_blocks(&ck).len(), total);
    // Running again with a complete checkpoint builds nothing and gives the same bytes.
    succeeds(&args);
    assert!(std::fs::read(&out).expect("map") == whole);
}

#[test]
fn a_checkpoint_of_other_settings_or_another_shard_is_refused() {
    let dir = temp_dir();
    let ck = dir.path().join("ck");
    let out = dir.path().join("map.dexmap");
    succeeds(&map_args(&["--checkpoint", s(&ck), "--out", s(&out)]));
    let other = dir.path().join("other.dexmap");
    rejects_leaving(
        &map_args(&["--seed", "3", "--checkpoint", s(&ck), "--out", s(&other)]),
        &["checkpoint.json", "seed 1", "3"],
        &[&other],
    );
    rejects_leaving(
        &map_args(&["--shard", "0/2", "--checkpoint", s(&ck), "--out", s(&other)]),
        &["checkpoint.json", "shard"],
        &[&other],
    );
    let file = common::write_file(dir.path(), "not-a-folder", "x");
    rejects_leaving(
        &map_args(&["--checkpoint", &file, "--out", s(&other)]),
        &["not-a-folder", "not a directory"],
        &[&other],
    );
}

const SURVEY: [&str; 11] = [
    "survey",
    "--robot",
    "paper-7r",
    "--voxel",
    "3",
    "--samples",
    "4000",
    "--attitudes",
    "uniform:8",
    "--angles",
    "2",
];

#[test]
fn survey_shards_merge_into_the_unsharded_files() {
    let dir = temp_dir();
    let run = |extra: &[&str]| {
        let mut args = SURVEY.to_vec();
        args.push("--quiet");
        args.extend(extra);
        succeeds(&args);
    };
    let whole = dir.path().join("whole");
    run(&["--out", s(&whole)]);
    let parts: Vec<PathBuf> = (0..4).map(|i| dir.path().join(format!("part{i}"))).collect();
    for (i, p) in parts.iter().enumerate() {
        run(&["--shard", &format!("{i}/4"), "--out", s(p)]);
    }
    let merged = dir.path().join("merged");
    let mut args = vec!["merge", "--out", s(&merged)];
    args.extend(parts.iter().rev().map(|p| s(p)));
    succeeds(&args);
    for file in ["survey.csv", "survey.md", "survey_dexterity.png", "survey_volume.png"] {
        let a = std::fs::read(whole.join(file)).expect("unsharded file");
        let b = std::fs::read(merged.join(file)).expect("merged file");
        assert!(a == b, "{file} differs");
    }
    // Missing and mismatched parts are named.
    let out = dir.path().join("bad");
    let mut args = vec!["merge", "--out", s(&out)];
    args.extend(parts[..3].iter().map(|p| s(p)));
    rejects_leaving(&args, &["shard 3/4 is missing"], &[&out]);
    let other = dir.path().join("other");
    run(&["--seed", "5", "--shard", "3/4", "--out", s(&other)]);
    args.push(s(&other));
    rejects_leaving(&args, &["other", "seed"], &[&out]);
}
