//! The functions xacro exposes to expressions: Python's `math` module (directly,
//! `sin(x)`, and as `math.sin(x)`), the builtins xacro lists (`len str float int
//! bool min max round`, and `abs sum sorted range list tuple all any` as
//! `python.NAME`; `abs`, `sorted` and `range` directly too), and a few `str` methods.

use super::ops::{EvalError, MAX_VALUE_LEN, R, err, order, to_float, to_int};
use super::value::{Number, Value, float_repr};
use std::cmp::Ordering;

/// Calls `name` in namespace `ns` (`None`: the names xacro exposes directly).
pub(crate) fn call(ns: Option<&str>, name: &str, args: &[Value]) -> R<Value> {
    let builtin_ok = match ns {
        None => matches!(
            name,
            "len" | "str" | "float" | "int" | "bool" | "min" | "max" | "round" | "abs" | "sorted" | "range" | "list"
        ),
        Some("python") => true,
        _ => false,
    };
    if builtin_ok && let Some(v) = builtin(name, args)? {
        return Ok(v);
    }
    if matches!(ns, None | Some("math"))
        && let Some(v) = math(name, args)?
    {
        return Ok(v);
    }
    let shown = ns.map_or_else(|| name.to_string(), |ns| format!("{ns}.{name}"));
    Err(EvalError::Unknown(format!("{shown}()")))
}

fn arity(name: &str, args: &[Value], n: usize) -> R<()> {
    if args.len() != n {
        return err(format!("{name}() takes {n} argument(s), {} given", args.len()));
    }
    Ok(())
}

fn builtin(name: &str, args: &[Value]) -> R<Option<Value>> {
    let one = |args: &[Value]| -> R<Value> {
        arity(name, args, 1)?;
        Ok(args[0].clone())
    };
    Ok(Some(match name {
        "len" => Value::Int(match one(args)? {
            Value::Str(s) => s.chars().count() as i64,
            Value::List(v) | Value::Tuple(v) => v.len() as i64,
            other => return err(format!("object of type '{}' has no len()", other.type_name())),
        }),
        "str" if args.is_empty() => Value::Str(String::new()),
        "str" => Value::Str(one(args)?.to_text()),
        "float" if args.is_empty() => Value::Float(0.0),
        "float" => Value::Float(to_float(&one(args)?)?),
        "int" if args.is_empty() => Value::Int(0),
        "int" => Value::Int(to_int(&one(args)?)?),
        "bool" if args.is_empty() => Value::Bool(false),
        "bool" => Value::Bool(one(args)?.truthy()),
        "abs" => match one(args)?.number() {
            Some(Number::Int(i)) => Value::Int(
                i.checked_abs()
                    .ok_or_else(|| EvalError::Message("integer overflow".into()))?,
            ),
            Some(Number::Float(f)) => Value::Float(f.abs()),
            None => return err("bad operand type for abs()"),
        },
        "min" | "max" => extreme(name, args)?,
        "round" => round(args)?,
        "sum" => {
            let items = sequence(name, args.first())?;
            let mut total = args.get(1).cloned().unwrap_or(Value::Int(0));
            for item in items {
                total = super::ops::binary(super::expr::BinOp::Add, &total, &item)?;
            }
            total
        }
        "sorted" => {
            let mut items = sequence(name, args.first())?;
            let mut failed = false;
            items.sort_by(|a, b| {
                order(a, b).unwrap_or_else(|| {
                    failed = true;
                    Ordering::Equal
                })
            });
            if failed {
                return err("sorted(): the items cannot be compared");
            }
            Value::List(items)
        }
        "range" => range(args)?,
        "list" => Value::List(if args.is_empty() {
            Vec::new()
        } else {
            sequence(name, args.first())?
        }),
        "tuple" => Value::Tuple(if args.is_empty() {
            Vec::new()
        } else {
            sequence(name, args.first())?
        }),
        "all" => Value::Bool(sequence(name, args.first())?.iter().all(Value::truthy)),
        "any" => Value::Bool(sequence(name, args.first())?.iter().any(Value::truthy)),
        _ => return Ok(None),
    }))
}

/// The items of a list, tuple or string argument.
fn sequence(name: &str, v: Option<&Value>) -> R<Vec<Value>> {
    match v {
        Some(Value::List(v) | Value::Tuple(v)) => Ok(v.clone()),
        Some(Value::Str(s)) => Ok(s.chars().map(|c| Value::Str(c.to_string())).collect()),
        Some(other) => err(format!("'{}' object is not iterable", other.type_name())),
        None => err(format!("{name}() needs an argument")),
    }
}

fn extreme(name: &str, args: &[Value]) -> R<Value> {
    let items = match args {
        [] => return err(format!("{name}() needs an argument")),
        [one] => sequence(name, Some(one))?,
        many => many.to_vec(),
    };
    let mut best: Option<Value> = None;
    for item in items {
        best = Some(match best {
            None => item,
            Some(b) => {
                let o = order(&item, &b)
                    .ok_or_else(|| EvalError::Message(format!("{name}(): the items cannot be compared")))?;
                let better = if name == "max" {
                    o == Ordering::Greater
                } else {
                    o == Ordering::Less
                };
                if better { item } else { b }
            }
        });
    }
    best.ok_or_else(|| EvalError::Message(format!("{name}() of an empty sequence")))
}

/// Python's `round(x)` (half to even, an int) and `round(x, n)`.
fn round(args: &[Value]) -> R<Value> {
    let x = args.first().and_then(Value::number);
    match (x, args.get(1)) {
        (Some(Number::Int(i)), None) => Ok(Value::Int(i)),
        (Some(Number::Float(f)), None) => {
            let r = f.round_ties_even();
            if !r.is_finite() || r.abs() >= 9.2e18 {
                return err(format!("cannot convert float {} to integer", float_repr(f)));
            }
            Ok(Value::Int(r as i64))
        }
        (Some(x), Some(n)) => {
            let n = to_int(n)?;
            match x {
                Number::Int(i) => Ok(Value::Int(i)),
                Number::Float(f) if n >= 0 => {
                    let digits = n.min(340) as usize;
                    Ok(Value::Float(format!("{f:.digits$}").parse().unwrap_or(f)))
                }
                Number::Float(f) => {
                    let scale = 10f64.powi((-n).min(400) as i32);
                    Ok(Value::Float((f / scale).round_ties_even() * scale))
                }
            }
        }
        _ => err("round() takes a number and an optional number of digits"),
    }
}

fn range(args: &[Value]) -> R<Value> {
    let ints = args.iter().map(to_int).collect::<R<Vec<i64>>>()?;
    let (start, stop, step) = match ints.as_slice() {
        [stop] => (0, *stop, 1),
        [start, stop] => (*start, *stop, 1),
        [start, stop, step] if *step != 0 => (*start, *stop, *step),
        _ => return err("range() takes 1 to 3 ints, the step not zero"),
    };
    let len = if step > 0 {
        (stop as i128 - start as i128 + step as i128 - 1) / step as i128
    } else {
        (start as i128 - stop as i128 - step as i128 - 1) / (-step as i128)
    };
    if len > MAX_VALUE_LEN as i128 {
        return err(format!("range() longer than {MAX_VALUE_LEN} (a bound of the expander)"));
    }
    let len = len.max(0) as i64;
    Ok(Value::List((0..len).map(|k| Value::Int(start + k * step)).collect()))
}

/// Python's `math` functions; `None` for a name math does not have.
fn math(name: &str, args: &[Value]) -> R<Option<Value>> {
    let f = |i: usize| -> R<f64> {
        match args.get(i).and_then(Value::number) {
            Some(n) => Ok(n.as_f64()),
            None => err(format!("math.{name}() needs numbers")),
        }
    };
    let unary = unary_math(name);
    if let Some(op) = unary {
        arity(name, args, 1)?;
        return checked(name, &[f(0)?], op(f(0)?)).map(Some);
    }
    let v = match name {
        "floor" | "ceil" | "trunc" => {
            arity(name, args, 1)?;
            if let Some(Number::Int(i)) = args[0].number() {
                return Ok(Some(Value::Int(i)));
            }
            let x = f(0)?;
            let r = match name {
                "floor" => x.floor(),
                "ceil" => x.ceil(),
                _ => x.trunc(),
            };
            if !r.is_finite() || r.abs() >= 9.2e18 {
                return err(format!("cannot convert float {} to integer", float_repr(x)));
            }
            Value::Int(r as i64)
        }
        "log" => match args.len() {
            1 => checked(name, &[f(0)?], f(0)?.ln())?,
            2 => checked(name, &[f(0)?, f(1)?], f(0)?.ln() / f(1)?.ln())?,
            _ => return err("math.log() takes 1 or 2 arguments"),
        },
        "atan2" | "pow" | "fmod" | "copysign" => {
            arity(name, args, 2)?;
            let (x, y) = (f(0)?, f(1)?);
            let r = match name {
                "atan2" => x.atan2(y),
                "pow" => x.powf(y),
                "fmod" if y == 0.0 => return err("math domain error"),
                "fmod" => x % y,
                _ => x.copysign(y),
            };
            checked(name, &[x, y], r)?
        }
        "hypot" => {
            let xs = (0..args.len()).map(f).collect::<R<Vec<f64>>>()?;
            Value::Float(xs.iter().fold(0.0f64, |acc, x| acc.hypot(*x)))
        }
        "isnan" | "isinf" | "isfinite" => {
            arity(name, args, 1)?;
            let x = f(0)?;
            Value::Bool(match name {
                "isnan" => x.is_nan(),
                "isinf" => x.is_infinite(),
                _ => x.is_finite(),
            })
        }
        _ => return Ok(None),
    };
    Ok(Some(v))
}

/// The `math` functions of one float argument.
fn unary_math(name: &str) -> Option<fn(f64) -> f64> {
    match name {
        "sin" => Some(f64::sin),
        "cos" => Some(f64::cos),
        "tan" => Some(f64::tan),
        "asin" => Some(f64::asin),
        "acos" => Some(f64::acos),
        "atan" => Some(f64::atan),
        "sinh" => Some(f64::sinh),
        "cosh" => Some(f64::cosh),
        "tanh" => Some(f64::tanh),
        "asinh" => Some(f64::asinh),
        "acosh" => Some(f64::acosh),
        "atanh" => Some(f64::atanh),
        "sqrt" => Some(f64::sqrt),
        "exp" => Some(f64::exp),
        "expm1" => Some(f64::exp_m1),
        "log10" => Some(f64::log10),
        "log2" => Some(f64::log2),
        "log1p" => Some(f64::ln_1p),
        "fabs" => Some(f64::abs),
        "degrees" => Some(f64::to_degrees),
        "radians" => Some(f64::to_radians),
        _ => None,
    }
}

/// A math result, or Python's domain / range error where Python raises one.
fn checked(name: &str, inputs: &[f64], r: f64) -> R<Value> {
    if inputs.iter().any(|x| x.is_nan()) {
        return Ok(Value::Float(r));
    }
    if r.is_nan() {
        return err(format!("math.{name}(): math domain error"));
    }
    if r.is_infinite() && inputs.iter().all(|x| x.is_finite()) {
        let what = if matches!(name, "log" | "log10" | "log2" | "atanh" | "log1p") {
            "math domain error"
        } else {
            "math range error"
        };
        return err(format!("math.{name}(): {what}"));
    }
    Ok(Value::Float(r))
}

/// A few `str` methods (`lower upper strip split replace startswith endswith join`).
pub(crate) fn method(target: &Value, name: &str, args: &[Value]) -> R<Value> {
    let Value::Str(s) = target else {
        return err(format!("'{}' object has no method `{name}`", target.type_name()));
    };
    let text = |i: usize| -> R<&str> {
        match args.get(i) {
            Some(Value::Str(a)) => Ok(a),
            _ => err(format!("str.{name}() needs string arguments")),
        }
    };
    Ok(match name {
        "lower" => Value::Str(s.to_lowercase()),
        "upper" => Value::Str(s.to_uppercase()),
        "strip" => Value::Str(s.trim().to_string()),
        "split" if args.is_empty() => Value::List(s.split_whitespace().map(|p| Value::Str(p.into())).collect()),
        "split" => Value::List(s.split(text(0)?).map(|p| Value::Str(p.into())).collect()),
        "replace" => {
            let out = s.replace(text(0)?, text(1)?);
            if out.len() > MAX_VALUE_LEN {
                return err(format!("result longer than {MAX_VALUE_LEN} (a bound of the expander)"));
            }
            Value::Str(out)
        }
        "startswith" => Value::Bool(s.starts_with(text(0)?)),
        "endswith" => Value::Bool(s.ends_with(text(0)?)),
        "join" => {
            let items = sequence(name, args.first())?;
            let parts = items
                .iter()
                .map(|v| match v {
                    Value::Str(p) => Ok(p.as_str()),
                    _ => err("str.join() needs strings"),
                })
                .collect::<R<Vec<&str>>>()?;
            Value::Str(parts.join(s.as_str()))
        }
        _ => return err(format!("str method `{name}` is not supported")),
    })
}
