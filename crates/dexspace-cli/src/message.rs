//! Error messages for people: one line, each cause once, no Debug dumps, long
//! numbers shortened, control characters escaped.

/// Digits in a run beyond which a number is shortened (a `u64` has at most 20).
const MAX_DIGITS: usize = 24;
/// Significant digits kept of a shortened number.
const KEPT_DIGITS: usize = 4;
/// Characters kept of the whole message (a pasted file as an argument…).
const MAX_CHARS: usize = 2000;

/// The chain of `err` on one line: each cause's Display joined by `: `, a cause
/// left out when the text so far already contains it (the outer message quoted
/// it), then [`sanitize`]d.
pub fn error_line(err: &anyhow::Error) -> String {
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
    sanitize(&line)
}

/// clap's message (error, tip, usage) as its first paragraph on one line.
pub fn clap_line(err: &clap::Error) -> String {
    let rendered = err.render().to_string();
    let first: Vec<&str> = rendered
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect();
    sanitize(first.join(" ").trim_start_matches("error: "))
}

/// `true` if the chain holds a broken-pipe I/O error (stdout's reader left).
pub fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Makes `text` safe and short for a terminal line: control characters (C0, DEL,
/// C1) and bidirectional overrides become `\u{…}` escapes (newlines and tabs a
/// space), runs of more than 24 digits are shortened (`1.000e300`, or the first
/// digits, `…` and the count), and the whole is cut at 2000 characters.
pub fn sanitize(text: &str) -> String {
    let mut out = String::with_capacity(text.len().min(MAX_CHARS));
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c.is_ascii_digit() {
            let end = number_end(&chars, i);
            let digits = chars[i..end].iter().filter(|c| c.is_ascii_digit()).count();
            let run: String = chars[i..end].iter().collect();
            if digits > MAX_DIGITS {
                out.push_str(&shorten_number(&run, digits));
            } else {
                out.push_str(&run);
            }
            i = end;
            continue;
        }
        match c {
            '\n' | '\r' | '\t' => out.push(' '),
            c if c.is_control() || is_bidi_control(c) => out.push_str(&format!("\\u{{{:x}}}", c as u32)),
            c => out.push(c),
        }
        i += 1;
    }
    if out.chars().count() > MAX_CHARS {
        out = out.chars().take(MAX_CHARS).collect::<String>() + "…";
    }
    out
}

fn is_bidi_control(c: char) -> bool {
    matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' | '\u{200e}' | '\u{200f}')
}

/// End of a number starting at `start`: digits, one `.`, digits, an optional exponent.
fn number_end(chars: &[char], start: usize) -> usize {
    let digits = |mut i: usize| {
        while i < chars.len() && chars[i].is_ascii_digit() {
            i += 1;
        }
        i
    };
    let mut i = digits(start);
    if i + 1 < chars.len() && chars[i] == '.' && chars[i + 1].is_ascii_digit() {
        i = digits(i + 1);
    }
    if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
        let mut j = i + 1;
        if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
            j += 1;
        }
        if j < chars.len() && chars[j].is_ascii_digit() {
            i = digits(j);
        }
    }
    i
}

fn shorten_number(run: &str, digits: usize) -> String {
    match run.parse::<f64>() {
        Ok(v) if v.is_finite() && v != 0.0 => format!("{v:.prec$e}", prec = KEPT_DIGITS - 1),
        _ => {
            let head: String = run.chars().take(KEPT_DIGITS * 3).collect();
            format!("{head}…({digits} digits)")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_numbers_are_shortened_short_ones_kept() {
        let big = format!("1{}", "0".repeat(300));
        assert_eq!(sanitize(&format!("value {big} m")), "value 1.000e300 m");
        assert_eq!(sanitize("seed 18446744073709551615"), "seed 18446744073709551615");
        let huge = "9".repeat(400);
        let s = sanitize(&huge);
        assert!(s.starts_with("999999999999…(400 digits)"), "{s}");
        let frac = format!("0.{}1", "0".repeat(40));
        assert_eq!(sanitize(&frac), "1.000e-41");
    }

    #[test]
    fn control_characters_are_escaped() {
        assert_eq!(sanitize("a\u{1b}[31mb"), "a\\u{1b}[31mb");
        assert_eq!(sanitize("x\ny\tz"), "x y z");
        assert_eq!(sanitize("\u{202e}evil"), "\\u{202e}evil");
        assert_eq!(sanitize("\u{85}"), "\\u{85}");
    }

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
