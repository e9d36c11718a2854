//! The output policy: every file dexspace writes goes through here.
//!
//! - **What may be replaced.** A file that is an input of the same run (same
//!   device and inode, see [`note_input`]) or whose content is not of the kind
//!   being written ([`OutputKind`], judged by [`sniff`]) is refused unless the run
//!   set [`set_force`]. An empty file may always be replaced.
//! - **Where bytes go.** A new or regular file is written to a temporary file in
//!   the same folder (named `.NAME.dexspace-tmp.PID.RANDOM[.EXT]`), fsynced,
//!   renamed over the final name, and the folder fsynced: a reader or a crash sees
//!   the old file or the complete new one. A symlink to a regular file replaces
//!   the *target*, the link stays. A character device, a FIFO or `-` (stdout) is
//!   written through; a directory, socket or block device is refused.
//! - **Permissions.** A new file gets `0666 & !umask`; a replaced file keeps its
//!   mode (set-id bits dropped) and, where allowed, its owner.
//! - **Early failure.** [`check`] runs every test that does not need the bytes —
//!   call it before expensive work.
//! - **Several files.** An [`OutputSet`] stages every file first and renames them
//!   in one final step; if a rename fails the error lists what was written.
//!   [`staged`] does the same for every output a closure writes on its thread,
//!   so a command's writers need not know they are part of a set.
//! - **Killed runs.** Temporary files of a process that no longer runs are removed
//!   by the next write into the same folder; a live writer's are left alone.

pub use super::kinds::{Content, OutputKind, may_replace, sniff};
use super::{IoError, file_error, os_error};
use std::collections::HashSet;
use std::fs::{File, Metadata, OpenOptions};
use std::io::{Read, Write};
use std::os::unix::fs::{FileTypeExt, MetadataExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

mod staging;
use staging::{stage_in_scope, staging};
pub use staging::{staged, unstaged};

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

/// The run's policy state: shared by the whole process (a run is one command).
#[derive(Default)]
struct RunState {
    force: bool,
    inputs: HashSet<(u64, u64)>,
}

fn run_state() -> std::sync::MutexGuard<'static, RunState> {
    static STATE: OnceLock<Mutex<RunState>> = OnceLock::new();
    let m = STATE.get_or_init(|| Mutex::new(RunState::default()));
    // The state is two plain values: a panic elsewhere cannot leave it inconsistent.
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// Sets whether this run may overwrite its own inputs and files of another kind
/// (the CLI's `--force`). Symlinks, devices and directories are handled the same
/// either way.
pub fn set_force(force: bool) {
    run_state().force = force;
}

/// Whether [`set_force`] is on.
pub fn force() -> bool {
    run_state().force
}

/// Records `path` as an input of this run: outputs will refuse to replace it.
/// Paths that cannot be inspected are ignored (reading them fails anyway).
pub fn note_input(path: &Path) {
    if let Ok(m) = std::fs::metadata(path) {
        run_state().inputs.insert((m.dev(), m.ino()));
    }
}

/// Forgets every input noted so far (for long-lived processes and tests).
pub fn clear_inputs() {
    run_state().inputs.clear();
}

fn is_input(meta: &Metadata) -> bool {
    run_state().inputs.contains(&(meta.dev(), meta.ino()))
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

/// Judges `path` as an output of `kind` (`None`: judged later from the bytes).
fn resolve(path: &Path, kind: Option<OutputKind>) -> Result<Target, IoError> {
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
    if !force() {
        if is_input(&meta) {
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

/// Checks that `path` can take an output of `kind`, without writing it: call
/// before expensive work. The same checks run again when the file is written.
pub fn check(path: &Path, kind: OutputKind) -> Result<(), IoError> {
    resolve(path, Some(kind)).map(drop)
}

/// [`check`] with the kind the extension stands for ([`OutputKind::from_path`]);
/// for other names only the checks that need no kind.
pub fn check_path(path: &Path) -> Result<(), IoError> {
    resolve(path, OutputKind::from_path(path)).map(drop)
}

/// Writes one output of `kind` at `path` by the policy (see the module docs).
pub fn write(
    path: &Path,
    kind: OutputKind,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), IoError> {
    write_judged(path, Some(kind), write)
}

/// Like [`write`] for a kind that is not known in advance (`None`): the new bytes'
/// kind, sniffed once they are written, is what an existing file must match.
pub fn write_judged(
    path: &Path,
    kind: Option<OutputKind>,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), IoError> {
    if staging() {
        return commit_unless_staged(Staged::new(path, kind, write)?);
    }
    write_now(path, kind, write)
}

/// [`write_judged`] put in place at once, whether or not a [`staged`] set runs.
fn write_now(
    path: &Path,
    kind: Option<OutputKind>,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), IoError> {
    match resolve(path, kind)? {
        Target::Stdout => {
            let stdout = std::io::stdout();
            let mut lock = stdout.lock();
            write_through(&mut lock, write).map_err(IoError::Stdout)
        }
        Target::Through(p) => {
            let mut f = open_through(&p)?;
            write_through(&mut f, write).map_err(|e| os_error(path, "cannot write", e))
        }
        Target::Replace { .. } => {
            let staged = Staged::new(path, kind, write)?;
            staged.commit()
        }
    }
}

/// Like [`write`] for encoders that write to a path themselves: `encode` gets a
/// temporary path with the same extension as `path`.
pub fn write_via_path(
    path: &Path,
    kind: OutputKind,
    encode: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), IoError> {
    commit_unless_staged(Staged::via_path(path, kind, encode)?)
}

fn commit_unless_staged(staged: Staged) -> Result<(), IoError> {
    match stage_in_scope(staged)? {
        Some(s) => s.commit(),
        None => Ok(()),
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
struct Staged {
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
    fn new(
        path: &Path,
        kind: Option<OutputKind>,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<Staged, IoError> {
        let write_err = |e: std::io::Error| os_error(path, "cannot write", e);
        match resolve(path, kind)? {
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

    fn via_path(
        path: &Path,
        kind: OutputKind,
        encode: impl FnOnce(&Path) -> Result<(), String>,
    ) -> Result<Staged, IoError> {
        let encode_err = |m: String| file_error(path, format!("cannot write: {m}"));
        let tmp = match resolve(path, Some(kind))? {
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
        let body = match resolve(path, Some(kind))? {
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
    fn commit(self) -> Result<(), IoError> {
        let path = self.shown.as_path();
        let tmp = match self.body {
            StagedBody::Bytes(bytes) => {
                return write_now(path, self.kind, |w| w.write_all(&bytes));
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
        } = resolve(path, kind)?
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

/// Several outputs put in place together: each is staged (written to its
/// temporary file) when added, and all are renamed into place by
/// [`OutputSet::commit`]. Dropping an uncommitted set removes its temporary files
/// and leaves every final path untouched.
#[derive(Default)]
pub struct OutputSet {
    staged: Vec<Staged>,
}

impl OutputSet {
    /// An empty set.
    pub fn new() -> OutputSet {
        OutputSet::default()
    }

    /// Stages one output of `kind` at `path` (nothing at `path` changes yet).
    pub fn add(
        &mut self,
        path: &Path,
        kind: OutputKind,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<(), IoError> {
        self.duplicate(path)?;
        self.staged.push(Staged::new(path, Some(kind), write)?);
        Ok(())
    }

    /// Stages one output written by an encoder that takes a path (see [`write_via_path`]).
    pub fn add_via_path(
        &mut self,
        path: &Path,
        kind: OutputKind,
        encode: impl FnOnce(&Path) -> Result<(), String>,
    ) -> Result<(), IoError> {
        self.duplicate(path)?;
        self.staged.push(Staged::via_path(path, kind, encode)?);
        Ok(())
    }

    fn duplicate(&self, path: &Path) -> Result<(), IoError> {
        if self.staged.iter().any(|s| s.shown == path) {
            return Err(file_error(path, "is written twice by one command"));
        }
        Ok(())
    }

    /// The paths staged so far, in order.
    pub fn paths(&self) -> Vec<PathBuf> {
        self.staged.iter().map(|s| s.shown.clone()).collect()
    }

    /// Puts every staged output in place, in the order added. On failure the error
    /// names the file that failed, those already written and those not written.
    pub fn commit(self) -> Result<Vec<PathBuf>, IoError> {
        let all = self.paths();
        let mut written = Vec::with_capacity(all.len());
        let mut rest = self.staged.into_iter();
        while let Some(s) = rest.next() {
            let path = s.shown.clone();
            if let Err(e) = s.commit() {
                let list = |v: &mut dyn Iterator<Item = PathBuf>| {
                    let names: Vec<String> = v.map(|p| p.display().to_string()).collect();
                    if names.is_empty() {
                        "none".to_string()
                    } else {
                        names.join(", ")
                    }
                };
                return Err(IoError::Partial {
                    failed: e.to_string(),
                    written: list(&mut written.clone().into_iter()),
                    not_written: list(&mut rest.map(|s| s.shown)),
                });
            }
            written.push(path);
        }
        Ok(written)
    }
}
