//! Error messages for people: one line, each cause once, no Debug dumps, long
//! numbers shortened, control characters escaped (by [`dexspace::text`]).

use dexspace::text::one_line;

/// The chain of `err` on one line: each cause's Display joined by `: `, a cause
/// left out when the text so far already contains it (the outer message quoted
/// it), then made safe by [`one_line`]. A memory refusal names the command line's
/// flags (`--voxel`, `--max-memory`) where the library names its fields.
pub fn error_line(err: &anyhow::Error) -> String {
    let refusal = err
        .chain()
        .find_map(|c| c.downcast_ref::<dexspace::dexterity::MemoryRefusal>());
    let line = causes_line(err);
    match refusal {
        Some(r) => one_line(&line.replace(&r.to_string(), &r.cli_line())),
        None => one_line(&line),
    }
}

fn causes_line(err: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in err.chain() {
        let text = cause.to_string();
        let text = text.split_whitespace().collect::<Vec<_>>().join(" ");
        if text.is_empty() || line.contains(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    line
}

/// clap's message (error, tip, usage) as its first paragraph on one line.
pub fn clap_line(err: &clap::Error) -> String {
    let rendered = err.render().to_string();
    let first: Vec<&str> = rendered
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect();
    one_line(first.join(" ").trim_start_matches("error: "))
}

/// `true` if the chain holds a broken-pipe I/O error (stdout's reader left).
pub fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_cause_once() {
        #[derive(Debug, thiserror::Error)]
        #[error("inner failure")]
        struct Inner;
        #[derive(Debug, thiserror::Error)]
        #[error("outer: {0}")]
        struct Outer(#[source] Inner);
        let err = anyhow::Error::new(Outer(Inner)).context("--map `m.dexmap`");
        assert_eq!(error_line(&err), "--map `m.dexmap`: outer: inner failure");
    }
}
