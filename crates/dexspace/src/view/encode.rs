//! Compact encodings of the viewer's arrays: base64 (RFC 4648, with padding) of
//! little-endian float32 values or of raw bytes, which JavaScript decodes with `atob`
//! and a `Float32Array`/`Uint8Array` view.

const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Standard base64 with `=` padding.
pub fn base64(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for (i, shift) in [18, 12, 6, 0].into_iter().enumerate() {
            if i <= chunk.len() {
                out.push(ALPHABET[(n >> shift) as usize & 63] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// base64 of the values as little-endian float32 (the viewer's precision: 1e-7
/// relative, far below a pixel).
pub fn base64_f32(values: impl IntoIterator<Item = f64>) -> String {
    let bytes: Vec<u8> = values.into_iter().flat_map(|v| (v as f32).to_le_bytes()).collect();
    base64(&bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rfc4648_test_vectors() {
        // RFC 4648 §10.
        for (plain, encoded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(plain.as_bytes()), encoded);
        }
    }

    #[test]
    fn float32_is_little_endian_ieee754() {
        // 1.0f32 = 0x3F800000 → bytes 00 00 80 3F → "AACAPw==".
        assert_eq!(base64_f32([1.0]), "AACAPw==");
        // -2.0f32 = 0xC0000000 → 00 00 00 C0 → "AAAAwA==".
        assert_eq!(base64_f32([-2.0]), "AAAAwA==");
    }
}
