//! The version 1 object header and the messages it holds (specification section IV.A).

use super::{Attribute, Chunking, Float};

/// Message types (specification IV.A.2).
pub(super) const DATASPACE: u16 = 0x0001;
pub(super) const DATATYPE: u16 = 0x0003;
pub(super) const FILL_VALUE: u16 = 0x0005;
pub(super) const LAYOUT: u16 = 0x0008;
pub(super) const FILTER_PIPELINE: u16 = 0x000B;
pub(super) const ATTRIBUTE: u16 = 0x000C;
pub(super) const SYMBOL_TABLE: u16 = 0x0011;

/// Filter identifiers (IV.A.2.l): deflate (zlib) and shuffle.
pub(super) const FILTER_DEFLATE: u16 = 1;
pub(super) const FILTER_SHUFFLE: u16 = 2;
/// Filter flag bit 0: optional (a reader may skip it where it fails), as HDF5's own
/// `H5Pset_deflate` and `H5Pset_shuffle` mark both.
const FILTER_OPTIONAL: u16 = 1;

/// Space allocation times of the fill value message: late (at the first write) for
/// contiguous data, incremental (chunk by chunk) for chunked data, HDF5's defaults.
const ALLOC_LATE: u8 = 2;
const ALLOC_INCREMENTAL: u8 = 3;
/// Fill value write time "if set" (HDF5's default).
const FILL_IF_SET: u8 = 2;

/// Layout classes (IV.A.2.i).
const LAYOUT_CONTIGUOUS: u8 = 1;
const LAYOUT_CHUNKED: u8 = 2;

/// `bytes` padded with zeros to a multiple of 8.
pub(super) fn pad8(mut bytes: Vec<u8>) -> Vec<u8> {
    bytes.resize(bytes.len().next_multiple_of(8), 0);
    bytes
}

/// A version 1 object header (IV.A.1.a): version 1, a reserved byte, the message
/// count (`u16`), the reference count (`u32`, 1), the header data size (`u32`) and 4
/// bytes aligning the messages; each message is its type (`u16`), its size (`u16`,
/// padding included), flags (`u8`), 3 reserved bytes and its data padded to 8 bytes.
pub(super) fn object_header(messages: &[(u16, Vec<u8>)]) -> Vec<u8> {
    let mut body = Vec::new();
    for (kind, data) in messages {
        let data = pad8(data.clone());
        body.extend_from_slice(&kind.to_le_bytes());
        body.extend_from_slice(&(data.len() as u16).to_le_bytes());
        body.extend_from_slice(&[0; 4]);
        body.extend_from_slice(&data);
    }
    let mut header = vec![1, 0];
    header.extend_from_slice(&(messages.len() as u16).to_le_bytes());
    header.extend_from_slice(&1u32.to_le_bytes());
    header.extend_from_slice(&(body.len() as u32).to_le_bytes());
    header.extend_from_slice(&[0; 4]);
    header.extend_from_slice(&body);
    header
}

/// A version 1 dataspace (IV.A.2.b): version, rank, flags (bit 0: maximum dimensions
/// follow), 5 reserved bytes, the dimensions and the maximum dimensions (`u64`,
/// unlimited as all bits set).
pub(super) fn dataspace(shape: &[u64], max: Option<&[Option<u64>]>) -> Vec<u8> {
    let mut out = vec![1, shape.len() as u8, u8::from(max.is_some()), 0, 0, 0, 0, 0];
    for d in shape {
        out.extend_from_slice(&d.to_le_bytes());
    }
    for m in max.unwrap_or_default() {
        out.extend_from_slice(&m.unwrap_or(super::UNDEFINED).to_le_bytes());
    }
    out
}

/// A version 1 floating-point datatype (IV.A.2.d): class 1 and version 1 in the first
/// byte, bit fields (little-endian, no padding, implied mantissa bit, the sign bit's
/// position), the size, and the bit offset, precision, exponent position and size,
/// mantissa position and size, and exponent bias of IEEE 754.
pub(super) fn datatype(float: Float) -> Vec<u8> {
    // (sign bit, exponent position, exponent bits, mantissa bits, bias)
    let (sign, exponent_at, exponent_bits, mantissa_bits, bias): (u8, u8, u8, u8, u32) = match float {
        Float::F32 => (31, 23, 8, 23, 127),
        Float::F64 => (63, 52, 11, 52, 1023),
    };
    let size = float.size() as u32;
    // Bits 4-5 of the first bit-field byte: 2 = the mantissa's leading 1 is implied.
    let mut out = vec![0x11, 0x20, sign, 0];
    out.extend_from_slice(&size.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&(8 * size as u16).to_le_bytes());
    out.extend_from_slice(&[exponent_at, exponent_bits, 0, mantissa_bits]);
    out.extend_from_slice(&bias.to_le_bytes());
    out
}

/// A version 2 fill value message (IV.A.2.f): HDF5's default fill value (zero), which
/// is "defined" with a size of 0.
pub(super) fn fill_value(chunked: bool) -> Vec<u8> {
    let alloc = if chunked { ALLOC_INCREMENTAL } else { ALLOC_LATE };
    vec![2, alloc, FILL_IF_SET, 1, 0, 0, 0, 0]
}

/// A version 3 contiguous layout (IV.A.2.i): the data's address and size.
pub(super) fn contiguous_layout(address: u64, size: u64) -> Vec<u8> {
    let mut out = vec![3, LAYOUT_CONTIGUOUS];
    out.extend_from_slice(&address.to_le_bytes());
    out.extend_from_slice(&size.to_le_bytes());
    out
}

/// A version 3 chunked layout: the rank + 1, the chunk B-tree's address and the chunk
/// shape (`u32` each) followed by the element size as its last dimension.
pub(super) fn chunked_layout(btree: u64, chunk: &[u64], element: usize) -> Vec<u8> {
    let mut out = vec![3, LAYOUT_CHUNKED, chunk.len() as u8 + 1];
    out.extend_from_slice(&btree.to_le_bytes());
    for c in chunk {
        out.extend_from_slice(&(*c as u32).to_le_bytes());
    }
    out.extend_from_slice(&(element as u32).to_le_bytes());
    out
}

/// A version 1 filter pipeline (IV.A.2.l), or `None` without filters: version, the
/// filter count and 6 reserved bytes, then per filter its id, name length (padded to 8,
/// NUL included), flags, client value count, name, values (`u32`) and, for an odd
/// count, 4 bytes of padding. Shuffle's value is the element size, deflate's the level.
pub(super) fn filter_pipeline(chunking: &Chunking, element: usize) -> Option<Vec<u8>> {
    let mut filters: Vec<(u16, &str, u32)> = Vec::new();
    if chunking.shuffle {
        filters.push((FILTER_SHUFFLE, "shuffle", element as u32));
    }
    if let Some(level) = chunking.deflate {
        filters.push((FILTER_DEFLATE, "deflate", u32::from(level)));
    }
    if filters.is_empty() {
        return None;
    }
    let mut out = vec![1, filters.len() as u8, 0, 0, 0, 0, 0, 0];
    for (id, name, value) in filters {
        let mut name = name.as_bytes().to_vec();
        name.push(0);
        let name = pad8(name);
        out.extend_from_slice(&id.to_le_bytes());
        out.extend_from_slice(&(name.len() as u16).to_le_bytes());
        out.extend_from_slice(&FILTER_OPTIONAL.to_le_bytes());
        out.extend_from_slice(&1u16.to_le_bytes());
        out.extend_from_slice(&name);
        out.extend_from_slice(&value.to_le_bytes());
        out.extend_from_slice(&[0; 4]);
    }
    Some(out)
}

/// A version 1 attribute (IV.A.2.m): version, a reserved byte, the sizes (`u16`) of the
/// name (NUL included), datatype and dataspace, then each of them padded to 8 bytes,
/// then the data.
pub(super) fn attribute(attribute: &Attribute) -> Vec<u8> {
    let mut name = attribute.name.as_bytes().to_vec();
    name.push(0);
    let datatype = datatype(attribute.float);
    let dataspace = dataspace(&[attribute.values.len() as u64], None);
    let mut out = vec![1, 0];
    for part in [&name, &datatype, &dataspace] {
        out.extend_from_slice(&(part.len() as u16).to_le_bytes());
    }
    for part in [name, datatype, dataspace] {
        out.extend_from_slice(&pad8(part));
    }
    for v in &attribute.values {
        match attribute.float {
            Float::F32 => out.extend_from_slice(&(*v as f32).to_le_bytes()),
            Float::F64 => out.extend_from_slice(&v.to_le_bytes()),
        }
    }
    out
}

/// A symbol table message (IV.A.2.r): the group's v1 B-tree and local heap addresses.
pub(super) fn symbol_table(btree: u64, heap: u64) -> Vec<u8> {
    let mut out = btree.to_le_bytes().to_vec();
    out.extend_from_slice(&heap.to_le_bytes());
    out
}
