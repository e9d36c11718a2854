//! Every bad-input path of the binary ends the same way: exit code 2, nothing on
//! stdout, and exactly one stderr line `dexspace: error: …` made of Display texts —
//! no Debug dump, no cause twice, no 300-digit number, no raw control character.

use std::path::Path;
use std::process::{Command, Output};

fn dexspace(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dexspace"))
        .args(args)
        .env_remove("RUST_BACKTRACE")
        .output()
        .expect("the dexspace binary runs")
}

/// Text that only a `{:?}` rendering produces.
const DEBUG_LOOKS: [&str; 9] = [
    "{ ", "Custom {", "kind:", "Os {", "code:", "Error(", "Some(", "\\\"", "panicked",
];

/// Longest run of digits allowed in a message (a u64 has 20).
const MAX_DIGIT_RUN: usize = 24;

fn longest_digit_run(s: &str) -> usize {
    s.split(|c: char| !c.is_ascii_digit()).map(str::len).max().unwrap_or(0)
}

/// Checks the one-line rule for `args` and returns the line.
fn one_clean_line(args: &[&str]) -> String {
    let out = dexspace(args);
    let stderr = String::from_utf8(out.stderr.clone()).expect("stderr is UTF-8");
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(
        out.stdout.is_empty(),
        "{args:?}: stdout {:?}",
        String::from_utf8_lossy(&out.stdout)
    );
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: not one line: {stderr}");
    let line = lines[0];
    assert!(line.starts_with("dexspace: error: "), "{args:?}: {line}");
    for d in DEBUG_LOOKS {
        assert!(!line.contains(d), "{args:?}: Debug-looking `{d}` in: {line}");
    }
    assert!(
        !line.chars().any(|c| c.is_control()),
        "{args:?}: raw control character in: {line:?}"
    );
    assert!(
        longest_digit_run(line) <= MAX_DIGIT_RUN,
        "{args:?}: long number in: {line}"
    );
    // No cause twice: no sentence-sized piece of the message repeats.
    let parts: Vec<&str> = line["dexspace: error: ".len()..]
        .split(": ")
        .filter(|p| p.len() > 12)
        .collect();
    for (i, p) in parts.iter().enumerate() {
        assert!(!parts[i + 1..].contains(p), "{args:?}: `{p}` twice in: {line}");
    }
    line.to_string()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const ROBOT: &str = "name = \"r\"\nconvention = \"modified-dh\"\n[[joints]]\nname = \"j1\"\na = 0.0\nalpha = 0.0\nd = 0.5\ntheta = 0.0\n";

#[test]
fn bad_robot_files() {
    let d = tempfile::tempdir().unwrap();
    let zero = d.path().join("zero.toml");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let folder = d.path().join("folder.toml");
    std::fs::create_dir(&folder).unwrap();
    let absurd = d.path().join("absurd.toml");
    std::fs::write(&absurd, ROBOT.replace("a = 0.0", "a = 1e308")).unwrap();
    let evil = d.path().join("evil.toml");
    let evil_joint = "[[joints]]\nname = \"j\\u001b[31m\"\na = 0.0\nalpha = 0.0\nd = 0.5\ntheta = 0.0\n";
    std::fs::write(&evil, format!("{ROBOT}{evil_joint}{evil_joint}")).unwrap();
    let deep = d.path().join("deep.urdf");
    std::fs::write(&deep, format!("<robot name=\"d\">{}</robot>", "<a>".repeat(20_000))).unwrap();
    let syntax = d.path().join("syntax.toml");
    std::fs::write(&syntax, "name = [").unwrap();
    let binary = d.path().join("binary.toml");
    std::fs::write(&binary, b"\xff\xfe\x00\x01").unwrap();

    assert!(one_clean_line(&["robot", "--robot", "no-such-robot"]).contains("unknown robot"));
    assert!(one_clean_line(&["robot", "--robot", s(&zero)]).contains("too large"));
    assert!(one_clean_line(&["robot", "--robot", s(&folder)]).contains("is a directory"));
    let line = one_clean_line(&["robot", "--robot", s(&absurd)]);
    assert!(line.contains("joint[1].a") && line.contains("1e308"), "{line}");
    let line = one_clean_line(&["robot", "--robot", s(&evil)]);
    assert!(line.contains("duplicate") && line.contains("\\u{1b}"), "{line}");
    assert!(one_clean_line(&["robot", "--robot", s(&deep)]).contains("nest more than"));
    assert!(one_clean_line(&["robot", "--robot", s(&syntax)]).contains("line 1"));
    assert!(one_clean_line(&["robot", "--robot", s(&binary)]).contains("UTF-8"));
}

#[test]
fn bad_numbers_and_references() {
    let big = format!("1{}", "0".repeat(300));
    let q = format!("{big},0,0,0,0,0,0");
    let line = one_clean_line(&["fk", "--q", &q]);
    assert!(line.contains("outside its limits"), "{line}");
    one_clean_line(&["fk", "--q", "a,b"]);
    one_clean_line(&["ik", "--pose", "1,2,3"]);
    one_clean_line(&["ik", "--pose", &format!("{big},0,0,0,0,nan")]);
    let digits = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/digit_names.toml");
    let line = one_clean_line(&["robot", "--robot", s(&digits), "--lock", "1=10"]);
    assert!(
        line.contains("ambiguous") && line.contains("#1") && line.contains("name:1"),
        "{line}"
    );
    one_clean_line(&["robot", "--lock", &format!("{big}=10")]);
    one_clean_line(&["robot", "--lock", "j2=1e999"]);
    one_clean_line(&["robot", "--lock", "\u{1b}]0;title\u{7}=10"]);
    one_clean_line(&["no-such-command"]);
    one_clean_line(&["robot", "--no-such-flag"]);
    one_clean_line(&["map", "--samples", &big, "--out", "x.dexmap"]);
}

/// A checkpoint block that cannot be written: the line names it once. The policy's
/// error used to be wrapped as text under the same path (`P: P: is a directory`).
#[test]
fn a_refused_checkpoint_block_is_named_once() {
    let d = tempfile::tempdir().unwrap();
    let checkpoint = d.path().join("ck");
    let block = checkpoint.join("block-00000.bin");
    std::fs::create_dir_all(&block).unwrap();
    let out = d.path().join("m.dexmap");
    let line = one_clean_line(&[
        "map",
        "--lock",
        "6=149",
        "--voxel",
        "3",
        "--samples",
        "500",
        "--step",
        "120",
        "--quiet",
        "--checkpoint",
        s(&checkpoint),
        "--out",
        s(&out),
    ]);
    assert_eq!(line.matches("block-00000.bin").count(), 1, "{line}");
    assert!(line.contains("is a directory"), "{line}");
    assert!(!out.exists());
}

#[test]
fn bad_outputs_and_maps() {
    let d = tempfile::tempdir().unwrap();
    let notes = d.path().join("notes.csv");
    std::fs::write(&notes, "dear diary\n").unwrap();
    let line = one_clean_line(&["workspace", "--samples", "10", "--out", s(&notes)]);
    assert!(line.contains("refusing to overwrite"), "{line}");
    assert_eq!(std::fs::read_to_string(&notes).unwrap(), "dear diary\n");
    let folder = d.path().join("folder.csv");
    std::fs::create_dir(&folder).unwrap();
    let line = one_clean_line(&["workspace", "--samples", "10", "--out", s(&folder)]);
    assert!(line.contains("is a directory"), "{line}");
    one_clean_line(&["workspace", "--samples", "10", "--out", "/nonexistent/dir/x.csv"]);
    one_clean_line(&["workspace", "--samples", "10", "--out", "/dev/full"]);
    let missing = d.path().join("missing.dexmap");
    one_clean_line(&["export", "--map", s(&missing), "--out", s(&d.path().join("x.csv"))]);
    let forged = d.path().join("forged.dexmap");
    std::fs::write(&forged, b"DEXMAP\r\n\x07\x00\x00\x00garbage").unwrap();
    one_clean_line(&["query", "--map", s(&forged), "--point", "0,0,0"]);
    let text = d.path().join("text.dexmap");
    std::fs::write(&text, ROBOT).unwrap();
    one_clean_line(&["query", "--map", s(&text), "--point", "0,0,0"]);
}

/// What a command prints on stdout and stderr when it succeeds or answers "no"
/// (exit 1) follows the same rules as an error line: names from files are escaped
/// and numbers the user typed are shortened (issue: `robot` printed an ESC raw,
/// `query --point 1e308,…` a 310-digit number).
#[test]
fn printed_results_escape_names_and_shorten_numbers() {
    let d = tempfile::tempdir().unwrap();
    let evil = d.path().join("evil.toml");
    let joint = |name: &str| format!("[[joints]]\nname = \"{name}\"\na = 0.5\nalpha = 0.0\nd = 0.5\ntheta = 0.0\n");
    std::fs::write(
        &evil,
        format!(
            "name = \"r\\u0007\"\nconvention = \"modified-dh\"\n{}{}",
            joint("j\\u001b[31mred"),
            joint("b\\u202eidi")
        ),
    )
    .unwrap();
    let out = dexspace(&["robot", "--robot", s(&evil)]);
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        !text.contains('\u{1b}') && !text.contains('\u{7}') && !text.contains('\u{202e}'),
        "{text:?}"
    );
    assert!(
        text.contains("j\\u{1b}[31mred") && text.contains("b\\u{202e}idi"),
        "{text}"
    );

    // `robot --json` keeps the name as data: JSON escapes it its own way.
    let out = dexspace(&["robot", "--robot", s(&evil), "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("robot --json is JSON");
    assert!(json.to_string().contains("j\\u001b[31mred"), "{json}");

    let map = d.path().join("m.dexmap");
    let built = dexspace(&[
        "map",
        "--robot",
        s(&evil),
        "--voxel",
        "0.5",
        "--samples",
        "500",
        "--out",
        s(&map),
        "--quiet",
    ]);
    assert_eq!(built.status.code(), Some(0), "{built:?}");
    let out = dexspace(&["query", "--map", s(&map), "--point", "1e308,0,0"]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let text = String::from_utf8(out.stdout).unwrap() + &String::from_utf8(out.stderr).unwrap();
    assert!(longest_digit_run(&text) <= MAX_DIGIT_RUN, "{text}");
    assert!(text.contains("1.000e308"), "{text}");
    let out = dexspace(&["plan", "--map", s(&map), "--start", "0,0,1", "--goal", "1e300,0,0"]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let text = String::from_utf8(out.stderr).unwrap();
    assert!(
        longest_digit_run(&text) <= MAX_DIGIT_RUN && text.contains("1.000e300"),
        "{text}"
    );
}

#[test]
fn bad_xacro_files_name_the_file_and_line() {
    let d = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = d.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let head = "<robot name=\"r\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\">\n";
    let wheel = write(
        "arm.urdf.xacro",
        &format!("{head}  <link name=\"a\"/>\n  <xacro:wheel/>\n</robot>\n"),
    );
    for args in [
        &["robot", "--robot", s(&wheel)][..],
        &["xacro", s(&wheel), "--out", "-"],
    ] {
        let line = one_clean_line(args);
        assert!(line.contains("arm.urdf.xacro:3: unknown macro `xacro:wheel`"), "{line}");
    }
    write(
        "a.xacro",
        &format!("{head}<xacro:include filename=\"b.xacro\"/></robot>"),
    );
    let b = write(
        "b.xacro",
        &format!("{head}\n<xacro:include filename=\"a.xacro\"/></robot>"),
    );
    let line = one_clean_line(&["xacro", s(&b)]);
    assert!(line.contains("a.xacro:2: include cycle: "), "{line}");
    let find = write(
        "find.xacro",
        &format!("{head}<xacro:include filename=\"$(find nowhere_pkg)/x.xacro\"/></robot>"),
    );
    let line = one_clean_line(&["xacro", s(&find)]);
    assert!(line.contains("find.xacro:2: package `nowhere_pkg` not found"), "{line}");
    let expr = write("expr.xacro", &format!("{head}<v x=\"${{1/0}}\"/></robot>"));
    let line = one_clean_line(&["fk", "--robot", s(&expr), "--q", "0"]);
    assert!(
        line.contains("expr.xacro:2: expression `1/0`: division by zero"),
        "{line}"
    );
    let line = one_clean_line(&["robot", "--robot", "ur5", "--xacro-arg", "a=1"]);
    assert!(
        line.contains("--xacro-arg/--package apply only to .xacro robots"),
        "{line}"
    );
    let line = one_clean_line(&["robot", "--robot", s(&wheel), "--xacro-arg", "novalue"]);
    assert!(line.contains("--xacro-arg `novalue`: expected NAME=VALUE"), "{line}");
}

/// Negative values are read as the flag's values and checked there, and absurd
/// planner parameters are bad input naming the flag and the documented range (issue:
/// `--k -1` got clap's "unexpected argument '-1'", `--lambda 1e308` was reported as
/// "no path" with exit 1).
#[test]
fn negative_and_absurd_values_name_their_flag_and_range() {
    let map = crate::common::shared_small_j6_map().to_str().unwrap().to_string();
    let plan = |extra: &[&str]| {
        let mut args = vec!["plan", "--map", map.as_str(), "--start", "0,6,-3", "--goal", "0,-3,1"];
        args.extend_from_slice(extra);
        one_clean_line(&args)
    };
    let line = plan(&["--k", "-1"]);
    assert!(
        line.contains("--lambda/--k") && line.contains("k = -1") && line.contains("between 0 and 1"),
        "{line}"
    );
    let line = plan(&["--lambda", "1e308"]);
    assert!(
        line.contains("--lambda") && line.contains("[0, 1e6]") && line.contains("1.000e308"),
        "{line}"
    );
    let line = plan(&["--lambda", "-0.5"]);
    assert!(line.contains("lambda = -0.5") && line.contains("[0, 1e6]"), "{line}");
    let line = one_clean_line(&["map", "--step", "-72", "--out", "x.dexmap"]);
    assert!(line.contains("--step") && line.contains("-72"), "{line}");
    let line = one_clean_line(&["map", "--voxel", "-1", "--out", "x.dexmap"]);
    assert!(line.contains("--voxel -1"), "{line}");
    // A negative coordinate is a value, not a flag.
    let out = dexspace(&["plan", "--map", map.as_str(), "--start", "-0,6,-3", "--goal", "0,-3,1"]);
    assert_eq!(out.status.code(), Some(0), "{out:?}");
}
