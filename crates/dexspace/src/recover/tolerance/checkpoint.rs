//! A tolerance scan's checkpoint (`tolerance --checkpoint DIR`): the cells, joints ×
//! instants in the scan's order, in blocks of [`BLOCK_CELLS`], each finished block
//! saved at once as `cells-NNNNN.bin` (a checkpoint record: magic `DEXTOLCK`, JSON of
//! its cells; [`crate::dexterity::checkpoint::RecordKind`]). `checkpoint.json`
//! records what the cells depend on (the arm, the trajectory, the goal, every setting
//! of the recoveries); a folder of another scan is refused, as `map --checkpoint`
//! refuses one. Every cell is decided alone, so a resumed scan's cells, and so its
//! outputs, are the uninterrupted scan's, byte for byte.

use super::{ScanStore, ToleranceCell, ToleranceTask};
use crate::dexterity::Progress;
use crate::dexterity::checkpoint::{CheckpointError, RecordKind, open_folder, read_file, write_now};
use crate::math::Real;
use crate::recover::{MapCache, NotRecoverable, RecoverError};
use crate::shard::{content_hash, differences};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Cells per checkpoint block: at 0.2–100 ms a cell, a kill loses a second or two of
/// work, and a block keeps both threads busy but at its end.
pub const BLOCK_CELLS: usize = 16;
const RECORD: RecordKind = RecordKind {
    magic: b"DEXTOLCK",
    version: 1,
};

/// What a tolerance checkpoint belongs to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Meta {
    tool_version: String,
    robot: String,
    model_fingerprint: String,
    /// Content hash of every row (rad / m, as checked).
    trajectory: String,
    rows: usize,
    /// The failing joints, 1-based in the robot file, in the scan's order.
    joints: Vec<usize>,
    instants: usize,
    /// Content hash of the rows scanned.
    instant_rows: String,
    goal: [Real; 3],
    /// `world_from_tool` of the goal, column-major.
    goal_attitude: Vec<Real>,
    voxel: Real,
    attitudes: String,
    seed: u64,
    /// Content hash of every setting of the recoveries (their `Debug` text).
    settings: String,
    block_cells: usize,
    cells: usize,
}

/// A cell as a checkpoint holds it (its reason by name).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct CellRecord {
    joint: usize,
    name: String,
    sample: usize,
    s: Real,
    lock_value: Real,
    recoverable: bool,
    reason: Option<String>,
    length: Option<Real>,
    extra: Option<Real>,
    min_dexterity: Option<Real>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct BlockHeader {
    block: usize,
    cells: Vec<CellRecord>,
}

impl CellRecord {
    fn of(c: &ToleranceCell) -> CellRecord {
        CellRecord {
            joint: c.joint,
            name: c.name.clone(),
            sample: c.sample,
            s: c.s,
            lock_value: c.lock_value,
            recoverable: c.recoverable,
            reason: c.reason.map(str::to_string),
            length: c.length,
            extra: c.extra,
            min_dexterity: c.min_dexterity,
        }
    }

    /// The cell, `None` for a reason this version does not know.
    fn cell(self) -> Option<ToleranceCell> {
        let reason = match &self.reason {
            None => None,
            Some(r) => Some(*NotRecoverable::KINDS.iter().find(|k| **k == r.as_str())?),
        };
        Some(ToleranceCell {
            joint: self.joint,
            name: self.name,
            sample: self.sample,
            s: self.s,
            lock_value: self.lock_value,
            recoverable: self.recoverable,
            reason,
            length: self.length,
            extra: self.extra,
            min_dexterity: self.min_dexterity,
        })
    }
}

fn hash_reals<'a>(values: impl Iterator<Item = &'a Real>) -> String {
    let bytes: Vec<u8> = values.flat_map(|v| v.to_bits().to_le_bytes()).collect();
    content_hash(&bytes)
}

impl ToleranceTask<'_> {
    fn meta(&self, cells: usize) -> Meta {
        let settings = &self.request.recover;
        Meta {
            tool_version: env!("CARGO_PKG_VERSION").to_string(),
            robot: self.model.name().to_string(),
            model_fingerprint: format!("{:016x}", self.model.fingerprint()),
            trajectory: hash_reals(self.rows.iter().flatten()),
            rows: self.rows.len(),
            joints: self
                .joints
                .iter()
                .map(|&j| self.model.joints()[j].source_index + 1)
                .collect(),
            instants: self.instants.len(),
            instant_rows: content_hash(
                &self
                    .instants
                    .iter()
                    .flat_map(|t| (*t as u64).to_le_bytes())
                    .collect::<Vec<_>>(),
            ),
            goal: self.goal.0,
            goal_attitude: self.goal.1.matrix().iter().copied().collect(),
            voxel: settings.voxel.get(),
            attitudes: settings.attitudes.spec_string(),
            seed: settings.seed,
            settings: content_hash(format!("{settings:?}").as_bytes()),
            block_cells: BLOCK_CELLS,
            cells,
        }
    }

    /// Every cell of `pairs` (joint, row), with finished blocks taken from and saved
    /// to `store`'s checkpoint folder when it has one.
    pub(super) fn scan(
        &self,
        pairs: &[(usize, usize)],
        progress: &dyn Progress,
        store: &ScanStore<'_>,
    ) -> Result<Vec<ToleranceCell>, RecoverError> {
        let Some(dir) = store.checkpoint else {
            return self.scan_block(pairs, progress, store.cache);
        };
        let outputs = store.outputs();
        open_folder(dir, &self.meta(pairs.len()), outputs, differences).map_err(RecoverError::Checkpoint)?;
        let mut cells = Vec::with_capacity(pairs.len());
        for (n, chunk) in pairs.chunks(BLOCK_CELLS).enumerate() {
            let path = dir.join(format!("cells-{n:05}.bin"));
            let block = match self.read_block(&path, n, chunk) {
                Some(block) => {
                    progress.advance(block.len() as u64);
                    block
                }
                None => {
                    let block = self.scan_block(chunk, progress, store.cache)?;
                    let header = BlockHeader {
                        block: n,
                        cells: block.iter().map(CellRecord::of).collect(),
                    };
                    write_now(&path, &RECORD.bytes(&header, &[]), outputs)
                        .map_err(|e| RecoverError::Checkpoint(CheckpointError::Io(e)))?;
                    block
                }
            };
            cells.extend(block);
        }
        Ok(cells)
    }

    /// The cells of `pairs`, in parallel.
    fn scan_block(
        &self,
        pairs: &[(usize, usize)],
        progress: &dyn Progress,
        cache: Option<&MapCache<'_>>,
    ) -> Result<Vec<ToleranceCell>, RecoverError> {
        use rayon::prelude::*;
        pairs
            .par_iter()
            .map(|&(j, t)| {
                let cell = self.cell(j, t, cache);
                progress.advance(1);
                cell
            })
            .collect()
    }

    /// Block `n` of `pairs` from `path`, `None` when absent or not that block's
    /// (blocks are written atomically: only an edited file is unusable).
    fn read_block(&self, path: &Path, n: usize, pairs: &[(usize, usize)]) -> Option<Vec<ToleranceCell>> {
        let bytes = read_file(path).ok()?;
        let (header, payload): (BlockHeader, _) = RECORD.read(&bytes)?;
        if header.block != n || header.cells.len() != pairs.len() || !payload.is_empty() {
            return None;
        }
        let cells: Vec<ToleranceCell> = header.cells.into_iter().map(CellRecord::cell).collect::<Option<_>>()?;
        let matches = cells
            .iter()
            .zip(pairs)
            .all(|(c, &(j, t))| c.joint == self.model.joints()[j].source_index + 1 && c.sample == t);
        matches.then_some(cells)
    }
}
