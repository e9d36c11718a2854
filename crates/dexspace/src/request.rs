//! What every interface shares when it turns a user's text into library values:
//! the names of the enums a user types (one spelling, `FromStr` and `Display`), and
//! the error of a request field out of range. The CLI and the Python package parse
//! the same strings into the same types and build the same requests
//! ([`crate::dexterity::MapRequest`], [`crate::planner::PlanRequest`],
//! [`crate::trajectory::FollowRequest`], [`crate::survey::SurveyRequest`]).

use crate::attitude::{AttitudeError, AttitudeKind, AttitudeSet};
use crate::grid::VoxelSize;
use std::num::NonZeroUsize;

use crate::names::one_of;
pub use crate::names::{Named, UnknownName};

/// A request field with a value out of range: `samples 0: need at least one Monte
/// Carlo sample`. `field` is the library's (and Python's) name of the field; the CLI
/// spells it as a flag ([`RequestError::cli_line`]), Python as a keyword
/// ([`RequestError::python_line`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RequestError {
    /// The field, e.g. `samples` or `max_jump`.
    pub field: &'static str,
    /// The value given, as the user wrote it (or as it displays).
    pub value: String,
    /// What is wrong.
    pub message: String,
    /// Values of a named field that would work (e.g. `auto`, `numeric` for `ik`).
    pub alternatives: &'static [&'static str],
}

impl std::fmt::Display for RequestError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}: {}", self.field, self.value, self.message)?;
        if !self.alternatives.is_empty() {
            write!(f, "; use {}", one_of(self.alternatives))?;
        }
        Ok(())
    }
}

impl std::error::Error for RequestError {}

impl RequestError {
    /// An error of `field` with `value`.
    pub fn new(field: &'static str, value: impl ToString, message: impl Into<String>) -> RequestError {
        RequestError {
            field,
            value: value.to_string(),
            message: message.into(),
            alternatives: &[],
        }
    }

    /// The same error, naming values of the field that would work.
    pub fn or_use(self, alternatives: &'static [&'static str]) -> RequestError {
        RequestError { alternatives, ..self }
    }

    /// The field as a command-line flag: `max_jump` → `--max-jump`.
    pub fn flag(&self) -> String {
        format!("--{}", self.field.replace('_', "-"))
    }

    /// The error with the field spelled as a command-line flag:
    /// `--samples 0: need at least one Monte Carlo sample`.
    pub fn cli_line(&self) -> String {
        let flag = self.flag();
        let mut line = format!("{flag} {}: {}", self.value, self.message);
        if !self.alternatives.is_empty() {
            let spelled: Vec<String> = self.alternatives.iter().map(|a| format!("{flag} {a}")).collect();
            let spelled: Vec<&str> = spelled.iter().map(String::as_str).collect();
            line += &format!("; use {}", one_of(&spelled));
        }
        line
    }

    /// The error with the field spelled as a Python keyword argument: `samples 0: …`,
    /// and for a named value `ik="analytic": …; use ik="auto" or "numeric"`.
    pub fn python_line(&self) -> String {
        if self.alternatives.is_empty() {
            return self.to_string();
        }
        let quoted: Vec<String> = self.alternatives.iter().map(|a| format!("\"{a}\"")).collect();
        let quoted: Vec<&str> = quoted.iter().map(String::as_str).collect();
        format!(
            "{}=\"{}\": {}; use {}={}",
            self.field,
            self.value,
            self.message,
            self.field,
            one_of(&quoted)
        )
    }
}

/// A cube side `l` (m): finite and `> 0`.
pub fn voxel(value: f64) -> Result<VoxelSize, RequestError> {
    VoxelSize::new(value).map_err(|_| RequestError::new("voxel", value, "must be a finite length > 0 (m)"))
}

/// [`voxel`] of a number as text (the CLI's `--voxel`).
pub fn voxel_text(text: &str) -> Result<VoxelSize, RequestError> {
    let value: f64 = text
        .trim()
        .parse()
        .map_err(|_| RequestError::new("voxel", text.trim(), "must be a finite length > 0 (m)"))?;
    voxel(value)
}

/// An attitude set from its description (`euler:72`, `uniform:64`, `directions:100`,
/// `position`; [`AttitudeKind`]), built and checked once.
pub fn attitudes(text: &str) -> Result<AttitudeSet, RequestError> {
    let fail = |e: AttitudeError| RequestError::new("attitudes", text.trim(), e.to_string());
    AttitudeSet::new(text.parse::<AttitudeKind>().map_err(fail)?).map_err(fail)
}

/// The Euler grid of step `step_deg` (deg), as the hidden `--step` alias of
/// `--attitudes euler:Δ` names it.
pub fn euler_step(step_deg: f64) -> Result<AttitudeSet, RequestError> {
    AttitudeSet::euler_grid(step_deg).map_err(|e| RequestError::new("step", step_deg, e.to_string()))
}

/// Splits a list given as `a,b,c` (commas and/or spaces).
pub fn split_list(text: &str) -> Vec<&str> {
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .collect()
}

/// `N` finite numbers separated by commas and/or spaces; the message says what is
/// wrong (the caller names the field).
pub fn numbers<const N: usize>(text: &str) -> Result<[f64; N], String> {
    let items = split_list(text);
    if items.len() != N {
        return Err(format!("expected {N} numbers, got {}", items.len()));
    }
    let mut out = [0.0; N];
    for (o, s) in out.iter_mut().zip(&items) {
        let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
        if !v.is_finite() {
            return Err(format!("`{s}` is not finite"));
        }
        *o = v;
    }
    Ok(out)
}

/// A memory limit as text (`--max-memory`, Python's `max_memory=`): a size such as
/// `512M` or `2G` ([`crate::memory::parse_size`]).
pub fn max_memory(text: &str) -> Result<crate::memory::MemoryLimit, RequestError> {
    crate::memory::parse_size(text)
        .map(crate::memory::MemoryLimit::Bytes)
        .map_err(|message| RequestError::new("max_memory", text, message))
}

/// Monte Carlo samples: at least one.
pub fn samples(n: usize) -> Result<NonZeroUsize, RequestError> {
    at_least_one("samples", n, "Monte Carlo sample")
}

/// A finite value `> 0` of `field` (`unit` names its unit in the message).
pub fn positive(field: &'static str, value: f64, unit: &str) -> Result<f64, RequestError> {
    if value > 0.0 && value.is_finite() {
        Ok(value)
    } else {
        Err(RequestError::new(
            field,
            value,
            format!("must be a finite value > 0 ({unit})"),
        ))
    }
}

/// A whole number of `field` (`what` says what it counts): at least one.
pub fn at_least_one(field: &'static str, n: usize, what: &str) -> Result<NonZeroUsize, RequestError> {
    NonZeroUsize::new(n).ok_or_else(|| RequestError::new(field, n, format!("need at least one {what}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_field_and_value() {
        let e = samples(0).unwrap_err();
        assert_eq!(e.to_string(), "samples 0: need at least one Monte Carlo sample");
        assert_eq!(e.cli_line(), "--samples 0: need at least one Monte Carlo sample");
        let e = positive("max_jump", -1.0, "deg").unwrap_err();
        assert_eq!(e.cli_line(), "--max-jump -1: must be a finite value > 0 (deg)");
        assert_eq!(samples(3).unwrap().get(), 3);
        let e = RequestError::new("ik", "analytic", "no decomposition").or_use(&["auto", "numeric"]);
        assert_eq!(e.to_string(), "ik analytic: no decomposition; use auto or numeric");
        assert_eq!(
            e.cli_line(),
            "--ik analytic: no decomposition; use --ik auto or --ik numeric"
        );
        assert_eq!(
            e.python_line(),
            r#"ik="analytic": no decomposition; use ik="auto" or "numeric""#
        );
        assert_eq!(
            voxel(-1.0).unwrap_err().cli_line(),
            "--voxel -1: must be a finite length > 0 (m)"
        );
        assert_eq!(voxel_text("x").unwrap_err().field, "voxel");
        assert!(
            attitudes("euler:7")
                .unwrap_err()
                .to_string()
                .starts_with("attitudes euler:7: ")
        );
        assert_eq!(attitudes("directions:9").unwrap().len(), 9);
        assert_eq!(numbers::<2>("1, 2"), Ok([1.0, 2.0]));
        assert_eq!(numbers::<2>("1,nan"), Err("`nan` is not finite".to_string()));
        assert_eq!(max_memory("2G"), Ok(crate::memory::MemoryLimit::Bytes(2 << 30)));
        assert!(
            max_memory("2GB")
                .unwrap_err()
                .cli_line()
                .starts_with("--max-memory 2GB: not a size")
        );
    }
}
