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
use crate::io::os_error;
use crate::io::policy::{Outputs, Sink};
use crate::math::Fnv1a;
use crate::memory::MemoryLimit;
use crate::model::Model;
use crate::shard::{Shard, differences};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Attitudes per checkpoint block: small enough that a kill loses little work, large
/// enough that the per-block overhead (a propagation round over every cube) is small.
pub const BLOCK_ATTITUDES: usize = 8;
const RECORD: RecordKind = RecordKind {
    magic: b"DEXCKPT\n",
    version: 1,
};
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
    /// Per cube, the block's pairs blocked by collision (absent without checks).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    blocked: Vec<u32>,
}

/// Why a checkpointed build failed.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// The checkpoint folder or one of its files does not belong to this build.
    #[error("{path}: {message}")]
    File {
        /// The file or folder.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A checkpoint file cannot be read or written (the error names it).
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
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
/// saved there by `outputs` at once (a later failure must not take back finished
/// work) and reused when the same build runs again. Refused when its
/// [`super::MapEstimate`] (for blocks of the share's attitudes) exceeds `limit`.
pub fn build_share(
    model: &Model,
    settings: &MapSettings,
    shard: Shard,
    checkpoint: Option<&Path>,
    limit: MemoryLimit,
    progress: &dyn Progress,
    outputs: &Outputs,
) -> Result<DexterityMap, CheckpointError> {
    let share = shard.tasks(settings.attitudes.len()).count();
    let block = if checkpoint.is_some() {
        share.min(BLOCK_ATTITUDES)
    } else {
        share
    };
    let mut prepared = Prepared::prepare(model, settings, limit, block, progress)?;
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
    open(dir, &meta, outputs)?;
    let mut blocks = Vec::new();
    for (n, chunk) in attitudes.chunks(BLOCK_ATTITUDES).enumerate() {
        let path = dir.join(format!("block-{n:05}.bin"));
        let block = match read_block(&path, n, chunk, prepared.cube_count()) {
            Some(block) => block,
            None => {
                let block = prepared.build_block(chunk, progress)?;
                let bytes = block_bytes(n, &block);
                write_now(&path, &bytes, outputs)?;
                block
            }
        };
        blocks.push(block);
    }
    Ok(prepared.finish(blocks)?)
}

/// Creates the folder for `meta`, or checks that it already belongs to it.
fn open(dir: &Path, meta: &Meta, outputs: &Outputs) -> Result<(), CheckpointError> {
    open_folder(dir, meta, outputs, |this, stored| {
        if stored.header != this.header {
            differences(&this.header, &stored.header)
        } else {
            differences(this, stored)
        }
    })
}

/// Creates the checkpoint folder `dir` for `meta` (written as `checkpoint.json`), or
/// checks that it already belongs to it: a folder of another run is refused, naming
/// the fields `differ(this, stored)` finds, so its finished units are never mixed in.
pub fn open_folder<M: Serialize + DeserializeOwned + PartialEq>(
    dir: &Path,
    meta: &M,
    outputs: &Outputs,
    differ: impl Fn(&M, &M) -> Vec<(String, String, String)>,
) -> Result<(), CheckpointError> {
    if dir.exists() && !dir.is_dir() {
        return Err(error(dir, "--checkpoint is not a directory"));
    }
    std::fs::create_dir_all(dir).map_err(|e| os_error(dir, "cannot create the checkpoint folder", e))?;
    let path = dir.join(META_FILE);
    if path.exists() {
        let text = read_file(&path)?;
        let stored: M = serde_json::from_slice(&text).map_err(|e| {
            error(
                &path,
                format!("not a dexspace checkpoint ({e}); remove the folder to start over"),
            )
        })?;
        if stored != *meta {
            let found: Vec<String> = differ(meta, &stored)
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
    Ok(write_now(&path, &bytes, outputs)?)
}

fn block_bytes(n: usize, block: &AttitudeBlock) -> Vec<u8> {
    let header = BlockHeader {
        block: n,
        attitudes: block.attitudes.clone(),
        stats: block.stats.clone(),
        blocked: block.blocked.clone(),
    };
    RECORD.bytes(&header, &words_bytes(&block.bits))
}

/// The finished block `n` with `attitudes` from `path`, or `None` when it is absent
/// or unusable (then it is built again: blocks are written atomically, so only an
/// edited file can be unusable).
fn read_block(path: &Path, n: usize, attitudes: &[usize], cubes: usize) -> Option<AttitudeBlock> {
    let bytes = read_file(path).ok()?;
    let (header, payload): (BlockHeader, _) = RECORD.read(&bytes)?;
    let words = attitudes.len().div_ceil(64) * cubes;
    let blocked_ok = header.blocked.is_empty() || header.blocked.len() == cubes;
    if header.block != n || header.attitudes != attitudes || payload.len() != 8 * words || !blocked_ok {
        return None;
    }
    Some(AttitudeBlock {
        attitudes: header.attitudes,
        bits: bytes_words(payload)?,
        stats: header.stats,
        blocked: header.blocked,
    })
}

/// A kind of record file (map blocks, tolerance and tolerant checkpoints, recover's
/// cache): its magic and the version this dexspace writes and reads.
#[derive(Debug, Clone, Copy)]
pub struct RecordKind {
    /// The first 8 bytes of every record of the kind.
    pub magic: &'static [u8; 8],
    /// The format version written after the magic.
    pub version: u32,
}

impl RecordKind {
    /// A record's bytes: the magic, u32 version, u64 JSON length, the JSON `header`,
    /// `payload`, and the FNV-1a of every byte before, all little-endian.
    pub fn bytes(&self, header: &impl Serialize, payload: &[u8]) -> Vec<u8> {
        let json = serde_json::to_vec(header).expect("record headers serialise");
        let mut out = Vec::with_capacity(28 + json.len() + payload.len());
        out.extend_from_slice(self.magic);
        out.extend_from_slice(&self.version.to_le_bytes());
        out.extend_from_slice(&(json.len() as u64).to_le_bytes());
        out.extend_from_slice(&json);
        out.extend_from_slice(payload);
        let mut h = Fnv1a::new();
        h.bytes(&out);
        out.extend_from_slice(&h.finish().to_le_bytes());
        out
    }

    /// The header and payload of a record ([`RecordKind::bytes`]), or `None` when the
    /// bytes are not a record of this kind or fail their checksum (truncated, edited).
    pub fn read<'a, H: DeserializeOwned>(&self, bytes: &'a [u8]) -> Option<(H, &'a [u8])> {
        let body = bytes.len().checked_sub(8)?;
        let mut h = Fnv1a::new();
        h.bytes(&bytes[..body]);
        if h.finish() != u64::from_le_bytes(bytes[body..].try_into().ok()?) || !bytes.starts_with(self.magic) {
            return None;
        }
        let at = self.magic.len();
        let found = u32::from_le_bytes(bytes.get(at..at + 4)?.try_into().ok()?);
        let len = usize::try_from(u64::from_le_bytes(bytes.get(at + 4..at + 12)?.try_into().ok()?)).ok()?;
        let json_end = (at + 12).checked_add(len)?;
        if found != self.version || json_end > body {
            return None;
        }
        let header = serde_json::from_slice(&bytes[at + 12..json_end]).ok()?;
        Some((header, &bytes[json_end..body]))
    }
}

/// The bytes of a checkpoint file, through the input policy (bounded; a FIFO or a
/// device never blocks the build).
pub fn read_file(path: &Path) -> Result<Vec<u8>, crate::io::IoError> {
    crate::io::input::read(path, crate::io::input::InputKind::Checkpoint)
}

/// Words as little-endian bytes.
pub fn words_bytes(words: &[u64]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

/// Little-endian bytes as words (`None` unless a whole number of words).
pub fn bytes_words(bytes: &[u8]) -> Option<Vec<u64>> {
    if bytes.len() % 8 != 0 {
        return None;
    }
    Some(
        bytes
            .chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect(),
    )
}

/// The block files of a checkpoint folder (for tests and progress reports).
pub fn finished_blocks(dir: &Path) -> Vec<PathBuf> {
    finished_files(dir, "block-")
}

/// The files `PREFIX*.bin` of a checkpoint folder, sorted.
pub fn finished_files(dir: &Path, prefix: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(prefix) && n.ends_with(".bin"))
        })
        .collect();
    files.sort();
    files
}

/// Writes a checkpoint file in place at once: through the policy itself, never a
/// set of a command's staged outputs.
pub fn write_now(path: &Path, bytes: &[u8], outputs: &Outputs) -> Result<(), crate::io::IoError> {
    outputs.write_atomic(path, |w| w.write_all(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::AttitudeSet;

    fn meta() -> Meta {
        let settings = MapSettings {
            voxel: crate::grid::VoxelSize::new(1.0).unwrap(),
            attitudes: AttitudeSet::euler_grid(120.0).unwrap(),
            samples: 1,
            seed: 1,
            effort: super::super::MapEffort::Fast,
            workspace: super::super::WorkspaceMode::Sampled,
            ik: MapSettings::default_ik(),
            method: crate::ik::IkMethod::Numeric,
            collision: None,
        };
        Meta {
            header: MapHeader::expected(&crate::model::builtin::paper_7r(), &settings),
            shard: Shard::WHOLE,
            block_attitudes: BLOCK_ATTITUDES,
            cubes: 1,
        }
    }

    /// A refused checkpoint file is named once: the policy's error used to be
    /// wrapped as text under the same path (`P: P: is a symlink …`).
    #[test]
    fn a_refused_checkpoint_file_is_named_once() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join(META_FILE);
        std::os::unix::fs::symlink(dir.path().join("missing/target"), &file).unwrap();
        let err = open(dir.path(), &meta(), &Outputs::default()).unwrap_err();
        let text = err.to_string();
        assert_eq!(text.matches(&*file.display().to_string()).count(), 1, "{text}");
        assert!(text.contains("refusing to replace the link"), "{text}");
    }

    /// A record reads back as written; any truncation, any flipped bit or another
    /// version is refused (FNV-1a's steps are bijections, so one changed byte always
    /// changes the checksum).
    #[test]
    fn a_record_reads_back_and_a_truncated_or_edited_one_is_refused() {
        let kind = RecordKind {
            magic: b"TESTREC\n",
            version: 3,
        };
        let bytes = kind.bytes(&vec![1u32, 2], &[9u8; 17]);
        let (header, payload): (Vec<u32>, _) = kind.read(&bytes).unwrap();
        assert_eq!((header, payload), (vec![1, 2], &[9u8; 17][..]));
        for n in 0..bytes.len() {
            assert!(kind.read::<Vec<u32>>(&bytes[..n]).is_none(), "truncated to {n}");
        }
        for i in 0..bytes.len() * 8 {
            let mut edited = bytes.clone();
            edited[i / 8] ^= 1 << (i % 8);
            assert!(kind.read::<Vec<u32>>(&edited).is_none(), "bit {i} flipped");
        }
        let other_version = RecordKind { version: 4, ..kind };
        assert!(other_version.read::<Vec<u32>>(&bytes).is_none());
        let other_magic = RecordKind {
            magic: b"OTHERREC",
            ..kind
        };
        assert!(other_magic.read::<Vec<u32>>(&bytes).is_none());
    }

    /// A record's bytes as the module docs lay them out, built here by hand with
    /// FNV-1a 64's published offset basis and prime.
    #[test]
    fn a_record_is_laid_out_as_documented() {
        let kind = RecordKind {
            magic: b"TESTREC\n",
            version: 3,
        };
        let mut want = b"TESTREC\n".to_vec();
        want.extend_from_slice(&[3, 0, 0, 0]);
        want.extend_from_slice(&[5, 0, 0, 0, 0, 0, 0, 0]);
        want.extend_from_slice(b"[1,2]");
        want.extend_from_slice(&[9u8; 2]);
        let fnv = want.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
            (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
        });
        want.extend_from_slice(&fnv.to_le_bytes());
        assert_eq!(kind.bytes(&vec![1u32, 2], &[9u8; 2]), want);
    }

    /// An OS error stays the source of the checkpoint error (it was only its text).
    #[test]
    fn a_folder_that_cannot_be_made_keeps_the_os_error_as_its_source() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("file");
        std::fs::write(&file, "").unwrap();
        let err = open(&file.join("ck"), &meta(), &Outputs::default()).unwrap_err();
        let os = std::error::Error::source(&err)
            .and_then(|s| s.downcast_ref::<std::io::Error>())
            .expect("the OS error is the source");
        assert_eq!(os.kind(), std::io::ErrorKind::NotADirectory);
        assert!(err.to_string().contains("cannot create the checkpoint folder"), "{err}");
    }
}
