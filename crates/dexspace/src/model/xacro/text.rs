//! The two small grammars of xacro text: the pieces of an attribute or text
//! (`${expr}`, `$(command args)`, `$${` escapes, plain text), and a macro's
//! `params="a b:=1 c:=^|2 *block **blocks"` list.

/// A piece of a text to evaluate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Segment<'a> {
    /// Literal text (an escape `$${` already turned into `${`).
    Text(&'a str),
    /// The inside of `${…}`.
    Expr(&'a str),
    /// The inside of `$(…)`.
    Ext(&'a str),
}

/// Splits `text` as xacro's lexer does: `$$…{` / `$$…(` lose one `$` and stay
/// text; `${…}` runs to the first `}` and `$(…)` to the first `)` (no nesting);
/// other `$` signs are text. A `${` or `$(` that never closes is an error
/// (returned: the rest of the text from it).
pub(crate) fn segments(text: &str) -> Result<Vec<Segment<'_>>, &str> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i] != b'$' {
            let end = b[i..].iter().position(|&c| c == b'$').map_or(b.len(), |p| i + p);
            out.push(Segment::Text(&text[i..end]));
            i = end;
            continue;
        }
        let dollars = b[i..].iter().take_while(|&&c| c == b'$').count();
        let after = i + dollars;
        match b.get(after) {
            Some(b'{') | Some(b'(') if dollars >= 2 => {
                // `$${` → `${`: one `$` dropped, the rest (with the brace) is text.
                out.push(Segment::Text(&text[i + 1..after + 1]));
                i = after + 1;
            }
            Some(&open @ (b'{' | b'(')) => {
                let close = if open == b'{' { b'}' } else { b')' };
                let Some(len) = b[after + 1..].iter().position(|&c| c == close) else {
                    return Err(&text[i..]);
                };
                let inner = &text[after + 1..after + 1 + len];
                out.push(if open == b'{' {
                    Segment::Expr(inner)
                } else {
                    Segment::Ext(inner)
                });
                i = after + 2 + len;
            }
            _ => {
                // `$` signs followed by ordinary text (or the end): all text.
                let end = b[after..]
                    .iter()
                    .position(|&c| matches!(c, b'$' | b'{' | b'('))
                    .map_or(b.len(), |p| after + p);
                out.push(Segment::Text(&text[i..end]));
                i = end;
            }
        }
    }
    Ok(out)
}

/// One parameter of a macro.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Param {
    /// The name, with its `*` / `**` for block parameters.
    pub name: String,
    /// `^` or `^|`: take the caller's property of the same name when there is one.
    pub forward: bool,
    /// The default's text, unevaluated (quotes kept).
    pub default: Option<String>,
}

/// Parses a `params` attribute as xacro does: `NAME`, `NAME:=DEFAULT`
/// (or `=`), `NAME:=^`, `NAME:=^|DEFAULT`; a default is `${…}`, `$(…)` or a run
/// of quoted strings and non-blank characters. An empty default (`a:=`) is none.
pub(crate) fn parse_params(spec: &str) -> Vec<Param> {
    let mut params = Vec::new();
    let mut rest = spec;
    while !rest.trim().is_empty() {
        let s = rest.trim_start();
        match parse_with_default(s) {
            Some((param, tail)) => {
                params.push(param);
                rest = tail;
            }
            None => {
                let (name, tail) = s.split_once(char::is_whitespace).unwrap_or((s, ""));
                params.push(Param {
                    name: name.to_string(),
                    forward: false,
                    default: None,
                });
                rest = tail;
            }
        }
    }
    params
}

/// `NAME:=…` at the start of `s` (no leading blanks), with the text after it.
fn parse_with_default(s: &str) -> Option<(Param, &str)> {
    let name_end = s.find(|c: char| c.is_whitespace() || c == ':' || c == '=')?;
    if name_end == 0 {
        return None;
    }
    let name = &s[..name_end];
    let after_name = s[name_end..].trim_start();
    let after_eq = after_name
        .strip_prefix(":=")
        .or_else(|| after_name.strip_prefix('='))?
        .trim_start();
    let (forward, value) = match after_eq.strip_prefix("^|") {
        Some(v) => (true, v),
        None => match after_eq.strip_prefix('^') {
            Some(v) => (true, v),
            None => (false, after_eq),
        },
    };
    let len = default_len(value)?;
    let (default, tail) = value.split_at(len);
    Some((
        Param {
            name: name.to_string(),
            forward,
            default: (!default.is_empty()).then(|| default.to_string()),
        },
        tail,
    ))
}

/// Length of the default at the start of `v`, which must end at a blank or the end.
fn default_len(v: &str) -> Option<usize> {
    let ends_ok = |n: usize| v[n..].is_empty() || v[n..].starts_with(char::is_whitespace);
    for (open, close) in [("${", '}'), ("$(", ')')] {
        if v.starts_with(open)
            && let Some(p) = v.find(close)
            && ends_ok(p + 1)
        {
            return Some(p + 1);
        }
    }
    // A run of quoted strings and non-blank, non-quote characters.
    let b = v.as_bytes();
    let mut i = 0;
    while i < b.len() && !b[i].is_ascii_whitespace() {
        if b[i] == b'\'' || b[i] == b'"' {
            let close = b[i + 1..].iter().position(|&c| c == b[i])?;
            i += close + 2;
        } else {
            i += 1;
        }
    }
    ends_ok(i).then_some(i)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_as_xacros_lexer() {
        use Segment::*;
        assert_eq!(segments("a ${b} c").unwrap(), vec![Text("a "), Expr("b"), Text(" c")]);
        assert_eq!(segments("$(arg x)/y").unwrap(), vec![Ext("arg x"), Text("/y")]);
        assert_eq!(segments("$${x}").unwrap(), vec![Text("${"), Text("x}")]);
        assert_eq!(segments("$$$(x)").unwrap(), vec![Text("$$("), Text("x)")]);
        assert_eq!(
            segments("cost: 5$ and $x").unwrap(),
            vec![Text("cost: 5"), Text("$ and "), Text("$x")]
        );
        assert_eq!(segments("${a}${b}").unwrap(), vec![Expr("a"), Expr("b")]);
        assert_eq!(segments("x ${a").unwrap_err(), "${a");
        assert_eq!(segments("$(find").unwrap_err(), "$(find");
    }

    #[test]
    fn params_with_defaults_forwards_and_blocks() {
        let p = parse_params("prefix  a:=1 b=2 c:=^ d:=^|3 xyz:='0 0 0' e:=${x + 1} *origin **rest f:=");
        let view: Vec<(&str, bool, Option<&str>)> = p
            .iter()
            .map(|p| (p.name.as_str(), p.forward, p.default.as_deref()))
            .collect();
        assert_eq!(
            view,
            vec![
                ("prefix", false, None),
                ("a", false, Some("1")),
                ("b", false, Some("2")),
                ("c", true, None),
                ("d", true, Some("3")),
                ("xyz", false, Some("'0 0 0'")),
                ("e", false, Some("${x + 1}")),
                ("*origin", false, None),
                ("**rest", false, None),
                ("f", false, None),
            ]
        );
        assert!(parse_params("  \n ").is_empty());
    }
}
