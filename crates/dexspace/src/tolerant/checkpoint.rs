//! A tolerant build's checkpoint (`tolerant --checkpoint DIR`): the pre-failure map in
//! `DIR/pre` (a map checkpoint, [`crate::dexterity::checkpoint`]), then the tolerant
//! stage's cubes in blocks of [`BLOCK_CUBES`], each finished block saved at once as
//! `cubes-NNNNN.bin` (a checkpoint record: magic `DEXFTCK\n`, JSON of the block's
//! worst failures, its tolerant bits as u64 words). `checkpoint.json` records what the
//! stage depends on (the pre-failure map's header, the arm, the ranges, the scan's
//! settings); a folder of another build is refused, as `map --checkpoint` refuses one.
//! Each cube's result depends on that cube alone, so a resumed build is the
//! uninterrupted one, byte for byte.

use super::{SCAN_RESTARTS, Scanned, WorstFailure};
use crate::dexterity::checkpoint::{
    CheckpointError, RecordKind, bytes_words, open_folder, read_file, words_bytes, write_now,
};
use crate::dexterity::{DexterityMap, MapHeader};
use crate::io::policy::Outputs;
use crate::math::Real;
use crate::model::{JointLimits, Model};
use crate::shard::differences;
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Cubes per checkpoint block: the paper arm's cubes take up to a second or so each
/// to scan, so a kill loses a few seconds.
pub const BLOCK_CUBES: usize = 8;
/// The pre-failure map's checkpoint, inside the folder.
pub const PRE_FOLDER: &str = "pre";
const RECORD: RecordKind = RecordKind {
    magic: b"DEXFTCK\n",
    version: 1,
};

/// What a tolerant checkpoint's cube blocks belong to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Meta {
    /// The pre-failure map (the arm limited to the ranges).
    pre: MapHeader,
    /// [`Model::fingerprint`] of the arm with its own limits, hex.
    model_fingerprint: String,
    /// The ranges A (rad or m), model order.
    ranges: Vec<[Real; 2]>,
    scan_step: Real,
    scan_restarts: usize,
    block_cubes: usize,
    cubes: usize,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct BlockHeader {
    block: usize,
    first: usize,
    worst: Vec<Option<WorstFailure>>,
}

/// The tolerant stage's blocks in a checkpoint folder.
pub(super) struct CubeBlocks<'a> {
    dir: PathBuf,
    outputs: &'a Outputs,
    words: usize,
}

impl<'a> CubeBlocks<'a> {
    /// Opens (or creates) the folder's stage for `pre` of `model` limited to `limits`.
    pub(super) fn open(
        dir: &Path,
        model: &Model,
        pre: &DexterityMap,
        limits: &[JointLimits],
        scan_step: Real,
        outputs: &'a Outputs,
    ) -> Result<CubeBlocks<'a>, CheckpointError> {
        let meta = Meta {
            pre: pre.header(),
            model_fingerprint: format!("{:016x}", model.fingerprint()),
            ranges: limits.iter().map(|l| [l.lower, l.upper]).collect(),
            scan_step,
            scan_restarts: SCAN_RESTARTS,
            block_cubes: BLOCK_CUBES,
            cubes: pre.len(),
        };
        open_folder(dir, &meta, outputs, |this, stored| {
            if this.pre != stored.pre {
                differences(&this.pre, &stored.pre)
            } else {
                differences(this, stored)
            }
        })?;
        Ok(CubeBlocks {
            dir: dir.to_path_buf(),
            outputs,
            words: pre.words_per_cell(),
        })
    }

    fn path(&self, n: usize) -> PathBuf {
        self.dir.join(format!("cubes-{n:05}.bin"))
    }

    /// Block `n` (cubes `range`), `None` when absent or not that block's.
    pub(super) fn load(&self, n: usize, range: &Range<usize>) -> Option<Scanned> {
        let bytes = read_file(&self.path(n)).ok()?;
        let (header, payload): (BlockHeader, _) = RECORD.read(&bytes)?;
        let count = range.len();
        if header.block != n || header.first != range.start || header.worst.len() != count {
            return None;
        }
        let words = bytes_words(payload)?;
        if words.len() != count * self.words {
            return None;
        }
        let bits = words.chunks_exact(self.words).map(<[u64]>::to_vec).collect();
        Some((bits, header.worst))
    }

    /// Saves block `n` (cubes from `first`) at once.
    pub(super) fn save(&self, n: usize, first: usize, block: &Scanned) -> Result<(), CheckpointError> {
        let (bits, worst) = block;
        let header = BlockHeader {
            block: n,
            first,
            worst: worst.clone(),
        };
        let words: Vec<u64> = bits.iter().flatten().copied().collect();
        let bytes = RECORD.bytes(&header, &words_bytes(&words));
        Ok(write_now(&self.path(n), &bytes, self.outputs)?)
    }
}
