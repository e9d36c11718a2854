//! A minimal PNG decoder (8-bit RGB / RGBA, non-interlaced), written from RFC 1950/1951
//! and the PNG specification, independent of the encoder used by the code under test:
//! chunk walk with CRC check, zlib inflate, scanline unfiltering.

use dexspace::report::RGBColor;
use std::path::Path;

/// A decoded image.
pub struct Image {
    pub width: u32,
    pub height: u32,
    /// RGB triples, row-major.
    pub pixels: Vec<[u8; 3]>,
}

impl Image {
    /// The pixel at column `x`, row `y`.
    pub fn at(&self, x: u32, y: u32) -> [u8; 3] {
        self.pixels[(y * self.width + x) as usize]
    }

    /// How many different colours the image holds.
    pub fn distinct_colours(&self) -> usize {
        let mut seen = std::collections::HashSet::new();
        for p in &self.pixels {
            seen.insert(*p);
        }
        seen.len()
    }

    /// Pixels within `tolerance` (per channel) of `colour`.
    pub fn count_near(&self, colour: RGBColor, tolerance: i32) -> usize {
        self.pixels.iter().filter(|p| near(**p, colour, tolerance)).count()
    }
}

/// `p` within `tolerance` (per channel) of `c`.
pub fn near(p: [u8; 3], c: RGBColor, tolerance: i32) -> bool {
    (i32::from(p[0]) - i32::from(c.0)).abs() <= tolerance
        && (i32::from(p[1]) - i32::from(c.1)).abs() <= tolerance
        && (i32::from(p[2]) - i32::from(c.2)).abs() <= tolerance
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xffff_ffffu32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

fn be32(b: &[u8]) -> u32 {
    u32::from_be_bytes([b[0], b[1], b[2], b[3]])
}

/// Width and height straight from the IHDR chunk bytes.
pub fn ihdr_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR", "first chunk must be IHDR");
    (be32(&bytes[16..20]), be32(&bytes[20..24]))
}

/// Decodes a whole PNG file, checking every chunk CRC and the zlib checksum.
pub fn decode_png(bytes: &[u8]) -> Image {
    let (width, height) = ihdr_size(bytes);
    let mut offset = 8;
    let mut idat = Vec::new();
    let mut header = None;
    loop {
        let length = be32(&bytes[offset..]) as usize;
        let kind = &bytes[offset + 4..offset + 8];
        let data = &bytes[offset + 8..offset + 8 + length];
        let crc = be32(&bytes[offset + 8 + length..]);
        assert_eq!(crc, crc32(&bytes[offset + 4..offset + 8 + length]), "chunk CRC");
        match kind {
            b"IHDR" => header = Some((data[8], data[9], data[12])),
            b"IDAT" => idat.extend_from_slice(data),
            b"IEND" => break,
            _ => {}
        }
        offset += 12 + length;
    }
    let (depth, colour_type, interlace) = header.expect("IHDR");
    assert_eq!((depth, interlace), (8, 0), "8-bit, non-interlaced");
    let channels = match colour_type {
        2 => 3,
        6 => 4,
        other => panic!("unsupported colour type {other}"),
    };
    let raw = zlib_decompress(&idat);
    let stride = width as usize * channels;
    assert_eq!(raw.len(), height as usize * (stride + 1), "decompressed size");
    let mut previous = vec![0u8; stride];
    let mut pixels = Vec::with_capacity((width * height) as usize);
    for row in 0..height as usize {
        let line = &raw[row * (stride + 1)..(row + 1) * (stride + 1)];
        let filter = line[0];
        let mut current = line[1..].to_vec();
        for i in 0..stride {
            let left = if i >= channels { current[i - channels] } else { 0 };
            let up = previous[i];
            let up_left = if i >= channels { previous[i - channels] } else { 0 };
            let predictor = match filter {
                0 => 0,
                1 => left,
                2 => up,
                3 => ((u16::from(left) + u16::from(up)) / 2) as u8,
                4 => paeth(left, up, up_left),
                other => panic!("bad filter {other}"),
            };
            current[i] = current[i].wrapping_add(predictor);
        }
        for px in current.chunks(channels) {
            pixels.push([px[0], px[1], px[2]]);
        }
        previous = current;
    }
    Image { width, height, pixels }
}

fn paeth(a: u8, b: u8, c: u8) -> u8 {
    let p = i16::from(a) + i16::from(b) - i16::from(c);
    let (pa, pb, pc) = (
        (p - i16::from(a)).abs(),
        (p - i16::from(b)).abs(),
        (p - i16::from(c)).abs(),
    );
    if pa <= pb && pa <= pc {
        a
    } else if pb <= pc {
        b
    } else {
        c
    }
}

struct BitReader<'a> {
    data: &'a [u8],
    position: usize,
    buffer: u64,
    count: u32,
}

impl BitReader<'_> {
    fn bits(&mut self, n: u32) -> u32 {
        while self.count < n {
            let byte = *self.data.get(self.position).expect("deflate stream ended early");
            self.buffer |= u64::from(byte) << self.count;
            self.position += 1;
            self.count += 8;
        }
        let value = (self.buffer & ((1u64 << n) - 1)) as u32;
        self.buffer >>= n;
        self.count -= n;
        value
    }

    fn align(&mut self) {
        let drop = self.count % 8;
        self.bits(drop);
    }
}

/// Canonical Huffman code as counts per length and symbols in code order (as in zlib's puff).
struct Huffman {
    counts: [u16; 16],
    symbols: Vec<u16>,
}

impl Huffman {
    fn new(lengths: &[u8]) -> Self {
        let mut counts = [0u16; 16];
        for &l in lengths {
            counts[l as usize] += 1;
        }
        counts[0] = 0;
        let mut offsets = [0u16; 16];
        for len in 1..15 {
            offsets[len + 1] = offsets[len] + counts[len];
        }
        let mut symbols = vec![0u16; lengths.len()];
        for (symbol, &l) in lengths.iter().enumerate() {
            if l != 0 {
                symbols[offsets[l as usize] as usize] = symbol as u16;
                offsets[l as usize] += 1;
            }
        }
        Self { counts, symbols }
    }

    fn decode(&self, bits: &mut BitReader) -> u16 {
        let (mut code, mut first, mut index) = (0i32, 0i32, 0i32);
        for len in 1..16 {
            code |= bits.bits(1) as i32;
            let count = i32::from(self.counts[len]);
            if code - count < first {
                return self.symbols[(index + code - first) as usize];
            }
            index += count;
            first = (first + count) << 1;
            code <<= 1;
        }
        panic!("invalid Huffman code");
    }
}

const LENGTH_BASE: [u16; 29] = [
    3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258,
];
const LENGTH_EXTRA: [u8; 29] = [
    0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0,
];
const DIST_BASE: [u16; 30] = [
    1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145,
    8193, 12289, 16385, 24577,
];
const DIST_EXTRA: [u8; 30] = [
    0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13,
];

fn zlib_decompress(data: &[u8]) -> Vec<u8> {
    assert_eq!(data[0] & 0x0f, 8, "zlib method deflate");
    assert_eq!(
        (u16::from(data[0]) * 256 + u16::from(data[1])) % 31,
        0,
        "zlib header check"
    );
    let mut bits = BitReader {
        data: &data[2..],
        position: 0,
        buffer: 0,
        count: 0,
    };
    let mut out: Vec<u8> = Vec::new();
    loop {
        let last = bits.bits(1) == 1;
        match bits.bits(2) {
            0 => {
                bits.align();
                let length = bits.bits(16) as usize;
                let complement = bits.bits(16) as usize;
                assert_eq!(length, !complement & 0xffff, "stored block length");
                for _ in 0..length {
                    out.push(bits.bits(8) as u8);
                }
            }
            1 => {
                let mut lengths = [0u8; 288];
                lengths[..144].fill(8);
                lengths[144..256].fill(9);
                lengths[256..280].fill(7);
                lengths[280..].fill(8);
                inflate_block(&mut bits, &mut out, &Huffman::new(&lengths), &Huffman::new(&[5u8; 30]));
            }
            2 => {
                let (literal, distance) = dynamic_codes(&mut bits);
                inflate_block(&mut bits, &mut out, &literal, &distance);
            }
            _ => panic!("reserved deflate block type"),
        }
        if last {
            break;
        }
    }
    // Adler-32 of the output follows the deflate stream, big-endian, byte aligned.
    bits.align();
    let stored = (bits.bits(8) << 24) | (bits.bits(8) << 16) | (bits.bits(8) << 8) | bits.bits(8);
    let (mut a, mut b) = (1u32, 0u32);
    for &byte in &out {
        a = (a + u32::from(byte)) % 65521;
        b = (b + a) % 65521;
    }
    assert_eq!(stored, (b << 16) | a, "adler32");
    out
}

/// A dynamic block's literal/length and distance codes (RFC 1951 3.2.7): code lengths
/// coded by a code-length code, with runs (16 repeats the last length, 17 and 18 zeros).
fn dynamic_codes(bits: &mut BitReader) -> (Huffman, Huffman) {
    let literal_count = bits.bits(5) as usize + 257;
    let distance_count = bits.bits(5) as usize + 1;
    let code_count = bits.bits(4) as usize + 4;
    const ORDER: [usize; 19] = [16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15];
    let mut code_lengths = [0u8; 19];
    for &slot in &ORDER[..code_count] {
        code_lengths[slot] = bits.bits(3) as u8;
    }
    let code_code = Huffman::new(&code_lengths);
    let mut lengths = Vec::with_capacity(literal_count + distance_count);
    while lengths.len() < literal_count + distance_count {
        match code_code.decode(bits) {
            symbol @ 0..=15 => lengths.push(symbol as u8),
            16 => {
                let previous = *lengths.last().expect("repeat with no previous length");
                let repeat = 3 + bits.bits(2);
                lengths.extend(std::iter::repeat_n(previous, repeat as usize));
            }
            17 => {
                let repeat = 3 + bits.bits(3);
                lengths.extend(std::iter::repeat_n(0, repeat as usize));
            }
            _ => {
                let repeat = 11 + bits.bits(7);
                lengths.extend(std::iter::repeat_n(0, repeat as usize));
            }
        }
    }
    (
        Huffman::new(&lengths[..literal_count]),
        Huffman::new(&lengths[literal_count..]),
    )
}

fn inflate_block(bits: &mut BitReader, out: &mut Vec<u8>, literal: &Huffman, distance: &Huffman) {
    loop {
        let symbol = literal.decode(bits) as usize;
        if symbol < 256 {
            out.push(symbol as u8);
        } else if symbol == 256 {
            return;
        } else {
            let index = symbol - 257;
            let length = LENGTH_BASE[index] as usize + bits.bits(u32::from(LENGTH_EXTRA[index])) as usize;
            let code = distance.decode(bits) as usize;
            let back = DIST_BASE[code] as usize + bits.bits(u32::from(DIST_EXTRA[code])) as usize;
            assert!(back <= out.len(), "distance beyond output");
            let start = out.len() - back;
            for k in 0..length {
                out.push(out[start + k]);
            }
        }
    }
}

/// Reads and decodes the PNG at `path`.
pub fn read_image(path: &Path) -> Image {
    decode_png(&std::fs::read(path).unwrap())
}

/// A figure looks real: requested size, white corner, many colours.
pub fn assert_plausible(image: &Image, width: u32, height: u32) {
    assert_eq!((image.width, image.height), (width, height));
    assert_eq!(image.at(0, 0), [255, 255, 255], "white background");
    assert!(
        image.distinct_colours() > 30,
        "only {} colours",
        image.distinct_colours()
    );
    let white = image.pixels.iter().filter(|p| **p == [255, 255, 255]).count();
    assert!(white < image.pixels.len() * 98 / 100, "almost blank");
}

/// The size every figure has unless its options say otherwise (900 × 700 px, as
/// documented on `report::FigureOptions`).
pub const DEFAULT_SIZE: (u32, u32) = (900, 700);

/// The PNG at `path` decodes and looks like a real figure of the default size.
pub fn assert_default_figure(path: &Path) {
    let image = read_image(path);
    assert_eq!(
        (image.width, image.height),
        DEFAULT_SIZE,
        "{}: size {}x{}",
        path.display(),
        image.width,
        image.height
    );
    assert_plausible(&image, DEFAULT_SIZE.0, DEFAULT_SIZE.1);
}
