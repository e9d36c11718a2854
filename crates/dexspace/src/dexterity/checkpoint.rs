//! Resumable builds: a map (or one shard of it) built in blocks of attitudes, each
//! finished block saved atomically into a checkpoint folder. Run again after a kill,
//! the build loads the finished blocks and computes only the others; since every
//! attitude's bits are independent of the others ([`super::Prepared`]), the result
//! is the uninterrupted build's, bit for bit.
//!
//! The folder holds `checkpoint.json` (the map header, the shard, the block size and
//! the cube count: what the blocks belong to) and one `block-NNNNN.bin` per finished
//! block (little-endian: magic `DEXCKPT\n`, u32 version, u64 JSON length, JSON
//! `{"block", "attitudes", "stats"}`, the block's bits as u64 words, FNV-1a of every byte
//! before). A folder written for other settings or another shard is refused.

use super::{AttitudeBlock, DexterityMap, MapError, MapHeader, MapSettings, MapStats, Prepared, Progress};
use crate::math::Fnv1a;
use crate::model::Model;
use crate::shard::{Shard, differences};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Attitudes per checkpoint block: small enough that a kill loses little work, large
/// enough that the per-block overhead (a propagation round over every cube) is small.
pub const BLOCK_ATTITUDES: usize = 8;
const MAGIC: &[u8; 8] = b"DEXCKPT\n";
const VERSION: u32 = 1;
const META_FILE: &str = "checkpoint.json";

/// What a checkpoint folder belongs to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Meta {
    header: MapHeader,
    shard: Shard,
    block_attitudes: usize,
    cubes: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct BlockHeader {
    block: usize,
    attitudes: Vec<usize>,
    stats: MapStats,
}

/// Why a checkpointed build failed.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// The checkpoint folder or one of its files is refused or cannot be written.
    #[error("{path}: {message}")]
    File {
        /// The file or folder.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The build itself failed.
    #[error(transparent)]
    Map(#[from] MapError),
}

fn error(path: &Path, message: impl std::fmt::Display) -> CheckpointError {
    CheckpointError::File {
        path: path.display().to_string(),
        message: message.to_string(),
    }
}

/// Builds `shard`'s share of the map of `model` (the whole map for [`Shard::WHOLE`]):
/// a map whose other attitudes are unreached. With `checkpoint`, finished blocks are
/// saved there and reused when the same build runs again.
pub fn build_share(
    model: &Model,
    settings: &MapSettings,
    shard: Shard,
    checkpoint: Option<&Path>,
    progress: &dyn Progress,
) -> Result<DexterityMap, CheckpointError> {
    let mut prepared = Prepared::new(model, settings, progress)?;
    // Every shard repeats the workspace fill; only shard 0 counts its IK effort, so
    // the merged statistics equal the unsharded build's.
    if shard.index != 0 {
        prepared.forget_fill_stats();
    }
    let attitudes: Vec<usize> = shard.tasks(prepared.attitude_count()).collect();
    let Some(dir) = checkpoint else {
        let block = prepared.build_block(&attitudes, progress)?;
        return Ok(prepared.finish(vec![block])?);
    };
    let meta = Meta {
        header: prepared.header(),
        shard,
        block_attitudes: BLOCK_ATTITUDES,
        cubes: prepared.cube_count(),
    };
    open(dir, &meta)?;
    let mut blocks = Vec::new();
    for (n, chunk) in attitudes.chunks(BLOCK_ATTITUDES).enumerate() {
        let path = dir.join(format!("block-{n:05}.bin"));
        let block = match read_block(&path, n, chunk, prepared.cube_count()) {
            Some(block) => block,
            None => {
                let block = prepared.build_block(chunk, progress)?;
                let bytes = block_bytes(n, &block);
                write_now(&path, &bytes).map_err(|e| error(&path, e))?;
                block
            }
        };
        blocks.push(block);
    }
    Ok(prepared.finish(blocks)?)
}

/// Creates the folder for `meta`, or checks that it already belongs to it.
fn open(dir: &Path, meta: &Meta) -> Result<(), CheckpointError> {
    if dir.exists() && !dir.is_dir() {
        return Err(error(dir, "--checkpoint is not a directory"));
    }
    std::fs::create_dir_all(dir).map_err(|e| error(dir, format!("cannot create the checkpoint folder: {e}")))?;
    let path = dir.join(META_FILE);
    if path.exists() {
        let text = std::fs::read(&path).map_err(|e| error(&path, format!("cannot read: {e}")))?;
        let stored: Meta = serde_json::from_slice(&text).map_err(|e| {
            error(
                &path,
                format!("not a dexspace checkpoint ({e}); remove the folder to start over"),
            )
        })?;
        if stored != *meta {
            let found = if stored.header != meta.header {
                differences(&meta.header, &stored.header)
            } else {
                differences(meta, &stored)
            };
            let found: Vec<String> = found
                .iter()
                .map(|(field, this, there)| format!("{field} {there}, this build has {this}"))
                .collect();
            return Err(error(
                &path,
                format!(
                    "the checkpoint belongs to another build ({}); use another folder or remove it",
                    found.join("; ")
                ),
            ));
        }
        return Ok(());
    }
    let bytes = serde_json::to_vec_pretty(meta).expect("checkpoint metadata serialises");
    write_now(&path, &bytes).map_err(|e| error(&path, e))
}

fn block_bytes(n: usize, block: &AttitudeBlock) -> Vec<u8> {
    let json = serde_json::to_vec(&BlockHeader {
        block: n,
        attitudes: block.attitudes.clone(),
        stats: block.stats.clone(),
    })
    .expect("block headers serialise");
    let mut out = Vec::with_capacity(32 + json.len() + 8 * block.bits.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(json.len() as u64).to_le_bytes());
    out.extend_from_slice(&json);
    for w in &block.bits {
        out.extend_from_slice(&w.to_le_bytes());
    }
    let mut h = Fnv1a::new();
    h.bytes(&out);
    out.extend_from_slice(&h.finish().to_le_bytes());
    out
}

/// The finished block `n` with `attitudes` from `path`, or `None` when it is absent
/// or unusable (then it is built again: blocks are written atomically, so only an
/// edited file can be unusable).
fn read_block(path: &Path, n: usize, attitudes: &[usize], cubes: usize) -> Option<AttitudeBlock> {
    let bytes = std::fs::read(path).ok()?;
    let body = bytes.len().checked_sub(8)?;
    let mut h = Fnv1a::new();
    h.bytes(&bytes[..body]);
    if h.finish() != u64::from_le_bytes(bytes[body..].try_into().ok()?) || !bytes.starts_with(MAGIC) {
        return None;
    }
    let at = MAGIC.len();
    let version = u32::from_le_bytes(bytes.get(at..at + 4)?.try_into().ok()?);
    let len = u64::from_le_bytes(bytes.get(at + 4..at + 12)?.try_into().ok()?) as usize;
    let json_end = (at + 12).checked_add(len)?;
    let header: BlockHeader = serde_json::from_slice(bytes.get(at + 12..json_end)?).ok()?;
    let words = attitudes.len().div_ceil(64) * cubes;
    if version != VERSION || header.block != n || header.attitudes != attitudes || body - json_end != 8 * words {
        return None;
    }
    let bits = bytes[json_end..body]
        .chunks_exact(8)
        .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect();
    Some(AttitudeBlock {
        attitudes: header.attitudes,
        bits,
        stats: header.stats,
    })
}

/// The block files of a checkpoint folder (for tests and progress reports).
pub fn finished_blocks(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("block-") && n.ends_with(".bin"))
        })
        .collect();
    files.sort();
    files
}

/// Writes a checkpoint file in place at once, even inside a command's staged
/// outputs ([`crate::io::policy::staged`]): a later failure must not take back
/// finished work.
fn write_now(path: &Path, bytes: &[u8]) -> Result<(), crate::io::IoError> {
    crate::io::policy::unstaged(|| crate::io::write_atomic(path, |w| w.write_all(bytes)))
}
