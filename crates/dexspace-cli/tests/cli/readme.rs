//! The README runs as written: every `dexspace …` line of its shell code blocks is run,
//! in order, by the freshly built binary, and must exit 0 — or the code its comment
//! states (`# exits 1: …` for a "no" result). And `--help` states every default.
//!
//! The commands run in a temporary folder holding a link to the repository's `robots/`,
//! so paths such as `robots/panda.urdf` resolve as they do from the repository root and
//! the outputs never land in the repository.

use crate::common;

use common::{dexspace, dexspace_in, stdout_of};
use std::path::Path;

/// README commands that cannot run in the suite, each with its reason. Empty today:
/// every example is small enough to run.
const UNRUNNABLE: &[(&str, &str)] = &[];

/// One `dexspace` line of the README.
#[derive(Debug)]
struct Example {
    /// The line as written (for messages).
    line: String,
    /// Its arguments after `dexspace`.
    args: Vec<String>,
    /// The exit code it must give.
    code: i32,
}

/// Shell-like words of `text`: whitespace-separated, with '…' and "…" quoting.
fn words(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut word: Option<String> = None;
    let mut quote: Option<char> = None;
    for c in text.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => word.get_or_insert_with(String::new).push(c),
            (None, '\'' | '"') => {
                quote = Some(c);
                word.get_or_insert_with(String::new);
            }
            (None, c) if c.is_whitespace() => out.extend(word.take()),
            (None, c) => word.get_or_insert_with(String::new).push(c),
        }
    }
    out.extend(word);
    out
}

/// Splits `line` into its command and its trailing `# comment` (a `#` after whitespace).
fn split_comment(line: &str) -> (&str, &str) {
    let bytes = line.as_bytes();
    for (i, &b) in bytes.iter().enumerate() {
        if b == b'#' && i > 0 && bytes[i - 1].is_ascii_whitespace() {
            return (line[..i].trim_end(), line[i + 1..].trim());
        }
    }
    (line.trim_end(), "")
}

/// The exit code a comment states (`exits 1` / `exit 1`), else 0.
fn stated_code(comment: &str) -> i32 {
    let words: Vec<&str> = comment.split(|c: char| !c.is_ascii_alphanumeric()).collect();
    words
        .windows(2)
        .find(|w| w[0] == "exits" || w[0] == "exit")
        .and_then(|w| w[1].parse().ok())
        .unwrap_or(0)
}

/// Every `dexspace …` line in the README's `sh`/`bash`/`console` code blocks.
fn examples(readme: &str) -> Vec<Example> {
    let mut out = Vec::new();
    let mut in_shell = false;
    let mut in_block = false;
    for line in readme.lines() {
        let trimmed = line.trim_start();
        if let Some(lang) = trimmed.strip_prefix("```") {
            if in_block {
                in_block = false;
                in_shell = false;
            } else {
                in_block = true;
                in_shell = matches!(lang.trim(), "sh" | "bash" | "console" | "shell");
            }
            continue;
        }
        if !in_shell {
            continue;
        }
        let command = trimmed.strip_prefix("$ ").unwrap_or(trimmed);
        let (command, comment) = split_comment(command);
        let mut args = words(command);
        if args.first().map(String::as_str) != Some("dexspace") {
            continue;
        }
        args.remove(0);
        out.push(Example {
            line: command.to_string(),
            args,
            code: stated_code(comment),
        });
    }
    out
}

fn repository() -> &'static Path {
    // The repository root: the CLI crate sits at crates/dexspace-cli.
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

#[test]
fn the_extractor_reads_commands_comments_and_codes() {
    let text = "```sh\n# a comment line\ndexspace plan --map m.dexmap --start 0,6,-3   # hold it; exits 1: no path\nmkdir -p x\n```\n```python\ndexspace nope\n```\n```sh\n$ dexspace robot --robot 'robots/my arm.toml'\n```\n";
    let found = examples(text);
    assert_eq!(found.len(), 2, "{found:?}");
    assert_eq!(found[0].args, ["plan", "--map", "m.dexmap", "--start", "0,6,-3"]);
    assert_eq!(found[0].code, 1);
    assert_eq!(found[1].args, ["robot", "--robot", "robots/my arm.toml"]);
    assert_eq!(found[1].code, 0);
    assert_eq!(split_comment("a --lock #6=1 b"), ("a --lock", "6=1 b"));
}

#[test]
fn every_readme_command_runs_as_written() {
    let readme = std::fs::read_to_string(repository().join("README.md")).expect("README.md");
    let examples = examples(&readme);
    assert!(examples.len() >= 20, "only {} README commands found", examples.len());
    let dir = common::temp_dir();
    #[cfg(unix)]
    std::os::unix::fs::symlink(repository().join("robots"), dir.path().join("robots")).expect("link robots/");
    let mut failures = Vec::new();
    for example in &examples {
        if let Some((_, reason)) = UNRUNNABLE.iter().find(|(line, _)| *line == example.line) {
            eprintln!("not run ({reason}): {}", example.line);
            continue;
        }
        let args: Vec<&str> = example.args.iter().map(String::as_str).collect();
        let started = std::time::Instant::now();
        let out = dexspace_in(Some(dir.path()), &args);
        eprintln!("{:6.2} s  {}", started.elapsed().as_secs_f64(), example.line);
        if out.status.code() != Some(example.code) {
            failures.push(format!(
                "`{}` exited {:?}, the README says {}: {}",
                example.line,
                out.status.code(),
                example.code,
                String::from_utf8_lossy(&out.stderr).trim()
            ));
        }
    }
    assert!(failures.is_empty(), "README commands failed:\n{}", failures.join("\n"));
}

/// The subcommands listed under "Commands:" in a `--help` text (without `help`).
fn subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|name| *name != "help")
        .map(str::to_string)
        .collect()
}

/// One option of a `--help` text: its flag, whether it takes a value, and its help text.
#[derive(Debug)]
struct OptionHelp {
    flag: String,
    takes_value: bool,
    text: String,
}

/// The options of a `--help` text (the "Options:" section, long help format).
fn options(help: &str) -> Vec<OptionHelp> {
    let mut out: Vec<OptionHelp> = Vec::new();
    let mut in_options = false;
    for line in help.lines() {
        if line.ends_with(':') && !line.starts_with(' ') {
            in_options = line == "Options:";
            continue;
        }
        if !in_options {
            continue;
        }
        let trimmed = line.trim_start();
        let indent = line.len() - trimmed.len();
        // Option lines are indented by two (`-r, --robot`) or six (`    --map`) spaces;
        // their help text by ten.
        if indent <= 6 && trimmed.starts_with('-') {
            let head = trimmed.split("  ").next().unwrap_or(trimmed);
            let flag = head
                .split([',', ' '])
                .find(|w| w.starts_with("--"))
                .unwrap_or(head)
                .to_string();
            out.push(OptionHelp {
                flag,
                takes_value: head.contains('<'),
                text: trimmed[head.len()..].trim().to_string(),
            });
        } else if let Some(last) = out.last_mut() {
            last.text.push(' ');
            last.text.push_str(trimmed);
        }
    }
    out
}

/// Whether an option's help says what happens when it is not given.
fn states_default(option: &OptionHelp, usage: &str) -> bool {
    let text = option.text.to_lowercase();
    let required = usage.contains(&format!(" {} <", option.flag));
    // A list option (repeatable) defaults to empty; anything else names its default,
    // through clap (`[default: …]`) or in words (`default: none, not written`).
    required || text.contains("default") || text.contains("repeatable")
}

#[test]
fn help_states_every_default() {
    let top = stdout_of(&dexspace(&["--help"]));
    let mut commands: Vec<Vec<String>> = Vec::new();
    for name in subcommands(&top) {
        let help = stdout_of(&dexspace(&[&name, "--help"]));
        let nested = subcommands(&help);
        if nested.is_empty() {
            commands.push(vec![name]);
        } else {
            commands.extend(nested.into_iter().map(|n| vec![name.clone(), n]));
        }
    }
    assert!(commands.len() >= 15, "{commands:?}");
    let mut missing = Vec::new();
    for command in &commands {
        let mut args: Vec<&str> = command.iter().map(String::as_str).collect();
        args.push("--help");
        let help = stdout_of(&dexspace(&args));
        let usage = help.lines().find(|l| l.starts_with("Usage:")).unwrap_or("").to_string();
        let found = options(&help);
        assert!(
            found.iter().any(|o| o.flag == "--help"),
            "{command:?}: no options parsed from\n{help}"
        );
        for option in found.iter().filter(|o| o.takes_value) {
            if !states_default(option, &usage) {
                missing.push(format!(
                    "dexspace {} {}: {}",
                    command.join(" "),
                    option.flag,
                    option.text
                ));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "options whose --help states no default (add `[default: …]` via clap, or say what happens without them):\n{}",
        missing.join("\n")
    );
}

#[test]
fn the_help_parser_reads_clap_layouts() {
    let help = "Usage: dexspace plan [OPTIONS] --map <MAP>\n\nOptions:\n      --map <MAP>\n          Map file\n\n  -r, --robot <ROBOT>\n          A robot\n          \n          [default: paper-7r]\n\n      --json\n          Print JSON\n\n  -h, --help\n          Print help\n";
    let found = options(help);
    assert_eq!(
        found.iter().map(|o| o.flag.as_str()).collect::<Vec<_>>(),
        ["--map", "--robot", "--json", "--help"]
    );
    let usage = help.lines().next().unwrap();
    assert!(states_default(&found[0], usage), "required");
    assert!(states_default(&found[1], usage), "[default: …]");
    assert!(!found[2].takes_value);
    let bare = OptionHelp {
        flag: "--out".to_string(),
        takes_value: true,
        text: "Write the path".to_string(),
    };
    assert!(!states_default(&bare, usage));
    let stated = OptionHelp {
        text: "Write the path (default: none, not written)".to_string(),
        ..bare
    };
    assert!(states_default(&stated, usage));
}
