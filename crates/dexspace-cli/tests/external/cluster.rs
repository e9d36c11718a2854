//! The cluster recipes of docs/cluster.md, run for real: the Slurm array script and
//! its dependent merge job on a one-machine Slurm cluster (scripts/slurm-up.sh), and
//! the Kubernetes Indexed Job's container command once per completion index. Both
//! must give the bytes of an unsharded build. The test fails, never skips, when the
//! cluster cannot start; only `scripts/test` skips it, by `DEXSPACE_SKIP_SLURM=1`, when
//! it is not root (the daemons run as root; never under `CI=true`).

use crate::common;

use common::{s, succeeds};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// The small map every recipe builds (seconds on one core).
const MAP_ARGS: &str = "--robot paper-7r --lock 6=149 --voxel 2 --samples 20000 --step 120";
/// Array size and throttle of the Slurm run.
const SHARDS: usize = 4;
const PARALLEL: usize = 2;
/// Longest wait for the array and the merge job.
const JOB_TIMEOUT: Duration = Duration::from_secs(900);

fn root() -> &'static Path {
    // The repository root: the CLI crate sits at crates/dexspace-cli.
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn describe(what: &str, out: &Output) -> String {
    format!(
        "{what}: exit {:?}\nstdout: {}\nstderr: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// A running one-machine cluster; stops it when dropped, also when the test fails.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
}

impl Cluster {
    /// Starts (or reuses) the cluster in `DEXSPACE_SLURM_DIR` or a folder of the target dir.
    fn up() -> Cluster {
        let dir = std::env::var_os("DEXSPACE_SLURM_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| Path::new(env!("CARGO_TARGET_TMPDIR")).join("slurm"));
        let out = Command::new(root().join("scripts/slurm-up.sh"))
            .arg(&dir)
            .output()
            .expect("scripts/slurm-up.sh runs");
        // The guard exists before the check: a half-started cluster is stopped too.
        let cluster = Cluster {
            conf: dir.join("slurm.conf"),
            dir,
        };
        assert!(
            out.status.success(),
            "{}",
            describe("the Slurm cluster did not start", &out)
        );
        cluster
    }

    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    fn run(&self, program: &str, args: &[&str]) -> String {
        let out = self.command(program).args(args).output().expect("a Slurm command runs");
        assert!(
            out.status.success(),
            "{}",
            describe(&format!("{program} {args:?}"), &out)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    /// Waits until none of `jobs` is queued or running.
    fn wait(&self, jobs: &[&str], logs: &Path) {
        let started = Instant::now();
        let list = jobs.join(",");
        loop {
            let queued = self.run("squeue", &["-h", "-o", "%i %T %r", "-j", &list]);
            if queued.trim().is_empty() {
                return;
            }
            if started.elapsed() > JOB_TIMEOUT {
                panic!(
                    "jobs {list} still queued after {JOB_TIMEOUT:?}:\n{queued}\nlogs:\n{}",
                    read_logs(logs)
                );
            }
            std::thread::sleep(Duration::from_millis(500));
        }
    }

    /// `JobState` of a finished job (kept by slurmctld for MinJobAge seconds).
    fn state(&self, job: &str) -> String {
        let text = self.run("scontrol", &["show", "job", "-o", job]);
        text.split_whitespace()
            .filter_map(|f| f.strip_prefix("JobState="))
            .collect::<Vec<_>>()
            .join(",")
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let out = Command::new(root().join("scripts/slurm-down.sh"))
            .arg(&self.dir)
            .output();
        if let Ok(out) = out
            && !out.status.success()
        {
            eprintln!("{}", describe("scripts/slurm-down.sh", &out));
        }
    }
}

fn read_logs(dir: &Path) -> String {
    let mut text = String::new();
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let path = entry.path();
        if path.extension().is_some_and(|e| e == "log") {
            text += &format!(
                "--- {}\n{}\n",
                path.display(),
                std::fs::read_to_string(&path).unwrap_or_default()
            );
        }
    }
    text
}

fn unsharded(dir: &Path) -> Vec<u8> {
    let out = dir.join("unsharded.dexmap");
    let mut args: Vec<&str> = vec!["map"];
    args.extend(MAP_ARGS.split_whitespace());
    args.extend(["--quiet", "--out", s(&out)]);
    succeeds(&args);
    std::fs::read(&out).expect("the unsharded map")
}

fn bin_dir() -> PathBuf {
    Path::new(env!("CARGO_BIN_EXE_dexspace"))
        .parent()
        .expect("bin dir")
        .to_path_buf()
}

/// `PATH` with the freshly built `dexspace` first, as in a container image.
fn path_with_dexspace() -> std::ffi::OsString {
    let mut dirs = vec![bin_dir()];
    dirs.extend(std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()));
    std::env::join_paths(dirs).expect("a PATH")
}

#[test]
fn slurm_array_and_dependent_merge_give_the_unsharded_bytes() {
    if crate::skipped(crate::SKIP_SLURM, "a one-machine Slurm cluster") {
        return;
    }
    let started = Instant::now();
    let cluster = Cluster::up();
    let up = started.elapsed();
    let tmp = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).expect("a work folder");
    let work = tmp.path().join("run");
    let expected = unsharded(tmp.path());

    let submitted = started.elapsed();
    let out = cluster
        .command(s(&root().join("docs/cluster/submit-map.sh")))
        .args([SHARDS.to_string(), PARALLEL.to_string()])
        .env("WORK", &work)
        .env("MAP_ARGS", MAP_ARGS)
        .env("DEXSPACE", env!("CARGO_BIN_EXE_dexspace"))
        .output()
        .expect("submit-map.sh runs");
    assert!(out.status.success(), "{}", describe("submit-map.sh", &out));
    let ids = String::from_utf8_lossy(&out.stdout).into_owned();
    let ids: Vec<&str> = ids.split_whitespace().collect();
    assert_eq!(
        ids.len(),
        2,
        "submit-map.sh prints the array's and the merge's ids: {ids:?}"
    );
    let (array, merge) = (ids[0], ids[1]);
    cluster.wait(&[array, merge], &work);
    let ran = started.elapsed() - submitted;

    let state = cluster.state(merge);
    assert_eq!(state, "COMPLETED", "merge job {merge}; logs:\n{}", read_logs(&work));
    for task in 0..SHARDS {
        let state = cluster.state(&format!("{array}_{task}"));
        assert_eq!(state, "COMPLETED", "array task {task}; logs:\n{}", read_logs(&work));
        assert!(work.join(format!("parts/part-{task}.dexmap")).is_file());
    }
    let merged = std::fs::read(work.join("map.dexmap")).expect("the merge job wrote map.dexmap");
    assert!(merged == expected, "the merged map differs from the unsharded build");
    eprintln!(
        "slurm: cluster up in {:.1} s, array of {SHARDS} (%{PARALLEL}) + merge in {:.1} s, whole test {:.1} s",
        up.as_secs_f64(),
        ran.as_secs_f64(),
        started.elapsed().as_secs_f64()
    );
    drop(cluster);
}

/// The `command:` of the one container of a manifest, a flow sequence of strings
/// (YAML's JSON subset), and the manifest's `completions` if it has one.
fn container_command(manifest: &str) -> (Vec<String>, Option<usize>) {
    let text = std::fs::read_to_string(root().join(manifest)).expect("the manifest");
    let lines: Vec<&str> = text.lines().map(str::trim).filter(|l| !l.starts_with('#')).collect();
    let commands: Vec<&str> = lines.iter().filter_map(|l| l.strip_prefix("command:")).collect();
    assert_eq!(commands.len(), 1, "{manifest}: one container command");
    let command: Vec<String> = serde_json::from_str(commands[0]).expect("a flow sequence of strings");
    let completions = lines
        .iter()
        .find_map(|l| l.strip_prefix("completions:"))
        .map(|v| v.trim().parse().expect("completions is a number"));
    assert!(
        lines.contains(&"mountPath: /work"),
        "{manifest}: the work volume is /work"
    );
    assert!(lines.contains(&"value: /work"), "{manifest}: WORK names the volume");
    (command, completions)
}

#[test]
fn kubernetes_indexed_job_commands_give_the_unsharded_bytes() {
    let (map_command, completions) = container_command("docs/cluster/map-indexed-job.yaml");
    let (merge_command, _) = container_command("docs/cluster/map-merge-job.yaml");
    let text = std::fs::read_to_string(root().join("docs/cluster/map-indexed-job.yaml")).expect("manifest");
    assert!(text.contains("completionMode: Indexed"));
    let completions = completions.expect("an Indexed Job has completions");
    assert!(
        map_command
            .iter()
            .any(|a| a.contains(&format!("--shards {completions}"))),
        "--shards must equal completions: {map_command:?}"
    );
    let tmp = common::temp_dir();
    // The manifest's map is the test's small map, so the unsharded bytes compare.
    assert!(map_command.iter().any(|a| a.contains(MAP_ARGS)), "{map_command:?}");
    let expected = unsharded(tmp.path());
    let work = tmp.path().join("volume");
    std::fs::create_dir_all(&work).expect("the volume");
    let run = |command: &[String], index: Option<usize>| {
        let mut c = Command::new(&command[0]);
        c.args(&command[1..])
            .env("WORK", &work)
            .env("PATH", path_with_dexspace());
        if let Some(i) = index {
            c.env("JOB_COMPLETION_INDEX", i.to_string());
        }
        let out = c.output().expect("the container command runs");
        assert!(out.status.success(), "{}", describe(&format!("index {index:?}"), &out));
    };
    // Pods finish in any order; run the indices backwards.
    for index in (0..completions).rev() {
        run(&map_command, Some(index));
    }
    run(&merge_command, None);
    let merged = std::fs::read(work.join("map.dexmap")).expect("the merge wrote map.dexmap");
    assert!(merged == expected, "the merged map differs from the unsharded build");
}

#[test]
fn docs_show_the_files_the_tests_run() {
    let doc = std::fs::read_to_string(root().join("docs/cluster.md")).expect("docs/cluster.md");
    for file in [
        "submit-map.sh",
        "map-array.sbatch",
        "map-merge.sbatch",
        "map-indexed-job.yaml",
        "map-merge-job.yaml",
    ] {
        let text = std::fs::read_to_string(root().join("docs/cluster").join(file)).expect("a cluster file");
        assert!(
            doc.contains(&text),
            "docs/cluster.md does not show docs/cluster/{file} as it is"
        );
    }
}
