//! A linear, non-recursive pre-scan of XML text that bounds element nesting
//! before a real parser sees it (the URDF parser recurses per level: 20 000
//! levels overflow the stack, 200 000 take minutes).
//!
//! It only tracks what changes the depth — start tags, end tags, empty-element
//! tags — and skips comments, CDATA, processing instructions and declarations
//! (a `<!DOCTYPE …>` internal subset is skipped by bracket count). Quoted
//! attribute values may contain `>`. Malformed text that the scan cannot follow
//! is left to the real parser to report.

/// Deepest element nesting accepted in a URDF. Real robot descriptions nest
/// about 6 levels (`robot/link/visual/geometry/mesh`); Gazebo extensions a few more.
pub const MAX_XML_DEPTH: usize = 256;

/// Checks that no element of `text` nests deeper than `max_depth`. The error
/// gives the line of the first element beyond the bound.
pub fn check_depth(text: &str, max_depth: usize) -> Result<(), String> {
    let b = text.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    while let Some(off) = memchr(b'<', &b[i..]) {
        let start = i + off;
        let rest = &b[start..];
        i = if rest.starts_with(b"<!--") {
            skip_past(b, start + 4, b"-->")
        } else if rest.starts_with(b"<![CDATA[") {
            skip_past(b, start + 9, b"]]>")
        } else if rest.starts_with(b"<?") {
            skip_past(b, start + 2, b"?>")
        } else if rest.starts_with(b"<!") {
            skip_declaration(b, start + 2)
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            skip_tag(b, start + 2).0
        } else {
            let (end, empty) = skip_tag(b, start + 1);
            if !empty {
                depth += 1;
                if depth > max_depth {
                    let line = b[..start].iter().filter(|&&c| c == b'\n').count() + 1;
                    return Err(format!(
                        "elements nest more than {max_depth} levels deep (line {line}); not a robot description"
                    ));
                }
            }
            end
        };
    }
    Ok(())
}

fn memchr(needle: u8, hay: &[u8]) -> Option<usize> {
    hay.iter().position(|&c| c == needle)
}

/// Index just past the first `pat` at or after `from` (or the end of the text).
fn skip_past(b: &[u8], from: usize, pat: &[u8]) -> usize {
    b.get(from..)
        .and_then(|r| r.windows(pat.len()).position(|w| w == pat))
        .map_or(b.len(), |p| from + p + pat.len())
}

/// The first `found(i, byte)` over the bytes from `i` on that lie outside quoted
/// (`"…"` or `'…'`) attribute values, or `None` at the end of the text.
fn first_unquoted<T>(b: &[u8], i: usize, mut found: impl FnMut(usize, u8) -> Option<T>) -> Option<T> {
    let mut quote = None;
    for (i, &c) in b.iter().enumerate().skip(i) {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if c == b'"' || c == b'\'' => quote = Some(c),
            None => {
                if let Some(t) = found(i, c) {
                    return Some(t);
                }
            }
        }
    }
    None
}

/// Skips a tag's attributes to just past its `>`; also says whether it was `/>`.
fn skip_tag(b: &[u8], i: usize) -> (usize, bool) {
    first_unquoted(b, i, |i, c| (c == b'>').then(|| (i + 1, i > 0 && b[i - 1] == b'/'))).unwrap_or((b.len(), false))
}

/// Skips `<!DOCTYPE …>` (with an internal `[…]` subset) or another `<!…>` declaration.
fn skip_declaration(b: &[u8], i: usize) -> usize {
    let mut brackets = 0usize;
    let end = first_unquoted(b, i, |i, c| {
        match c {
            b'[' => brackets += 1,
            b']' => brackets = brackets.saturating_sub(1),
            b'>' if brackets == 0 => return Some(i + 1),
            _ => {}
        }
        None
    });
    end.unwrap_or(b.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nested(levels: usize) -> String {
        let mut s = String::from("<robot name=\"r\">");
        s.push_str(&"<a>".repeat(levels));
        s.push_str(&"</a>".repeat(levels));
        s.push_str("</robot>");
        s
    }

    #[test]
    fn depth_counts_start_tags_only() {
        // robot + 3 × a = 4 levels.
        assert!(check_depth(&nested(3), 4).is_ok());
        assert!(check_depth(&nested(4), 4).unwrap_err().contains("more than 4 levels"));
    }

    #[test]
    fn empty_elements_comments_and_quotes_do_not_nest() {
        let text = "<?xml version=\"1.0\"?><!-- <a><a><a> --><!DOCTYPE r [<!ENTITY x \"<a>\">]>\
                    <robot name='a>b'><link name=\"l\"/><link name=\"m\"/><![CDATA[<a><a>]]></robot>";
        assert!(check_depth(text, 1).is_ok());
        assert!(check_depth("<a><b/></a>", 1).is_ok());
        assert!(check_depth("<a><b></b></a>", 1).is_err());
    }

    #[test]
    fn siblings_do_not_add_up() {
        let text = format!("<robot>{}</robot>", "<link><visual/></link>".repeat(1000));
        assert!(check_depth(&text, 2).is_ok());
    }

    #[test]
    fn the_error_names_the_line() {
        let text = "<a>\n<b>\n<c>";
        assert!(check_depth(text, 2).unwrap_err().contains("line 3"));
    }
}
