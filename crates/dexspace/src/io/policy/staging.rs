//! Staging: a command's outputs written to temporary files first and put in place
//! together by one [`OutputSet::commit`].

use super::{
    Content, IoError, OutputKind, Outputs, Sink, Target, existing_content, folder_of, remove_stale_temps, temp_in,
};
use crate::io::{file_error, os_error};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::os::unix::fs::{OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Writes one output at once: through for stdout and devices, else staged alone
/// and committed.
pub(super) fn write_now(
    outputs: &Outputs,
    path: &Path,
    kind: Option<OutputKind>,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), IoError> {
    match outputs.resolve(path, kind)? {
        Target::Stdout => {
            let stdout = std::io::stdout();
            let mut lock = stdout.lock();
            write_through(&mut lock, write).map_err(IoError::Stdout)
        }
        Target::Through(p) => {
            let mut f = open_through(&p)?;
            write_through(&mut f, write).map_err(|e| os_error(path, "cannot write", e))
        }
        Target::Replace { .. } => Staged::new(outputs, path, kind, write)?.commit(outputs),
    }
}

fn write_through(w: &mut dyn Write, write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> std::io::Result<()> {
    let mut buffered = std::io::BufWriter::new(w);
    write(&mut buffered).and_then(|()| buffered.flush())
}

/// Opens a FIFO or device for writing without waiting for a reader forever.
fn open_through(path: &Path) -> Result<File, IoError> {
    let nonblock = rustix::fs::OFlags::NONBLOCK.bits() as i32;
    let f = OpenOptions::new()
        .write(true)
        .custom_flags(nonblock)
        .open(path)
        .map_err(|e| match e.raw_os_error() {
            Some(code) if code == rustix::io::Errno::NXIO.raw_os_error() => {
                file_error(path, "is a FIFO with no reader; refusing to wait for one")
            }
            _ => file_error(path, format!("cannot open for writing: {e}")),
        })?;
    // Writes then block as usual: a slow reader is waited for, a missing one was not.
    let flags = rustix::fs::fcntl_getfl(&f).map_err(|e| file_error(path, e))?;
    rustix::fs::fcntl_setfl(&f, flags.difference(rustix::fs::OFlags::NONBLOCK)).map_err(|e| file_error(path, e))?;
    Ok(f)
}

/// One output written to its temporary file, not yet in place.
pub(super) struct Staged {
    /// The path as the user gave it (for messages and the final re-check).
    shown: PathBuf,
    kind: Option<OutputKind>,
    body: StagedBody,
}

enum StagedBody {
    /// A temporary file next to the final one.
    File(tempfile::NamedTempFile),
    /// Bytes for stdout or a device, written at commit.
    Bytes(Vec<u8>),
}

impl Staged {
    pub(super) fn new(
        outputs: &Outputs,
        path: &Path,
        kind: Option<OutputKind>,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<Staged, IoError> {
        let write_err = |e: std::io::Error| os_error(path, "cannot write", e);
        match outputs.resolve(path, kind)? {
            Target::Stdout | Target::Through(_) => {
                let mut bytes = Vec::new();
                write(&mut bytes).map_err(write_err)?;
                Ok(Staged {
                    shown: path.to_path_buf(),
                    kind,
                    body: StagedBody::Bytes(bytes),
                })
            }
            Target::Replace { path: real, .. } => {
                let mut tmp = new_temp(path, &real)?;
                {
                    let mut buffered = std::io::BufWriter::new(tmp.as_file_mut());
                    write(&mut buffered)
                        .and_then(|()| buffered.flush())
                        .map_err(write_err)?;
                }
                Ok(Staged {
                    shown: path.to_path_buf(),
                    kind,
                    body: StagedBody::File(tmp),
                })
            }
        }
    }

    pub(super) fn via_path(
        outputs: &Outputs,
        path: &Path,
        kind: OutputKind,
        encode: impl FnOnce(&Path) -> Result<(), String>,
    ) -> Result<Staged, IoError> {
        let encode_err = |m: String| file_error(path, format!("cannot write: {m}"));
        let tmp = match outputs.resolve(path, Some(kind))? {
            Target::Replace { path: real, .. } => new_temp(path, &real)?,
            // Devices and stdout: encode into a private temporary file, copy at commit.
            Target::Stdout | Target::Through(_) => {
                let suffix = path
                    .extension()
                    .map(|e| format!(".{}", e.to_string_lossy()))
                    .unwrap_or_default();
                tempfile::Builder::new()
                    .suffix(&suffix)
                    .tempfile()
                    .map_err(|e| file_error(path, format!("cannot create a temporary file: {e}")))?
            }
        };
        encode(tmp.path()).map_err(encode_err)?;
        let body = match outputs.resolve(path, Some(kind))? {
            Target::Replace { .. } => StagedBody::File(tmp),
            _ => StagedBody::Bytes(std::fs::read(tmp.path()).map_err(|e| encode_err(e.to_string()))?),
        };
        Ok(Staged {
            shown: path.to_path_buf(),
            kind: Some(kind),
            body,
        })
    }

    /// Puts the output in place: re-judges the path (it may have changed while the
    /// bytes were computed), fixes mode and owner, fsyncs, renames, fsyncs the folder.
    pub(super) fn commit(self, outputs: &Outputs) -> Result<(), IoError> {
        let path = self.shown.as_path();
        let tmp = match self.body {
            StagedBody::Bytes(bytes) => {
                return write_now(outputs, path, self.kind, |w| w.write_all(&bytes));
            }
            StagedBody::File(tmp) => tmp,
        };
        let kind = match self.kind {
            Some(k) => Some(k),
            None => new_content_kind(tmp.path()),
        };
        let Target::Replace {
            path: real,
            mode,
            owner,
        } = outputs.resolve(path, kind)?
        else {
            return Err(file_error(
                path,
                "changed into a device or FIFO while being written; not written",
            ));
        };
        let fail = |what: &str, e: std::io::Error| os_error(path, what, e);
        if let Some((uid, gid)) = owner {
            // Best effort: only root may give a file away.
            let _ = std::os::unix::fs::fchown(tmp.as_file(), Some(uid), Some(gid));
        }
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(mode))
            .map_err(|e| fail("cannot set the file mode", e))?;
        tmp.as_file().sync_all().map_err(|e| fail("cannot write (fsync)", e))?;
        tmp.persist(&real)
            .map_err(|e| fail("cannot rename the temporary file into place", e.error))?;
        sync_folder(&real).map_err(|e| fail("cannot sync the directory", e))
    }
}

fn new_temp(shown: &Path, real: &Path) -> Result<tempfile::NamedTempFile, IoError> {
    remove_stale_temps(real);
    temp_in(real).map_err(|e| file_error(shown, format!("cannot create a temporary file: {e}")))
}

/// The kind of freshly written bytes, for outputs whose kind was not given.
fn new_content_kind(tmp: &Path) -> Option<OutputKind> {
    let meta = std::fs::metadata(tmp).ok()?;
    match existing_content(tmp, &meta).ok()? {
        Content::Kind(k) => Some(k),
        Content::OtherText => Some(OutputKind::Text),
        // Empty output or an unrecognised format: no kind to hold an old file to.
        _ => None,
    }
}

fn sync_folder(real: &Path) -> std::io::Result<()> {
    match File::open(folder_of(real)).and_then(|d| d.sync_all()) {
        // Some file systems cannot sync a directory; the rename itself stands.
        Err(e) if matches!(e.raw_os_error(), Some(c) if c == rustix::io::Errno::INVAL.raw_os_error()) => Ok(()),
        other => other,
    }
}

/// Several outputs put in place together, under one [`Outputs`] policy: each is
/// staged (judged and written to its temporary file) when written to the set, and
/// all are renamed into place by [`OutputSet::commit`]. Dropping an uncommitted set
/// removes its temporary files and leaves every final path untouched.
pub struct OutputSet<'a> {
    outputs: &'a Outputs,
    staged: Mutex<Vec<Staged>>,
}

impl std::fmt::Debug for OutputSet<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OutputSet")
            .field("outputs", self.outputs)
            .field("staged", &self.paths())
            .finish()
    }
}

impl<'a> OutputSet<'a> {
    /// An empty set judged by `outputs` (also [`Outputs::set`]).
    pub fn new(outputs: &'a Outputs) -> OutputSet<'a> {
        OutputSet {
            outputs,
            staged: Mutex::default(),
        }
    }

    fn staged_list(&self) -> std::sync::MutexGuard<'_, Vec<Staged>> {
        // A list of finished stagings: a panic elsewhere cannot leave it half-changed.
        self.staged.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Stages one output made by `stage`; a path staged twice is a bug of the
    /// caller, named before any byte is written.
    pub(super) fn push(&self, path: &Path, stage: impl FnOnce() -> Result<Staged, IoError>) -> Result<(), IoError> {
        if self.staged_list().iter().any(|s| s.shown == path) {
            return Err(file_error(path, "is written twice by one command"));
        }
        let staged = stage()?;
        self.staged_list().push(staged);
        Ok(())
    }

    /// The paths staged so far, in order.
    pub fn paths(&self) -> Vec<PathBuf> {
        self.staged_list().iter().map(|s| s.shown.clone()).collect()
    }

    /// Puts every staged output in place, in the order added. On failure the error
    /// names the file that failed, those already written and those not written.
    pub fn commit(self) -> Result<Vec<PathBuf>, IoError> {
        let outputs = self.outputs;
        let staged = self.staged.into_inner().unwrap_or_else(|p| p.into_inner());
        let all: Vec<PathBuf> = staged.iter().map(|s| s.shown.clone()).collect();
        let mut written = Vec::with_capacity(all.len());
        let mut rest = staged.into_iter();
        while let Some(s) = rest.next() {
            let path = s.shown.clone();
            if let Err(e) = s.commit(outputs) {
                let list = |v: &mut dyn Iterator<Item = PathBuf>| {
                    let names: Vec<String> = v.map(|p| p.display().to_string()).collect();
                    if names.is_empty() {
                        "none".to_string()
                    } else {
                        names.join(", ")
                    }
                };
                return Err(IoError::Partial {
                    failed: Box::new(e),
                    written: list(&mut written.clone().into_iter()),
                    not_written: list(&mut rest.map(|s| s.shown)),
                });
            }
            written.push(path);
        }
        Ok(written)
    }
}

impl Sink for OutputSet<'_> {
    fn policy(&self) -> &Outputs {
        self.outputs
    }

    fn open_set(&self) -> Option<&OutputSet<'_>> {
        Some(self)
    }
}
