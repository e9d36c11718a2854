//! Standard output for the binary, without panics.
//!
//! `println!` panics when stdout is closed (`dexspace robot | head -1`) or full
//! (`> /dev/full`). [`outln!`] and [`out!`] take the same arguments but never
//! panic: the first failed write is remembered, later writes are skipped, and
//! `main` reports it once at the end ([`finish`]) — a broken pipe quietly, as
//! coreutils end, any other error as one line with a non-zero exit code.
//! Loops that print a lot may call [`check`] to stop early.

use std::borrow::Cow;
use std::fmt;
use std::io::Write;
use std::sync::Mutex;

/// The first error of a write to stdout, if any (its kind and text).
static FAILED: Mutex<Option<(std::io::ErrorKind, String)>> = Mutex::new(None);

fn failed() -> std::sync::MutexGuard<'static, Option<(std::io::ErrorKind, String)>> {
    // Plain data: a poisoned lock still holds a usable value.
    FAILED.lock().unwrap_or_else(|p| p.into_inner())
}

/// Writes formatted text to stdout (what [`out!`] and [`outln!`] call).
pub(crate) fn write_fmt(args: fmt::Arguments<'_>, newline: bool) {
    let mut state = failed();
    if state.is_some() {
        return;
    }
    // Every line a command prints passes here: names from files and numbers the
    // user typed are escaped and shortened in this one place.
    let text = args
        .as_str()
        .map_or_else(|| Cow::Owned(args.to_string()), Cow::Borrowed);
    write_raw(&mut state, &dexspace::text::terminal_safe(&text), newline);
}

/// Prints `value` as JSON on one line (`pretty`: indented). serde_json escapes C0
/// controls itself; the C1 controls and bidirectional overrides it leaves raw are
/// written as `\uXXXX` escapes, which are valid JSON and harmless on a terminal.
pub(crate) fn json<T: serde::Serialize>(value: &T, pretty: bool) -> serde_json::Result<()> {
    let text = if pretty {
        serde_json::to_string_pretty(value)?
    } else {
        serde_json::to_string(value)?
    };
    let safe = dexspace::text::json_safe(&text);
    let mut state = failed();
    if state.is_none() {
        write_raw(&mut state, &safe, true);
    }
    Ok(())
}

fn write_raw(state: &mut Option<(std::io::ErrorKind, String)>, safe: &str, newline: bool) {
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    let result = lock
        .write_all(safe.as_bytes())
        .and_then(|()| if newline { lock.write_all(b"\n") } else { Ok(()) });
    if let Err(e) = result {
        *state = Some((e.kind(), e.to_string()));
    }
}

/// Writes one line to stderr, made safe like stdout's lines (what [`errln!`] calls).
/// A failed write to stderr has nowhere to be reported, so it is ignored.
pub(crate) fn write_err_line(args: fmt::Arguments<'_>) {
    let text = args
        .as_str()
        .map_or_else(|| Cow::Owned(args.to_string()), Cow::Borrowed);
    let safe = dexspace::text::terminal_safe(&text);
    let _ = writeln!(std::io::stderr().lock(), "{safe}");
}

/// `eprintln!` with names and numbers made safe for the terminal.
macro_rules! errln {
    ($($arg:tt)*) => {
        $crate::cli::out::write_err_line(format_args!($($arg)*))
    };
}

/// `print!` without the panic.
#[allow(
    unused_macros,
    reason = "print!-style output without a newline; no command needs it yet"
)]
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::out::write_fmt(format_args!($($arg)*), false)
    };
}

/// `println!` without the panic.
macro_rules! outln {
    () => {
        $crate::cli::out::write_fmt(format_args!(""), true)
    };
    ($($arg:tt)*) => {
        $crate::cli::out::write_fmt(format_args!($($arg)*), true)
    };
}

/// How stdout ended.
#[derive(Debug, PartialEq, Eq)]
pub(crate) enum Ending {
    /// Every byte was written.
    Ok,
    /// The reader went away (`| head`): end quietly.
    BrokenPipe,
    /// Another error, e.g. no space left: the message.
    Failed(String),
}

/// `Err` once a write to stdout has failed, to stop long outputs early.
#[expect(dead_code, reason = "for long-printing commands; wired by the lead")]
pub(crate) fn check() -> anyhow::Result<()> {
    match &*failed() {
        None => Ok(()),
        Some((_, message)) => anyhow::bail!("cannot write to stdout: {message}"),
    }
}

/// Flushes stdout and says how it ended.
pub(crate) fn finish() -> Ending {
    if failed().is_none()
        && let Err(e) = std::io::stdout().lock().flush()
    {
        *failed() = Some((e.kind(), e.to_string()));
    }
    match &*failed() {
        None => Ending::Ok,
        Some((std::io::ErrorKind::BrokenPipe, _)) => Ending::BrokenPipe,
        Some((_, message)) => Ending::Failed(message.clone()),
    }
}
