//! Shards: a disjoint share of a job's independent tasks, so that a cluster
//! scheduler's array tasks (Slurm `--array`, Kubernetes Indexed Jobs) can split a map
//! build or a survey and a merge can put the shares back together.
//!
//! Shard `index` of `count` (0-based) owns the tasks `t` with `t mod count = index`:
//! a stride, so tasks of similar cost (neighbouring attitudes, the lock angles of one
//! joint) spread evenly over the shards. The tasks of a map are its attitudes, the
//! tasks of a survey its cases.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// One shard of a job split `count` ways.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Shard {
    /// 0-based shard index, `< count`.
    pub index: usize,
    /// Number of shards, `≥ 1`.
    pub count: usize,
}

/// Why a shard specification was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// Not `I/N` with `N ≥ 1` and `I < N`.
    #[error("shard `{0}`: expected I/N with 0 ≤ I < N, e.g. 0/4")]
    Malformed(String),
}

impl Shard {
    /// The whole job as one shard.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Shard `index` of `count`, checked.
    pub fn new(index: usize, count: usize) -> Result<Shard, ShardError> {
        if count == 0 || index >= count {
            return Err(ShardError::Malformed(format!("{index}/{count}")));
        }
        Ok(Shard { index, count })
    }

    /// Parses `I/N`.
    pub fn parse(text: &str) -> Result<Shard, ShardError> {
        let bad = || ShardError::Malformed(text.to_string());
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index = i.trim().parse().map_err(|_| bad())?;
        let count = n.trim().parse().map_err(|_| bad())?;
        Shard::new(index, count).map_err(|_| bad())
    }

    /// `true` if task `task` belongs to this shard.
    pub fn owns(&self, task: usize) -> bool {
        task % self.count == self.index
    }

    /// The tasks among `0..total` that belong to this shard, in increasing order.
    pub fn tasks(&self, total: usize) -> impl Iterator<Item = usize> + use<> {
        (self.index..total).step_by(self.count)
    }

    /// `true` for the whole job (one shard).
    pub fn is_whole(&self) -> bool {
        self.count == 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The 64-bit FNV-1a hash of `bytes` as 16 hex digits: the content hash of shard
/// and checkpoint files.
pub fn content_hash(bytes: &[u8]) -> String {
    let mut h = crate::math::Fnv1a::new();
    h.bytes(bytes);
    format!("{:016x}", h.finish())
}

/// Why a set of shard parts cannot be merged; names the part at fault.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// One part is at fault.
    #[error("{path}: {message}")]
    Part {
        /// The part.
        path: String,
        /// What is wrong with it.
        message: String,
    },
    /// A part cannot be read (the input policy's error names it).
    #[error(transparent)]
    Read(#[from] crate::io::IoError),
    /// The set as a whole is wrong (a part is missing).
    #[error("merge: {0}")]
    Set(String),
}

impl MergeError {
    /// An error of the part at `path`.
    pub fn part(path: &Path, message: impl std::fmt::Display) -> MergeError {
        MergeError::Part {
            path: path.display().to_string(),
            message: message.to_string(),
        }
    }
}

/// The first field in which two serialisable values differ: `(field, a's value, b's value)`.
pub fn first_difference<S: Serialize>(a: &S, b: &S) -> (String, String, String) {
    differences(a, b)
        .into_iter()
        .next()
        .unwrap_or_else(|| ("settings".into(), "?".into(), "?".into()))
}

/// Every top-level field in which two serialisable values differ, by field name:
/// `(field, a's value, b's value)`. A changed setting and the counts derived from
/// it are then named together, whatever their order.
pub fn differences<S: Serialize>(a: &S, b: &S) -> Vec<(String, String, String)> {
    let (a, b) = (serde_json::to_value(a), serde_json::to_value(b));
    let (Ok(serde_json::Value::Object(a)), Ok(serde_json::Value::Object(b))) = (&a, &b) else {
        return Vec::new();
    };
    a.iter()
        .filter_map(|(key, va)| {
            let vb = b.get(key).unwrap_or(&serde_json::Value::Null);
            (va != vb).then(|| (key.clone(), va.to_string(), vb.to_string()))
        })
        .collect()
}

/// Checks that `parts` — (file, shard, settings) — are shards `0 … N-1` of one job,
/// each exactly once, all with the same `N` and settings equal to the first part's.
/// Returns `N`.
pub fn check_complete<S: Serialize + PartialEq>(parts: &[(&Path, Shard, &S)]) -> Result<usize, MergeError> {
    let Some(&(first_path, first, first_settings)) = parts.first() else {
        return Err(MergeError::Set("no parts given".into()));
    };
    let count = first.count;
    let mut seen: Vec<Option<&Path>> = vec![None; count];
    for &(path, shard, settings) in parts {
        if settings != first_settings {
            let (field, mine, theirs) = first_difference(settings, first_settings);
            return Err(MergeError::part(
                path,
                format!(
                    "was built with other settings than {}: {field} {mine} (there: {theirs})",
                    first_path.display()
                ),
            ));
        }
        if shard.count != count {
            return Err(MergeError::part(
                path,
                format!(
                    "is shard {shard}, but {} is one of {count} shards",
                    first_path.display()
                ),
            ));
        }
        if let Some(other) = seen[shard.index] {
            return Err(MergeError::part(
                path,
                format!("is shard {shard} again (duplicate of {})", other.display()),
            ));
        }
        seen[shard.index] = Some(path);
    }
    if let Some(missing) = seen.iter().position(Option::is_none) {
        let have: Vec<String> = (0..count)
            .filter(|&i| seen[i].is_some())
            .map(|i| format!("{i}/{count}"))
            .collect();
        return Err(MergeError::Set(format!(
            "shard {missing}/{count} is missing (got {})",
            have.join(", ")
        )));
    }
    Ok(count)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_tasks() {
        for count in 1..6 {
            let mut seen = vec![0; 17];
            for index in 0..count {
                let shard = Shard::new(index, count).unwrap();
                for t in shard.tasks(17) {
                    assert!(shard.owns(t));
                    seen[t] += 1;
                }
            }
            assert!(seen.iter().all(|&n| n == 1), "{count}: {seen:?}");
        }
    }

    #[test]
    fn parse_accepts_only_i_of_n() {
        assert_eq!(Shard::parse("2/5"), Ok(Shard { index: 2, count: 5 }));
        for bad in ["5/5", "0/0", "1", "-1/3", "a/b", "1/2/3", ""] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(Shard::parse("3/4").unwrap().to_string(), "3/4");
    }
}
