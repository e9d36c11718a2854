//! The output and input policies as the commands use them (#15): figures through
//! the policy, multi-file outputs staged as a whole, maps and plan CSVs as noted
//! and bounded inputs, `--out -` for tables, absurd values through the binary, the
//! URDF that `dexspace xacro` writes.

use crate::common;

use common::{dexspace, planar_2r_text, rejects, s, succeeds, temp_dir, write_file};
use dexspace::io::IoError;
use dexspace::io::policy::{self, OutputKind, Outputs, Sink};
use dexspace::report::{self, ReportError, ScatterOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// A command that returns at once must not need longer than this; only a hang
/// (a read waiting forever) reaches it.
const HANG_GUARD: Duration = Duration::from_secs(60);

/// The small map of these tests: paper-7r, joint 6 locked, 3 m cubes.
const MAP: [&str; 12] = [
    "map",
    "--lock",
    "6=149",
    "--voxel",
    "3",
    "--samples",
    "4000",
    "--step",
    "120",
    "--quiet",
    "--seed",
    "1",
];

fn small_map() -> &'static Path {
    static MAP_FILE: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    let (_, path) = MAP_FILE.get_or_init(|| {
        let dir = temp_dir();
        let path = dir.path().join("small.dexmap");
        let mut args = MAP.to_vec();
        args.extend(["--out", s(&path)]);
        succeeds(&args);
        (dir, path)
    });
    path
}

/// Runs `args`, killing the process if it outlives [`HANG_GUARD`].
fn run_guarded(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_dexspace"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > HANG_GUARD {
            child.kill().unwrap();
            panic!("{args:?} still ran after {HANG_GUARD:?}: it waits on its input");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn one_error_line(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    stderr
}

fn temp_files(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(policy::TEMP_MARKER))
        .collect()
}

fn mkfifo(path: &Path) {
    let status = Command::new("mkfifo").arg(path).status().expect("mkfifo runs");
    assert!(status.success());
}

#[test]
fn a_png_output_over_the_commands_own_input_is_refused() {
    let d = temp_dir();
    let robot = write_file(
        d.path(),
        "arm.toml",
        &std::fs::read_to_string("robots/paper-7r.toml").unwrap(),
    );
    let before = std::fs::read(&robot).unwrap();
    // A figure name that leads to the robot file: the policy follows the link.
    let figure = d.path().join("fig.png");
    std::os::unix::fs::symlink(&robot, &figure).unwrap();
    rejects(
        &["workspace", "--robot", &robot, "--samples", "10", "--plot", s(&figure)],
        &["fig.png", "input of this command"],
    );
    assert_eq!(std::fs::read(&robot).unwrap(), before);
    assert!(temp_files(d.path()).is_empty());
}

#[test]
fn figures_get_the_policy_refusals_and_plain_messages() {
    let d = temp_dir();
    let points = [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]];
    let notes = d.path().join("notes.png");
    std::fs::write(&notes, "dear diary\n").unwrap();
    let outputs = Outputs::default();
    let refused = report::scatter3d(&notes, "T", &points, None, &ScatterOptions::default(), &outputs);
    let Err(ReportError::Write(e)) = refused else {
        panic!("expected a policy refusal, got {refused:?}");
    };
    let message = e.to_string();
    assert!(
        message.contains("notes.png") && message.contains("refusing to overwrite"),
        "{message}"
    );
    assert_eq!(std::fs::read_to_string(&notes).unwrap(), "dear diary\n");
    // A figure to a full device: one Display line, no Debug dump of the encoder's error.
    let full_link = d.path().join("full.png");
    std::os::unix::fs::symlink("/dev/full", &full_link).unwrap();
    let full = report::scatter3d(&full_link, "T", &points, None, &ScatterOptions::default(), &outputs);
    let message = full.unwrap_err().to_string();
    assert!(message.contains("No space left"), "{message}");
    assert!(
        !message.contains("Custom {") && !message.contains("IoError("),
        "{message}"
    );
    let out = dexspace(&["workspace", "--samples", "10", "--plot", "/nonexistent/dir/fig.png"]);
    let line = one_error_line(&out);
    assert!(line.contains("does not exist") && !line.contains("Custom {"), "{line}");
    // A new figure honours the umask like every other output (0666 & !022).
    let fresh = d.path().join("fresh.png");
    report::scatter3d(&fresh, "T", &points, None, &ScatterOptions::default(), &outputs).unwrap();
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(&fresh).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode & 0o200, 0o200, "owner-writable: {mode:o}");
    assert_eq!(mode & 0o111, 0, "not executable: {mode:o}");
}

fn survey_args<'a>(robot: &'a str, out: &'a str, voxel: &'a str) -> Vec<&'a str> {
    vec![
        "survey",
        "--robot",
        robot,
        "--angles",
        "2",
        "--voxel",
        voxel,
        "--attitudes",
        "uniform:4",
        "--samples",
        "3000",
        "--out",
        out,
        "--quiet",
    ]
}

#[test]
fn a_survey_that_fails_part_way_leaves_the_old_outputs_intact() {
    let d = temp_dir();
    let robot = write_file(d.path(), "arm.toml", &planar_2r_text(1.0, 1.0, [[-180.0, 180.0]; 2]));
    let out = d.path().join("out");
    succeeds(&survey_args(&robot, s(&out), "1"));
    let names = ["survey.csv", "survey.md", "survey_dexterity.png"];
    let before: Vec<Vec<u8>> = names.iter().map(|n| std::fs::read(out.join(n)).unwrap()).collect();
    // The last file of the set cannot be written: the run fails after the
    // first three are staged, and none of them may have been replaced.
    let volume = out.join("survey_volume.png");
    std::fs::remove_file(&volume).unwrap();
    std::fs::create_dir(&volume).unwrap();
    let run = dexspace(&survey_args(&robot, s(&out), "0.5"));
    let line = one_error_line(&run);
    assert!(
        line.contains("survey_volume.png") && line.contains("is a directory"),
        "{line}"
    );
    for (n, old) in names.iter().zip(&before) {
        assert_eq!(&std::fs::read(out.join(n)).unwrap(), old, "{n} was replaced");
    }
    assert!(temp_files(&out).is_empty(), "{:?}", temp_files(&out));
    // With the obstacle gone the same command replaces all four.
    std::fs::remove_dir(&volume).unwrap();
    succeeds(&survey_args(&robot, s(&out), "0.5"));
    assert_ne!(std::fs::read(out.join("survey.csv")).unwrap(), before[0]);
    assert!(volume.is_file());
}

fn write_text(out: &impl Sink, path: &Path, text: &str) -> Result<(), IoError> {
    out.write(path, OutputKind::Text, |w| w.write_all(text.as_bytes()))
}

#[test]
fn staged_outputs_land_together_or_not_at_all() {
    let d = temp_dir();
    let (a, b, c) = (d.path().join("a.txt"), d.path().join("b.txt"), d.path().join("c.txt"));
    let outputs = Outputs::default();
    write_text(&outputs, &a, "old a\n").unwrap();
    // A failure after two writes: neither lands, no temporaries stay.
    let failed = outputs.staged(|set| -> Result<(), IoError> {
        write_text(set, &a, "new a\n")?;
        write_text(set, &b, "new b\n")?;
        assert!(!b.exists(), "staged, not yet in place");
        Err(dexspace::io::IoError::Stdout(std::io::Error::other("stop")))
    });
    assert!(failed.is_err());
    assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a\n");
    assert!(!b.exists());
    assert!(temp_files(d.path()).is_empty());
    // Success: all in place, listed in the order written; a nested set joins the
    // outer one; a write through the policy itself lands at once.
    let ((), written) = outputs
        .staged(|set| -> Result<(), IoError> {
            write_text(set, &a, "new a\n")?;
            let ((), inner) = set.staged(|inner| write_text(inner, &b, "new b\n"))?;
            assert!(inner.is_empty() && !b.exists());
            write_text(set.policy(), &c, "at once\n")?;
            assert!(c.exists());
            Ok(())
        })
        .unwrap();
    assert_eq!(written, vec![a.clone(), b.clone()]);
    assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a\n");
    assert_eq!(std::fs::read_to_string(&b).unwrap(), "new b\n");
    // One path twice in a set is a bug of the caller, named.
    let twice = outputs.staged(|set| -> Result<(), IoError> {
        write_text(set, &a, "1\n")?;
        write_text(set, &a, "2\n")
    });
    assert!(twice.unwrap_err().to_string().contains("written twice"));
    assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a\n");
}

#[test]
fn a_device_or_fifo_map_is_refused_promptly() {
    let out = run_guarded(&["query", "--map", "/dev/zero", "--point", "0,0,0"]);
    let line = one_error_line(&out);
    assert!(
        line.contains("/dev/zero") && line.contains("not a dexspace map"),
        "{line}"
    );
    let out = run_guarded(&["query", "--map", "/dev/urandom", "--point", "0,0,0"]);
    one_error_line(&out);
    // A FIFO nobody writes to: an empty map, not a wait.
    let d = temp_dir();
    let fifo = d.path().join("map.fifo");
    mkfifo(&fifo);
    let out = run_guarded(&["query", "--map", s(&fifo), "--point", "0,0,0"]);
    let line = one_error_line(&out);
    assert!(line.contains("map.fifo"), "{line}");
    // A map streamed through a FIFO is read like the file.
    let writer = {
        let (fifo, map) = (fifo.clone(), small_map().to_path_buf());
        std::thread::spawn(move || {
            let bytes = std::fs::read(map).unwrap();
            std::fs::OpenOptions::new()
                .write(true)
                .open(fifo)
                .unwrap()
                .write_all(&bytes)
        })
    };
    let through_fifo = run_guarded(&["query", "--map", s(&fifo), "--point", "0,0,0", "--json"]);
    writer.join().unwrap().unwrap();
    let from_file = run_guarded(&["query", "--map", s(small_map()), "--point", "0,0,0", "--json"]);
    assert_eq!(through_fifo.status.code(), from_file.status.code());
    assert_eq!(through_fifo.stdout, from_file.stdout);
}

#[test]
fn a_device_plan_csv_is_bounded() {
    let out = run_guarded(&["follow", "--map", s(small_map()), "--plan", "/dev/zero", "--quiet"]);
    let line = one_error_line(&out);
    assert!(
        line.contains("/dev/zero") && line.contains("too large for a plan CSV"),
        "{line}"
    );
}

#[test]
fn maps_and_plans_are_inputs_an_output_may_not_replace() {
    let d = temp_dir();
    // A plan CSV as the trajectory output of the command that reads it.
    let plan = d.path().join("plan.csv");
    succeeds(&[
        "plan",
        "--map",
        s(small_map()),
        "--start",
        "0,3,-3",
        "--goal",
        "0,-3,0",
        "--snap",
        "--out",
        s(&plan),
    ]);
    let before = std::fs::read(&plan).unwrap();
    let out = dexspace(&[
        "follow",
        "--map",
        s(small_map()),
        "--plan",
        s(&plan),
        "--out",
        s(&plan),
        "--quiet",
    ]);
    let line = one_error_line(&out);
    assert!(
        line.contains("plan.csv") && line.contains("input of this command"),
        "{line}"
    );
    assert_eq!(std::fs::read(&plan).unwrap(), before);
    // A shard file as the merged map: both are maps, only the input rule refuses.
    let parts: Vec<PathBuf> = (0..2)
        .map(|i| {
            let p = d.path().join(format!("part{i}.dexmap"));
            let spec = format!("{i}/2");
            let mut args = MAP.to_vec();
            args.extend(["--shard", &spec, "--out", s(&p)]);
            succeeds(&args);
            p
        })
        .collect();
    let before = std::fs::read(&parts[0]).unwrap();
    rejects(
        &["merge", "--out", s(&parts[0]), s(&parts[0]), s(&parts[1])],
        &["part0.dexmap", "input of this command"],
    );
    assert_eq!(std::fs::read(&parts[0]).unwrap(), before);
    succeeds(&[
        "merge",
        "--out",
        s(&d.path().join("merged.dexmap")),
        s(&parts[0]),
        s(&parts[1]),
    ]);
}

#[test]
fn tables_can_go_to_stdout() {
    let d = temp_dir();
    let file = d.path().join("cubes.csv");
    succeeds(&["export", "--map", s(small_map()), "--out", s(&file)]);
    let out = dexspace(&["export", "--map", s(small_map()), "--out", "-"]);
    assert_eq!(out.status.code(), Some(0));
    // Exactly the file's bytes: no note mixed into the table.
    assert_eq!(out.stdout, std::fs::read(&file).unwrap());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("x,y,z,D\n"), "{text}");
    let points = dexspace(&["workspace", "--samples", "25", "--out", "-"]);
    assert_eq!(points.status.code(), Some(0));
    let text = String::from_utf8(points.stdout).unwrap();
    assert_eq!(text.lines().count(), 26, "header and 25 rows: {text}");
    assert!(text.starts_with("x,y,z\n"));
    rejects(
        &["workspace", "--samples", "25", "--out", "-", "--json"],
        &["--out -", "--json"],
    );
}

#[test]
fn an_absurd_dh_length_is_rejected_by_the_binary() {
    let d = temp_dir();
    let robot = write_file(
        d.path(),
        "big.toml",
        "name = \"r\"\nconvention = \"modified-dh\"\n[[joints]]\na = 1e308\nalpha = 0.0\nd = 0.0\ntheta = 0.0\n",
    );
    let out = dexspace(&["fk", "--robot", &robot, "--q", "0"]);
    let line = one_error_line(&out);
    assert!(
        line.contains("big.toml") && line.contains("joint[1].a") && line.contains("1e308"),
        "{line}"
    );
    assert!(out.stdout.is_empty());
}

/// `dexspace xacro` writes the expansion as a URDF output: the file loads as the same
/// robot, a second run replaces it, `-` prints it; it never replaces its own input or
/// a file of another kind (a TOML robot).
#[test]
fn xacro_writes_a_urdf_by_the_output_policy() {
    let dir = temp_dir();
    let xacro = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/ur5.urdf.xacro");
    let urdf = dir.path().join("ur5.urdf");
    for _ in 0..2 {
        let out = dexspace(&["xacro", xacro, "--xacro-arg", "prefix=r1_", "--out", s(&urdf)]);
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        assert!(String::from_utf8_lossy(&out.stderr).contains("wrote"), "{out:?}");
    }
    let said = succeeds(&["robot", "--robot", s(&urdf)]);
    assert!(
        said.contains("URDF chain r1_base_link -> r1_tool0") && said.contains("dof        6"),
        "{said}"
    );
    let printed = succeeds(&["xacro", xacro]);
    assert!(
        printed.starts_with("<?xml") && printed.contains("<robot name=\"ur5-xacro\">"),
        "{printed}"
    );
    let toml = write_file(
        dir.path(),
        "robot.toml",
        "name = \"two\"\nconvention = \"modified-dh\"\n",
    );
    rejects(
        &["xacro", xacro, "--out", &toml],
        &["robot.toml", "refusing to overwrite"],
    );
    let copy = dir.path().join("copy.urdf.xacro");
    std::fs::copy(xacro, &copy).unwrap();
    rejects(
        &["xacro", s(&copy), "--out", s(&copy)],
        &["is an input of this command"],
    );
}
