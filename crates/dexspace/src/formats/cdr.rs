//! OMG CDR (Common Data Representation, DDS-XTypes "XCDR1" plain CDR), the wire
//! format of ROS 2 messages, as rosbag2 stores them: little-endian, after a 4-byte
//! encapsulation header.
//!
//! - The header is `00 01 00 00`: representation `CDR_LE` (`0x0001`, big-endian on the
//!   wire), options 0.
//! - A primitive of size n (1, 2, 4 or 8 bytes) starts at a multiple of n, counted from
//!   the end of the header; padding bytes are 0.
//! - A string is a `u32` length that counts its terminating NUL, the bytes and the NUL
//!   (`""` is `01 00 00 00 00`).
//! - A sequence (`T[]`) is a `u32` element count and then the elements; a fixed array
//!   has no count; a nested message is its fields in order, with no padding of its own.

/// The encapsulation header of little-endian plain CDR.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Why a value cannot be encoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CdrError {
    /// A string or sequence longer than a `u32` count can say.
    #[error("{what} of {len} elements is longer than CDR's 32-bit length allows")]
    TooLong {
        /// What was being encoded.
        what: &'static str,
        /// Its length.
        len: usize,
    },
    /// A string with a NUL byte, which would end it early on the wire.
    #[error("string `{0}` holds a NUL character, which CDR strings cannot")]
    Nul(String),
}

/// A CDR message being written: the header, then the fields in order.
#[derive(Debug, Clone)]
pub struct CdrWriter {
    bytes: Vec<u8>,
}

impl Default for CdrWriter {
    fn default() -> Self {
        CdrWriter::new()
    }
}

impl CdrWriter {
    /// An empty little-endian message (only the encapsulation header).
    pub fn new() -> CdrWriter {
        CdrWriter {
            bytes: CDR_LE_HEADER.to_vec(),
        }
    }

    /// The message's bytes, header included.
    pub fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }

    /// Pads with zeros to a multiple of `n` bytes after the header.
    fn align(&mut self, n: usize) {
        let offset = self.bytes.len() - CDR_LE_HEADER.len();
        let pad = (n - offset % n) % n;
        self.bytes.resize(self.bytes.len() + pad, 0);
    }

    /// A `bool`: one byte, 0 or 1.
    pub fn bool(&mut self, v: bool) {
        self.bytes.push(u8::from(v));
    }

    /// A `uint8`.
    pub fn u8(&mut self, v: u8) {
        self.bytes.push(v);
    }

    /// An `int32`.
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// A `uint32`.
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// A `float32`.
    pub fn f32(&mut self, v: f32) {
        self.align(4);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// A `float64`.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// The `u32` count that starts a sequence of `len` elements.
    pub fn sequence_len(&mut self, len: usize, what: &'static str) -> Result<(), CdrError> {
        let n = u32::try_from(len).map_err(|_| CdrError::TooLong { what, len })?;
        self.u32(n);
        Ok(())
    }

    /// A `string`: its length with the NUL, the UTF-8 bytes, a NUL.
    pub fn string(&mut self, s: &str) -> Result<(), CdrError> {
        if s.contains('\0') {
            return Err(CdrError::Nul(s.replace('\0', "\\0")));
        }
        self.sequence_len(s.len() + 1, "string")?;
        self.bytes.extend_from_slice(s.as_bytes());
        self.bytes.push(0);
        Ok(())
    }

    /// A `float64[]`.
    pub fn f64_sequence(&mut self, values: &[f64]) -> Result<(), CdrError> {
        self.sequence_len(values.len(), "float64[]")?;
        values.iter().for_each(|&v| self.f64(v));
        Ok(())
    }

    /// A `uint8[]`.
    pub fn u8_sequence(&mut self, values: &[u8]) -> Result<(), CdrError> {
        self.sequence_len(values.len(), "uint8[]")?;
        self.bytes.extend_from_slice(values);
        Ok(())
    }

    /// A `string[]`.
    pub fn string_sequence(&mut self, values: &[String]) -> Result<(), CdrError> {
        self.sequence_len(values.len(), "string[]")?;
        values.iter().try_for_each(|v| self.string(v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bytes(f: impl FnOnce(&mut CdrWriter)) -> Vec<u8> {
        let mut w = CdrWriter::new();
        f(&mut w);
        w.into_bytes()
    }

    #[test]
    fn header_and_primitives_are_little_endian() {
        // 1 = 01 00 00 00; -2 = fe ff ff ff; 1.0f32 = 0x3f800000; 1.0f64 = 0x3ff0000000000000.
        assert_eq!(bytes(|_| ()), [0, 1, 0, 0]);
        assert_eq!(bytes(|w| w.u32(1)), [0, 1, 0, 0, 1, 0, 0, 0]);
        assert_eq!(bytes(|w| w.i32(-2)), [0, 1, 0, 0, 0xfe, 0xff, 0xff, 0xff]);
        assert_eq!(bytes(|w| w.f32(1.0)), [0, 1, 0, 0, 0, 0, 0x80, 0x3f]);
        assert_eq!(bytes(|w| w.f64(1.0)), [0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0xf0, 0x3f]);
        assert_eq!(bytes(|w| w.bool(true)), [0, 1, 0, 0, 1]);
    }

    #[test]
    fn alignment_counts_from_the_end_of_the_header() {
        // A bool at offset 0, then an int32 padded to offset 4, then a float64 padded to 8.
        let b = bytes(|w| {
            w.bool(true);
            w.i32(7);
            w.f64(-0.5);
        });
        let mut want = vec![0, 1, 0, 0, 1, 0, 0, 0, 7, 0, 0, 0];
        want.extend_from_slice(&(-0.5f64).to_le_bytes());
        assert_eq!(b, want);
        // An int32 at offset 0 and a float64 after it: 4 bytes of padding.
        let b = bytes(|w| {
            w.u32(3);
            w.f64(2.0);
        });
        assert_eq!(b.len(), 4 + 4 + 4 + 8);
        assert_eq!(&b[8..12], &[0, 0, 0, 0]);
    }

    #[test]
    fn strings_count_their_nul_and_sequences_their_elements() {
        // "" is 01 00 00 00 00; "ab" is 03 00 00 00 'a' 'b' 00.
        assert_eq!(bytes(|w| w.string("").unwrap()), [0, 1, 0, 0, 1, 0, 0, 0, 0]);
        assert_eq!(
            bytes(|w| w.string("ab").unwrap()),
            [0, 1, 0, 0, 3, 0, 0, 0, b'a', b'b', 0]
        );
        // ["a", "bc"]: count 2; "a" as length 2, 'a', NUL; 2 bytes of padding before
        // the next length.
        assert_eq!(
            bytes(|w| w.string_sequence(&["a".into(), "bc".into()]).unwrap()),
            [
                0, 1, 0, 0, 2, 0, 0, 0, 2, 0, 0, 0, b'a', 0, 0, 0, 3, 0, 0, 0, b'b', b'c', 0
            ]
        );
        // float64[] [1.5]: count at 0, the value padded to offset 8.
        let b = bytes(|w| w.f64_sequence(&[1.5]).unwrap());
        let mut want = vec![0, 1, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0];
        want.extend_from_slice(&1.5f64.to_le_bytes());
        assert_eq!(b, want);
        // An empty float64[] is its count alone (no padding for absent elements).
        assert_eq!(bytes(|w| w.f64_sequence(&[]).unwrap()), [0, 1, 0, 0, 0, 0, 0, 0]);
        assert_eq!(
            bytes(|w| w.u8_sequence(&[9, 8]).unwrap()),
            [0, 1, 0, 0, 2, 0, 0, 0, 9, 8]
        );
    }

    #[test]
    fn a_std_msgs_string_is_the_bytes_ros_2_sends() {
        // std_msgs/msg/String "hello" as ROS 2 publishes it (rmw_fastrtps, rosbag2).
        assert_eq!(
            bytes(|w| w.string("hello").unwrap()),
            [
                0x00, 0x01, 0x00, 0x00, 0x06, 0x00, 0x00, 0x00, 0x68, 0x65, 0x6c, 0x6c, 0x6f, 0x00
            ]
        );
    }

    #[test]
    fn a_nul_in_a_string_is_refused() {
        let mut w = CdrWriter::new();
        let err = w.string("a\0b").unwrap_err();
        assert_eq!(err, CdrError::Nul("a\\0b".into()));
        assert!(err.to_string().contains("NUL"), "{err}");
    }
}
