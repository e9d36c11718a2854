//! Tables for numpy and pandas: CSV with a header line, and `.npy` float64 arrays.

use crate::io::{IoError, file_error, policy, write_atomic};
use npyz::WriterBuilder;
use std::io::Write;
use std::path::Path;

/// `true` for the output path `-`: standard output (written through, see
/// [`crate::io::policy`]).
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Writes a CSV file by the output policy: one header line of `columns`, then
/// `rows` (each of `columns.len()` values), full precision. `-` is stdout.
pub fn write_csv(path: &Path, columns: &[&str], rows: &[Vec<f64>]) -> Result<(), IoError> {
    if let Some(r) = rows.iter().find(|r| r.len() != columns.len()) {
        return Err(file_error(
            path,
            format!("row of {} values for {} columns", r.len(), columns.len()),
        ));
    }
    policy::write(path, policy::OutputKind::Csv, |w| write_csv_to(w, columns, rows))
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
pub(crate) fn write_npy(path: &Path, columns: usize, rows: &[Vec<f64>]) -> Result<(), IoError> {
    if let Some(r) = rows.iter().find(|r| r.len() != columns) {
        return Err(file_error(
            path,
            format!("row of {} values for {columns} columns", r.len()),
        ));
    }
    write_atomic(path, |w| {
        let mut writer = npyz::WriteOptions::<f64>::new()
            .default_dtype()
            .shape(&[rows.len() as u64, columns as u64])
            .writer(w)
            .begin_nd()?;
        for r in rows {
            writer.extend(r.iter().copied())?;
        }
        writer.finish()?;
        Ok(())
    })
}

/// Writes CSV or `.npy` by the file's extension; `-` writes CSV to stdout.
pub fn write_table(path: &Path, columns: &[&str], rows: &[Vec<f64>]) -> Result<(), IoError> {
    if is_stdout(path) {
        return write_csv(path, columns, rows);
    }
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("csv") => write_csv(path, columns, rows),
        Some("npy") => write_npy(path, columns.len(), rows),
        _ => Err(file_error(
            path,
            "unknown output type: expected a .csv or .npy extension, or `-` for CSV on stdout",
        )),
    }
}
