//! Python's operators on [`Value`]s, shared by the evaluator and the builtins: `+ - *
//! / // % **` with Python's int/float rules (checked 64-bit ints), sequence `+` and
//! `*` within [`MAX_VALUE_LEN`], `==` and ordering, `float()` and `int()`.

use super::XacroError;
use super::expr::BinOp;
use super::value::{Number, Value, parse_py_float, parse_py_int};
use std::cmp::Ordering;

/// Longest string or list an expression may build (bytes or items): a bound on
/// `'x' * 10**9` and on text that doubles through properties.
pub const MAX_VALUE_LEN: usize = 1 << 20;

/// Why an evaluation failed.
#[derive(Debug)]
pub(crate) enum EvalError {
    /// A name that is neither a property nor a function or constant.
    Unknown(String),
    /// A Python error (type, value, division by zero, …).
    Message(String),
    /// An error while evaluating a property the expression uses (already located).
    Nested(Box<XacroError>),
}

pub(crate) type R<T> = Result<T, EvalError>;

pub(crate) fn err<T>(m: impl Into<String>) -> R<T> {
    Err(EvalError::Message(m.into()))
}

pub(crate) fn overflow() -> EvalError {
    EvalError::Message("integer overflow (beyond 64 bits)".into())
}

fn type_error(op: &str, a: &Value, b: &Value) -> EvalError {
    EvalError::Message(format!(
        "unsupported operand types for {op}: '{}' and '{}'",
        a.type_name(),
        b.type_name()
    ))
}

fn check_len(len: usize) -> R<()> {
    if len > MAX_VALUE_LEN {
        return err(format!("result longer than {MAX_VALUE_LEN} (a bound of the expander)"));
    }
    Ok(())
}

pub(crate) fn binary(op: BinOp, a: &Value, b: &Value) -> R<Value> {
    let sym = match op {
        BinOp::Add => "+",
        BinOp::Sub => "-",
        BinOp::Mul => "*",
        BinOp::Div => "/",
        BinOp::FloorDiv => "//",
        BinOp::Mod => "%",
        BinOp::Pow => "**",
    };
    match (op, a, b) {
        (BinOp::Add, Value::Str(x), Value::Str(y)) => {
            check_len(x.len() + y.len())?;
            return Ok(Value::Str(format!("{x}{y}")));
        }
        (BinOp::Add, Value::List(x), Value::List(y)) => {
            check_len(x.len() + y.len())?;
            return Ok(Value::List(x.iter().chain(y).cloned().collect()));
        }
        (BinOp::Mul, Value::Str(_) | Value::List(_), _) | (BinOp::Mul, _, Value::Str(_) | Value::List(_)) => {
            return repeat(a, b);
        }
        (BinOp::Mod, Value::Str(_), _) => return err("%-formatting of strings is not supported"),
        _ => {}
    }
    let (Some(x), Some(y)) = (a.number(), b.number()) else {
        return Err(type_error(sym, a, b));
    };
    arithmetic(op, x, y).map(Number::value)
}

fn repeat(a: &Value, b: &Value) -> R<Value> {
    let (seq, n) = if matches!(a, Value::Str(_) | Value::List(_)) {
        (a, b)
    } else {
        (b, a)
    };
    let Some(Number::Int(n)) = n.number() else {
        return err(format!(
            "can't multiply sequence by non-int of type '{}'",
            n.type_name()
        ));
    };
    // An empty sequence stays empty however large `n` is (no loop over `n`).
    let n = if matches!(seq, Value::Str(s) if s.is_empty()) || matches!(seq, Value::List(v) if v.is_empty()) {
        0
    } else {
        n.max(0) as usize
    };
    match seq {
        Value::Str(s) => {
            check_len(s.len().saturating_mul(n))?;
            Ok(Value::Str(s.repeat(n)))
        }
        Value::List(v) => {
            check_len(v.len().saturating_mul(n))?;
            Ok(Value::List((0..n).flat_map(|_| v.iter().cloned()).collect()))
        }
        _ => Err(type_error("*", a, b)),
    }
}

fn arithmetic(op: BinOp, x: Number, y: Number) -> R<Number> {
    use Number::{Float, Int};
    let zero = || EvalError::Message("division by zero".into());
    if let (Int(a), Int(b)) = (x, y) {
        return match op {
            BinOp::Add => a.checked_add(b).map(Int).ok_or_else(overflow),
            BinOp::Sub => a.checked_sub(b).map(Int).ok_or_else(overflow),
            BinOp::Mul => a.checked_mul(b).map(Int).ok_or_else(overflow),
            BinOp::Div if b == 0 => Err(zero()),
            BinOp::Div => Ok(Float(a as f64 / b as f64)),
            BinOp::FloorDiv | BinOp::Mod if b == 0 => Err(zero()),
            BinOp::FloorDiv => {
                let q = a.checked_div(b).ok_or_else(overflow)?;
                Ok(Int(if (a % b != 0) && ((a < 0) != (b < 0)) { q - 1 } else { q }))
            }
            BinOp::Mod => {
                let r = a.checked_rem(b).ok_or_else(overflow)?;
                Ok(Int(if r != 0 && ((r < 0) != (b < 0)) { r + b } else { r }))
            }
            BinOp::Pow if b >= 0 => {
                let e = u32::try_from(b).map_err(|_| overflow())?;
                a.checked_pow(e).map(Int).ok_or_else(overflow)
            }
            BinOp::Pow => float_pow(a as f64, b as f64).map(Float),
        };
    }
    let (a, b) = (x.as_f64(), y.as_f64());
    Ok(Float(match op {
        BinOp::Add => a + b,
        BinOp::Sub => a - b,
        BinOp::Mul => a * b,
        BinOp::Div if b == 0.0 => return Err(zero()),
        BinOp::Div => a / b,
        BinOp::FloorDiv if b == 0.0 => return Err(zero()),
        BinOp::FloorDiv => (a / b).floor(),
        BinOp::Mod if b == 0.0 => return Err(zero()),
        BinOp::Mod => {
            let r = a % b;
            if r != 0.0 && ((r < 0.0) != (b < 0.0)) { r + b } else { r }
        }
        BinOp::Pow => float_pow(a, b)?,
    }))
}

/// Python's float `**`: errors where Python raises (zero to a negative power, a
/// negative base to a fractional power, overflow).
fn float_pow(a: f64, b: f64) -> R<f64> {
    if a == 0.0 && b < 0.0 {
        return err("0.0 cannot be raised to a negative power");
    }
    if a < 0.0 && b.fract() != 0.0 && b.is_finite() {
        return err("a negative number to a fractional power is complex");
    }
    let r = a.powf(b);
    if r.is_infinite() && a.is_finite() && b.is_finite() {
        return err("numerical result out of range");
    }
    Ok(r)
}

/// Python's `==` between values (numbers across int/float/bool).
pub(crate) fn equal(a: &Value, b: &Value) -> bool {
    match (a.number(), b.number()) {
        (Some(x), Some(y)) => match (x, y) {
            (Number::Int(i), Number::Int(j)) => i == j,
            _ => x.as_f64() == y.as_f64(),
        },
        _ => match (a, b) {
            (Value::Str(x), Value::Str(y)) => x == y,
            (Value::None, Value::None) => true,
            (Value::List(x), Value::List(y)) | (Value::Tuple(x), Value::Tuple(y)) => {
                x.len() == y.len() && x.iter().zip(y).all(|(p, q)| equal(p, q))
            }
            _ => false,
        },
    }
}

/// Python's ordering between values; `None` when Python raises a TypeError.
pub(crate) fn order(a: &Value, b: &Value) -> Option<Ordering> {
    match (a.number(), b.number()) {
        (Some(Number::Int(i)), Some(Number::Int(j))) => Some(i.cmp(&j)),
        (Some(x), Some(y)) => x.as_f64().partial_cmp(&y.as_f64()).or(Some(Ordering::Greater)),
        _ => match (a, b) {
            (Value::Str(x), Value::Str(y)) => Some(x.cmp(y)),
            (Value::List(x), Value::List(y)) | (Value::Tuple(x), Value::Tuple(y)) => {
                for (p, q) in x.iter().zip(y) {
                    if !equal(p, q) {
                        return order(p, q);
                    }
                }
                Some(x.len().cmp(&y.len()))
            }
            _ => None,
        },
    }
}

/// Python's `float(v)`.
pub(crate) fn to_float(v: &Value) -> R<f64> {
    match v {
        Value::Str(s) => parse_py_float(s)
            .ok_or_else(|| EvalError::Message(format!("could not convert string to float: {}", v.repr()))),
        other => other.number().map(Number::as_f64).ok_or_else(|| {
            EvalError::Message(format!(
                "float() argument must be a string or a number, not '{}'",
                other.type_name()
            ))
        }),
    }
}

/// Python's `int(v)` (truncating floats).
pub(crate) fn to_int(v: &Value) -> R<i64> {
    match v {
        Value::Str(s) => {
            parse_py_int(s).ok_or_else(|| EvalError::Message(format!("invalid literal for int(): {}", v.repr())))
        }
        Value::Float(f) if f.is_finite() && f.abs() < 9.2e18 => Ok(f.trunc() as i64),
        Value::Float(f) => err(format!(
            "cannot convert float {} to integer",
            super::value::float_repr(*f)
        )),
        other => match other.number() {
            Some(Number::Int(i)) => Ok(i),
            _ => err(format!(
                "int() argument must be a string or a number, not '{}'",
                other.type_name()
            )),
        },
    }
}
