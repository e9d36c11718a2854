//! The Python expression subset of `${…}`: literals (ints, floats, strings,
//! `True`/`False`/`None`, lists, tuples), names, `ns.name`, calls, indexing,
//! `+ - * / // % **`, unary `- + not`, comparisons (chained, `in`, `is`),
//! `and`/`or` and `a if c else b`, with Python's precedence. Parsed into an
//! [`Expr`] tree that [`super::eval`] evaluates.

use super::value::Value;

/// Deepest nesting of an expression (parentheses, operators) accepted.
pub const MAX_EXPR_DEPTH: usize = 100;

/// A parsed expression.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Expr {
    Lit(Value),
    Name(String),
    Attr(Box<Expr>, String),
    Call(Box<Expr>, Vec<Expr>),
    Index(Box<Expr>, Box<Expr>),
    List(Vec<Expr>),
    Tuple(Vec<Expr>),
    Neg(Box<Expr>),
    Pos(Box<Expr>),
    Not(Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    Compare(Box<Expr>, Vec<(CmpOp, Expr)>),
    And(Box<Expr>, Box<Expr>),
    Or(Box<Expr>, Box<Expr>),
    IfElse(Box<Expr>, Box<Expr>, Box<Expr>),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    FloorDiv,
    Mod,
    Pow,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum CmpOp {
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    In,
    NotIn,
    Is,
    IsNot,
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(Value),
    Str(String),
    Name(String),
    Op(&'static str),
}

const OPS: [&str; 24] = [
    "**", "//", "==", "!=", "<=", ">=", "<<", ">>", "<", ">", "+", "-", "*", "/", "%", "(", ")", "[", "]", ",", ".",
    "|", "&", "^",
];
const UNSUPPORTED_OPS: [&str; 5] = ["<<", ">>", "|", "&", "^"];

fn tokenize(src: &str) -> Result<Vec<Tok>, String> {
    let b = src.as_bytes();
    let mut toks = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || (c == b'.' && b.get(i + 1).is_some_and(u8::is_ascii_digit)) {
            let (tok, len) = number(&src[i..])?;
            toks.push(tok);
            i += len;
        } else if c == b'\'' || c == b'"' {
            let (s, len) = string(&src[i..])?;
            toks.push(Tok::Str(s));
            i += len;
        } else if src[i..].starts_with(|ch: char| ch.is_alphabetic() || ch == '_') {
            let len = src[i..]
                .find(|ch: char| !(ch.is_alphanumeric() || ch == '_'))
                .unwrap_or(src.len() - i);
            let word = &src[i..i + len];
            // A string prefix (r'…', f'…', b'…') is not supported.
            if matches!(b.get(i + len), Some(b'\'' | b'"')) {
                return Err(format!("string prefix `{word}` is not supported"));
            }
            toks.push(Tok::Name(word.to_string()));
            i += len;
        } else if let Some(op) = OPS.iter().find(|op| src[i..].starts_with(**op)) {
            if UNSUPPORTED_OPS.contains(op) {
                return Err(format!("operator `{op}` is not supported"));
            }
            toks.push(Tok::Op(op));
            i += op.len();
        } else {
            let ch = src[i..].chars().next().unwrap_or('?');
            return Err(format!("unexpected character `{ch}`"));
        }
    }
    Ok(toks)
}

/// A numeric literal at the start of `s`: Python's ints (decimal, `0x`, `0o`,
/// `0b`, `_` separators) and floats.
fn number(s: &str) -> Result<(Tok, usize), String> {
    let b = s.as_bytes();
    let lower = s.get(..2).map(str::to_ascii_lowercase);
    if let Some(radix) = match lower.as_deref() {
        Some("0x") => Some(16),
        Some("0o") => Some(8),
        Some("0b") => Some(2),
        _ => None,
    } {
        let len = 2 + s[2..]
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(s.len() - 2);
        let digits: String = s[2..len].chars().filter(|c| *c != '_').collect();
        let v = i64::from_str_radix(&digits, radix).map_err(|_| format!("bad number `{}`", &s[..len]))?;
        return Ok((Tok::Num(Value::Int(v)), len));
    }
    let mut i = 0;
    let digits = |i: &mut usize| {
        while *i < b.len() && (b[*i].is_ascii_digit() || b[*i] == b'_') {
            *i += 1;
        }
    };
    digits(&mut i);
    let mut is_float = false;
    if i < b.len() && b[i] == b'.' {
        is_float = true;
        i += 1;
        digits(&mut i);
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        if j < b.len() && b[j].is_ascii_digit() {
            is_float = true;
            i = j;
            digits(&mut i);
        }
    }
    let text: String = s[..i].chars().filter(|c| *c != '_').collect();
    if b.get(i).is_some_and(|c| c.is_ascii_alphabetic() || *c == b'_') {
        return Err(format!("bad number `{}`", &s[..=i]));
    }
    if is_float {
        let v: f64 = text.parse().map_err(|_| format!("bad number `{}`", &s[..i]))?;
        return Ok((Tok::Num(Value::Float(v)), i));
    }
    if text.len() > 1 && text.starts_with('0') && text.bytes().any(|c| c != b'0') {
        return Err(format!("leading zeros in `{}` are not allowed (as in Python)", &s[..i]));
    }
    match text.parse::<i64>() {
        Ok(v) => Ok((Tok::Num(Value::Int(v)), i)),
        Err(_) => Err(format!("integer `{}` does not fit 64 bits", &s[..i])),
    }
}

/// A quoted string at the start of `s` with Python's escapes.
fn string(s: &str) -> Result<(String, usize), String> {
    let quote = s.as_bytes()[0] as char;
    if s[1..].starts_with(&format!("{quote}{quote}")) {
        return Err("triple-quoted strings are not supported".into());
    }
    let mut out = String::new();
    let mut chars = s.char_indices().skip(1);
    while let Some((i, c)) = chars.next() {
        match c {
            c if c == quote => return Ok((out, i + 1)),
            '\\' => {
                let Some((_, e)) = chars.next() else { break };
                match e {
                    'n' => out.push('\n'),
                    't' => out.push('\t'),
                    'r' => out.push('\r'),
                    '0' => out.push('\0'),
                    '\\' | '\'' | '"' => out.push(e),
                    'x' => {
                        let hex: String = chars.by_ref().take(2).map(|(_, c)| c).collect();
                        let v = u32::from_str_radix(&hex, 16).map_err(|_| format!("bad escape `\\x{hex}`"))?;
                        out.push(char::from_u32(v).unwrap_or('\u{fffd}'));
                    }
                    '\n' => {}
                    other => {
                        out.push('\\');
                        out.push(other);
                    }
                }
            }
            c => out.push(c),
        }
    }
    Err("string literal does not close".into())
}

/// Parses an expression (the inside of `${…}`).
pub(crate) fn parse(src: &str) -> Result<Expr, String> {
    let toks = tokenize(src)?;
    if toks.is_empty() {
        return Err("empty expression".into());
    }
    let mut p = Parser { toks, pos: 0, depth: 0 };
    let e = p.ternary()?;
    match p.toks.get(p.pos) {
        None => Ok(e),
        Some(t) => Err(format!("unexpected {}", describe(t))),
    }
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Num(v) => format!("number `{}`", v.repr()),
        Tok::Str(s) => format!("string {}", Value::Str(s.clone()).repr()),
        Tok::Name(n) => format!("`{n}`"),
        Tok::Op(o) => format!("`{o}`"),
    }
}

struct Parser {
    toks: Vec<Tok>,
    pos: usize,
    depth: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos)
    }

    fn is_op(&self, op: &str) -> bool {
        matches!(self.peek(), Some(Tok::Op(o)) if *o == op)
    }

    fn is_word(&self, w: &str) -> bool {
        matches!(self.peek(), Some(Tok::Name(n)) if n == w)
    }

    fn eat_op(&mut self, op: &str) -> bool {
        let hit = self.is_op(op);
        self.pos += usize::from(hit);
        hit
    }

    fn eat_word(&mut self, w: &str) -> bool {
        let hit = self.is_word(w);
        self.pos += usize::from(hit);
        hit
    }

    fn expect_op(&mut self, op: &str) -> Result<(), String> {
        if self.eat_op(op) {
            return Ok(());
        }
        Err(match self.peek() {
            Some(t) => format!("expected `{op}`, found {}", describe(t)),
            None => format!("expected `{op}` at the end"),
        })
    }

    fn enter(&mut self) -> Result<(), String> {
        self.depth += 1;
        if self.depth > MAX_EXPR_DEPTH {
            return Err(format!("nested more than {MAX_EXPR_DEPTH} levels deep"));
        }
        Ok(())
    }

    fn ternary(&mut self) -> Result<Expr, String> {
        self.enter()?;
        if self.is_word("lambda") {
            return Err("`lambda` is not supported".into());
        }
        let then = self.or()?;
        let e = if self.eat_word("if") {
            let cond = self.or()?;
            if !self.eat_word("else") {
                return Err("`if` without `else`".into());
            }
            let other = self.ternary()?;
            Expr::IfElse(Box::new(cond), Box::new(then), Box::new(other))
        } else {
            then
        };
        if self.is_word("for") {
            return Err("comprehensions are not supported".into());
        }
        self.depth -= 1;
        Ok(e)
    }

    fn or(&mut self) -> Result<Expr, String> {
        let mut e = self.and()?;
        while self.eat_word("or") {
            e = Expr::Or(Box::new(e), Box::new(self.and()?));
        }
        Ok(e)
    }

    fn and(&mut self) -> Result<Expr, String> {
        let mut e = self.not()?;
        while self.eat_word("and") {
            e = Expr::And(Box::new(e), Box::new(self.not()?));
        }
        Ok(e)
    }

    fn not(&mut self) -> Result<Expr, String> {
        if self.eat_word("not") {
            self.enter()?;
            let e = Expr::Not(Box::new(self.not()?));
            self.depth -= 1;
            return Ok(e);
        }
        self.comparison()
    }

    fn cmp_op(&mut self) -> Option<CmpOp> {
        let op = match self.peek()? {
            Tok::Op("<") => CmpOp::Lt,
            Tok::Op("<=") => CmpOp::Le,
            Tok::Op(">") => CmpOp::Gt,
            Tok::Op(">=") => CmpOp::Ge,
            Tok::Op("==") => CmpOp::Eq,
            Tok::Op("!=") => CmpOp::Ne,
            Tok::Name(n) if n == "in" => CmpOp::In,
            Tok::Name(n) if n == "is" => {
                self.pos += 1;
                return Some(if self.eat_word("not") { CmpOp::IsNot } else { CmpOp::Is });
            }
            Tok::Name(n) if n == "not" && matches!(self.toks.get(self.pos + 1), Some(Tok::Name(m)) if m == "in") => {
                self.pos += 2;
                return Some(CmpOp::NotIn);
            }
            _ => return None,
        };
        self.pos += 1;
        Some(op)
    }

    fn comparison(&mut self) -> Result<Expr, String> {
        let first = self.arith()?;
        let mut rest = Vec::new();
        while let Some(op) = self.cmp_op() {
            rest.push((op, self.arith()?));
        }
        Ok(if rest.is_empty() {
            first
        } else {
            Expr::Compare(Box::new(first), rest)
        })
    }

    fn arith(&mut self) -> Result<Expr, String> {
        let mut e = self.term()?;
        loop {
            let op = if self.eat_op("+") {
                BinOp::Add
            } else if self.eat_op("-") {
                BinOp::Sub
            } else {
                return Ok(e);
            };
            e = Expr::Binary(op, Box::new(e), Box::new(self.term()?));
        }
    }

    fn term(&mut self) -> Result<Expr, String> {
        let mut e = self.factor()?;
        loop {
            let op = if self.eat_op("*") {
                BinOp::Mul
            } else if self.eat_op("/") {
                BinOp::Div
            } else if self.eat_op("//") {
                BinOp::FloorDiv
            } else if self.eat_op("%") {
                BinOp::Mod
            } else {
                return Ok(e);
            };
            e = Expr::Binary(op, Box::new(e), Box::new(self.factor()?));
        }
    }

    fn factor(&mut self) -> Result<Expr, String> {
        let wrap: Option<fn(Box<Expr>) -> Expr> = if self.eat_op("-") {
            Some(Expr::Neg)
        } else if self.eat_op("+") {
            Some(Expr::Pos)
        } else {
            None
        };
        match wrap {
            Some(w) => {
                self.enter()?;
                let e = w(Box::new(self.factor()?));
                self.depth -= 1;
                Ok(e)
            }
            None => self.power(),
        }
    }

    fn power(&mut self) -> Result<Expr, String> {
        let base = self.postfix()?;
        if self.eat_op("**") {
            // Right-associative, and binds tighter than a unary minus on its left.
            self.enter()?;
            let exp = self.factor()?;
            self.depth -= 1;
            return Ok(Expr::Binary(BinOp::Pow, Box::new(base), Box::new(exp)));
        }
        Ok(base)
    }

    fn postfix(&mut self) -> Result<Expr, String> {
        let mut e = self.atom()?;
        loop {
            if self.eat_op("(") {
                let args = self.items(")")?;
                e = Expr::Call(Box::new(e), args);
            } else if self.eat_op("[") {
                if self.is_op(":") {
                    return Err("slices are not supported".into());
                }
                let index = self.ternary()?;
                self.expect_op("]")?;
                e = Expr::Index(Box::new(e), Box::new(index));
            } else if self.eat_op(".") {
                match self.peek().cloned() {
                    Some(Tok::Name(n)) => {
                        self.pos += 1;
                        e = Expr::Attr(Box::new(e), n);
                    }
                    _ => return Err("expected a name after `.`".into()),
                }
            } else {
                return Ok(e);
            }
        }
    }

    /// Comma-separated expressions up to `close` (consumed); a trailing comma is allowed.
    fn items(&mut self, close: &str) -> Result<Vec<Expr>, String> {
        let mut items = Vec::new();
        while !self.eat_op(close) {
            items.push(self.ternary()?);
            if !self.eat_op(",") {
                self.expect_op(close)?;
                break;
            }
        }
        Ok(items)
    }

    fn atom(&mut self) -> Result<Expr, String> {
        let Some(tok) = self.peek().cloned() else {
            return Err("unexpected end of the expression".into());
        };
        self.pos += 1;
        match tok {
            Tok::Num(v) => Ok(Expr::Lit(v)),
            Tok::Str(mut s) => {
                // Adjacent literals concatenate, as in Python.
                while let Some(Tok::Str(next)) = self.peek().cloned() {
                    s.push_str(&next);
                    self.pos += 1;
                }
                Ok(Expr::Lit(Value::Str(s)))
            }
            Tok::Name(n) => match n.as_str() {
                "True" => Ok(Expr::Lit(Value::Bool(true))),
                "False" => Ok(Expr::Lit(Value::Bool(false))),
                "None" => Ok(Expr::Lit(Value::None)),
                "and" | "or" | "not" | "if" | "else" | "in" | "is" | "for" | "lambda" => {
                    Err(format!("unexpected `{n}`"))
                }
                _ => Ok(Expr::Name(n)),
            },
            Tok::Op("(") => {
                self.enter()?;
                if self.eat_op(")") {
                    self.depth -= 1;
                    return Ok(Expr::Tuple(Vec::new()));
                }
                let first = self.ternary()?;
                let e = if self.eat_op(",") {
                    let mut items = vec![first];
                    items.extend(self.items(")")?);
                    Expr::Tuple(items)
                } else {
                    self.expect_op(")")?;
                    first
                };
                self.depth -= 1;
                Ok(e)
            }
            Tok::Op("[") => {
                self.enter()?;
                let items = self.items("]")?;
                self.depth -= 1;
                Ok(Expr::List(items))
            }
            other => Err(format!("unexpected {}", describe(&other))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn precedence_as_python() {
        // -2**2 is -(2**2); 2**-1 is allowed; 2**3**2 is 2**(3**2).
        let neg = parse("-2**2").unwrap();
        assert!(matches!(neg, Expr::Neg(ref b) if matches!(**b, Expr::Binary(BinOp::Pow, _, _))));
        assert!(parse("2**-1").is_ok());
        let right = parse("2**3**2").unwrap();
        match right {
            Expr::Binary(BinOp::Pow, l, r) => {
                assert_eq!(*l, Expr::Lit(Value::Int(2)));
                assert!(matches!(*r, Expr::Binary(BinOp::Pow, _, _)));
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(parse("a if b else c").unwrap(), Expr::IfElse(..)));
        assert!(matches!(parse("1 < x <= 3").unwrap(), Expr::Compare(_, ref v) if v.len() == 2));
        assert!(matches!(parse("x not in y").unwrap(), Expr::Compare(_, ref v) if v[0].0 == CmpOp::NotIn));
    }

    #[test]
    fn literals() {
        assert_eq!(parse("0x1F").unwrap(), Expr::Lit(Value::Int(31)));
        assert_eq!(parse("1_000").unwrap(), Expr::Lit(Value::Int(1000)));
        assert_eq!(parse(".5").unwrap(), Expr::Lit(Value::Float(0.5)));
        assert_eq!(parse("1e3").unwrap(), Expr::Lit(Value::Float(1000.0)));
        assert_eq!(parse("'a' \"b\"").unwrap(), Expr::Lit(Value::Str("ab".into())));
        assert_eq!(parse("'it\\'s'").unwrap(), Expr::Lit(Value::Str("it's".into())));
        assert!(parse("007").is_err());
        assert!(parse("1 +").is_err());
        assert!(parse("(1").is_err());
        assert!(parse("a | b").unwrap_err().contains("not supported"));
        assert!(parse(&"(".repeat(500)).unwrap_err().contains("nested"));
        assert!(parse("a°").unwrap_err().contains("unexpected character `°`"));
        assert!(matches!(parse("länge").unwrap(), Expr::Name(n) if n == "länge"));
    }
}
