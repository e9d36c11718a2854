//! Tables for numpy and pandas: CSV with a header line, and `.npy` float64 arrays.

use crate::io::policy::{OutputKind, Sink};
use crate::io::{IoError, file_error};
use std::io::Write;
use std::path::Path;

/// `true` for the output path `-`: standard output (written through, see
/// [`crate::io::policy`]).
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Writes a CSV file to `out`: one header line of `columns`, then `rows` (each of
/// `columns.len()` values), full precision. `-` is stdout.
pub fn write_csv(path: &Path, columns: &[&str], rows: &[Vec<f64>], out: &impl Sink) -> Result<(), IoError> {
    if let Some(r) = rows.iter().find(|r| r.len() != columns.len()) {
        return Err(file_error(
            path,
            format!("row of {} values for {} columns", r.len(), columns.len()),
        ));
    }
    out.write(path, OutputKind::Csv, |w| write_csv_to(w, columns, rows))
}

/// Writes the CSV of [`write_csv`] to any writer (rows of the wrong length are the
/// caller's to check).
pub fn write_csv_to(w: &mut dyn Write, columns: &[&str], rows: &[Vec<f64>]) -> std::io::Result<()> {
    writeln!(w, "{}", columns.join(","))?;
    let mut line = String::new();
    for r in rows {
        line.clear();
        for (n, v) in r.iter().enumerate() {
            if n > 0 {
                line.push(',');
            }
            line.push_str(&v.to_string());
        }
        writeln!(w, "{line}")?;
    }
    Ok(())
}

/// Writes an `rows × columns` little-endian float64 `.npy` array (C order).
pub(crate) fn write_npy(path: &Path, columns: usize, rows: &[Vec<f64>], out: &impl Sink) -> Result<(), IoError> {
    if let Some(r) = rows.iter().find(|r| r.len() != columns) {
        return Err(file_error(
            path,
            format!("row of {} values for {columns} columns", r.len()),
        ));
    }
    out.write_atomic(path, |w| {
        w.write_all(&npy_header(rows.len(), columns))?;
        let mut bytes = Vec::with_capacity(8 * columns);
        for r in rows {
            bytes.clear();
            r.iter().for_each(|v| bytes.extend_from_slice(&v.to_le_bytes()));
            w.write_all(&bytes)?;
        }
        Ok(())
    })
}

/// The `.npy` preamble aligns the data to this many bytes (numpy's `ARRAY_ALIGN`).
const NPY_ALIGN: usize = 64;

/// The header of a `rows × columns` little-endian float64 C-order array in the
/// `.npy` format 1.0 (numpy's `numpy/lib/format.py`): the magic `\x93NUMPY`, the
/// version 1.0, the header's length (u16, little-endian), and the header, a Python
/// dict literal padded with spaces and ended by `\n` so that the data starts at a
/// multiple of [`NPY_ALIGN`] bytes.
fn npy_header(rows: usize, columns: usize) -> Vec<u8> {
    let dict = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {columns}, ), }}");
    const PREAMBLE: usize = 10; // magic (6), version (2), header length (2)
    let len = (PREAMBLE + dict.len() + 1).div_ceil(NPY_ALIGN) * NPY_ALIGN - PREAMBLE;
    let mut out = Vec::with_capacity(PREAMBLE + len);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    // A header of two numbers and fixed text stays far below the format's u16 bound.
    out.extend_from_slice(&(len as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out.resize(PREAMBLE + len - 1, b' ');
    out.push(b'\n');
    out
}

/// Writes CSV or `.npy` to `out` by the file's extension; `-` writes CSV to stdout.
pub fn write_table(path: &Path, columns: &[&str], rows: &[Vec<f64>], out: &impl Sink) -> Result<(), IoError> {
    if is_stdout(path) {
        return write_csv(path, columns, rows, out);
    }
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("csv") => write_csv(path, columns, rows, out),
        Some("npy") => write_npy(path, columns.len(), rows, out),
        _ => Err(file_error(
            path,
            "unknown output type: expected a .csv or .npy extension, or `-` for CSV on stdout",
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::npy_header;

    #[test]
    fn the_npy_header_is_numpys_format_1_0() {
        // Written out by hand from numpy's format description: 10 bytes of preamble,
        // then the dict, spaces and a newline to 128 bytes.
        let h = npy_header(343, 4);
        assert_eq!(h.len(), 128);
        assert_eq!(&h[..8], b"\x93NUMPY\x01\x00");
        assert_eq!(u16::from_le_bytes([h[8], h[9]]), 118);
        let text = std::str::from_utf8(&h[10..]).unwrap();
        assert!(text.starts_with("{'descr': '<f8', 'fortran_order': False, 'shape': (343, 4, ), }  "));
        assert!(text.ends_with(" \n"));
        // A dict of exactly 53 characters would need 64 bytes with its newline: the
        // header grows to the next multiple instead of dropping the newline.
        for rows in [0, 9, 10_000_000_000] {
            let h = npy_header(rows, 3);
            assert_eq!(h.len() % 64, 0);
            assert_eq!(*h.last().unwrap(), b'\n');
        }
    }
}
