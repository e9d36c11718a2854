//! A small HDF5 writer, written from the HDF5 File Format Specification (version 3.0,
//! <https://support.hdfgroup.org/documentation/hdf5/latest/_f_m_t3.html>): groups of
//! floating-point datasets, each contiguous or chunked (with the shuffle and deflate
//! filters), and float-array attributes.
//!
//! Written by hand rather than with the `hdf5-pure` crate: the few structures below are
//! all dexspace writes, and that crate's 127 k lines were about a tenth of the CPU of a
//! clean build (issue #21).
//!
//! The file uses the format's original structures, the ones every HDF5 reader since
//! 1.0 opens and that HDF5 writes by default (`libver="earliest"`): a version 0
//! superblock, version 1 object headers, groups as symbol tables (a v1 B-tree of
//! symbol table nodes and a local heap of names), and chunk indexes as v1 B-trees of
//! raw data chunks. None of them carries a checksum. Offsets and lengths are 8 bytes,
//! every integer is little-endian, and every structure starts on an 8-byte boundary.
//!
//! Files: [`groups`] (superblock, local heap, symbol table node and group B-tree),
//! [`messages`] (the object header and its messages), [`chunks`] (filters and the
//! chunk B-tree).

mod chunks;
mod groups;
mod messages;
#[cfg(test)]
mod tests;

/// The undefined address (all bits set).
const UNDEFINED: u64 = u64::MAX;

/// Errors of encoding a file.
#[derive(Debug, thiserror::Error)]
pub enum Hdf5Error {
    /// A dataset's data is not its shape's element count times the element size.
    #[error("dataset `{name}`: {bytes} bytes of data for shape {shape:?} of {size}-byte elements")]
    DataSize {
        /// The dataset's name.
        name: String,
        /// Bytes given.
        bytes: usize,
        /// The shape.
        shape: Vec<u64>,
        /// The element size (bytes).
        size: usize,
    },
    /// A chunked dataset's chunk shape or maximum shape does not fit its shape.
    #[error("dataset `{name}`: {what}")]
    Chunking {
        /// The dataset's name.
        name: String,
        /// What is wrong.
        what: String,
    },
    /// A group holds more members than one symbol table node (8).
    #[error("group `{name}`: {count} members, at most {max} are written")]
    TooManyMembers {
        /// The group's name (`/` for the root).
        name: String,
        /// Members given.
        count: usize,
        /// The limit.
        max: usize,
    },
    /// A name is empty or holds `/` or NUL.
    #[error("invalid HDF5 name {0:?}")]
    Name(String),
}

/// An IEEE 754 little-endian floating-point element type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Float {
    /// `binary32` (numpy `float32`).
    F32,
    /// `binary64` (numpy `float64`).
    F64,
}

impl Float {
    /// The element size (bytes).
    pub fn size(self) -> usize {
        match self {
            Float::F32 => 4,
            Float::F64 => 8,
        }
    }
}

/// Chunked storage of a dataset (instead of contiguous).
#[derive(Debug, Clone, PartialEq)]
pub struct Chunking {
    /// The chunk shape (elements per dimension).
    pub chunk: Vec<u64>,
    /// The maximum shape: `None` is unlimited.
    pub max: Vec<Option<u64>>,
    /// The shuffle filter (bytes grouped by significance before deflating).
    pub shuffle: bool,
    /// The deflate (zlib) filter's level, 0-9.
    pub deflate: Option<u8>,
}

/// A float-array attribute.
#[derive(Debug, Clone, PartialEq)]
pub struct Attribute {
    /// Its name.
    pub name: String,
    /// The element type.
    pub float: Float,
    /// The values (a one-dimensional array), converted to `float`.
    pub values: Vec<f64>,
}

/// A dataset of floats.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// Its name in its group.
    pub name: String,
    /// The element type.
    pub float: Float,
    /// The shape (elements per dimension, slowest first).
    pub shape: Vec<u64>,
    /// The elements in row-major order, little-endian.
    pub data: Vec<u8>,
    /// Chunked storage, or `None` for contiguous.
    pub chunking: Option<Chunking>,
    /// Its attributes.
    pub attributes: Vec<Attribute>,
}

impl Dataset {
    /// A contiguous `float64` dataset without attributes.
    pub fn f64(name: &str, shape: &[u64], values: &[f64]) -> Dataset {
        Dataset::new(
            name,
            Float::F64,
            shape,
            values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        )
    }

    /// A contiguous `float32` dataset without attributes.
    pub fn f32(name: &str, shape: &[u64], values: &[f32]) -> Dataset {
        Dataset::new(
            name,
            Float::F32,
            shape,
            values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        )
    }

    fn new(name: &str, float: Float, shape: &[u64], data: Vec<u8>) -> Dataset {
        Dataset {
            name: name.to_string(),
            float,
            shape: shape.to_vec(),
            data,
            chunking: None,
            attributes: Vec::new(),
        }
    }
}

/// A group of the root group, holding datasets.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// Its name in the root group.
    pub name: String,
    /// Its datasets.
    pub datasets: Vec<Dataset>,
}

/// The bytes of the file being written: structures are appended, each at an 8-byte
/// boundary, and named by their address (the offset from the file's start).
#[derive(Default)]
struct FileBuf(Vec<u8>);

impl FileBuf {
    /// Appends `bytes` at the next 8-byte boundary and returns their address.
    fn put(&mut self, bytes: &[u8]) -> u64 {
        let start = self.next();
        self.0.resize(start as usize, 0);
        self.0.extend_from_slice(bytes);
        start
    }

    /// The address the next structure gets.
    fn next(&self) -> u64 {
        (self.0.len() as u64).next_multiple_of(8)
    }
}

/// Encodes a file whose root group holds `groups`.
pub fn encode(groups: &[Group]) -> Result<Vec<u8>, Hdf5Error> {
    let mut buf = FileBuf::default();
    buf.put(&[0; groups::SUPERBLOCK_SIZE]);
    let mut members = Vec::with_capacity(groups.len());
    for group in groups {
        check_name(&group.name)?;
        let mut datasets = Vec::with_capacity(group.datasets.len());
        for dataset in &group.datasets {
            check_name(&dataset.name)?;
            datasets.push((dataset.name.as_str(), write_dataset(&mut buf, dataset)?));
        }
        let group_tables = groups::write_group(&mut buf, &group.name, datasets)?;
        members.push((group.name.as_str(), group_tables.header));
    }
    let root = groups::write_group(&mut buf, "/", members)?;
    let mut bytes = buf.0;
    let superblock = groups::superblock(bytes.len() as u64, &root);
    bytes[..groups::SUPERBLOCK_SIZE].copy_from_slice(&superblock);
    Ok(bytes)
}

/// HDF5 names may hold any byte but `/` (the path separator) and NUL.
fn check_name(name: &str) -> Result<(), Hdf5Error> {
    if name.is_empty() || name.contains(['/', '\0']) {
        return Err(Hdf5Error::Name(name.to_string()));
    }
    Ok(())
}

/// Writes a dataset's raw data (and chunk index) and object header; returns the
/// header's address.
fn write_dataset(buf: &mut FileBuf, dataset: &Dataset) -> Result<u64, Hdf5Error> {
    let elements: u64 = dataset.shape.iter().product();
    if elements as usize * dataset.float.size() != dataset.data.len() {
        return Err(Hdf5Error::DataSize {
            name: dataset.name.clone(),
            bytes: dataset.data.len(),
            shape: dataset.shape.clone(),
            size: dataset.float.size(),
        });
    }
    let (max, layout, filters) = match &dataset.chunking {
        None => {
            let address = if dataset.data.is_empty() {
                UNDEFINED
            } else {
                buf.put(&dataset.data)
            };
            let layout = messages::contiguous_layout(address, dataset.data.len() as u64);
            (None, layout, None)
        }
        Some(chunking) => {
            chunks::check(dataset, chunking)?;
            let index = chunks::write_chunks(buf, dataset, chunking)?;
            let layout = messages::chunked_layout(index, &chunking.chunk, dataset.float.size());
            let filters = messages::filter_pipeline(chunking, dataset.float.size());
            (Some(chunking.max.as_slice()), layout, filters)
        }
    };
    let mut list = vec![
        (messages::DATASPACE, messages::dataspace(&dataset.shape, max)),
        (messages::DATATYPE, messages::datatype(dataset.float)),
        (messages::FILL_VALUE, messages::fill_value(dataset.chunking.is_some())),
        (messages::LAYOUT, layout),
    ];
    if let Some(filters) = filters {
        list.push((messages::FILTER_PIPELINE, filters));
    }
    for attribute in &dataset.attributes {
        check_name(&attribute.name)?;
        list.push((messages::ATTRIBUTE, messages::attribute(attribute)));
    }
    Ok(buf.put(&messages::object_header(&list)))
}
