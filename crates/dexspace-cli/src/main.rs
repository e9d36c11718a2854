//! The `dexspace` binary: thin glue over the library (see `cli`), and the one
//! place that turns errors into exit codes and stderr lines.
//!
//! Exit codes: 0 success, 1 a "no" result (no solution, no path), 2 bad input or
//! a failed output; a closed stdout (`| head`) ends quietly with 141, the status
//! a shell reports for coreutils killed by SIGPIPE.

mod cli;
mod message;

use clap::error::ErrorKind;
use std::io::Write;
use std::process::ExitCode;

/// Exit status for bad input and failed outputs.
const EXIT_ERROR: u8 = 2;
/// Exit status when stdout's reader went away: 128 + SIGPIPE, as a shell reports it.
const EXIT_BROKEN_PIPE: u8 = 141;

fn main() -> ExitCode {
    let code = match cli::parse() {
        Ok(parsed) => match cli::run(parsed) {
            Ok(code) => code,
            Err(err) if message::is_broken_pipe(&err) => ExitCode::from(EXIT_BROKEN_PIPE),
            Err(err) => {
                error_line(&message::error_line(&err));
                ExitCode::from(EXIT_ERROR)
            }
        },
        Err(err) => match err.kind() {
            ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                // Help asked for goes to stdout (exit 0); help for a missing command to
                // stderr (exit 2), as clap itself would, but without its panicking print.
                let text = err.render().to_string();
                if err.use_stderr() {
                    let _ = write!(std::io::stderr().lock(), "{text}");
                } else {
                    cli::out::write_fmt(format_args!("{text}"), false);
                }
                ExitCode::from(u8::try_from(err.exit_code()).unwrap_or(EXIT_ERROR))
            }
            _ => {
                error_line(&format!("{} (see `dexspace --help`)", message::clap_line(&err)));
                ExitCode::from(EXIT_ERROR)
            }
        },
    };
    match cli::out::finish() {
        cli::out::Ending::Ok => code,
        cli::out::Ending::BrokenPipe => ExitCode::from(EXIT_BROKEN_PIPE),
        cli::out::Ending::Failed(why) => {
            error_line(&dexspace::text::one_line(&format!("cannot write to stdout: {why}")));
            ExitCode::from(EXIT_ERROR)
        }
    }
}

/// One `dexspace: error: …` line on stderr; a failing stderr is ignored (there is
/// nowhere left to report to), never a panic.
fn error_line(text: &str) {
    let _ = writeln!(std::io::stderr().lock(), "dexspace: error: {text}");
}
