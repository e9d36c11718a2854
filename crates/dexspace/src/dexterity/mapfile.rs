//! The `.dexmap` file: a versioned, checksummed binary dexterity map.
//!
//! Layout (little-endian):
//! ```text
//! magic            8 bytes  "DEXMAP\r\n"
//! format_version   u32      MAP_FORMAT_VERSION
//! header_len       u64      then header_len bytes of JSON: {"header": MapHeader, "stats": MapStats}
//! cell_count       u64
//! words_per_cell   u32      ceil(attitudes / 64)
//! cells            cell_count × (i32 i, i32 j, i32 k, u32 samples, words_per_cell × u64 bitset)
//! quality          cell_count × f64, only when the header JSON has a "quality" key
//! blocked          cell_count × u32, only when the header JSON has "blocked": true
//! checksum         u64      FNV-1a of every byte before it
//! ```
//! Attitude `a` of a cube is reached when bit `a % 64` of word `a / 64` is set.
//! The quality section (`map --quality`, [`super::quality`]) is optional: a map
//! without it has exactly the bytes it had before the section existed. So is the
//! blocked section (per cube, the attitudes reached only in collision; maps built
//! with collision checks).

use super::{DexterityMap, MAP_FORMAT_VERSION, MapCell, MapHeader, MapQuality, MapStats, QualitySpec};
use crate::grid::GridKey;
use crate::io::input::{self, InputKind};
use crate::io::policy::Sink;
use crate::io::{IoError, file_error};
use crate::math::Fnv1a;
use serde::{Deserialize, Serialize};
use std::path::Path;

const MAGIC: &[u8; 8] = b"DEXMAP\r\n";

#[derive(Serialize, Deserialize)]
struct HeaderBlock {
    header: MapHeader,
    stats: MapStats,
    /// Present when the cell table is followed by a quality section.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    quality: Option<QualitySpec>,
    /// Present (true) when a blocked section follows.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    blocked: bool,
}

/// The one key of the header JSON that [`load`] reads before the whole file: whether
/// a quality section follows the cells (its size counts in the file's length).
#[derive(Deserialize)]
struct QualityProbe {
    #[serde(default)]
    quality: Option<serde::de::IgnoredAny>,
    #[serde(default)]
    blocked: bool,
}

/// Serialises a map to bytes.
pub fn to_bytes(map: &DexterityMap) -> Vec<u8> {
    let mut out = Vec::with_capacity(64 + map.len() * (16 + 8 * map.words_per_cell()));
    write_to(map, &mut out).expect("writing to memory does not fail");
    out
}

/// Bytes [`save`] hands to its writer at a time: a fine map is written through one
/// buffer of this size, not a copy of the whole file.
pub(crate) const SAVE_BUFFER: usize = 1 << 20;

/// Writes the bytes of [`to_bytes`] to `w` a buffer at a time, the checksum fed
/// along the way.
fn write_to(map: &DexterityMap, w: &mut dyn std::io::Write) -> std::io::Result<()> {
    let words = map.words_per_cell();
    let json = serde_json::to_vec(&HeaderBlock {
        header: map.header().clone(),
        stats: map.stats().clone(),
        quality: map.quality().map(|q| q.spec.clone()),
        blocked: map.blocked().is_some(),
    })
    .expect("headers serialise");
    let mut h = Fnv1a::new();
    let mut out = Vec::with_capacity(SAVE_BUFFER);
    let flush = |out: &mut Vec<u8>, h: &mut Fnv1a, w: &mut dyn std::io::Write| {
        h.bytes(out);
        let written = w.write_all(out);
        out.clear();
        written
    };
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&MAP_FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(json.len() as u64).to_le_bytes());
    out.extend_from_slice(&json);
    out.extend_from_slice(&(map.len() as u64).to_le_bytes());
    out.extend_from_slice(&(words as u32).to_le_bytes());
    for (n, c) in map.cells().iter().enumerate() {
        if out.len() + 16 + 8 * words > SAVE_BUFFER {
            flush(&mut out, &mut h, w)?;
        }
        for v in [c.key.i, c.key.j, c.key.k] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&c.samples.to_le_bytes());
        for word in map.cell_bits(n) {
            out.extend_from_slice(&word.to_le_bytes());
        }
    }
    if let Some(q) = map.quality() {
        for v in &q.values {
            if out.len() + 8 > SAVE_BUFFER {
                flush(&mut out, &mut h, w)?;
            }
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    for b in map.blocked().unwrap_or_default() {
        if out.len() + 4 > SAVE_BUFFER {
            flush(&mut out, &mut h, w)?;
        }
        out.extend_from_slice(&b.to_le_bytes());
    }
    flush(&mut out, &mut h, w)?;
    w.write_all(&h.finish().to_le_bytes())
}

/// Writes a map atomically to `out` (an [`super::policy::Outputs`] policy or a set of it).
pub fn save(map: &DexterityMap, path: &Path, out: &impl Sink) -> Result<(), IoError> {
    out.write_atomic(path, |w| write_to(map, w))
}

/// Little-endian reads from a byte slice, `None` past its end: the reader of map
/// files and of map shards (`dexterity::shard`).
pub(crate) struct Reader<'a> {
    /// The bytes read.
    pub(crate) bytes: &'a [u8],
    /// The position of the next read.
    pub(crate) at: usize,
}

impl<'a> Reader<'a> {
    /// The next `n` bytes.
    pub(crate) fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.at.checked_add(n)?;
        let s = self.bytes.get(self.at..end)?;
        self.at = end;
        Some(s)
    }
    /// The next `u32`.
    pub(crate) fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
    /// The next `i32`.
    pub(crate) fn i32(&mut self) -> Option<i32> {
        Some(i32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
    /// The next `u64`.
    pub(crate) fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
}

/// Parses a map from bytes; `path` names the source in errors.
pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<DexterityMap, IoError> {
    let bad = |m: &str| file_error(path, m);
    let mut r = checked_body(bytes, path)?;
    let header_len = r.u64().ok_or_else(|| bad("truncated header"))? as usize;
    let json = r.take(header_len).ok_or_else(|| bad("truncated header"))?;
    let block: HeaderBlock =
        serde_json::from_slice(json).map_err(|e| file_error(path, format!("malformed map header: {e}")))?;
    if block.header.format_version != MAP_FORMAT_VERSION {
        return Err(bad("header format version does not match the file's"));
    }
    let cells = read_cells(&mut r, &block, path)?;
    let count = cells.len();
    let values = match &block.quality {
        None => None,
        Some(_) => Some(
            (0..count)
                .map(|_| r.u64().map(f64::from_bits))
                .collect::<Option<Vec<f64>>>()
                .ok_or_else(|| bad("truncated quality section"))?,
        ),
    };
    let blocked = match block.blocked {
        false => None,
        true => Some(
            (0..count)
                .map(|_| r.u32())
                .collect::<Option<Vec<u32>>>()
                .ok_or_else(|| bad("truncated blocked section"))?,
        ),
    };
    if r.at != r.bytes.len() {
        return Err(bad("trailing bytes after the cell table"));
    }
    let mut map = DexterityMap::from_parts(block.header, block.stats, cells).map_err(|e| file_error(path, e))?;
    if let (Some(spec), Some(values)) = (block.quality, values) {
        map = map
            .with_quality(MapQuality { spec, values })
            .map_err(|e| file_error(path, e))?;
    }
    match blocked {
        // Cells come sorted by (k, j, i) in the file as in the map.
        Some(b) => map.with_blocked(b).map_err(|e| file_error(path, e)),
        None => Ok(map),
    }
}

/// The reader of a map file's body (all but the trailing checksum), placed after the
/// format version, once the magic bytes, the version and the checksum are checked
/// (in that order, so an old or foreign file says so rather than "corrupt").
fn checked_body<'a>(bytes: &'a [u8], path: &Path) -> Result<Reader<'a>, IoError> {
    let bad = |m: &str| file_error(path, m);
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(bad("not a dexspace map file (wrong magic bytes)"));
    }
    if bytes.len() < MAGIC.len() + 4 + 8 + 8 {
        return Err(bad("truncated map file"));
    }
    let body_len = bytes.len() - 8;
    let stored = u64::from_le_bytes(bytes[body_len..].try_into().expect("8 bytes"));
    let mut h = Fnv1a::new();
    h.bytes(&bytes[..body_len]);
    let mut r = Reader {
        bytes: &bytes[..body_len],
        at: MAGIC.len(),
    };
    let version = r.u32().ok_or_else(|| bad("truncated map file"))?;
    if version != MAP_FORMAT_VERSION {
        return Err(file_error(
            path,
            format!(
                "map format version {version} is not supported (this dexspace reads version {MAP_FORMAT_VERSION}); rebuild the map"
            ),
        ));
    }
    if h.finish() != stored {
        return Err(bad("checksum mismatch: the map file is corrupt or truncated"));
    }
    Ok(r)
}

/// The cell table (count, words per cell, then each cell's key, samples and bitset),
/// its size checked against the bytes left (with the quality and blocked sections
/// `block` announces) before anything is allocated: a corrupt count or width must not
/// ask for gigabytes.
fn read_cells(r: &mut Reader<'_>, block: &HeaderBlock, path: &Path) -> Result<Vec<(MapCell, Vec<u64>)>, IoError> {
    let bad = |m: &str| file_error(path, m);
    let count = r.u64().ok_or_else(|| bad("truncated cell table"))? as usize;
    let words = r.u32().ok_or_else(|| bad("truncated cell table"))? as usize;
    if words != block.header.attitude_count.div_ceil(64) {
        return Err(bad("bitset width does not match the header's attitude count"));
    }
    let per_cell = 16 + if block.quality.is_some() { 8 } else { 0 } + if block.blocked { 4 } else { 0 };
    let cell_bytes = words.checked_mul(8).and_then(|w| w.checked_add(per_cell));
    if cell_bytes.and_then(|b| b.checked_mul(count)) != Some(r.bytes.len() - r.at) {
        return Err(bad(
            "cell table size does not match the file length (truncated or corrupt)",
        ));
    }
    let mut cells = Vec::with_capacity(count);
    for _ in 0..count {
        let (i, j, k) = (r.i32(), r.i32(), r.i32());
        let samples = r.u32();
        let (Some(i), Some(j), Some(k), Some(samples)) = (i, j, k, samples) else {
            return Err(bad("truncated cell table"));
        };
        let mut bits = Vec::with_capacity(words);
        for _ in 0..words {
            bits.push(r.u64().ok_or_else(|| bad("truncated cell table"))?);
        }
        cells.push((
            MapCell {
                key: GridKey::new(i, j, k),
                samples,
                reached: 0,
            },
            bits,
        ));
    }
    Ok(cells)
}

/// `true` if `path` starts with the map magic bytes (whatever its version or state).
pub fn looks_like_map(path: &Path) -> bool {
    input::open(path, InputKind::Map)
        .and_then(|mut f| f.read_vec(MAGIC.len() as u64, "magic bytes"))
        .is_ok_and(|m| m == MAGIC)
}

/// Bytes before the header JSON: magic, format version, header length.
const PREAMBLE: u64 = MAGIC.len() as u64 + 4 + 8;
/// Bytes between the header JSON and the cells: cell count, words per cell.
const TABLE_PREAMBLE: u64 = 8 + 4;
/// Bytes of a cell besides its bitset: i, j, k, samples.
const CELL_FIXED: u64 = 16;
/// Bytes of a cell's value in the quality section (f64).
const QUALITY_VALUE: u64 = 8;
/// Bytes of a cell's value in the blocked section (u32).
const BLOCKED_VALUE: u64 = 4;
/// Largest header JSON accepted (bytes): a header is a few KiB; the bound keeps a
/// forged length on a FIFO from asking for gigabytes before the checksum is seen.
const MAX_HEADER_BYTES: u64 = 16 << 20;
/// The trailing checksum.
const CHECKSUM: u64 = 8;

/// Reads a map file by the input policy ([`super::input`], [`InputKind::Map`]): a
/// FIFO or device is read with the map limit and never waited on forever, and the
/// sizes the file announces (header length, cell count × cell size) are checked
/// against the limit and the file's length before anything is allocated for them.
/// A caller that writes outputs too protects `path` ([`super::policy::Outputs::protect`]),
/// unless its outputs may replace the map (a cache it rebuilds, e.g. the demo's maps).
pub fn load(path: &Path) -> Result<DexterityMap, IoError> {
    let mut input = input::open(path, InputKind::Map)?;
    let mut bytes = input.read_vec(MAGIC.len() as u64, "magic bytes").map_err(|e| {
        // A file shorter than the magic is not a map either.
        if input.size().is_some_and(|s| s < MAGIC.len() as u64) {
            file_error(path, "not a dexspace map file (too short for the magic bytes)")
        } else {
            e
        }
    })?;
    if bytes != MAGIC {
        return Err(file_error(path, "not a dexspace map file (wrong magic bytes)"));
    }
    bytes.extend(input.read_vec(PREAMBLE - MAGIC.len() as u64, "header")?);
    let header_len = u64::from_le_bytes(bytes[PREAMBLE as usize - 8..].try_into().expect("8 bytes"));
    if header_len > MAX_HEADER_BYTES {
        return Err(file_error(
            path,
            format!("its header announces {header_len} bytes of JSON, more than {MAX_HEADER_BYTES}: corrupt or forged"),
        ));
    }
    bytes.extend(input.read_vec(header_len, "header")?);
    // A malformed header is reported by `from_bytes`; here it only means no
    // optional sections.
    let probe = serde_json::from_slice::<QualityProbe>(&bytes[PREAMBLE as usize..]).ok();
    let quality = probe.as_ref().is_some_and(|p| p.quality.is_some());
    let blocked = probe.is_some_and(|p| p.blocked);
    bytes.extend(input.read_vec(TABLE_PREAMBLE, "cell table")?);
    let at = bytes.len();
    let count = u64::from_le_bytes(bytes[at - 12..at - 4].try_into().expect("8 bytes"));
    let words = u64::from(u32::from_le_bytes(bytes[at - 4..].try_into().expect("4 bytes")));
    let cells = words
        .checked_mul(8)
        .and_then(|w| {
            w.checked_add(
                CELL_FIXED + if quality { QUALITY_VALUE } else { 0 } + if blocked { BLOCKED_VALUE } else { 0 },
            )
        })
        .and_then(|c| c.checked_mul(count));
    let total = cells.and_then(|c| c.checked_add(at as u64 + CHECKSUM));
    input.expect_total(total)?;
    let rest = total.expect("checked by expect_total") - at as u64;
    bytes.extend(input.read_vec(rest, "cell table")?);
    let mut extra = [0u8; 1];
    if std::io::Read::read(&mut input, &mut extra)
        .map_err(|e| file_error(path, format!("cannot read map file: {e}")))?
        > 0
    {
        return Err(file_error(path, "trailing bytes after the checksum (corrupt map file)"));
    }
    from_bytes(&bytes, path)
}
