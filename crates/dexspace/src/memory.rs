//! Memory limits: how much a build may use (`--max-memory SIZE`, Python's
//! `max_memory=`), sizes as users write them (`512M`, `2G`), and the machine's
//! available memory, the default limit.
//!
//! A [`MemoryLimit`] is what a request holds; [`MemoryLimit::resolve`] turns it into
//! a number of bytes with where it came from ([`Budget`]), reading the available
//! memory only then. The estimate it is compared with lives with the maps
//! (`dexterity::MapEstimate`).

use std::io::Read;

/// Bytes in a KiB; `K`, `M`, `G`, `T` are powers of it.
const KIB: u64 = 1024;
/// The kernel's memory statistics (Linux).
const MEMINFO: &str = "/proc/meminfo";
/// Most bytes read of [`MEMINFO`]: the file is about 1.5 KiB.
const MEMINFO_READ_LIMIT: u64 = 64 * KIB;
/// The limit where the available memory cannot be read (no [`MEMINFO`], e.g. on
/// macOS or in a sandbox without `/proc`): 4 GiB, what a small laptop can spare.
/// `--max-memory` / `max_memory=` set another.
pub const FALLBACK_LIMIT: u64 = 4 * KIB * KIB * KIB;

/// How much memory a build may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MemoryLimit {
    /// The machine's available memory when the build starts (`MemAvailable` of
    /// `/proc/meminfo`; [`FALLBACK_LIMIT`] where it cannot be read). The default.
    #[default]
    Available,
    /// A number of bytes the caller chose.
    Bytes(u64),
}

/// Where a [`Budget`]'s bytes came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BudgetSource {
    /// Given by the caller (`--max-memory`, `max_memory=`).
    Given,
    /// The machine's available memory (`MemAvailable`).
    Available,
    /// [`FALLBACK_LIMIT`]: the available memory could not be read.
    Fallback,
}

/// A resolved [`MemoryLimit`]: bytes, and where they came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    /// The limit (bytes).
    pub bytes: u64,
    /// Where it came from.
    pub source: BudgetSource,
}

impl MemoryLimit {
    /// The limit in bytes now (reads the available memory for [`MemoryLimit::Available`]).
    pub fn resolve(self) -> Budget {
        match self {
            MemoryLimit::Bytes(bytes) => Budget {
                bytes,
                source: BudgetSource::Given,
            },
            MemoryLimit::Available => match available_bytes() {
                Some(bytes) => Budget {
                    bytes,
                    source: BudgetSource::Available,
                },
                None => Budget {
                    bytes: FALLBACK_LIMIT,
                    source: BudgetSource::Fallback,
                },
            },
        }
    }
}

impl std::fmt::Display for Budget {
    /// `21.9 GiB (the available memory)`, `1.0 MiB (given)`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let why = match self.source {
            BudgetSource::Given => "given",
            BudgetSource::Available => "the available memory",
            BudgetSource::Fallback => "the fallback: the available memory is unknown",
        };
        write!(f, "{} ({why})", crate::io::input::fmt_bytes(self.bytes))
    }
}

/// The machine's available memory (bytes): `MemAvailable` of `/proc/meminfo`, the
/// kernel's estimate of what can be allocated without swapping. `None` where the
/// file cannot be read or has no such line.
pub fn available_bytes() -> Option<u64> {
    let mut text = String::new();
    std::fs::File::open(MEMINFO)
        .ok()?
        .take(MEMINFO_READ_LIMIT)
        .read_to_string(&mut text)
        .ok()?;
    mem_available(&text)
}

/// `MemAvailable:   23478568 kB` of a `/proc/meminfo` text, in bytes.
fn mem_available(meminfo: &str) -> Option<u64> {
    let line = meminfo.lines().find_map(|l| l.strip_prefix("MemAvailable:"))?;
    let kib: u64 = line.trim().strip_suffix("kB")?.trim().parse().ok()?;
    kib.checked_mul(KIB)
}

/// A size as a user writes it: a number ≥ 1 byte, digits with at most one decimal
/// point, followed by nothing (bytes) or one of `K`, `M`, `G`, `T` (powers of 1024,
/// upper or lower case): `512M`, `2G`, `1.5G`, `65536`. Anything else (`2GB`, `-1G`,
/// `0`, ` 2G`, `1e9`) is refused with a message saying what is accepted.
pub fn parse_size(text: &str) -> Result<u64, String> {
    let bad =
        || "not a size: write a number with K, M, G or T (powers of 1024) or none (bytes), e.g. 512M or 2G".to_string();
    let (number, unit) = match text.char_indices().last() {
        Some((at, c)) if c.is_ascii_alphabetic() => (&text[..at], c.to_ascii_uppercase()),
        Some(_) => (text, 'B'),
        None => return Err(bad()),
    };
    let shift = match unit {
        'B' => 0,
        'K' => 1,
        'M' => 2,
        'G' => 3,
        'T' => 4,
        _ => return Err(bad()),
    };
    let (whole, fraction) = number.split_once('.').unwrap_or((number, ""));
    let digits = |s: &str| s.bytes().all(|b| b.is_ascii_digit());
    if whole.is_empty() || !digits(whole) || !digits(fraction) || (number.contains('.') && fraction.is_empty()) {
        return Err(bad());
    }
    let scale = KIB.pow(shift);
    let too_large = || "is larger than 2^64 bytes".to_string();
    let whole: u64 = whole.parse().map_err(|_| too_large())?;
    let mut bytes = whole.checked_mul(scale).ok_or_else(too_large)?;
    if !fraction.is_empty() {
        // The fraction of the unit, exactly: digits / 10^len × scale, rounded down.
        let digits: u128 = fraction.parse().map_err(|_| bad())?;
        let len = u32::try_from(fraction.len()).map_err(|_| bad())?;
        let denominator = 10u128.checked_pow(len).ok_or_else(bad)?;
        let part = u64::try_from(digits * u128::from(scale) / denominator).map_err(|_| too_large())?;
        bytes = bytes.checked_add(part).ok_or_else(too_large)?;
    }
    if bytes == 0 {
        return Err("must be at least 1 byte".into());
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_read_strictly() {
        assert_eq!(parse_size("512M"), Ok(512 << 20));
        assert_eq!(parse_size("2G"), Ok(2 << 30));
        assert_eq!(parse_size("2g"), Ok(2 << 30));
        assert_eq!(parse_size("1.5K"), Ok(1536));
        assert_eq!(parse_size("65536"), Ok(65536));
        assert_eq!(parse_size("1T"), Ok(1 << 40));
        for bad in [
            "", "G", "2GB", "-1G", " 2G", "2 G", "1e9", "1.G", ".5G", "2X", "1.2.3M", "+1M", "nan",
        ] {
            assert!(parse_size(bad).is_err(), "{bad:?}");
        }
        assert_eq!(parse_size("0").unwrap_err(), "must be at least 1 byte");
        assert_eq!(parse_size("0.0001K").unwrap_err(), "must be at least 1 byte");
        assert!(parse_size("99999999999T").unwrap_err().contains("larger"));
    }

    #[test]
    fn mem_available_is_read_in_bytes() {
        let text = "MemTotal:       32000000 kB\nMemFree:  100 kB\nMemAvailable:   23478568 kB\n";
        assert_eq!(mem_available(text), Some(23_478_568 * 1024));
        assert_eq!(mem_available("MemFree: 1 kB\n"), None);
        let given = MemoryLimit::Bytes(1 << 20).resolve();
        assert_eq!(given.to_string(), "1.0 MiB (given)");
    }
}
