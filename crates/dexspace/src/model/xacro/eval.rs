//! Evaluates an [`Expr`] with Python's semantics for the values xacro files use:
//! int and float arithmetic (`/` is true division, `//` and `%` floor, `**` an int
//! for int operands), string and list `+` and `*`, comparisons, short-circuit
//! `and`/`or`, and the functions xacro exposes (Python's `math` module directly
//! and as `math.NAME`, a few builtins directly and as `python.NAME`, `xacro.arg`).

use super::expr::{CmpOp, Expr};
use super::ops::{EvalError, R, binary, equal, err, order, overflow};
use super::value::{Number, Value};
use std::cmp::Ordering;

/// Where names come from: properties (or `$(eval)`'s arguments) and `xacro.arg`.
pub(crate) trait Names {
    /// The value of a property, `None` if there is none of that name.
    fn lookup(&mut self, name: &str) -> R<Option<Value>>;
    /// `xacro.arg(name)`: a substitution argument's text.
    fn arg(&mut self, name: &str) -> R<Value>;
    /// Whether a bare `arg(name)` means [`Names::arg`] (inside `$(eval …)`).
    fn direct_arg(&self) -> bool {
        false
    }
}

/// Namespaces xacro exposes to expressions.
const NAMESPACES: [&str; 3] = ["math", "python", "xacro"];

/// Evaluates `e`.
pub(crate) fn eval(e: &Expr, names: &mut dyn Names) -> R<Value> {
    match e {
        Expr::Lit(v) => Ok(v.clone()),
        Expr::Name(n) => match names.lookup(n)? {
            Some(v) => Ok(v),
            None => constant(n).ok_or_else(|| EvalError::Unknown(n.clone())),
        },
        Expr::Attr(base, attr) => match namespace(base, names)? {
            Some("math") => constant(attr).ok_or_else(|| EvalError::Message(format!("math has no constant `{attr}`"))),
            Some(ns) => err(format!("`{ns}.{attr}` is a function; call it")),
            None => err(format!("attribute `.{attr}` is not supported here")),
        },
        Expr::Call(callee, args) => call(callee, args, names),
        Expr::Index(base, index) => {
            let (base, index) = (eval(base, names)?, eval(index, names)?);
            subscript(&base, &index)
        }
        Expr::List(items) => Ok(Value::List(items.iter().map(|i| eval(i, names)).collect::<R<_>>()?)),
        Expr::Tuple(items) => Ok(Value::Tuple(items.iter().map(|i| eval(i, names)).collect::<R<_>>()?)),
        Expr::Neg(x) => match eval(x, names)?.number() {
            Some(Number::Int(i)) => i.checked_neg().map(Value::Int).ok_or_else(overflow),
            Some(Number::Float(f)) => Ok(Value::Float(-f)),
            None => err("bad operand type for unary -"),
        },
        Expr::Pos(x) => match eval(x, names)?.number() {
            Some(n) => Ok(n.value()),
            None => err("bad operand type for unary +"),
        },
        Expr::Not(x) => Ok(Value::Bool(!eval(x, names)?.truthy())),
        Expr::Binary(op, a, b) => {
            let (a, b) = (eval(a, names)?, eval(b, names)?);
            binary(*op, &a, &b)
        }
        Expr::Compare(first, rest) => {
            let mut left = eval(first, names)?;
            for (op, right) in rest {
                let right = eval(right, names)?;
                if !compare(*op, &left, &right)? {
                    return Ok(Value::Bool(false));
                }
                left = right;
            }
            Ok(Value::Bool(true))
        }
        Expr::And(a, b) => {
            let a = eval(a, names)?;
            if a.truthy() { eval(b, names) } else { Ok(a) }
        }
        Expr::Or(a, b) => {
            let a = eval(a, names)?;
            if a.truthy() { Ok(a) } else { eval(b, names) }
        }
        Expr::IfElse(cond, then, other) => {
            if eval(cond, names)?.truthy() {
                eval(then, names)
            } else {
                eval(other, names)
            }
        }
    }
}

/// `math`, `python` or `xacro` when `e` names one of them (and no property shadows it).
fn namespace(e: &Expr, names: &mut dyn Names) -> R<Option<&'static str>> {
    if let Expr::Name(n) = e
        && let Some(ns) = NAMESPACES.iter().find(|ns| **ns == n)
        && names.lookup(n)?.is_none()
    {
        return Ok(Some(ns));
    }
    Ok(None)
}

/// The math constants xacro exposes directly.
fn constant(name: &str) -> Option<Value> {
    Some(Value::Float(match name {
        "pi" => std::f64::consts::PI,
        "e" => std::f64::consts::E,
        "tau" => std::f64::consts::TAU,
        "inf" => f64::INFINITY,
        "nan" => f64::NAN,
        _ => return None,
    }))
}

fn call(callee: &Expr, args: &[Expr], names: &mut dyn Names) -> R<Value> {
    let (ns, name) = match callee {
        Expr::Name(n) if n == "arg" && names.direct_arg() => {
            return match args.iter().map(|a| eval(a, names)).collect::<R<Vec<_>>>()?.as_slice() {
                [Value::Str(a)] => names.arg(a),
                _ => err("arg() takes one string"),
            };
        }
        Expr::Name(n) => {
            if names.lookup(n)?.is_some() {
                return err(format!("property `{n}` is not a function"));
            }
            (None, n.as_str())
        }
        Expr::Attr(base, attr) => match namespace(base, names)? {
            Some(ns) => (Some(ns), attr.as_str()),
            None => {
                let target = eval(base, names)?;
                let args = args.iter().map(|a| eval(a, names)).collect::<R<Vec<_>>>()?;
                return super::builtins::method(&target, attr, &args);
            }
        },
        _ => return err("this expression cannot be called"),
    };
    let args = args.iter().map(|a| eval(a, names)).collect::<R<Vec<_>>>()?;
    if ns == Some("xacro") {
        return match (name, args.as_slice()) {
            ("arg", [Value::Str(a)]) => names.arg(a),
            ("arg", _) => err("xacro.arg() takes one string"),
            ("load_yaml" | "dotify", _) => err(format!("xacro.{name}() is not supported (YAML files are not read)")),
            _ => err(format!("unknown function `xacro.{name}`")),
        };
    }
    super::builtins::call(ns, name, &args)
}

fn subscript(base: &Value, index: &Value) -> R<Value> {
    let Some(Number::Int(i)) = index.number() else {
        return err(format!("indices must be integers, not {}", index.type_name()));
    };
    let pick = |len: usize| -> R<usize> {
        let len = len as i64;
        let k = if i < 0 { i + len } else { i };
        if (0..len).contains(&k) {
            Ok(k as usize)
        } else {
            err("index out of range")
        }
    };
    match base {
        Value::List(v) | Value::Tuple(v) => Ok(v[pick(v.len())?].clone()),
        Value::Str(s) => {
            let chars: Vec<char> = s.chars().collect();
            Ok(Value::Str(chars[pick(chars.len())?].to_string()))
        }
        other => err(format!("'{}' object is not subscriptable", other.type_name())),
    }
}

fn compare(op: CmpOp, a: &Value, b: &Value) -> R<bool> {
    let ordered = |want: fn(Ordering) -> bool, sym: &str| -> R<bool> {
        // NaN compares false with everything, as in Python.
        let nan = |v: &Value| matches!(v, Value::Float(f) if f.is_nan());
        if nan(a) || nan(b) {
            return Ok(false);
        }
        order(a, b).map(want).ok_or_else(|| {
            EvalError::Message(format!(
                "'{sym}' not supported between '{}' and '{}'",
                a.type_name(),
                b.type_name()
            ))
        })
    };
    match op {
        CmpOp::Eq => Ok(equal(a, b)),
        CmpOp::Ne => Ok(!equal(a, b)),
        CmpOp::Lt => ordered(|o| o == Ordering::Less, "<"),
        CmpOp::Le => ordered(|o| o != Ordering::Greater, "<="),
        CmpOp::Gt => ordered(|o| o == Ordering::Greater, ">"),
        CmpOp::Ge => ordered(|o| o != Ordering::Less, ">="),
        CmpOp::In | CmpOp::NotIn => {
            let found = match b {
                Value::Str(hay) => match a {
                    Value::Str(needle) => hay.contains(needle.as_str()),
                    _ => return err("'in <string>' requires a string on the left"),
                },
                Value::List(v) | Value::Tuple(v) => v.iter().any(|x| equal(a, x)),
                other => return err(format!("argument of type '{}' is not iterable", other.type_name())),
            };
            Ok(found == (op == CmpOp::In))
        }
        CmpOp::Is | CmpOp::IsNot => {
            let same = match (a, b) {
                (Value::None, Value::None) => true,
                (Value::None, _) | (_, Value::None) => false,
                _ => a.type_name() == b.type_name() && equal(a, b),
            };
            Ok(same == (op == CmpOp::Is))
        }
    }
}
