//! Files: the two policies every file goes through — [`policy`] for outputs
//! (atomic, never destroying data) and [`input`] for inputs (bounded, never waiting
//! forever). The formats written through them live with the layers they serialise:
//! the map file in `dexterity::mapfile`, tables, plan CSVs and HDF5 in `formats`.

pub mod input;
pub mod kinds;
pub mod policy;

use std::io::Write;
use std::path::{Path, PathBuf};

/// Errors of file output and input, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The OS refused, or the policy did.
    #[error("{}: {message}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong (includes the OS error's text, if any).
        message: String,
        /// The OS error behind it, if one (e.g. to tell a missing file).
        #[source]
        source: Option<std::io::Error>,
    },
    /// Writing an output given as `-` to standard output failed (a broken pipe
    /// is the reader going away, which callers may treat as a quiet end).
    #[error("stdout: cannot write: {0}")]
    Stdout(#[source] std::io::Error),
    /// A multi-file output ([`policy::OutputSet`]) stopped part way.
    #[error("{failed}; already written: {written}; not written: {not_written}")]
    Partial {
        /// The error of the file that failed (names it).
        failed: String,
        /// Files already in place, comma-separated (or `none`).
        written: String,
        /// Files not written, comma-separated (or `none`).
        not_written: String,
    },
}

pub(crate) fn file_error(path: &Path, message: impl std::fmt::Display) -> IoError {
    IoError::File {
        path: path.to_path_buf(),
        message: message.to_string(),
        source: None,
    }
}

/// An OS error on `path` while doing `what` (`"cannot read map file"`), kept as the source.
pub(crate) fn os_error(path: &Path, what: impl std::fmt::Display, source: std::io::Error) -> IoError {
    IoError::File {
        path: path.to_path_buf(),
        message: format!("{what}: {source}"),
        source: Some(source),
    }
}

/// Writes a file by the output [`policy`]: the kind comes from the extension
/// ([`policy::OutputKind::from_path`]) or, for other names, from the bytes
/// written. The bytes go to a temporary file in the same directory, which is
/// fsynced and renamed over `path` only once complete, so a crash or an error
/// never leaves a half-written file.
pub fn write_atomic(path: &Path, write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<(), IoError> {
    policy::write_judged(path, policy::OutputKind::from_path(path), write)
}
