//! Map shards: shard `I` of `N` of a map holds the bits of the attitudes
//! `a ≡ I (mod N)` in every workspace cube (see [`crate::shard`] and
//! docs/cluster.md). Every builder stage combines results of one attitude only, and
//! every IK query is seeded from `(seed, cube, attitude)`, so a shard's bits are the
//! unsharded map's bits of its attitudes and [`merge`] gives the unsharded map.
//!
//! A shard file (little-endian):
//! ```text
//! magic            8 bytes  "DEXSHRD\n"
//! format_version   u32      SHARD_FORMAT_VERSION
//! header_len       u64      then header_len bytes of JSON: {"header": MapHeader, "shard": Shard, "stats": MapStats}
//! cell_count       u64
//! words_per_cell   u32      ceil(owned attitudes / 64)
//! cells            cell_count × (i32 i, i32 j, i32 k, u32 samples, words_per_cell × u64 bitset)
//! content_hash     u64      FNV-1a of every byte before it
//! ```
//! Bit `m` of a cell's bitset is attitude `I + m·N`.

use super::mapfile::Reader;
use super::{DexterityMap, MapCell, MapHeader, MapStats};
use crate::grid::GridKey;
use crate::io::{IoError, write_atomic};
use crate::math::Fnv1a;
use crate::shard::{MergeError, Shard, check_complete};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"DEXSHRD\n";
/// Version of the shard file format.
pub const SHARD_FORMAT_VERSION: u32 = 1;

/// One shard's share of a map.
#[derive(Debug, Clone, PartialEq)]
pub struct MapShard {
    /// The header of the whole map.
    pub header: MapHeader,
    /// Which shard.
    pub shard: Shard,
    /// The shard's build statistics.
    pub stats: MapStats,
    /// Every workspace cube, in map order; `reached` counts the shard's attitudes.
    pub cells: Vec<MapCell>,
    /// [`MapShard::words`] words per cell: bit `m` is attitude `shard.index + m·shard.count`.
    pub bits: Vec<u64>,
}

#[derive(Serialize, Deserialize)]
struct HeaderBlock {
    header: MapHeader,
    shard: Shard,
    stats: MapStats,
}

impl MapShard {
    /// Attitudes this shard owns.
    pub fn owned(&self) -> usize {
        owned(self.shard, self.header.attitude_count)
    }

    /// Words per cell.
    pub fn words(&self) -> usize {
        self.owned().div_ceil(64)
    }

    /// The share of `shard` in `map`: the bits of its attitudes (a map built for one
    /// shard has no others set).
    pub fn of_map(map: &DexterityMap, shard: Shard) -> MapShard {
        let n_att = map.attitude_count();
        let words = owned(shard, n_att).div_ceil(64);
        let mut cells = Vec::with_capacity(map.len());
        let mut bits = vec![0u64; map.len() * words];
        for (n, cell) in map.cells().iter().enumerate() {
            let full = map.cell_bits(n);
            let own = &mut bits[n * words..(n + 1) * words];
            for (m, a) in shard.tasks(n_att).enumerate() {
                if full[a / 64] >> (a % 64) & 1 == 1 {
                    own[m / 64] |= 1 << (m % 64);
                }
            }
            cells.push(MapCell {
                reached: own.iter().map(|w| w.count_ones()).sum(),
                ..*cell
            });
        }
        MapShard {
            header: map.header(),
            shard,
            stats: map.stats().clone(),
            cells,
            bits,
        }
    }

    /// The file's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let words = self.words();
        let json = serde_json::to_vec(&HeaderBlock {
            header: self.header.clone(),
            shard: self.shard,
            stats: self.stats.clone(),
        })
        .expect("headers serialise");
        let mut out = Vec::with_capacity(64 + json.len() + self.cells.len() * (16 + 8 * words));
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&SHARD_FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(json.len() as u64).to_le_bytes());
        out.extend_from_slice(&json);
        out.extend_from_slice(&(self.cells.len() as u64).to_le_bytes());
        out.extend_from_slice(&(words as u32).to_le_bytes());
        for (n, c) in self.cells.iter().enumerate() {
            for v in [c.key.i, c.key.j, c.key.k] {
                out.extend_from_slice(&v.to_le_bytes());
            }
            out.extend_from_slice(&c.samples.to_le_bytes());
            for w in &self.bits[n * words..(n + 1) * words] {
                out.extend_from_slice(&w.to_le_bytes());
            }
        }
        let mut h = Fnv1a::new();
        h.bytes(&out);
        out.extend_from_slice(&h.finish().to_le_bytes());
        out
    }

    /// Parses a shard file; `path` names it in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<MapShard, MergeError> {
        let bad = |m: &str| MergeError::part(path, m);
        if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
            if bytes.starts_with(b"DEXMAP\r\n") {
                return Err(bad(
                    "is a whole map, not a shard part (build parts with `map --shard I/N`)",
                ));
            }
            return Err(bad("not a dexspace map shard (wrong magic bytes)"));
        }
        if bytes.len() < MAGIC.len() + 4 + 8 + 8 {
            return Err(bad("truncated shard file"));
        }
        let body_len = bytes.len() - 8;
        let mut h = Fnv1a::new();
        h.bytes(&bytes[..body_len]);
        if h.finish() != u64::from_le_bytes(bytes[body_len..].try_into().expect("8 bytes")) {
            return Err(bad("content hash mismatch: the shard is corrupt or truncated"));
        }
        let mut r = Reader {
            bytes: &bytes[..body_len],
            at: MAGIC.len(),
        };
        let version = r.u32().ok_or_else(|| bad("truncated shard file"))?;
        if version != SHARD_FORMAT_VERSION {
            return Err(MergeError::part(
                path,
                format!("shard format version {version} is not supported (this dexspace reads {SHARD_FORMAT_VERSION})"),
            ));
        }
        let header_len = r.u64().ok_or_else(|| bad("truncated header"))? as usize;
        let json = r.take(header_len).ok_or_else(|| bad("truncated header"))?;
        let block: HeaderBlock =
            serde_json::from_slice(json).map_err(|e| MergeError::part(path, format!("malformed shard header: {e}")))?;
        let shard = Shard::new(block.shard.index, block.shard.count).map_err(|e| MergeError::part(path, e))?;
        let count = r.u64().ok_or_else(|| bad("truncated cell table"))? as usize;
        let words = r.u32().ok_or_else(|| bad("truncated cell table"))? as usize;
        if words != owned(shard, block.header.attitude_count).div_ceil(64) {
            return Err(bad("bitset width does not match the shard's attitude count"));
        }
        let cell_bytes = words.checked_mul(8).and_then(|w| w.checked_add(16));
        if cell_bytes.and_then(|b| b.checked_mul(count)) != Some(body_len - r.at) {
            return Err(bad("cell table size does not match the file length"));
        }
        let mut cells = Vec::with_capacity(count);
        let mut bits = Vec::with_capacity(count * words);
        for _ in 0..count {
            let (i, j, k, samples) = (r.i32(), r.i32(), r.i32(), r.u32());
            let (Some(i), Some(j), Some(k), Some(samples)) = (i, j, k, samples) else {
                return Err(bad("truncated cell table"));
            };
            let mut reached = 0;
            for _ in 0..words {
                let w = r.u64().ok_or_else(|| bad("truncated cell table"))?;
                reached += w.count_ones();
                bits.push(w);
            }
            cells.push(MapCell {
                key: GridKey::new(i, j, k),
                samples,
                reached,
            });
        }
        Ok(MapShard {
            header: block.header,
            shard,
            stats: block.stats,
            cells,
            bits,
        })
    }

    /// Writes the shard file atomically.
    pub fn save(&self, path: &Path) -> Result<(), IoError> {
        let bytes = self.to_bytes();
        write_atomic(path, |w| w.write_all(&bytes))
    }

    /// Reads a shard file by the input policy (bounded like a map) and notes it
    /// as an input of this run, so the merged output may not replace it.
    pub fn load(path: &Path) -> Result<MapShard, MergeError> {
        let bytes = crate::io::input::read(path, crate::io::input::InputKind::Map)?;
        crate::io::policy::note_input(path);
        MapShard::from_bytes(&bytes, path)
    }
}

/// The statistics of two shares of one build: IK effort adds up, since each query
/// belongs to one attitude.
fn combined(a: &MapStats, b: &MapStats) -> MapStats {
    a.combined(b)
}

fn owned(shard: Shard, attitudes: usize) -> usize {
    shard.tasks(attitudes).count()
}

/// Merges shard files into the map an unsharded build writes: checks that the parts
/// are shards `0 … N-1` of one build, each once, with identical headers and the same
/// workspace cubes, then interleaves their attitudes.
pub fn merge(parts: &[(PathBuf, MapShard)]) -> Result<DexterityMap, MergeError> {
    let checks: Vec<(&Path, Shard, &MapHeader)> =
        parts.iter().map(|(p, s)| (p.as_path(), s.shard, &s.header)).collect();
    check_complete(&checks)?;
    let (first_path, first) = &parts[0];
    for (path, part) in parts {
        let same = part.cells.len() == first.cells.len()
            && part
                .cells
                .iter()
                .zip(&first.cells)
                .all(|(a, b)| a.key == b.key && a.samples == b.samples);
        if !same {
            return Err(MergeError::part(
                path,
                format!(
                    "has other workspace cubes than {} (same settings: corrupt?)",
                    first_path.display()
                ),
            ));
        }
    }
    let header = first.header.clone();
    let words = header.attitude_count.div_ceil(64);
    let mut stats = MapStats::default();
    let mut cells_bits: Vec<(MapCell, Vec<u64>)> = first.cells.iter().map(|c| (*c, vec![0u64; words])).collect();
    for (_, part) in parts {
        stats = combined(&stats, &part.stats);
        let own = part.words();
        for (n, (_, full)) in cells_bits.iter_mut().enumerate() {
            let bits = &part.bits[n * own..(n + 1) * own];
            for (m, a) in part.shard.tasks(header.attitude_count).enumerate() {
                if bits[m / 64] >> (m % 64) & 1 == 1 {
                    full[a / 64] |= 1 << (a % 64);
                }
            }
        }
    }
    DexterityMap::from_parts(header, stats, cells_bits).map_err(|e| MergeError::part(first_path, e))
}
