//! recover's map cache (`recover --cache DIR`, `tolerance --cache DIR`; docs/recover.md):
//! the cubes a [`LazySpace`] decided, kept in `DIR` for later recoveries of the same
//! locked arm.
//!
//! Recover never builds a whole degraded map: the search decides only the cubes it
//! looks at. So the cache holds those cubes, one entry per lazy space, named by its
//! [`LazySpace::fingerprint`] (the locked arm, the box, the attitudes, the decider):
//! `DIR/lazy-FINGERPRINT.dexcubes`. An entry is a checkpoint record (magic
//! `DEXCUBES`, u32 version, JSON header, payload, FNV-1a;
//! [`crate::dexterity::checkpoint::RecordKind`]) whose payload is, per cube, its
//! index in the box (u64) and its reached attitudes as u64 words.
//!
//! - **Reading** goes through the input policy, bounded by the largest entry the box
//!   can have; an entry that fails its checksum, is of another fingerprint or of the
//!   wrong size is ignored with a warning, and its cubes are decided again (then the
//!   entry is rewritten).
//! - **Writing** goes through the output policy: a temporary file renamed over the
//!   entry, so a reader (another process filling the same cache) sees the old entry
//!   or the complete new one, never half of one. Before writing, the entry on disk is
//!   read again and merged in; two writers at once can still lose each other's new
//!   cubes (the last rename wins), never correctness: an entry holds only cubes
//!   decided exactly as this space decides them.
//! - A cube from the cache is the cube the space would decide (each cube's answer
//!   depends on the cube alone), so a recovery with a cache is the recovery without.

use super::LazySpace;
use crate::dexterity::checkpoint::RecordKind;
use crate::io::input::{InputKind, open_limited};
use crate::io::policy::{Outputs, Sink};
use crate::planner::DexteritySpace;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

const RECORD: RecordKind = RecordKind {
    magic: b"DEXCUBES",
    version: 1,
};
/// Bytes allowed for an entry's header beside its cubes.
const HEADER_BYTES: u64 = 64 * 1024;

/// Decided cubes: `(index in the box, reached per attitude)`.
type Cubes = Vec<(usize, Vec<bool>)>;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Header {
    /// [`LazySpace::fingerprint`], hex.
    fingerprint: String,
    robot: String,
    /// Cubes in the box.
    box_cubes: usize,
    attitudes: usize,
    /// Cubes in the entry.
    cubes: usize,
}

/// A cache folder and what it did for one run (reused and decided cubes, warnings).
#[derive(Debug)]
pub struct MapCache<'a> {
    dir: PathBuf,
    outputs: &'a Outputs,
    reused: AtomicUsize,
    decided: AtomicUsize,
    warnings: Mutex<Vec<String>>,
}

impl<'a> MapCache<'a> {
    /// The cache in `dir` (created if missing), written through `outputs`.
    pub fn open(dir: &Path, outputs: &'a Outputs) -> Result<MapCache<'a>, crate::io::IoError> {
        if dir.exists() && !dir.is_dir() {
            return Err(crate::io::file_error(dir, "--cache is not a directory"));
        }
        std::fs::create_dir_all(dir).map_err(|e| crate::io::os_error(dir, "cannot create the cache folder", e))?;
        Ok(MapCache {
            dir: dir.to_path_buf(),
            outputs,
            reused: AtomicUsize::new(0),
            decided: AtomicUsize::new(0),
            warnings: Mutex::new(Vec::new()),
        })
    }

    /// The entry of a space of `fingerprint`.
    pub fn entry_path(&self, fingerprint: u64) -> PathBuf {
        self.dir.join(format!("lazy-{fingerprint:016x}.dexcubes"))
    }

    /// Cubes used from the cache so far (over every recovery of the run).
    pub fn reused(&self) -> usize {
        self.reused.load(Ordering::Relaxed)
    }

    /// Cubes decided (not found in the cache) so far.
    pub fn decided(&self) -> usize {
        self.decided.load(Ordering::Relaxed)
    }

    /// The warnings so far: entries ignored, entries that could not be written.
    pub fn warnings(&self) -> Vec<String> {
        self.lock_warnings().clone()
    }

    fn lock_warnings(&self) -> std::sync::MutexGuard<'_, Vec<String>> {
        // A list of plain strings: a panic elsewhere cannot leave it inconsistent.
        self.warnings.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn warn(&self, text: String) {
        self.lock_warnings().push(text);
    }

    /// Offers `space` the cubes of its entry.
    pub fn load(&self, space: &mut LazySpace<'_>) {
        let path = self.entry_path(space.fingerprint());
        if let Some(cubes) = self.read(&path, space) {
            space.preload(cubes);
        }
    }

    /// Records what `space` used: adds the cubes it decided to its entry (merged with
    /// the entry as it is on disk now). A failed write is a warning: the recovery
    /// stands without it.
    pub fn store(&self, space: &LazySpace<'_>, used: usize) {
        let computed = space.computed();
        self.decided.fetch_add(computed, Ordering::Relaxed);
        self.reused.fetch_add(used.saturating_sub(computed), Ordering::Relaxed);
        if computed == 0 {
            return;
        }
        let path = self.entry_path(space.fingerprint());
        // Entries are regular files: the policy would write through a FIFO or a
        // device, which a cache must never do.
        if std::fs::symlink_metadata(&path).is_ok_and(|m| !m.file_type().is_file()) {
            self.warn(format!(
                "{}: not a regular file; the cache entry is not written",
                path.display()
            ));
            return;
        }
        let mut cubes = space.known_cubes();
        if let Some(there) = self.read_quiet(&path, space) {
            cubes.extend(there);
            cubes.sort_by_key(|(n, _)| *n);
            cubes.dedup_by_key(|(n, _)| *n);
        }
        let header = Header {
            fingerprint: format!("{:016x}", space.fingerprint()),
            robot: space.model().name().to_string(),
            box_cubes: space.cube_count(),
            attitudes: space.attitude_count(),
            cubes: cubes.len(),
        };
        let bytes = RECORD.bytes(&header, &payload(&cubes));
        if let Err(e) = self.outputs.write_atomic(&path, |w| w.write_all(&bytes)) {
            self.warn(format!("cache entry not written: {e}"));
        }
    }

    fn read(&self, path: &Path, space: &LazySpace<'_>) -> Option<Cubes> {
        match self.parse(path, space) {
            Ok(cubes) => cubes,
            Err(why) => {
                self.warn(format!("{}: {why}; its cubes are decided again", path.display()));
                None
            }
        }
    }

    fn read_quiet(&self, path: &Path, space: &LazySpace<'_>) -> Option<Cubes> {
        self.parse(path, space).ok().flatten()
    }

    /// `Ok(None)`: no entry; `Err`: an entry that cannot be trusted.
    fn parse(&self, path: &Path, space: &LazySpace<'_>) -> Result<Option<Cubes>, String> {
        match std::fs::metadata(path) {
            Err(_) => return Ok(None),
            Ok(m) if !m.is_file() => return Err("not a regular file".into()),
            Ok(_) => {}
        }
        let words = space.attitude_count().div_ceil(64);
        let per_cube = 8 * (1 + words) as u64;
        let limit = HEADER_BYTES + per_cube * space.cube_count() as u64;
        let bytes = open_limited(path, InputKind::LazyCubes, limit)
            .and_then(|input| input.read_all())
            .map_err(|e| e.to_string())?;
        let (header, body): (Header, &[u8]) = RECORD
            .read(&bytes)
            .ok_or("not a complete cache entry (truncated or edited)")?;
        if header.fingerprint != format!("{:016x}", space.fingerprint()) || header.attitudes != space.attitude_count() {
            return Err(format!(
                "an entry of another space (fingerprint {}, {} attitudes)",
                header.fingerprint, header.attitudes
            ));
        }
        if body.len() as u64 != per_cube * header.cubes as u64 {
            return Err(format!(
                "{} bytes of cubes, not {} cubes' worth",
                body.len(),
                header.cubes
            ));
        }
        let word = |c: &[u8]| u64::from_le_bytes(c.try_into().expect("8 bytes"));
        let cubes = body
            .chunks_exact(per_cube as usize)
            .map(|c| {
                let n = usize::try_from(word(&c[..8])).unwrap_or(usize::MAX);
                let reached = (0..space.attitude_count())
                    .map(|a| word(&c[8 * (1 + a / 64)..8 * (2 + a / 64)]) >> (a % 64) & 1 == 1)
                    .collect();
                (n, reached)
            })
            .collect();
        Ok(Some(cubes))
    }
}

/// Per cube: its index (u64) and its reached attitudes as u64 words, little-endian.
fn payload(cubes: &[(usize, Vec<bool>)]) -> Vec<u8> {
    let mut out = Vec::new();
    for (n, reached) in cubes {
        out.extend_from_slice(&(*n as u64).to_le_bytes());
        for chunk in reached.chunks(64) {
            let w = chunk
                .iter()
                .enumerate()
                .fold(0u64, |w, (i, r)| w | (u64::from(*r) << i));
            out.extend_from_slice(&w.to_le_bytes());
        }
    }
    out
}
