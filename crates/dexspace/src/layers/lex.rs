//! The lexer of the architecture check: identifiers, `::`, punctuation and string
//! contents (for `#[path]`), with comments, character literals and lifetimes
//! dropped, each token with its line.

#[derive(Debug, Clone, PartialEq)]
pub(super) enum Tok {
    Ident(String),
    Str(String),
    PathSep,
    Punct(char),
}

#[derive(Debug, Clone)]
pub(super) struct Token {
    pub(super) tok: Tok,
    pub(super) line: usize,
}

/// Tokens of `text`: identifiers, `::`, punctuation and string contents (for `#[path]`).
pub(super) fn lex(text: &str) -> Vec<Token> {
    let c: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let (mut i, mut line) = (0, 1);
    while i < c.len() {
        let ch = c[i];
        let next = c.get(i + 1).copied();
        let push = |out: &mut Vec<Token>, tok: Tok, line: usize| out.push(Token { tok, line });
        if ch == '\n' {
            line += 1;
            i += 1;
        } else if ch.is_whitespace() {
            i += 1;
        } else if ch == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && next == Some('*') {
            i = block_comment(&c, i, &mut line);
        } else if ch == '"' {
            let start = line;
            let (s, j) = quoted(&c, i + 1, &mut line);
            push(&mut out, Tok::Str(s), start);
            i = j;
        } else if ch == '\'' {
            i = quote_or_lifetime(&c, i);
        } else if ch.is_alphabetic() || ch == '_' {
            let start = i;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            let word: String = c[start..i].iter().collect();
            let (tok, j) = after_word(&c, i, word, &mut line);
            if let Some(tok) = tok {
                push(&mut out, tok, line);
            }
            i = j;
        } else if ch.is_ascii_digit() {
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
        } else if ch == ':' && next == Some(':') {
            push(&mut out, Tok::PathSep, line);
            i += 2;
        } else {
            push(&mut out, Tok::Punct(ch), line);
            i += 1;
        }
    }
    out
}

/// A word just read ends at `i`: a raw or byte string or char (`r"…"`, `r#"…"#`,
/// `b"…"`, `b'…'`), a raw identifier (`r#type`), or an identifier.
fn after_word(c: &[char], i: usize, word: String, line: &mut usize) -> (Option<Tok>, usize) {
    let hashes = c[i..].iter().take_while(|&&h| h == '#').count();
    let raw = matches!(word.as_str(), "r" | "br" | "cr");
    if raw && c.get(i + hashes) == Some(&'"') {
        return raw_string(c, i + hashes + 1, hashes, line);
    }
    if word == "r" && hashes == 1 && c.get(i + 1).is_some_and(|ch| ch.is_alphabetic() || *ch == '_') {
        let mut j = i + 1;
        while j < c.len() && (c[j].is_alphanumeric() || c[j] == '_') {
            j += 1;
        }
        return (Some(Tok::Ident(c[i + 1..j].iter().collect())), j);
    }
    if matches!(word.as_str(), "b" | "c") && c.get(i) == Some(&'"') {
        let (s, j) = quoted(c, i + 1, line);
        return (Some(Tok::Str(s)), j);
    }
    if word == "b" && c.get(i) == Some(&'\'') {
        return (None, quote_or_lifetime(c, i));
    }
    (Some(Tok::Ident(word)), i)
}

/// Skips a (nested) block comment starting at `i`; returns the index after it.
fn block_comment(c: &[char], mut i: usize, line: &mut usize) -> usize {
    let mut depth = 0;
    while i < c.len() {
        if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            depth += 1;
            i += 2;
        } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
            depth -= 1;
            i += 2;
            if depth == 0 {
                return i;
            }
        } else {
            *line += usize::from(c[i] == '\n');
            i += 1;
        }
    }
    i
}

/// A string's content from just after its opening quote; returns it and the index
/// after the closing quote.
fn quoted(c: &[char], mut i: usize, line: &mut usize) -> (String, usize) {
    let mut s = String::new();
    while i < c.len() && c[i] != '"' {
        if c[i] == '\\' {
            i += 1;
        }
        if let Some(&ch) = c.get(i) {
            *line += usize::from(ch == '\n');
            s.push(ch);
        }
        i += 1;
    }
    (s, i + 1)
}

/// A raw string's content from just after its opening quote, closed by `"` and `hashes` `#`s.
fn raw_string(c: &[char], mut i: usize, hashes: usize, line: &mut usize) -> (Option<Tok>, usize) {
    let start = i;
    while i < c.len() {
        if c[i] == '"' && c[i + 1..].iter().take(hashes).filter(|&&h| h == '#').count() == hashes {
            return (Some(Tok::Str(c[start..i].iter().collect())), i + 1 + hashes);
        }
        *line += usize::from(c[i] == '\n');
        i += 1;
    }
    (None, i)
}

/// Skips a character literal (`'a'`, `'\n'`, `'\u{..}'`) or a lifetime at `i`.
fn quote_or_lifetime(c: &[char], i: usize) -> usize {
    if c.get(i + 1) == Some(&'\\') {
        let mut j = i + 3;
        while j < c.len() && c[j] != '\'' {
            j += 1;
        }
        return j + 1;
    }
    if c.get(i + 2) == Some(&'\'') {
        return i + 3;
    }
    let mut j = i + 1;
    while j < c.len() && (c[j].is_alphanumeric() || c[j] == '_') {
        j += 1;
    }
    j
}

/// The identifier at `i`, if the token there is one.
pub(super) fn ident(t: &[Token], i: usize) -> Option<&str> {
    match t.get(i).map(|k| &k.tok) {
        Some(Tok::Ident(s)) => Some(s),
        _ => None,
    }
}

/// Whether the token at `i` is `tok`.
pub(super) fn is(t: &[Token], i: usize, tok: &Tok) -> bool {
    t.get(i).map(|k| &k.tok) == Some(tok)
}
