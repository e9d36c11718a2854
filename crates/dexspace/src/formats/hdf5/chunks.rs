//! Chunked storage: the chunks cut from a dataset, filtered (shuffle, then deflate),
//! and indexed by a v1 B-tree of raw data chunks (specification III.A.1, node type 1).

use super::{Chunking, Dataset, FileBuf, Hdf5Error, UNDEFINED};

/// Indexed storage internal node K: every node of a chunk B-tree holds up to 2K
/// children. A version 0 superblock cannot store it, so readers take HDF5's default, 32.
pub(super) const CHUNK_K: usize = 32;

/// One key of a chunk B-tree: the stored (filtered) chunk's size, the filter mask (0:
/// every filter applied), and the chunk's offset in elements per dimension, followed
/// by an offset in the element-size dimension.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct ChunkKey {
    pub bytes: u32,
    pub offset: Vec<u64>,
}

impl ChunkKey {
    fn encode(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.bytes.to_le_bytes());
        out.extend_from_slice(&0u32.to_le_bytes());
        for o in &self.offset {
            out.extend_from_slice(&o.to_le_bytes());
        }
    }
}

/// Refuses a chunking that does not fit the dataset.
pub(super) fn check(dataset: &Dataset, chunking: &Chunking) -> Result<(), Hdf5Error> {
    let rank = dataset.shape.len();
    let fail = |what: String| Hdf5Error::Chunking {
        name: dataset.name.clone(),
        what,
    };
    if chunking.chunk.len() != rank || chunking.max.len() != rank {
        return Err(fail(format!(
            "chunk {:?} and maximum shape {:?} for rank {rank}",
            chunking.chunk, chunking.max
        )));
    }
    for d in 0..rank {
        let (c, n, m) = (chunking.chunk[d], dataset.shape[d], chunking.max[d]);
        if c == 0 || c > u64::from(u32::MAX) || m.is_some_and(|m| n > m || c > m) {
            return Err(fail(format!("dimension {d}: chunk {c}, size {n}, maximum {m:?}")));
        }
    }
    if chunking.deflate.is_some_and(|level| level > 9) {
        return Err(fail(format!("deflate level {:?} (0-9)", chunking.deflate)));
    }
    Ok(())
}

/// Shuffle (HDF5 filter 2): the first bytes of every element, then the second bytes,
/// and so on, which leaves runs for deflate where neighbours share high bytes.
pub(super) fn shuffle(data: &[u8], element: usize) -> Vec<u8> {
    let count = data.len() / element;
    let mut out = vec![0u8; data.len()];
    for (n, value) in data.chunks_exact(element).enumerate() {
        for (b, byte) in value.iter().enumerate() {
            out[b * count + n] = *byte;
        }
    }
    out
}

/// A chunk's bytes: the elements of the chunk at `origin`, row-major, with the part
/// past the dataset's shape zero (HDF5's default fill value).
fn cut(dataset: &Dataset, chunk: &[u64], origin: &[u64]) -> Vec<u8> {
    let size = dataset.float.size();
    let rank = chunk.len();
    let chunk_len: u64 = chunk.iter().product();
    let mut out = vec![0u8; chunk_len as usize * size];
    // Runs along the last dimension: (elements inside the shape) × size bytes each.
    let run = chunk[rank - 1].min(dataset.shape[rank - 1] - origin[rank - 1]) as usize;
    let mut index = vec![0u64; rank - 1];
    'runs: loop {
        let inside = (0..rank - 1).all(|d| origin[d] + index[d] < dataset.shape[d]);
        if inside {
            let (mut from, mut to) = (0u64, 0u64);
            for d in 0..rank - 1 {
                from = from * dataset.shape[d] + origin[d] + index[d];
                to = to * chunk[d] + index[d];
            }
            let from = (from * dataset.shape[rank - 1] + origin[rank - 1]) as usize * size;
            let to = (to * chunk[rank - 1]) as usize * size;
            out[to..to + run * size].copy_from_slice(&dataset.data[from..from + run * size]);
        }
        for d in (0..rank - 1).rev() {
            index[d] += 1;
            if index[d] < chunk[d] {
                continue 'runs;
            }
            index[d] = 0;
        }
        break;
    }
    out
}

/// The chunk origins in row-major order (the B-tree's key order), none for an empty
/// dataset.
fn origins(shape: &[u64], chunk: &[u64]) -> Vec<Vec<u64>> {
    if shape.contains(&0) {
        return Vec::new();
    }
    let counts: Vec<u64> = shape.iter().zip(chunk).map(|(n, c)| n.div_ceil(*c)).collect();
    let mut out = Vec::new();
    let mut index = vec![0u64; shape.len()];
    loop {
        out.push(index.iter().zip(chunk).map(|(i, c)| i * c).collect());
        let mut d = shape.len();
        loop {
            if d == 0 {
                return out;
            }
            d -= 1;
            index[d] += 1;
            if index[d] < counts[d] {
                break;
            }
            index[d] = 0;
        }
    }
}

/// Writes the dataset's chunks and their B-tree; returns the root node's address, or
/// the undefined address for a dataset without elements (no chunk is allocated).
pub(super) fn write_chunks(buf: &mut FileBuf, dataset: &Dataset, chunking: &Chunking) -> Result<u64, Hdf5Error> {
    let size = dataset.float.size();
    let mut leaves = Vec::new();
    for origin in origins(&dataset.shape, &chunking.chunk) {
        let mut bytes = cut(dataset, &chunking.chunk, &origin);
        if chunking.shuffle {
            bytes = shuffle(&bytes, size);
        }
        if let Some(level) = chunking.deflate {
            bytes = miniz_oxide::deflate::compress_to_vec_zlib(&bytes, level);
        }
        let stored = u32::try_from(bytes.len()).map_err(|_| Hdf5Error::Chunking {
            name: dataset.name.clone(),
            what: format!("a stored chunk of {} bytes (over 4 GiB)", bytes.len()),
        })?;
        let address = buf.put(&bytes);
        let mut offset = origin;
        offset.push(0);
        leaves.push((ChunkKey { bytes: stored, offset }, address));
    }
    let Some((last, _)) = leaves.last() else {
        return Ok(UNDEFINED);
    };
    // The last chunk's right key: one chunk further in every dimension (as HDF5 writes
    // it), the element-size dimension included.
    let mut dims = chunking.chunk.clone();
    dims.push(size as u64);
    let end = ChunkKey {
        bytes: 0,
        offset: last.offset.iter().zip(&dims).map(|(o, d)| o + d).collect(),
    };
    Ok(write_btree(buf, leaves, end, chunking.chunk.len() + 1))
}

/// Writes the B-tree over `entries` (key, child address) bottom-up: nodes of up to 2K
/// children, each level's nodes linked to their siblings; returns the root's address.
pub(super) fn write_btree(buf: &mut FileBuf, mut entries: Vec<(ChunkKey, u64)>, end: ChunkKey, dims: usize) -> u64 {
    let node_size = node_size(dims);
    let mut level = 0u8;
    loop {
        let groups: Vec<&[(ChunkKey, u64)]> = entries.chunks(2 * CHUNK_K).collect();
        let first = buf.next();
        let address = |n: usize| first + (n * node_size) as u64;
        let mut parents = Vec::with_capacity(groups.len());
        for (n, group) in groups.iter().enumerate() {
            let right_key = groups.get(n + 1).map_or(&end, |next| &next[0].0);
            let left = if n == 0 { UNDEFINED } else { address(n - 1) };
            let right = if n + 1 == groups.len() {
                UNDEFINED
            } else {
                address(n + 1)
            };
            let node = encode_node(level, (left, right), group, right_key, node_size);
            let at = buf.put(&node);
            debug_assert_eq!(at, address(n));
            parents.push((group[0].0.clone(), at));
        }
        if parents.len() == 1 {
            return parents[0].1;
        }
        entries = parents;
        level += 1;
    }
}

/// A chunk B-tree node's size (bytes), sized for 2K children: "TREE", type, level,
/// entry count, two sibling addresses, then 2K + 1 keys between 2K child addresses.
pub(super) fn node_size(dims: usize) -> usize {
    let key = 8 + 8 * dims;
    24 + 2 * CHUNK_K * 8 + (2 * CHUNK_K + 1) * key
}

/// One chunk B-tree node at `level` (0 for leaves, whose children are chunks).
fn encode_node(
    level: u8,
    siblings: (u64, u64),
    children: &[(ChunkKey, u64)],
    right_key: &ChunkKey,
    size: usize,
) -> Vec<u8> {
    let mut out = b"TREE".to_vec();
    out.extend_from_slice(&[1, level]);
    out.extend_from_slice(&(children.len() as u16).to_le_bytes());
    out.extend_from_slice(&siblings.0.to_le_bytes());
    out.extend_from_slice(&siblings.1.to_le_bytes());
    for (key, child) in children {
        key.encode(&mut out);
        out.extend_from_slice(&child.to_le_bytes());
    }
    right_key.encode(&mut out);
    out.resize(size, 0);
    out
}
