//! The output policy: every file dexspace writes goes through here, judged by an
//! [`Outputs`] value the caller owns (nothing of it is process state).
//!
//! - **What may be replaced.** A file the caller protected as an input
//!   ([`Outputs::protect`]: same device and inode, so also through a hard link or
//!   symlink) or whose content is not of the kind being written ([`OutputKind`],
//!   judged by [`sniff`]) is refused unless the policy replaces any file
//!   ([`Replace::Any`]: the CLI's `--force`, Python's `save`). An empty file may
//!   always be replaced.
//! - **Where bytes go.** A new or regular file is written to a temporary file in
//!   the same folder (named `.NAME.dexspace-tmp.PID.RANDOM[.EXT]`), fsynced,
//!   renamed over the final name, and the folder fsynced: a reader or a crash sees
//!   the old file or the complete new one. A symlink to a regular file replaces
//!   the *target*, the link stays. A character device, a FIFO or `-` (stdout) is
//!   written through; a directory, socket or block device is refused.
//! - **Permissions.** A new file gets `0666 & !umask`; a replaced file keeps its
//!   mode (set-id bits dropped) and, where allowed, its owner.
//! - **Early failure.** [`Outputs::check`] runs every test that does not need the
//!   bytes — call it before expensive work.
//! - **Where writers write.** Every writer takes a [`Sink`]: the [`Outputs`]
//!   itself puts each file in place at once; an [`OutputSet`] of it stages every
//!   file (judged when added, so refusals come as early) and renames them all in
//!   one final [`OutputSet::commit`]. Dropped uncommitted, the set leaves every
//!   final path untouched; if a rename fails the error lists what was written.
//!   Files that must land at once inside a set (checkpoints, caches) are written
//!   through [`Sink::policy`].
//! - **Killed runs.** Temporary files of a process that no longer runs are removed
//!   by the next write into the same folder; a live writer's are left alone.

pub use super::kinds::{Content, OutputKind, may_replace, sniff};
use super::{IoError, file_error};
use std::collections::BTreeSet;
use std::fs::{File, Metadata};
use std::io::{Read, Write};
use std::os::unix::fs::{FileTypeExt, MetadataExt};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

mod staging;
pub use staging::OutputSet;
use staging::{Staged, write_now};

/// Marker in every temporary file name: `.NAME.dexspace-tmp.PID.RANDOM[.EXT]`.
pub const TEMP_MARKER: &str = ".dexspace-tmp.";
/// Longest part of the final file name kept in a temporary name (bytes), so the
/// temporary name stays under the usual 255-byte limit.
const TEMP_NAME_KEEP: usize = 120;
/// How much of an existing file is read to judge its kind.
const SNIFF_HEAD: usize = 64 * 1024;
/// Existing text files up to this size are parsed fully (JSON, TOML) when judged.
const SNIFF_PARSE_LIMIT: u64 = 1024 * 1024;
/// Mode bits kept from a replaced file: permissions and sticky, no set-id bits.
const KEPT_MODE_BITS: u32 = 0o1777;

/// Which existing regular files an output may replace. Symlinks, devices and
/// directories are handled the same either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Replace {
    /// An empty file or one of the kind being written, never a protected input:
    /// the CLI's default.
    #[default]
    SameKind,
    /// Any regular file, protected inputs and other kinds too: the CLI's
    /// `--force`, and Python's `save` (which overwrites, as `numpy.save` does).
    Any,
}

/// One caller's output policy: which files may be replaced and the inputs to
/// protect. Build one per run (the CLI: one per command, from `--force`) and pass
/// it, or an [`OutputSet`] of it, to every writer; it is `Sync`, so threads share it,
/// and [`Outputs::new`] is `const`, so it can be a `static`.
#[derive(Debug, Default)]
pub struct Outputs {
    replace: Replace,
    /// (device, inode) of every protected input.
    protected: Mutex<BTreeSet<(u64, u64)>>,
}

impl Outputs {
    /// A policy that replaces files as `replace` says and protects no input yet.
    pub const fn new(replace: Replace) -> Outputs {
        Outputs {
            replace,
            protected: Mutex::new(BTreeSet::new()),
        }
    }

    /// A policy that replaces any regular file ([`Replace::Any`]): Python's `save`,
    /// which overwrites as `numpy.save` does, also the file a map was loaded from.
    pub const fn overwriting() -> Outputs {
        Outputs::new(Replace::Any)
    }

    /// Which files this policy replaces.
    pub fn replace(&self) -> Replace {
        self.replace
    }

    /// Protects the file at `path` (as it is now: its device and inode) as an input:
    /// no output replaces it unless the policy replaces any file. A path that cannot
    /// be inspected is ignored (reading it fails anyway).
    pub fn protect(&self, path: impl AsRef<Path>) {
        if let Ok(m) = std::fs::metadata(path.as_ref()) {
            self.protected_set().insert((m.dev(), m.ino()));
        }
    }

    fn is_protected(&self, meta: &Metadata) -> bool {
        self.protected_set().contains(&(meta.dev(), meta.ino()))
    }

    fn protected_set(&self) -> std::sync::MutexGuard<'_, BTreeSet<(u64, u64)>> {
        // A set of plain values: a panic elsewhere cannot leave it inconsistent.
        self.protected.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Checks that `path` can take an output of `kind`, without writing it: call
    /// before expensive work. The same checks run again when the file is written.
    pub fn check(&self, path: &Path, kind: OutputKind) -> Result<(), IoError> {
        self.resolve(path, Some(kind)).map(drop)
    }

    /// [`Outputs::check`] with the kind the extension stands for
    /// ([`OutputKind::from_path`]); for other names only the checks that need no kind.
    pub fn check_path(&self, path: &Path) -> Result<(), IoError> {
        self.resolve(path, OutputKind::from_path(path)).map(drop)
    }

    /// A new, empty set of outputs staged under this policy.
    pub fn set(&self) -> OutputSet<'_> {
        OutputSet::new(self)
    }
}

/// Where a writer's files go: put in place at once ([`Outputs`]) or staged until
/// one final commit ([`OutputSet`]). Every writer of the library takes one.
pub trait Sink {
    /// The policy the outputs are judged by; writing through it puts a file in
    /// place at once, also while a set of it is open (checkpoints, caches).
    fn policy(&self) -> &Outputs;

    /// The set the outputs join, or `None` where each is put in place at once (the
    /// policy itself).
    fn open_set(&self) -> Option<&OutputSet<'_>>;

    /// Writes (or stages) one output at `path`: `kind` is what an existing file
    /// must hold; `None` judges it by the new bytes' kind, sniffed once written.
    fn write_judged(
        &self,
        path: &Path,
        kind: Option<OutputKind>,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<(), IoError> {
        match self.open_set() {
            None => write_now(self.policy(), path, kind, write),
            Some(set) => set.push(path, || Staged::new(self.policy(), path, kind, write)),
        }
    }

    /// Like [`Sink::write`] for encoders that write to a path themselves: `encode`
    /// gets a temporary path with the same extension as `path`.
    fn write_via_path(
        &self,
        path: &Path,
        kind: OutputKind,
        encode: impl FnOnce(&Path) -> Result<(), String>,
    ) -> Result<(), IoError> {
        let stage = || Staged::via_path(self.policy(), path, kind, encode);
        match self.open_set() {
            None => stage()?.commit(self.policy()),
            Some(set) => set.push(path, stage),
        }
    }

    /// Runs `f` with a set that every output it writes joins, committed if `f`
    /// succeeds: the paths written come back with its value, in order. If `f` fails
    /// (or panics) nothing at a final path has changed. For a set, `f` joins it
    /// (and the list is empty: the set's own commit writes them).
    fn staged<T, E: From<IoError>>(
        &self,
        f: impl FnOnce(&OutputSet<'_>) -> Result<T, E>,
    ) -> Result<(T, Vec<PathBuf>), E> {
        if let Some(set) = self.open_set() {
            return f(set).map(|v| (v, Vec::new()));
        }
        let set = self.policy().set();
        let value = f(&set)?;
        Ok((value, set.commit()?))
    }

    /// Writes (or stages) one output of `kind` at `path` by the policy (module docs).
    fn write(
        &self,
        path: &Path,
        kind: OutputKind,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<(), IoError> {
        self.write_judged(path, Some(kind), write)
    }

    /// [`Sink::write`] with the kind of the extension ([`OutputKind::from_path`]) or,
    /// for other names, of the bytes written.
    fn write_atomic(
        &self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<(), IoError> {
        self.write_judged(path, OutputKind::from_path(path), write)
    }
}

impl Sink for Outputs {
    fn policy(&self) -> &Outputs {
        self
    }

    fn open_set(&self) -> Option<&OutputSet<'_>> {
        None
    }
}

/// Where an output's bytes go, after the policy has judged the path.
#[derive(Debug)]
enum Target {
    /// `-`: the process's standard output.
    Stdout,
    /// A character device or FIFO, opened and written in place.
    Through(PathBuf),
    /// A new file, or a regular file replaced atomically. `path` is the file
    /// itself (a symlink's target); `mode` the permissions to give it.
    Replace {
        path: PathBuf,
        mode: u32,
        owner: Option<(u32, u32)>,
    },
}

fn umask() -> u32 {
    static UMASK: OnceLock<u32> = OnceLock::new();
    *UMASK.get_or_init(|| {
        // Linux reports it without changing it; elsewhere set it and put it back
        // (once, at the first write).
        let from_proc = std::fs::read_to_string("/proc/self/status").ok().and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("Umask:"))
                .and_then(|v| u32::from_str_radix(v.trim(), 8).ok())
        });
        from_proc.unwrap_or_else(|| {
            let old = rustix::process::umask(rustix::fs::Mode::from_raw_mode(0o022));
            rustix::process::umask(old);
            old.as_raw_mode() as u32
        })
    })
}

fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

fn refuse(path: &Path, why: String) -> IoError {
    file_error(path, why)
}

impl Outputs {
    /// Judges `path` as an output of `kind` (`None`: judged later from the bytes).
    fn resolve(&self, path: &Path, kind: Option<OutputKind>) -> Result<Target, IoError> {
        if path.as_os_str() == "-" {
            return Ok(Target::Stdout);
        }
        if path.as_os_str().is_empty() {
            return Err(refuse(path, "empty output path".into()));
        }
        let link = match std::fs::symlink_metadata(path) {
            Ok(m) => m,
            // ENOTDIR: a parent is a file; check_folder names it.
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
                ) =>
            {
                check_folder(path, path)?;
                return Ok(Target::Replace {
                    path: path.to_path_buf(),
                    mode: 0o666 & !umask(),
                    owner: None,
                });
            }
            Err(e) => return Err(file_error(path, format!("cannot inspect the output path: {e}"))),
        };
        let is_link = link.file_type().is_symlink();
        let meta = if is_link {
            std::fs::metadata(path).map_err(|e| {
                file_error(
                    path,
                    format!("is a symlink whose target cannot be written ({e}); refusing to replace the link"),
                )
            })?
        } else {
            link
        };
        let ft = meta.file_type();
        if ft.is_dir() {
            return Err(refuse(path, "is a directory, not a file".into()));
        }
        if ft.is_fifo() || ft.is_char_device() {
            return Ok(Target::Through(path.to_path_buf()));
        }
        if !ft.is_file() {
            let what = if ft.is_block_device() {
                "a block device"
            } else {
                "a socket or special file"
            };
            return Err(refuse(path, format!("is {what}; refusing to write to it")));
        }
        let real = if is_link {
            std::fs::canonicalize(path).map_err(|e| file_error(path, format!("cannot resolve the symlink: {e}")))?
        } else {
            path.to_path_buf()
        };
        if self.replace == Replace::SameKind {
            if self.is_protected(&meta) {
                return Err(refuse(
                    path,
                    "is an input of this command; refusing to overwrite it (pass --force to overwrite)".into(),
                ));
            }
            if let Some(kind) = kind {
                judge_existing(path, &meta, kind)?;
            }
        }
        check_folder(path, &real)?;
        Ok(Target::Replace {
            path: real,
            mode: meta.mode() & KEPT_MODE_BITS,
            owner: Some((meta.uid(), meta.gid())),
        })
    }
}

fn existing_content(path: &Path, meta: &Metadata) -> Result<Content, IoError> {
    let file = File::open(path).map_err(|e| file_error(path, format!("cannot read the existing file: {e}")))?;
    let complete = meta.len() <= SNIFF_PARSE_LIMIT;
    let limit = if complete { SNIFF_PARSE_LIMIT } else { SNIFF_HEAD as u64 };
    let mut head = Vec::new();
    file.take(limit)
        .read_to_end(&mut head)
        .map_err(|e| file_error(path, format!("cannot read the existing file: {e}")))?;
    Ok(sniff(&head, complete && (head.len() as u64) < SNIFF_PARSE_LIMIT))
}

fn judge_existing(path: &Path, meta: &Metadata, kind: OutputKind) -> Result<(), IoError> {
    let content = existing_content(path, meta)?;
    if may_replace(kind, content) {
        Ok(())
    } else {
        Err(refuse(
            path,
            format!(
                "exists and is {}, not {}; refusing to overwrite it (pass --force to overwrite)",
                content.describe(),
                kind.describe()
            ),
        ))
    }
}

/// The folder of `real` exists, is a folder and takes new files (tried by
/// creating and removing a temporary file: permission bits alone do not tell,
/// e.g. on a read-only mount).
fn check_folder(shown: &Path, real: &Path) -> Result<(), IoError> {
    let dir = folder_of(real);
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => return Err(file_error(shown, format!("`{}` is not a directory", dir.display()))),
        Err(_) => {
            return Err(file_error(
                shown,
                format!("directory `{}` does not exist", dir.display()),
            ));
        }
    }
    temp_in(real)
        .map(drop)
        .map_err(|e| file_error(shown, format!("cannot create files in `{}`: {e}", dir.display())))
}

fn temp_prefix(file_name: &str) -> String {
    let mut keep = file_name.len().min(TEMP_NAME_KEEP);
    while !file_name.is_char_boundary(keep) {
        keep -= 1;
    }
    format!(".{}{TEMP_MARKER}", &file_name[..keep])
}

/// A new temporary file next to `real`, named so a later run can tell it apart.
fn temp_in(real: &Path) -> std::io::Result<tempfile::NamedTempFile> {
    let name = real
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    // Encoders that pick the format from the name see the real extension.
    let suffix = real
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    tempfile::Builder::new()
        .prefix(&format!("{}{}.", temp_prefix(&name), std::process::id()))
        .suffix(&suffix)
        .rand_bytes(8)
        .tempfile_in(folder_of(real))
}

/// Removes temporary files for `real` left by processes that no longer run.
fn remove_stale_temps(real: &Path) {
    let Some(name) = real.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return;
    };
    let prefix = temp_prefix(&name);
    let Ok(entries) = std::fs::read_dir(folder_of(real)) else {
        return;
    };
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some(rest) = file_name.to_str().and_then(|n| n.strip_prefix(&prefix)) else {
            continue;
        };
        let Some(pid) = rest.split('.').next().and_then(|p| p.parse::<i32>().ok()) else {
            continue;
        };
        if !process_alive(pid) && entry.file_type().is_ok_and(|t| t.is_file()) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

fn process_alive(pid: i32) -> bool {
    if pid == std::process::id() as i32 {
        return true;
    }
    match rustix::process::Pid::from_raw(pid) {
        // EPERM: it runs, as another user.
        Some(p) => !matches!(rustix::process::test_kill_process(p), Err(rustix::io::Errno::SRCH)),
        None => false,
    }
}
