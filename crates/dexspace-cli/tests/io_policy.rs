//! The output and input policies (`dexspace::io::policy`, `dexspace::io::input`):
//! what may be replaced, where bytes go, modes, multi-file outputs, stale
//! temporary files, size limits and special files.
//!
//! The policy is a value ([`Outputs`]): each test builds its own, so they share
//! no state and run in parallel.

use dexspace::io::IoError;
use dexspace::io::input::{self, InputKind};
use dexspace::io::policy::{self, Content, OutputKind, OutputSet, Outputs, Replace, Sink, may_replace, sniff};
use dexspace::model::Model;
use std::io::Write;
use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::{Path, PathBuf};

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn put(path: &Path, bytes: &[u8]) {
    std::fs::write(path, bytes).unwrap();
}

/// Writes `text` by the CLI's default policy (no input protected).
fn write_text(path: &Path, kind: OutputKind, text: &str) -> Result<(), IoError> {
    write_text_by(&Outputs::default(), path, kind, text)
}

fn write_text_by(outputs: &Outputs, path: &Path, kind: OutputKind, text: &str) -> Result<(), IoError> {
    outputs.write(path, kind, |w| w.write_all(text.as_bytes()))
}

fn temp_files(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.to_string_lossy().contains(policy::TEMP_MARKER))
        .collect()
}

const ROBOT_TOML: &str =
    "name = \"r\"\nconvention = \"modified-dh\"\n[[joints]]\na = 0.0\nalpha = 0.0\nd = 0.5\ntheta = 0.0\n";

#[test]
fn sniffing_tells_the_kinds_apart() {
    assert_eq!(sniff(b"", true), Content::Empty);
    assert_eq!(sniff(b"DEXMAP\r\n\x01\x00", true), Content::Kind(OutputKind::Map));
    assert_eq!(sniff(b"\x89PNG\r\n\x1a\n....", true), Content::Kind(OutputKind::Png));
    assert_eq!(sniff(b"\x93NUMPY\x01\x00", true), Content::Kind(OutputKind::Npy));
    // The MCAP magic of the format's specification: 0x89 "MCAP" '0' CR LF.
    assert_eq!(sniff(b"\x89MCAP0\r\n\x01", true), Content::Kind(OutputKind::Mcap));
    assert_eq!(sniff(b"x,y,z\n1,2,3\n", true), Content::Kind(OutputKind::Csv));
    assert_eq!(sniff(b"{\"a\": [1, 2]}\n", true), Content::Kind(OutputKind::Json));
    assert_eq!(sniff(b"# Survey\n\ntext\n", true), Content::Kind(OutputKind::Markdown));
    assert_eq!(
        sniff(b"<!DOCTYPE html><html></html>", true),
        Content::Kind(OutputKind::Html)
    );
    assert_eq!(sniff(ROBOT_TOML.as_bytes(), true), Content::Toml);
    // A TOML file that starts with a comment is still TOML, not a Markdown heading.
    assert_eq!(sniff(format!("# my arm\n{ROBOT_TOML}").as_bytes(), true), Content::Toml);
    assert_eq!(sniff(b"<?xml version=\"1.0\"?><robot name=\"r\"/>", true), Content::Xml);
    assert_eq!(sniff(b"dear diary\n", true), Content::OtherText);
    assert_eq!(sniff(b"\x00\x01\x02", true), Content::OtherBinary);
    // Rows with a different comma count than the first line: not our CSV.
    assert_eq!(sniff(b"a,b\n1,2,3\n", true), Content::OtherText);
}

#[test]
fn replacement_rules() {
    assert!(may_replace(OutputKind::Map, Content::Empty));
    assert!(may_replace(OutputKind::Map, Content::Kind(OutputKind::Map)));
    assert!(!may_replace(OutputKind::Map, Content::Toml));
    assert!(!may_replace(OutputKind::Csv, Content::Kind(OutputKind::Map)));
    assert!(!may_replace(OutputKind::Csv, Content::OtherText));
    assert!(may_replace(OutputKind::Text, Content::OtherText));
    assert!(!may_replace(OutputKind::Text, Content::Kind(OutputKind::Png)));
}

#[test]
fn refuses_a_file_of_another_kind_unless_forced() {
    let d = tmp();
    let robot = d.path().join("arm.toml");
    put(&robot, ROBOT_TOML.as_bytes());
    let outputs = Outputs::default();
    let err = outputs
        .write(&robot, OutputKind::Map, |w| w.write_all(b"DEXMAP\r\nxx"))
        .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("arm.toml") && msg.contains("TOML") && msg.contains("--force"),
        "{msg}"
    );
    assert_eq!(
        std::fs::read_to_string(&robot).unwrap(),
        ROBOT_TOML,
        "the file is untouched"
    );
    // The early check says the same before any work.
    assert!(outputs.check(&robot, OutputKind::Map).is_err());
    let forced = Outputs::new(Replace::Any).write(&robot, OutputKind::Map, |w| w.write_all(b"DEXMAP\r\nxx"));
    forced.unwrap();
    assert_eq!(std::fs::read(&robot).unwrap(), b"DEXMAP\r\nxx");
}

#[test]
fn refuses_an_input_of_the_run() {
    let d = tmp();
    let csv = d.path().join("plan.csv");
    put(&csv, b"x,y\n1,2\n");
    // A CSV over a CSV is the same kind: only the input rule stops it.
    write_text(&csv, OutputKind::Csv, "x,y\n3,4\n").unwrap();
    let outputs = Outputs::default();
    outputs.protect(&csv);
    let err = write_text_by(&outputs, &csv, OutputKind::Csv, "x,y\n5,6\n").unwrap_err();
    assert!(err.to_string().contains("input of this command"), "{err}");
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), "x,y\n3,4\n");
    // Also through a hard link: the rule compares device and inode, not names.
    let link = d.path().join("same.csv");
    std::fs::hard_link(&csv, &link).unwrap();
    let err = write_text_by(&outputs, &link, OutputKind::Csv, "x,y\n7,8\n");
    assert!(err.is_err());
    // Another policy value has protected nothing: the same write passes there.
    write_text(&link, OutputKind::Csv, "x,y\n7,8\n").unwrap();
}

#[test]
fn the_robot_file_a_load_reads_is_protected_by_its_caller() {
    let d = tmp();
    let robot = d.path().join("arm.toml");
    put(&robot, ROBOT_TOML.as_bytes());
    let name = robot.to_str().unwrap();
    Model::load(name).unwrap();
    // The loader names the file it read; a built-in robot has none.
    assert_eq!(Model::file_of(name), Some(robot.as_path()));
    assert_eq!(Model::file_of("ur5"), None);
    let outputs = Outputs::default();
    outputs.protect(Model::file_of(name).unwrap());
    // Even with the kind check forced off, the input check would stop a same-kind
    // output; with neither forced, the robot file is refused as an input first.
    let err = write_text_by(&outputs, &robot, OutputKind::Text, "overwritten").unwrap_err();
    assert!(err.to_string().contains("input of this command"), "{err}");
}

#[test]
fn directories_missing_folders_and_files_as_folders_fail_early() {
    let d = tmp();
    let outputs = Outputs::default();
    let err = outputs.check(d.path(), OutputKind::Csv).unwrap_err();
    assert!(err.to_string().contains("is a directory"), "{err}");
    let err = outputs
        .check(&d.path().join("no/such/dir/out.csv"), OutputKind::Csv)
        .unwrap_err();
    assert!(err.to_string().contains("does not exist"), "{err}");
    let file = d.path().join("plain");
    put(&file, b"");
    let err = outputs.check(&file.join("out.csv"), OutputKind::Csv).unwrap_err();
    assert!(err.to_string().contains("not a directory"), "{err}");
    outputs.check(&d.path().join("new.csv"), OutputKind::Csv).unwrap();
    assert!(
        std::fs::read_dir(d.path()).unwrap().count() == 1,
        "check leaves no file behind"
    );
}

#[test]
fn a_symlink_to_a_file_replaces_the_target_and_keeps_the_link() {
    let d = tmp();
    let target = d.path().join("real.csv");
    put(&target, b"a,b\n1,2\n");
    let link = d.path().join("link.csv");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    write_text(&link, OutputKind::Csv, "a,b\n3,4\n").unwrap();
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "a,b\n3,4\n");
    let dangling = d.path().join("dangling.csv");
    std::os::unix::fs::symlink(d.path().join("nowhere/x"), &dangling).unwrap();
    assert!(write_text(&dangling, OutputKind::Csv, "a\n").is_err());
    assert!(std::fs::symlink_metadata(&dangling).unwrap().file_type().is_symlink());
}

#[test]
fn a_character_device_is_written_through() {
    // /dev/null stays a device; /dev/full reports its error instead of exit 0.
    write_text(Path::new("/dev/null"), OutputKind::Csv, "a,b\n").unwrap();
    assert!(std::fs::metadata("/dev/null").unwrap().file_type().is_char_device());
    let err = write_text(Path::new("/dev/full"), OutputKind::Csv, "a,b\n").unwrap_err();
    assert!(err.to_string().contains("/dev/full"), "{err}");
}

#[test]
fn a_fifo_without_reader_is_refused_not_waited_for() {
    let d = tmp();
    let fifo = d.path().join("pipe.csv");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    let err = write_text(&fifo, OutputKind::Csv, "a\n").unwrap_err();
    assert!(err.to_string().contains("no reader"), "{err}");
    // With a reader it is written through and stays a FIFO.
    let reader = std::process::Command::new("cat")
        .arg(&fifo)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // `cat` may take a while to start on a loaded machine: up to 20 s.
    let mut written = Err(None);
    for _ in 0..2000 {
        match write_text(&fifo, OutputKind::Csv, "a,b\n1,2\n") {
            Ok(()) => {
                written = Ok(());
                break;
            }
            Err(e) => written = Err(Some(e.to_string())),
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    written.unwrap();
    let out = reader.wait_with_output().unwrap();
    assert_eq!(out.stdout, b"a,b\n1,2\n");
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
}

#[test]
fn new_files_honour_the_umask_and_replaced_files_keep_their_mode() {
    let d = tmp();
    let new = d.path().join("new.csv");
    write_text(&new, OutputKind::Csv, "a\n").unwrap();
    let umask = std::fs::read_to_string("/proc/self/status")
        .unwrap()
        .lines()
        .find_map(|l| {
            l.strip_prefix("Umask:")
                .map(|v| u32::from_str_radix(v.trim(), 8).unwrap())
        })
        .unwrap();
    let mode = std::fs::metadata(&new).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o666 & !umask);
    let kept = d.path().join("kept.csv");
    put(&kept, b"a,b\n");
    std::fs::set_permissions(&kept, std::fs::Permissions::from_mode(0o640)).unwrap();
    write_text(&kept, OutputKind::Csv, "c,d\n").unwrap();
    assert_eq!(std::fs::metadata(&kept).unwrap().permissions().mode() & 0o7777, 0o640);
}

#[test]
fn a_failed_write_leaves_the_old_file_and_no_temporary() {
    let d = tmp();
    let path = d.path().join("t.csv");
    put(&path, b"a,b\nold,old\n");
    let err = Outputs::default()
        .write(&path, OutputKind::Csv, |w| {
            w.write_all(b"a,b\nnew")?;
            Err(std::io::Error::other("disk on fire"))
        })
        .unwrap_err();
    assert!(err.to_string().contains("disk on fire"), "{err}");
    assert_eq!(std::fs::read(&path).unwrap(), b"a,b\nold,old\n");
    assert!(temp_files(d.path()).is_empty());
}

#[test]
fn stale_temporaries_of_dead_processes_are_removed_live_ones_kept() {
    let d = tmp();
    let path = d.path().join("m.csv");
    // A pid that cannot belong to a running process (above Linux's pid_max limit).
    let dead = d
        .path()
        .join(format!(".m.csv{}999999999.abcdefgh.csv", policy::TEMP_MARKER));
    let live = d.path().join(format!(
        ".m.csv{}{}.abcdefgh.csv",
        policy::TEMP_MARKER,
        std::process::id()
    ));
    let other = d
        .path()
        .join(format!(".n.csv{}999999999.abcdefgh.csv", policy::TEMP_MARKER));
    for p in [&dead, &live, &other] {
        put(p, b"partial");
    }
    write_text(&path, OutputKind::Csv, "a\n").unwrap();
    assert!(!dead.exists(), "a dead run's temporary for this output is removed");
    assert!(live.exists(), "a running process's temporary is left alone");
    assert!(other.exists(), "temporaries of other outputs are not touched");
}

#[test]
fn an_output_set_commits_all_or_names_what_was_written() {
    let d = tmp();
    let (a, b) = (d.path().join("a.csv"), d.path().join("b.md"));
    let outputs = Outputs::default();
    let set = OutputSet::new(&outputs);
    set.write(&a, OutputKind::Csv, |w| w.write_all(b"x,y\n1,2\n")).unwrap();
    set.write(&b, OutputKind::Markdown, |w| w.write_all(b"# B\n")).unwrap();
    assert!(!a.exists() && !b.exists(), "nothing is in place before commit");
    assert_eq!(set.commit().unwrap(), vec![a.clone(), b.clone()]);
    assert_eq!(std::fs::read(&a).unwrap(), b"x,y\n1,2\n");
    // A staging error drops the set: no file of it appears, old files stay.
    let c = d.path().join("c.csv");
    let set = outputs.set();
    set.write(&c, OutputKind::Csv, |w| w.write_all(b"x,y\n")).unwrap();
    assert!(
        set.write(&a, OutputKind::Csv, |_| Err(std::io::Error::other("boom")))
            .is_err()
    );
    drop(set);
    assert!(!c.exists());
    assert_eq!(std::fs::read(&a).unwrap(), b"x,y\n1,2\n");
    assert!(temp_files(d.path()).is_empty());
    // A file that changes kind between staging and commit: the error lists both lists.
    let set = outputs.set();
    set.write(&c, OutputKind::Csv, |w| w.write_all(b"x,y\n")).unwrap();
    set.write(&a, OutputKind::Csv, |w| w.write_all(b"x,y\n3,4\n")).unwrap();
    set.write(&b, OutputKind::Markdown, |w| w.write_all(b"# B2\n")).unwrap();
    put(&a, ROBOT_TOML.as_bytes());
    let err = set.commit().unwrap_err();
    // The failed file's own error stays the source, not only its text.
    let failed = std::error::Error::source(&err).expect("the failed file's error");
    let failed = failed.to_string();
    assert!(failed.contains("a.csv") && failed.contains("refusing"), "{failed}");
    let err = err.to_string();
    assert!(
        err.contains("a.csv") && err.contains("already written: ") && err.contains("not written: "),
        "{err}"
    );
    assert!(
        err.contains(&c.display().to_string()) && err.contains(&b.display().to_string()),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&b).unwrap(), "# B\n", "b was not replaced");
}

#[test]
fn write_atomic_judges_unknown_extensions_by_the_new_bytes() {
    let d = tmp();
    let path = d.path().join("arm.map");
    put(&path, ROBOT_TOML.as_bytes());
    let outputs = Outputs::default();
    let err = outputs
        .write_atomic(&path, |w| w.write_all(b"DEXMAP\r\nrest"))
        .unwrap_err();
    assert!(err.to_string().contains("TOML"), "{err}");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), ROBOT_TOML);
    put(&path, b"DEXMAP\r\nold");
    outputs.write_atomic(&path, |w| w.write_all(b"DEXMAP\r\nnew")).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"DEXMAP\r\nnew");
}

#[test]
fn inputs_are_bounded_by_kind() {
    let d = tmp();
    let big = d.path().join("big.toml");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(InputKind::RobotToml.limit() + 1).unwrap();
    let err = input::read(&big, InputKind::RobotToml).unwrap_err().to_string();
    assert!(
        err.contains("big.toml") && err.contains("too large") && err.contains("1.0 MiB"),
        "{err}"
    );
    // Devices are read up to the limit, then refused.
    let err = input::read(Path::new("/dev/zero"), InputKind::RobotToml)
        .unwrap_err()
        .to_string();
    assert!(err.contains("/dev/zero") && err.contains("too large"), "{err}");
    let err = input::read(d.path(), InputKind::Urdf).unwrap_err().to_string();
    assert!(err.contains("is a directory"), "{err}");
    let exact = d.path().join("exact.toml");
    put(&exact, &vec![b'#'; InputKind::RobotToml.limit() as usize]);
    assert_eq!(
        input::read(&exact, InputKind::RobotToml).unwrap().len() as u64,
        InputKind::RobotToml.limit()
    );
}

#[test]
fn a_fifo_input_never_blocks_forever() {
    let d = tmp();
    let fifo = d.path().join("robot.toml");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    // No writer: the open does not wait, and the read sees an empty file.
    let started = std::time::Instant::now();
    assert_eq!(input::read(&fifo, InputKind::RobotToml).unwrap(), b"");
    assert!(started.elapsed() < input::IDLE_TIMEOUT);
    // A writer: its bytes are read. A reader that opens while no writer has the
    // FIFO open sees end of file at once, so the writer's end is opened first, as
    // O_RDWR (which needs no reader), with the bytes already in the pipe; it is
    // closed (the reader's end of file) once the reader has taken them.
    const MESSAGE: &[u8] = b"name = \"x\"\n";
    let mut writer_end = std::fs::OpenOptions::new().read(true).write(true).open(&fifo).unwrap();
    writer_end.write_all(MESSAGE).unwrap();
    let reader = std::thread::spawn({
        let fifo = fifo.clone();
        move || input::read(&fifo, InputKind::RobotToml)
    });
    let started = std::time::Instant::now();
    while rustix::io::ioctl_fionread(&writer_end).unwrap() > 0 {
        assert!(
            started.elapsed() < input::IDLE_TIMEOUT,
            "the reader never took the bytes"
        );
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    drop(writer_end);
    assert_eq!(reader.join().unwrap().unwrap(), MESSAGE);
}

#[test]
fn header_sizes_are_checked_before_allocating() {
    let d = tmp();
    let path = d.path().join("m.dexmap");
    put(&path, &[7u8; 100]);
    let mut f = input::open(&path, InputKind::Map).unwrap();
    assert_eq!(f.size(), Some(100));
    assert!(f.expect_total(Some(100)).is_ok());
    assert!(f.expect_total(Some(101)).unwrap_err().to_string().contains("truncated"));
    assert!(f.expect_total(None).is_err());
    assert!(
        f.expect_total(Some(u64::MAX))
            .unwrap_err()
            .to_string()
            .contains("limit")
    );
    // A forged length never reaches the allocator.
    assert!(f.read_vec(1 << 40, "cell table").is_err());
    assert_eq!(f.read_vec(60, "header").unwrap().len(), 60);
    assert!(f.read_vec(41, "cells").is_err());
    assert_eq!(f.read_vec(40, "cells").unwrap().len(), 40);
}
