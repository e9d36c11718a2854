//! `--shard I/N | auto` and `--shards N`: which share of a job this process computes
//! (`map --shard` writes its part in `map`).

use anyhow::{Context, Result, bail};
use dexspace::shard::Shard;

/// Environment variables `--shard auto` reads, in order of preference.
const INDEX_VARIABLES: [&str; 2] = ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"];
const COUNT_VARIABLE: &str = "SLURM_ARRAY_TASK_COUNT";
const MIN_VARIABLE: &str = "SLURM_ARRAY_TASK_MIN";

#[derive(Debug, Clone, clap::Args)]
pub(crate) struct ShardArgs {
    /// Compute only shard I of N (0-based), e.g. `3/8`, into a part for `dexspace merge`;
    /// `auto` takes I from SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX and N from
    /// SLURM_ARRAY_TASK_COUNT or --shards (default: none, the whole job).
    #[arg(long, value_name = "I/N|auto")]
    pub(crate) shard: Option<String>,
    /// Number of shards for `--shard auto` (Kubernetes: the Job's `completions`)
    /// (default: SLURM_ARRAY_TASK_COUNT).
    #[arg(long, value_name = "N", requires = "shard")]
    pub(crate) shards: Option<usize>,
}

fn variable(name: &str) -> Result<Option<usize>> {
    match std::env::var(name) {
        Ok(text) => Ok(Some(text.trim().parse().with_context(|| {
            format!("--shard auto: {name}={text:?} is not a non-negative integer")
        })?)),
        Err(_) => Ok(None),
    }
}

impl ShardArgs {
    /// The shard to compute, or `None` for the whole job.
    pub(crate) fn resolve(&self) -> Result<Option<Shard>> {
        let Some(spec) = &self.shard else {
            return Ok(None);
        };
        if spec != "auto" {
            if self.shards.is_some() {
                bail!("--shards applies only to --shard auto (--shard {spec} already says N)");
            }
            return Ok(Some(Shard::parse(spec).with_context(|| format!("--shard {spec}"))?));
        }
        let mut index = None;
        for name in INDEX_VARIABLES {
            if let Some(i) = variable(name)? {
                let offset = if name == INDEX_VARIABLES[0] {
                    variable(MIN_VARIABLE)?.unwrap_or(0)
                } else {
                    0
                };
                let Some(i) = i.checked_sub(offset) else {
                    bail!("--shard auto: {name}={i} is below {MIN_VARIABLE}={offset}");
                };
                index = Some((name, i));
                break;
            }
        }
        let Some((index_name, index)) = index else {
            bail!("--shard auto: neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set (give --shard I/N)");
        };
        let count = match (variable(COUNT_VARIABLE)?, self.shards) {
            (Some(env), Some(flag)) if env != flag => {
                bail!("--shards {flag} contradicts {COUNT_VARIABLE}={env}")
            }
            (Some(n), _) | (None, Some(n)) => n,
            (None, None) => bail!("--shard auto: {COUNT_VARIABLE} is not set; give --shards N"),
        };
        Shard::new(index, count)
            .with_context(|| format!("--shard auto: {index_name} gives shard {index}, but there are {count} shards"))
            .map(Some)
    }
}
