//! The input policy: every file dexspace reads goes through here.
//!
//! - **Size.** Each [`InputKind`] has a limit ([`InputKind::limit`]); a regular
//!   file over it is refused from its length before anything is read, any other
//!   source when the limit is crossed. A map reader checks the sizes its header
//!   announces with [`Input::expect_total`] before allocating.
//! - **Special files.** A FIFO or character device (`/dev/stdin`, `<(cmd)`,
//!   `/dev/zero`) is read with the limit, opened without blocking and given up
//!   after [`IDLE_TIMEOUT`] without data; a directory, socket or block device is
//!   refused.
//! - **Messages** name the file, what it was read as, and the limit.

use super::{IoError, file_error, os_error};
use std::fs::{File, OpenOptions};
use std::io::Read;
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::{Path, PathBuf};
use std::time::Duration;

const MIB: u64 = 1024 * 1024;
/// How long a FIFO or device may go without data before the read is given up.
pub const IDLE_TIMEOUT: Duration = Duration::from_secs(10);
/// Chunk of a non-regular source read at a time.
const CHUNK: usize = 64 * 1024;

/// What a file is read as; decides its size limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    /// A TOML robot file.
    RobotToml,
    /// A URDF robot file.
    Urdf,
    /// A xacro file (a robot description, or a file it includes).
    Xacro,
    /// A planned path as CSV.
    PlanCsv,
    /// A trajectory table as CSV, as `follow --out traj.csv` writes it (`view`,
    /// `export --trajectory`, `recover --from`).
    TrajectoryCsv,
    /// A `.dexmap` dexterity map.
    Map,
    /// A `bench sweep --out` CSV, read back as `--reference`: one row per map.
    SweepCsv,
    /// A collision mesh a URDF names (STL, OBJ, COLLADA).
    Mesh,
    /// An SRDF file (MoveIt's semantic description: `<disable_collisions>`).
    Srdf,
    /// A TOML scene of obstacles (`--scene`).
    Scene,
    /// A file of a checkpoint folder (`--checkpoint`: its metadata, finished blocks).
    Checkpoint,
    /// An entry of recover's map cache (`--cache`): the decided cubes of one lazy space.
    LazyCubes,
}

impl InputKind {
    /// Largest accepted size in bytes. Robot files are a few KiB (URDFs with
    /// inline collision data a few MiB; a xacro file, each of its includes); a plan is one row per cube (a million cubes are about 40 MB), a trajectory one row per centimetre of path; a map of
    /// 10⁷ cubes × 256 attitudes is about 480 MiB.
    pub const fn limit(self) -> u64 {
        match self {
            InputKind::RobotToml => MIB,
            InputKind::Urdf => 32 * MIB,
            InputKind::Xacro => 8 * MIB,
            InputKind::PlanCsv => 64 * MIB,
            // A row per centimetre with a dozen columns: 64 MiB is some 3 km of path.
            InputKind::TrajectoryCsv => 64 * MIB,
            InputKind::Map => 4096 * MIB,
            // 360 angles × a few dozen joints of 80-byte rows.
            InputKind::SweepCsv => 4 * MIB,
            // Vendors' collision meshes are KiB to a few MiB; 64 MiB is some 1.3 M
            // binary STL triangles, beyond any collision model.
            InputKind::Mesh => 64 * MIB,
            InputKind::Srdf => 8 * MIB,
            InputKind::Scene => MIB,
            // A block of a map's attitudes holds up to the map's bits.
            InputKind::Checkpoint => 4096 * MIB,
            // 8 M cubes (a lazy space's most) × 2 words of attitudes and an index.
            InputKind::LazyCubes => 1024 * MIB,
        }
    }

    /// Human name, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            InputKind::RobotToml => "robot file",
            InputKind::Urdf => "URDF file",
            InputKind::Xacro => "xacro file",
            InputKind::PlanCsv => "plan CSV",
            InputKind::TrajectoryCsv => "trajectory CSV",
            InputKind::Map => "map file",
            InputKind::SweepCsv => "sweep reference CSV",
            InputKind::Mesh => "mesh file",
            InputKind::Srdf => "SRDF file",
            InputKind::Scene => "scene file",
            InputKind::Checkpoint => "checkpoint file",
            InputKind::LazyCubes => "map cache entry",
        }
    }
}

/// Formats a byte count for messages (`1.0 MiB`, `512 B`).
pub fn fmt_bytes(n: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = n as f64;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < UNITS.len() {
        v /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{n} B")
    } else {
        format!("{v:.1} {}", UNITS[unit])
    }
}

/// An open input: [`Read`] that fails once more than the kind's limit is read,
/// and never blocks longer than [`IDLE_TIMEOUT`] on a FIFO or device.
#[derive(Debug)]
pub struct Input {
    file: File,
    path: PathBuf,
    kind: InputKind,
    limit: u64,
    read: u64,
    /// The length of a regular file; `None` for FIFOs and devices.
    size: Option<u64>,
}

/// Opens `path` as an input of `kind` (see the module docs).
pub fn open(path: &Path, kind: InputKind) -> Result<Input, IoError> {
    open_limited(path, kind, kind.limit())
}

/// Like [`open`] with an explicit limit in bytes (at most the kind's).
pub fn open_limited(path: &Path, kind: InputKind, limit: u64) -> Result<Input, IoError> {
    let limit = limit.min(kind.limit());
    let what = kind.describe();
    // O_NONBLOCK: opening a FIFO must not wait for a writer.
    let file = OpenOptions::new()
        .read(true)
        .custom_flags(rustix::fs::OFlags::NONBLOCK.bits() as i32)
        .open(path)
        .map_err(|e| os_error(path, format_args!("cannot read {what}"), e))?;
    let meta = file
        .metadata()
        .map_err(|e| os_error(path, format_args!("cannot read {what}"), e))?;
    let ft = meta.file_type();
    let size = if ft.is_file() {
        if meta.len() > limit {
            return Err(too_large(path, kind, limit, Some(meta.len())));
        }
        Some(meta.len())
    } else if ft.is_fifo() || ft.is_char_device() {
        None
    } else if ft.is_dir() {
        return Err(file_error(path, format!("is a directory, not a {what}")));
    } else {
        return Err(file_error(
            path,
            format!("is not a regular file; cannot read it as a {what}"),
        ));
    };
    Ok(Input {
        file,
        path: path.to_path_buf(),
        kind,
        limit,
        read: 0,
        size,
    })
}

fn too_large(path: &Path, kind: InputKind, limit: u64, size: Option<u64>) -> IoError {
    let size = size.map_or_else(|| "more than that".to_string(), fmt_bytes);
    file_error(
        path,
        format!(
            "too large for a {} ({size}; the limit is {})",
            kind.describe(),
            fmt_bytes(limit)
        ),
    )
}

impl Input {
    /// The file (for messages).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The length of a regular file; `None` for a FIFO or device.
    pub fn size(&self) -> Option<u64> {
        self.size
    }

    /// Bytes read so far.
    pub fn position(&self) -> u64 {
        self.read
    }

    /// Checks a total size announced by the file's own header (e.g. a map's cell
    /// count × cell size) before the reader allocates for it: it must fit the
    /// limit and, for a regular file, equal the file's length. `None` (the size
    /// overflowed) is refused too.
    pub fn expect_total(&self, total: Option<u64>) -> Result<(), IoError> {
        let Some(total) = total.filter(|&t| t <= self.limit) else {
            return Err(file_error(
                &self.path,
                format!(
                    "its header announces more than the {} limit for a {}: corrupt or forged",
                    fmt_bytes(self.limit),
                    self.kind.describe()
                ),
            ));
        };
        match self.size {
            Some(len) if len != total => Err(file_error(
                &self.path,
                format!("its header announces {total} bytes but the file has {len}: truncated or corrupt"),
            )),
            _ => Ok(()),
        }
    }

    /// Reads exactly `n` bytes into a new vector, allocating only after `n` has
    /// been checked against the limit and (regular files) the bytes left.
    /// `what` names the part in the error, e.g. `"header"`.
    pub fn read_vec(&mut self, n: u64, what: &str) -> Result<Vec<u8>, IoError> {
        let left_in_file = self.size.map_or(u64::MAX, |s| s.saturating_sub(self.read));
        if n > self.limit.saturating_sub(self.read) || n > left_in_file {
            return Err(file_error(
                &self.path,
                format!(
                    "truncated or corrupt {}: its {what} needs {n} more bytes",
                    self.kind.describe()
                ),
            ));
        }
        let n = usize::try_from(n).map_err(|_| too_large(&self.path, self.kind, self.limit, None))?;
        let mut out = vec![0; n];
        self.read_exact(&mut out).map_err(|e| self.error(e, what))?;
        Ok(out)
    }

    /// Reads everything that is left.
    pub fn read_all(mut self) -> Result<Vec<u8>, IoError> {
        // Regular files: the length is known (and checked); others grow by chunks.
        let mut out = Vec::with_capacity(self.size.map_or(CHUNK, |s| s as usize));
        self.read_to_end(&mut out).map_err(|e| self.error(e, "content"))?;
        Ok(out)
    }

    /// Reads everything that is left as UTF-8 text.
    pub fn read_all_text(self) -> Result<String, IoError> {
        let path = self.path.clone();
        let what = self.kind.describe();
        String::from_utf8(self.read_all()?).map_err(|e| {
            file_error(
                &path,
                format!(
                    "is not UTF-8 text (invalid byte at offset {}); not a {what}",
                    e.utf8_error().valid_up_to()
                ),
            )
        })
    }

    fn error(&self, e: std::io::Error, what: &str) -> IoError {
        if e.kind() == std::io::ErrorKind::FileTooLarge {
            too_large(&self.path, self.kind, self.limit, None)
        } else if e.kind() == std::io::ErrorKind::UnexpectedEof {
            file_error(
                &self.path,
                format!("truncated {}: its {what} ends early", self.kind.describe()),
            )
        } else {
            os_error(&self.path, format_args!("cannot read {}", self.kind.describe()), e)
        }
    }

    /// Waits until the FIFO or device has data (or its writer left).
    fn wait_readable(&self) -> std::io::Result<()> {
        use rustix::event::{PollFd, PollFlags, Timespec};
        let timeout = Timespec {
            tv_sec: IDLE_TIMEOUT.as_secs() as _,
            tv_nsec: 0,
        };
        let mut fds = [PollFd::new(&self.file, PollFlags::IN)];
        loop {
            match rustix::event::poll(&mut fds, Some(&timeout)) {
                Ok(0) => {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::TimedOut,
                        format!("no data for {} s", IDLE_TIMEOUT.as_secs()),
                    ));
                }
                Ok(_) => return Ok(()),
                Err(rustix::io::Errno::INTR) => continue,
                Err(e) => return Err(e.into()),
            }
        }
    }
}

impl Read for Input {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        // One byte past the limit tells "too large" from "exactly the limit".
        let allowed = (self.limit - self.read.min(self.limit)).saturating_add(1);
        let want = buf.len().min(usize::try_from(allowed).unwrap_or(usize::MAX));
        loop {
            match self.file.read(&mut buf[..want]) {
                Ok(n) => {
                    self.read += n as u64;
                    if self.read > self.limit {
                        return Err(std::io::Error::new(std::io::ErrorKind::FileTooLarge, "over the limit"));
                    }
                    return Ok(n);
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => self.wait_readable()?,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
    }
}

/// Reads a whole input of `kind` (see the module docs).
pub fn read(path: &Path, kind: InputKind) -> Result<Vec<u8>, IoError> {
    open(path, kind)?.read_all()
}

/// Reads a whole input of `kind` as UTF-8 text.
pub fn read_to_string(path: &Path, kind: InputKind) -> Result<String, IoError> {
    open(path, kind)?.read_all_text()
}
