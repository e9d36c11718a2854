//! The values of xacro expressions, with Python's semantics: the types xacro's
//! evaluator (Python's `eval`) produces for robot descriptions, their `str()`
//! text, truthiness, and the literal rules xacro applies to property values.

use std::fmt::Write as _;

/// A value of a `${…}` expression or a property.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// Python's `None`.
    None,
    /// `True` / `False`.
    Bool(bool),
    /// A Python `int` (checked: beyond 64 bits is an error rather than a big integer).
    Int(i64),
    /// A Python `float`.
    Float(f64),
    /// A Python `str`.
    Str(String),
    /// A Python `list`.
    List(Vec<Value>),
    /// A Python `tuple`.
    Tuple(Vec<Value>),
}

impl Value {
    /// Python's type name, for messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::None => "NoneType",
            Value::Bool(_) => "bool",
            Value::Int(_) => "int",
            Value::Float(_) => "float",
            Value::Str(_) => "str",
            Value::List(_) => "list",
            Value::Tuple(_) => "tuple",
        }
    }

    /// Python's truthiness (`bool(value)`).
    pub fn truthy(&self) -> bool {
        match self {
            Value::None => false,
            Value::Bool(b) => *b,
            Value::Int(i) => *i != 0,
            Value::Float(f) => *f != 0.0,
            Value::Str(s) => !s.is_empty(),
            Value::List(v) | Value::Tuple(v) => !v.is_empty(),
        }
    }

    /// The number, for arithmetic: bools count as ints, as in Python.
    pub fn number(&self) -> Option<Number> {
        match self {
            Value::Bool(b) => Some(Number::Int(i64::from(*b))),
            Value::Int(i) => Some(Number::Int(*i)),
            Value::Float(f) => Some(Number::Float(*f)),
            _ => None,
        }
    }

    /// Python's `str(value)`: what xacro writes into attributes and text.
    pub fn to_text(&self) -> String {
        match self {
            Value::Str(s) => s.clone(),
            other => other.repr(),
        }
    }

    /// Python's `repr(value)` (strings quoted, as inside lists).
    pub fn repr(&self) -> String {
        match self {
            Value::None => "None".into(),
            Value::Bool(true) => "True".into(),
            Value::Bool(false) => "False".into(),
            Value::Int(i) => i.to_string(),
            Value::Float(f) => float_repr(*f),
            Value::Str(s) => str_repr(s),
            Value::List(v) => format!("[{}]", join_repr(v)),
            Value::Tuple(v) if v.len() == 1 => format!("({},)", v[0].repr()),
            Value::Tuple(v) => format!("({})", join_repr(v)),
        }
    }
}

fn join_repr(v: &[Value]) -> String {
    v.iter().map(Value::repr).collect::<Vec<_>>().join(", ")
}

fn str_repr(s: &str) -> String {
    let quote = if s.contains('\'') && !s.contains('"') {
        '"'
    } else {
        '\''
    };
    let mut out = String::with_capacity(s.len() + 2);
    out.push(quote);
    for c in s.chars() {
        match c {
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if c == quote => {
                out.push('\\');
                out.push(c);
            }
            c if (c as u32) < 0x20 || c as u32 == 0x7f => {
                let _ = write!(out, "\\x{:02x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push(quote);
    out
}

/// A number taken out of a [`Value`] for arithmetic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Number {
    /// An int (or a bool).
    Int(i64),
    /// A float.
    Float(f64),
}

impl Number {
    /// As a float (Python's `float(x)`).
    pub fn as_f64(self) -> f64 {
        match self {
            Number::Int(i) => i as f64,
            Number::Float(f) => f,
        }
    }

    /// Back into a value.
    pub fn value(self) -> Value {
        match self {
            Number::Int(i) => Value::Int(i),
            Number::Float(f) => Value::Float(f),
        }
    }
}

/// Python's `repr(float)`: the shortest text that reads back as the same float,
/// in positional notation for decimal exponents -4 … 15 and in scientific
/// notation (`1e-05`, `1e+16`) outside them.
pub fn float_repr(f: f64) -> String {
    if f.is_nan() {
        return "nan".into();
    }
    if f.is_infinite() {
        return if f > 0.0 { "inf".into() } else { "-inf".into() };
    }
    // `{:e}` is the shortest round-trip digits: `-1.2345e-7`.
    let sci = format!("{f:e}");
    let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let (sign, mantissa) = match mantissa.strip_prefix('-') {
        Some(m) => ("-", m),
        None => ("", mantissa),
    };
    let digits: String = mantissa.chars().filter(|c| *c != '.').collect();
    if (-4..16).contains(&exp) {
        let mut out = String::from(sign);
        if exp < 0 {
            out.push_str("0.");
            out.push_str(&"0".repeat((-exp - 1) as usize));
            out.push_str(&digits);
        } else {
            let int_len = exp as usize + 1;
            if digits.len() <= int_len {
                out.push_str(&digits);
                out.push_str(&"0".repeat(int_len - digits.len()));
                out.push_str(".0");
            } else {
                out.push_str(&digits[..int_len]);
                out.push('.');
                out.push_str(&digits[int_len..]);
            }
        }
        out
    } else {
        let rest = &digits[1..];
        let dot = if rest.is_empty() {
            String::new()
        } else {
            format!(".{rest}")
        };
        let esign = if exp < 0 { '-' } else { '+' };
        format!("{sign}{}{dot}e{esign}{:02}", &digits[..1], exp.abs())
    }
}

/// Python's `int(text)` for a string: optional whitespace and sign, decimal digits.
/// `None` when Python would raise (or the value does not fit 64 bits).
pub fn parse_py_int(text: &str) -> Option<i64> {
    let t = text.trim();
    let digits = t.strip_prefix(['+', '-']).unwrap_or(t);
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    t.parse().ok()
}

/// Python's `float(text)` for a string: optional whitespace, a decimal number,
/// or `inf` / `infinity` / `nan` in any case, with an optional sign.
pub fn parse_py_float(text: &str) -> Option<f64> {
    let t = text.trim();
    let body = t.strip_prefix(['+', '-']).unwrap_or(t);
    let lower = body.to_ascii_lowercase();
    if matches!(lower.as_str(), "inf" | "infinity" | "nan") {
        return t.to_ascii_lowercase().parse().ok();
    }
    // Rust accepts a few spellings Python does not (e.g. `1.e5` is fine in both);
    // restrict to digits, one dot, one exponent.
    let mut seen_digit = false;
    for (i, c) in body.char_indices() {
        match c {
            '0'..='9' => seen_digit = true,
            '.' => {}
            'e' | 'E' if seen_digit && i > 0 => {}
            '+' | '-' if i > 0 && matches!(body.as_bytes()[i - 1], b'e' | b'E') => {}
            _ => return None,
        }
    }
    if !seen_digit {
        return None;
    }
    t.parse().ok()
}

/// xacro's `get_boolean_value`: `true`/`True`/`false`/`False`, or a number
/// (non-zero is true) for strings; Python truthiness otherwise. `None` when a
/// string is none of these.
pub fn boolean_value(v: &Value) -> Option<bool> {
    match v {
        Value::Str(s) => match s.as_str() {
            "true" | "True" => Some(true),
            "false" | "False" => Some(false),
            other => parse_py_float(other).map(|f| f != 0.0),
        },
        other => Some(other.truthy()),
    }
}

/// xacro's `_eval_literal`: what a property or macro argument's text becomes.
/// A `'quoted'` text loses its quotes; a text with `_` stays text; otherwise an
/// int, a float or a boolean literal is taken as that value; anything else stays text.
pub fn eval_literal(v: Value) -> Value {
    let Value::Str(s) = v else { return v };
    if s.len() >= 2 && s.starts_with('\'') && s.ends_with('\'') {
        return Value::Str(s[1..s.len() - 1].to_string());
    }
    if s.contains('_') {
        return Value::Str(s);
    }
    if let Some(i) = parse_py_int(&s) {
        return Value::Int(i);
    }
    if let Some(f) = parse_py_float(&s) {
        return Value::Float(f);
    }
    match s.as_str() {
        "true" | "True" => Value::Bool(true),
        "false" | "False" => Value::Bool(false),
        _ => Value::Str(s),
    }
}

/// The `auto` conversion of `$(eval …)` for an argument's text: a number (a float
/// when it has a `.`), a boolean, else the text.
pub fn convert_auto(text: &str) -> Value {
    if text.contains('.') {
        if let Some(f) = parse_py_float(text) {
            return Value::Float(f);
        }
    } else if let Some(i) = parse_py_int(text) {
        return Value::Int(i);
    }
    match text.to_ascii_lowercase().as_str() {
        "true" => Value::Bool(true),
        "false" => Value::Bool(false),
        _ => Value::Str(text.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_print_as_python_does() {
        // Expected texts are Python 3's repr() of the same floats.
        let cases = [
            (1.0, "1.0"),
            (0.5, "0.5"),
            (-2.0, "-2.0"),
            (0.1 + 0.2, "0.30000000000000004"),
            (std::f64::consts::PI / 2.0, "1.5707963267948966"),
            (1e-5, "1e-05"),
            (0.0001, "0.0001"),
            (1.5e-7, "1.5e-07"),
            (1e16, "1e+16"),
            (123456789012345.0, "123456789012345.0"),
            (1.2345678901234567e16, "1.2345678901234568e+16"),
            (-0.0, "-0.0"),
            (f64::INFINITY, "inf"),
            (f64::NAN, "nan"),
            (100.0, "100.0"),
        ];
        for (f, text) in cases {
            assert_eq!(float_repr(f), text, "{f:e}");
        }
    }

    #[test]
    fn literals_follow_xacros_rules() {
        let lit = |s: &str| eval_literal(Value::Str(s.into()));
        assert_eq!(lit("1"), Value::Int(1));
        assert_eq!(lit(" 7 "), Value::Int(7));
        assert_eq!(lit("0.00"), Value::Float(0.0));
        assert_eq!(lit("1e3"), Value::Float(1000.0));
        assert_eq!(lit("true"), Value::Bool(true));
        assert_eq!(lit("False"), Value::Bool(false));
        assert_eq!(lit("'0 0 0'"), Value::Str("0 0 0".into()));
        assert_eq!(lit("1_000"), Value::Str("1_000".into()));
        assert_eq!(lit("0 0 1"), Value::Str("0 0 1".into()));
        assert_eq!(lit("0x10"), Value::Str("0x10".into()));
    }

    #[test]
    fn booleans_of_conditions() {
        assert_eq!(boolean_value(&Value::Str("1".into())), Some(true));
        assert_eq!(boolean_value(&Value::Str("0.0".into())), Some(false));
        assert_eq!(boolean_value(&Value::Str("yes".into())), None);
        assert_eq!(boolean_value(&Value::Str(String::new())), None);
        assert_eq!(boolean_value(&Value::Int(2)), Some(true));
    }
}
