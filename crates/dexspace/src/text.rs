//! Text for people: the one place where names from files (joints, links, robots,
//! packages) and numbers a user typed are made safe and short before anything
//! prints them: a terminal line, an error message, a figure's title.
//!
//! - Control characters (C0 but newline and tab, DEL, C1) and bidirectional
//!   overrides become `\u{…}` escapes, so a joint named `j\x1b[31mred` cannot
//!   recolour a terminal or reorder a line.
//! - Runs of more than [`MAX_DIGITS`] digits are shortened (`1.000e300`, or the
//!   first digits, `…` and the count): `--point 1e308,0,0` is echoed readably.
//!
//! JSON needs none of this (serde escapes control characters and writes floats
//! short); HTML is escaped for HTML where the viewer builds its page.

use std::borrow::Cow;

/// Digits in a run beyond which a number is shortened (a `u64` has at most 20).
pub const MAX_DIGITS: usize = 24;
/// Significant digits kept of a shortened number.
const KEPT_DIGITS: usize = 4;
/// Characters kept of a one-line message (a pasted file as an argument…).
pub const MAX_LINE_CHARS: usize = 2000;

/// `text` with control characters escaped and long numbers shortened; newlines
/// and tabs kept (for multi-line terminal output). Borrowed when nothing changes.
pub fn terminal_safe(text: &str) -> Cow<'_, str> {
    if !needs_work(text) {
        return Cow::Borrowed(text);
    }
    Cow::Owned(rewrite(text, false))
}

/// `text` on one line: as [`terminal_safe`], newlines and tabs as spaces, the whole
/// cut at [`MAX_LINE_CHARS`] characters (error lines, figure titles).
pub fn one_line(text: &str) -> String {
    let out = rewrite(text, true);
    if out.chars().count() > MAX_LINE_CHARS {
        return out.chars().take(MAX_LINE_CHARS).collect::<String>() + "…";
    }
    out
}

/// JSON text (as serde_json writes it) safe for a terminal: the characters serde
/// leaves raw that a terminal would act on (DEL, the C1 controls, bidirectional
/// overrides) become `\uXXXX` escapes. Outside strings JSON holds none of them, so
/// the result is the same JSON value.
pub fn json_safe(json: &str) -> Cow<'_, str> {
    if !json.chars().any(is_escaped) {
        return Cow::Borrowed(json);
    }
    let mut out = String::with_capacity(json.len() + 16);
    for c in json.chars() {
        if is_escaped(c) {
            out.push_str(&format!("\\u{:04x}", c as u32));
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

fn needs_work(text: &str) -> bool {
    let mut run = 0;
    for c in text.chars() {
        if is_escaped(c) {
            return true;
        }
        run = if c.is_ascii_digit() { run + 1 } else { 0 };
        if run > MAX_DIGITS {
            return true;
        }
    }
    false
}

fn is_escaped(c: char) -> bool {
    (c.is_control() && c != '\n' && c != '\t') || is_bidi_control(c)
}

fn is_bidi_control(c: char) -> bool {
    matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' | '\u{200e}' | '\u{200f}')
}

fn rewrite(text: &str, one_line: bool) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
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
            '\n' | '\r' | '\t' if one_line => out.push(' '),
            '\n' | '\t' => out.push(c),
            c if c.is_control() || is_bidi_control(c) => out.push_str(&format!("\\u{{{:x}}}", c as u32)),
            c => out.push(c),
        }
        i += 1;
    }
    out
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
        assert_eq!(one_line(&format!("value {big} m")), "value 1.000e300 m");
        assert_eq!(one_line("seed 18446744073709551615"), "seed 18446744073709551615");
        let huge = "9".repeat(400);
        let s = one_line(&huge);
        assert!(s.starts_with("999999999999…(400 digits)"), "{s}");
        let frac = format!("0.{}1", "0".repeat(40));
        assert_eq!(one_line(&frac), "1.000e-41");
        // f64::MAX printed by `{}` (309 digits) as a terminal line.
        let max = format!("point ({}, 0, 0) m", f64::MAX);
        assert_eq!(terminal_safe(&max), "point (1.798e308, 0, 0) m");
    }

    #[test]
    fn control_characters_are_escaped() {
        assert_eq!(one_line("a\u{1b}[31mb"), "a\\u{1b}[31mb");
        assert_eq!(one_line("x\ny\tz"), "x y z");
        assert_eq!(one_line("\u{202e}evil"), "\\u{202e}evil");
        assert_eq!(one_line("\u{85}"), "\\u{85}");
        assert_eq!(one_line("bell\u{7}"), "bell\\u{7}");
    }

    #[test]
    fn json_stays_json_without_raw_controls() {
        let value = serde_json::json!({"name": "j\u{1b}[31m\u{85}\u{202e}x", "n": 1e300});
        let text = serde_json::to_string(&value).unwrap();
        assert!(
            text.contains('\u{85}') && text.contains('\u{202e}'),
            "serde leaves these raw: {text}"
        );
        let safe = json_safe(&text);
        assert!(!safe.chars().any(|c| c.is_control() || is_bidi_control(c)), "{safe}");
        let back: serde_json::Value = serde_json::from_str(&safe).unwrap();
        assert_eq!(back, value);
        assert!(matches!(json_safe("{\"a\":1}"), Cow::Borrowed(_)));
    }

    #[test]
    fn terminal_text_keeps_its_lines_and_borrows_clean_text() {
        assert!(matches!(terminal_safe("joint 1\tj1\n"), Cow::Borrowed(_)));
        assert_eq!(terminal_safe("a\u{1b}b\nc\r\n"), "a\\u{1b}b\nc\\u{d}\n");
        assert_eq!(
            one_line(&"x".repeat(MAX_LINE_CHARS + 5)).chars().count(),
            MAX_LINE_CHARS + 1
        );
    }
}
