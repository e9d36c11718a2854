//! Joint references as users write them (`--lock J=VALUE`).
//!
//! | form      | means                                                        |
//! |-----------|--------------------------------------------------------------|
//! | `#3`      | the 3rd joint of the robot as first loaded (1-based index)   |
//! | `name:j3` | the joint named `j3` (any name, also one made of digits)     |
//! | `j3`      | the joint named `j3`                                         |
//! | `3`       | the 3rd joint — unless a *different* joint is named `3`: then the reference is ambiguous and refused, asking for `#3` or `name:3` |
//!
//! Indices count the joints of the robot as first loaded, so `#6` still means
//! joint 6 after joint 2 was locked.

use super::Model;
use std::fmt;
use std::str::FromStr;

/// Prefix of the explicit index form, `#3`.
pub const INDEX_PREFIX: char = '#';
/// Prefix of the explicit name form, `name:j3`.
pub const NAME_PREFIX: &str = "name:";

/// A parsed joint reference (see the module docs for the forms).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum JointRef {
    /// `#K`: the 1-based index `K` of the robot as first loaded.
    Index(usize),
    /// `name:N`: the joint named `N`.
    Name(String),
    /// A bare word: a name, or (all digits) an index if no other joint has it as its name.
    Bare(String),
}

/// Why a joint reference does not resolve. Messages quote the reference.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum JointRefError {
    /// Empty text, `#` without a number, `#0`, …
    #[error("joint reference `{text}` is malformed: {why} (write `#K` for the K-th joint or `name:NAME` for a name)")]
    Malformed {
        /// The text given.
        text: String,
        /// What is wrong.
        why: &'static str,
    },
    /// A bare number that is both a joint's index and another joint's name.
    #[error(
        "joint reference `{text}` is ambiguous: joint #{text} is `{by_index}`, but joint #{named_index} is named `{text}`; write `#{text}` for the index or `name:{text}` for the name"
    )]
    Ambiguous {
        /// The text given (digits).
        text: String,
        /// Name of the joint with that index.
        by_index: String,
        /// 1-based index of the joint with that name.
        named_index: usize,
    },
    /// No joint of the robot matches.
    #[error("unknown joint `{text}` (robot `{robot}` has joints 1..={count} named {names})")]
    Unknown {
        /// The text given.
        text: String,
        /// The robot's name.
        robot: String,
        /// Number of joints of the robot as first loaded.
        count: usize,
        /// The joint names, comma-separated.
        names: String,
    },
    /// The joint exists but is already locked in this model.
    #[error("joint `{text}` (#{index}, `{name}`) is already locked")]
    Locked {
        /// The text given.
        text: String,
        /// 1-based index.
        index: usize,
        /// Its name.
        name: String,
    },
}

impl FromStr for JointRef {
    type Err = JointRefError;

    fn from_str(text: &str) -> Result<JointRef, JointRefError> {
        let t = text.trim();
        let malformed = |why| JointRefError::Malformed {
            text: t.to_string(),
            why,
        };
        if let Some(k) = t.strip_prefix(INDEX_PREFIX) {
            if k.is_empty() || !k.bytes().all(|b| b.is_ascii_digit()) {
                return Err(malformed("an index is `#` and digits"));
            }
            return match k.parse::<usize>() {
                Ok(0) => Err(malformed("indices start at 1")),
                Ok(k) => Ok(JointRef::Index(k)),
                Err(_) => Err(malformed("the index is too large")),
            };
        }
        if let Some(name) = t.strip_prefix(NAME_PREFIX) {
            if name.is_empty() {
                return Err(malformed("empty name"));
            }
            return Ok(JointRef::Name(name.to_string()));
        }
        if t.is_empty() {
            return Err(malformed("empty"));
        }
        Ok(JointRef::Bare(t.to_string()))
    }
}

impl fmt::Display for JointRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            JointRef::Index(k) => write!(f, "{INDEX_PREFIX}{k}"),
            JointRef::Name(n) => write!(f, "{NAME_PREFIX}{n}"),
            JointRef::Bare(t) => f.write_str(t),
        }
    }
}

/// `(1-based source index, name)` of every joint of the robot as first loaded,
/// free or locked, in index order.
fn source_joints(model: &Model) -> Vec<(usize, String)> {
    let mut all: Vec<(usize, String)> = model
        .joints()
        .iter()
        .map(|j| (j.source_index + 1, j.name.clone()))
        .chain(model.locks().iter().map(|l| (l.number(), l.name().to_string())))
        .collect();
    all.sort_unstable();
    all
}

impl Model {
    /// Resolves a joint reference (see [`JointRef`]) to the 0-based index of a
    /// free joint of this model.
    pub fn resolve_joint_ref(&self, reference: &JointRef) -> Result<usize, JointRefError> {
        let all = source_joints(self);
        let text = reference.to_string();
        let by_index = |k: usize| all.iter().find(|(i, _)| *i == k);
        let by_name = |n: &str| all.iter().find(|(_, name)| name == n);
        let found = match reference {
            JointRef::Index(k) => by_index(*k),
            JointRef::Name(n) => by_name(n),
            JointRef::Bare(t) => {
                let named = by_name(t);
                let indexed = t.parse::<usize>().ok().and_then(by_index);
                match (named, indexed) {
                    (Some(n), Some(i)) if n.0 != i.0 => {
                        return Err(JointRefError::Ambiguous {
                            text: t.clone(),
                            by_index: i.1.clone(),
                            named_index: n.0,
                        });
                    }
                    (n, i) => n.or(i),
                }
            }
        };
        let Some((index, name)) = found else {
            return Err(JointRefError::Unknown {
                text: match reference {
                    JointRef::Bare(t) => t.clone(),
                    _ => text,
                },
                robot: self.name().to_string(),
                count: self.source_dof(),
                names: all.iter().map(|(_, n)| n.as_str()).collect::<Vec<_>>().join(", "),
            });
        };
        self.joints()
            .iter()
            .position(|j| j.source_index + 1 == *index)
            .ok_or_else(|| JointRefError::Locked {
                text,
                index: *index,
                name: name.clone(),
            })
    }

    /// Parses and resolves a joint reference given as text (see [`JointRef`]):
    /// the 0-based index of a free joint of this model.
    pub fn resolve_joint(&self, reference: &str) -> Result<usize, JointRefError> {
        self.resolve_joint_ref(&reference.parse()?)
    }
}
