//! Library errors as Python exceptions: bad input is `ValueError` with the CLI's
//! one-line message, a missing file is `FileNotFoundError`, other I/O is `OSError`.

use pyo3::PyErr;
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use std::path::Path;

/// `ValueError(message)`, the message on one line.
pub fn value_error(message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(message.to_string().replace('\n', " "))
}

/// `FileNotFoundError(ENOENT, message, path)` (so `e.filename` is set, as for `open`).
pub fn not_found(path: &Path, message: impl std::fmt::Display) -> PyErr {
    PyFileNotFoundError::new_err((2, message.to_string(), path.display().to_string()))
}

/// Fails with `FileNotFoundError` unless `path` exists.
pub fn require_file(path: &Path, what: &str) -> Result<(), PyErr> {
    if path.exists() {
        Ok(())
    } else {
        Err(not_found(path, format!("{}: {what} not found", path.display())))
    }
}

/// Fails with `FileNotFoundError` when the directory an output goes to is missing.
pub fn require_parent_dir(path: &Path) -> Result<(), PyErr> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.is_dir() => Err(not_found(
            path,
            format!("{}: directory `{}` does not exist", path.display(), dir.display()),
        )),
        _ => Ok(()),
    }
}

/// `text` as the enum `T` a user names ([`dexspace::request::Named`]), or
/// `ValueError("{arg} `{text}`: expected a, b or c")`.
pub fn named<T: dexspace::request::Named>(text: &str, arg: &str) -> Result<T, PyErr> {
    text.parse::<T>().map_err(|e| value_error(format!("{arg} {e}")))
}
