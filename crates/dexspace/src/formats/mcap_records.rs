//! The MCAP container, written directly from the specification (<https://mcap.dev/spec>,
//! major version 0): one uncompressed chunk holding the schemas, channels and messages,
//! a message index per channel after it, and a summary (schemas, channels, statistics,
//! chunk index) with its summary offsets, so readers can seek as in any indexed file.
//!
//! Written by hand rather than with the `mcap` crate: these eight fixed-layout records
//! are all dexspace writes, and the crate's derive stack (binrw, darling, enumset) cost
//! about 70 s of CPU in every clean build. Foxglove's own Python reader checks the files
//! (tests/external/mcap_export.rs), indexes included.
//!
//! Every integer is little-endian; a string is a `u32` byte length and UTF-8; a byte
//! array, map or array is prefixed by its byte length (`u32`, or `u64` for a chunk's
//! records); a record is its opcode (`u8`), its content length (`u64`) and the content.

use std::collections::BTreeMap;

/// Starts and ends every MCAP file: `0x89 MCAP` and the major version `0`.
pub const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// Record opcodes (the specification's opcode table).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
enum Op {
    Header = 0x01,
    Footer = 0x02,
    Schema = 0x03,
    Channel = 0x04,
    Message = 0x05,
    Chunk = 0x06,
    MessageIndex = 0x07,
    ChunkIndex = 0x08,
    Statistics = 0x0B,
    SummaryOffset = 0x0E,
    DataEnd = 0x0F,
}

/// One message to write, on a topic whose schema is `schema` (a `ros2msg` definition).
pub struct Record<'a> {
    /// The topic (one channel per topic).
    pub topic: &'a str,
    /// The schema's name, e.g. `sensor_msgs/msg/JointState`.
    pub schema: &'a str,
    /// The schema's text.
    pub definition: &'a str,
    /// Log and publish time (ns).
    pub time: u64,
    /// The encoded message.
    pub data: &'a [u8],
}

/// What every channel and schema of the file is encoded with.
pub struct Encodings<'a> {
    /// The header's profile (`ros2`).
    pub profile: &'a str,
    /// The header's library (the writer's name and version).
    pub library: &'a str,
    /// The channels' message encoding (`cdr`).
    pub message: &'a str,
    /// The schemas' encoding (`ros2msg`).
    pub schema: &'a str,
}

/// A byte buffer with the specification's primitive encodings.
#[derive(Default)]
struct Buf(Vec<u8>);

impl Buf {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u16(&mut self, v: u16) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    /// A `u32` byte length, then the bytes.
    fn bytes32(&mut self, b: &[u8]) -> Result<(), String> {
        let len = u32::try_from(b.len()).map_err(|_| format!("a field of {} bytes exceeds 4 GiB", b.len()))?;
        self.u32(len);
        self.0.extend_from_slice(b);
        Ok(())
    }
    fn string(&mut self, s: &str) -> Result<(), String> {
        self.bytes32(s.as_bytes())
    }
    /// A record: the opcode, a length filled in once `content` has written it.
    fn record(&mut self, op: Op, content: impl FnOnce(&mut Buf) -> Result<(), String>) -> Result<(), String> {
        self.u8(op as u8);
        let at = self.0.len();
        self.u64(0);
        content(self)?;
        let len = (self.0.len() - at - 8) as u64;
        self.0[at..at + 8].copy_from_slice(&len.to_le_bytes());
        Ok(())
    }
    fn len(&self) -> u64 {
        self.0.len() as u64
    }
}

fn schema_record(b: &mut Buf, id: u16, name: &str, encoding: &str, text: &str) -> Result<(), String> {
    b.record(Op::Schema, |b| {
        b.u16(id);
        b.string(name)?;
        b.string(encoding)?;
        b.bytes32(text.as_bytes())
    })
}

fn channel_record(b: &mut Buf, id: u16, schema: u16, topic: &str, encoding: &str) -> Result<(), String> {
    b.record(Op::Channel, |b| {
        b.u16(id);
        b.u16(schema);
        b.string(topic)?;
        b.string(encoding)?;
        b.u32(0); // no metadata
        Ok(())
    })
}

/// A channel of the file, in first-use order.
struct Channel<'a> {
    topic: &'a str,
    schema: u16,
    /// `(log time, offset of the message record in the chunk's records)`.
    index: Vec<(u64, u64)>,
}

/// The schemas (ids from 1; 0 means "no schema") and channels (ids from 0) of
/// `records`, and the chunk's records: each schema and channel before its first message.
struct Chunk<'a> {
    schemas: Vec<(&'a str, &'a str)>,
    channels: Vec<Channel<'a>>,
    records: Buf,
    start: u64,
    end: u64,
}

fn chunk<'a>(records: &[Record<'a>], enc: &Encodings<'_>) -> Result<Chunk<'a>, String> {
    let mut c = Chunk {
        schemas: Vec::new(),
        channels: Vec::new(),
        records: Buf::default(),
        start: records.iter().map(|r| r.time).min().unwrap_or(0),
        end: records.iter().map(|r| r.time).max().unwrap_or(0),
    };
    let mut sequences: BTreeMap<u16, u32> = BTreeMap::new();
    for r in records {
        let channel = match c.channels.iter().position(|ch| ch.topic == r.topic) {
            Some(n) => n,
            None => {
                let schema = match c.schemas.iter().position(|s| s.0 == r.schema) {
                    Some(n) => n + 1,
                    None => {
                        c.schemas.push((r.schema, r.definition));
                        schema_record(
                            &mut c.records,
                            c.schemas.len() as u16,
                            r.schema,
                            enc.schema,
                            r.definition,
                        )?;
                        c.schemas.len()
                    }
                };
                let id = c.channels.len() as u16;
                channel_record(&mut c.records, id, schema as u16, r.topic, enc.message)?;
                c.channels.push(Channel {
                    topic: r.topic,
                    schema: schema as u16,
                    index: Vec::new(),
                });
                id as usize
            }
        };
        let id = channel as u16;
        let sequence = sequences.entry(id).or_insert(0);
        *sequence += 1;
        let offset = c.records.len();
        let seq = *sequence;
        c.records.record(Op::Message, |b| {
            b.u16(id);
            b.u32(seq);
            b.u64(r.time);
            b.u64(r.time);
            b.0.extend_from_slice(r.data);
            Ok(())
        })?;
        c.channels[channel].index.push((r.time, offset));
    }
    if c.schemas.len() > usize::from(u16::MAX) || c.channels.len() > usize::from(u16::MAX) {
        return Err("more than 65535 schemas or channels".into());
    }
    Ok(c)
}

/// The bytes of an MCAP file of `records` (see the module docs).
pub fn encode(records: &[Record<'_>], enc: &Encodings<'_>) -> Result<Vec<u8>, String> {
    let chunk = chunk(records, enc)?;
    let mut f = Buf::default();
    f.0.extend_from_slice(MAGIC);
    f.record(Op::Header, |b| {
        b.string(enc.profile)?;
        b.string(enc.library)
    })?;
    let layout = data_section(&mut f, &chunk)?;
    let data_crc = crc32fast::hash(&f.0);
    f.record(Op::DataEnd, |b| {
        b.u32(data_crc);
        Ok(())
    })?;
    let summary_start = f.len();
    let groups = summary(&mut f, records.len() as u64, &chunk, &layout, enc)?;
    let summary_offset_start = f.len();
    for (op, start, length) in groups {
        f.record(Op::SummaryOffset, |b| {
            b.u8(op as u8);
            b.u64(start);
            b.u64(length);
            Ok(())
        })?;
    }
    // The footer's CRC covers the summary up to and including the footer's fields before it.
    f.u8(Op::Footer as u8);
    f.u64(8 + 8 + 4);
    f.u64(summary_start);
    f.u64(summary_offset_start);
    let summary_crc = crc32fast::hash(&f.0[summary_start as usize..]);
    f.u32(summary_crc);
    f.0.extend_from_slice(MAGIC);
    Ok(f.0)
}

/// Where the data section put the chunk and its message indexes: what the summary's
/// chunk index points at (offsets and lengths in bytes from the file's start).
struct DataLayout {
    chunk_start: u64,
    chunk_length: u64,
    /// `(channel id, offset of the channel's message index record)`.
    index_offsets: Vec<(u16, u64)>,
    index_length: u64,
}

/// Writes the chunk, then one message index per channel (entries in log-time order).
fn data_section(f: &mut Buf, chunk: &Chunk<'_>) -> Result<DataLayout, String> {
    let chunk_start = f.len();
    let uncompressed = chunk.records.len();
    f.record(Op::Chunk, |b| {
        b.u64(chunk.start);
        b.u64(chunk.end);
        b.u64(uncompressed);
        b.u32(crc32fast::hash(&chunk.records.0));
        b.string("")?; // no compression
        b.u64(uncompressed);
        b.0.extend_from_slice(&chunk.records.0);
        Ok(())
    })?;
    let chunk_length = f.len() - chunk_start;
    let mut index_offsets = Vec::new();
    for (id, channel) in chunk.channels.iter().enumerate() {
        index_offsets.push((id as u16, f.len()));
        let mut entries = channel.index.clone();
        entries.sort_unstable();
        f.record(Op::MessageIndex, |b| {
            b.u16(id as u16);
            let mut e = Buf::default();
            for (time, offset) in &entries {
                e.u64(*time);
                e.u64(*offset);
            }
            b.bytes32(&e.0)
        })?;
    }
    Ok(DataLayout {
        chunk_start,
        chunk_length,
        index_offsets,
        index_length: f.len() - chunk_start - chunk_length,
    })
}

/// Writes the summary's groups (schemas, channels, statistics, chunk index) and
/// returns each group's `(opcode, start, length)` for the summary offsets.
fn summary(
    f: &mut Buf,
    message_count: u64,
    chunk: &Chunk<'_>,
    layout: &DataLayout,
    enc: &Encodings<'_>,
) -> Result<Vec<(Op, u64, u64)>, String> {
    let mut groups = Vec::new();
    let mut group = |f: &mut Buf, op: Op, write: &mut dyn FnMut(&mut Buf) -> Result<(), String>| {
        let start = f.len();
        write(f)?;
        groups.push((op, start, f.len() - start));
        Ok::<(), String>(())
    };
    group(f, Op::Schema, &mut |f| {
        for (n, (name, text)) in chunk.schemas.iter().enumerate() {
            schema_record(f, n as u16 + 1, name, enc.schema, text)?;
        }
        Ok(())
    })?;
    group(f, Op::Channel, &mut |f| {
        for (id, ch) in chunk.channels.iter().enumerate() {
            channel_record(f, id as u16, ch.schema, ch.topic, enc.message)?;
        }
        Ok(())
    })?;
    group(f, Op::Statistics, &mut |f| statistics_record(f, message_count, chunk))?;
    group(f, Op::ChunkIndex, &mut |f| chunk_index_record(f, chunk, layout))?;
    Ok(groups)
}

/// The statistics record: counts, the time range and each channel's message count.
fn statistics_record(f: &mut Buf, message_count: u64, chunk: &Chunk<'_>) -> Result<(), String> {
    f.record(Op::Statistics, |b| {
        b.u64(message_count);
        b.u16(chunk.schemas.len() as u16);
        b.u32(chunk.channels.len() as u32);
        b.u32(0); // attachments
        b.u32(0); // metadata
        b.u32(1); // chunks
        b.u64(chunk.start);
        b.u64(chunk.end);
        let mut counts = Buf::default();
        for (id, ch) in chunk.channels.iter().enumerate() {
            counts.u16(id as u16);
            counts.u64(ch.index.len() as u64);
        }
        b.bytes32(&counts.0)
    })
}

/// The chunk index record: where the chunk and its message indexes are.
fn chunk_index_record(f: &mut Buf, chunk: &Chunk<'_>, layout: &DataLayout) -> Result<(), String> {
    let uncompressed = chunk.records.len();
    f.record(Op::ChunkIndex, |b| {
        b.u64(chunk.start);
        b.u64(chunk.end);
        b.u64(layout.chunk_start);
        b.u64(layout.chunk_length);
        let mut offsets = Buf::default();
        for (id, at) in &layout.index_offsets {
            offsets.u16(*id);
            offsets.u64(*at);
        }
        b.bytes32(&offsets.0)?;
        b.u64(layout.index_length);
        b.string("")?;
        b.u64(uncompressed);
        b.u64(uncompressed);
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const ENC: Encodings<'static> = Encodings {
        profile: "ros2",
        library: "test",
        message: "cdr",
        schema: "ros2msg",
    };

    fn le(b: &[u8], at: usize, n: usize) -> u64 {
        b[at..at + n].iter().rev().fold(0, |v, x| (v << 8) | u64::from(*x))
    }

    /// Walks the file's top-level records: `(opcode, content start, content length)`.
    fn walk(b: &[u8]) -> Vec<(u8, usize, usize)> {
        let mut at = MAGIC.len();
        let mut out = Vec::new();
        while at + 9 <= b.len() - MAGIC.len() {
            let len = le(b, at + 1, 8) as usize;
            out.push((b[at], at + 9, len));
            at += 9 + len;
        }
        assert_eq!(at, b.len() - MAGIC.len(), "records end at the trailing magic");
        out
    }

    #[test]
    fn the_layout_follows_the_specification() {
        let recs = [
            Record {
                topic: "/a",
                schema: "s/msg/A",
                definition: "int32 x",
                time: 5,
                data: &[1, 2],
            },
            Record {
                topic: "/b",
                schema: "s/msg/A",
                definition: "int32 x",
                time: 2,
                data: &[3],
            },
            Record {
                topic: "/a",
                schema: "s/msg/A",
                definition: "int32 x",
                time: 9,
                data: &[],
            },
        ];
        let b = encode(&recs, &ENC).unwrap();
        assert!(b.starts_with(MAGIC) && b.ends_with(MAGIC));
        let ops: Vec<u8> = walk(&b).iter().map(|r| r.0).collect();
        // Header, chunk, two message indexes, data end; summary: schema, 2 channels,
        // statistics, chunk index; 4 summary offsets; footer.
        assert_eq!(ops, [1, 6, 7, 7, 15, 3, 4, 4, 11, 8, 14, 14, 14, 14, 2]);
        let recs_at = walk(&b);
        let (_, chunk, _) = recs_at[1];
        // Chunk: start 2, end 9, its records' CRC checks out.
        assert_eq!((le(&b, chunk, 8), le(&b, chunk + 8, 8)), (2, 9));
        let size = le(&b, chunk + 16, 8) as usize;
        let crc = le(&b, chunk + 24, 4) as u32;
        let inner = chunk + 28 + 4 + 8; // empty compression string, records' u64 length
        assert_eq!(crc, crc32fast::hash(&b[inner..inner + size]));
        // The first message index (channel 0, "/a") points at messages with times 5 and 9.
        let (_, idx, _) = recs_at[2];
        assert_eq!(le(&b, idx, 2), 0);
        assert_eq!(le(&b, idx + 2, 4), 32);
        for k in 0..2 {
            let time = le(&b, idx + 6 + 16 * k, 8);
            let off = le(&b, idx + 14 + 16 * k, 8) as usize;
            assert_eq!(b[inner + off], 0x05, "a Message record's opcode");
            assert_eq!(le(&b, inner + off + 9 + 2 + 4, 8), time, "the log time at the offset");
        }
        // Data end: the CRC of everything before it.
        let (_, data_end, _) = recs_at[4];
        assert_eq!(le(&b, data_end, 4) as u32, crc32fast::hash(&b[..data_end - 9]));
        // Footer: the summary starts at the first schema record; its CRC checks out.
        let (_, footer, _) = recs_at[14];
        let summary = le(&b, footer, 8) as usize;
        assert_eq!(summary, recs_at[5].1 - 9);
        assert_eq!(le(&b, footer + 16, 4) as u32, crc32fast::hash(&b[summary..footer + 16]));
    }
}
