//! Tests that run outside programs: the viewer in headless Chromium, the Reuleaux HDF5
//! export read back by h5py, the MCAP export decoded by Foxglove's Python readers,
//! EAIK's IK solutions beside dexspace's, shape distances against coal, and the cluster
//! recipes on a one-machine Slurm cluster.
//!
//! One test binary per area (linking a binary is the slow part of building the suite):
//! each file of this folder is a module, `tests/common/` is shared once.
//!
//! A test that needs a missing program fails and says how to install it, unless its
//! skip variable ([`SKIP_VIEW`], [`SKIP_H5PY`], [`SKIP_MCAP`], [`SKIP_EAIK`], [`SKIP_COAL`],
//! [`SKIP_SLURM`]) is `1`: `scripts/test` sets it when the machine lacks the part and
//! the script cannot install it (not root). Under `CI=true` nothing is skipped: a set
//! skip variable fails the test.

#[path = "../common/mod.rs"]
mod common;

mod cluster;
mod collision_oracle;
mod eaik_compare;
mod mcap_export;
mod reuleaux;
mod view;
mod view_collision;

/// Skips the tests that need Chromium.
pub const SKIP_VIEW: &str = "DEXSPACE_SKIP_VIEW";
/// Skips the test that needs the h5py venv (`.venv-test`).
pub const SKIP_H5PY: &str = "DEXSPACE_SKIP_H5PY";
/// Skips the tests that need `mcap` and `mcap-ros2-support` in the test venv (`.venv-test`).
pub const SKIP_MCAP: &str = "DEXSPACE_SKIP_MCAP";
/// Skips the tests that need EAIK in the test venv (`.venv-test`).
pub const SKIP_EAIK: &str = "DEXSPACE_SKIP_EAIK";
/// Skips the test that needs coal in the test venv (`.venv-test`).
pub const SKIP_COAL: &str = "DEXSPACE_SKIP_COAL";
/// Skips the test that needs a one-machine Slurm cluster (root).
pub const SKIP_SLURM: &str = "DEXSPACE_SKIP_SLURM";

/// Whether the calling test, which needs `part`, is to be skipped: `var` is `1`.
/// Panics when it is and `CI` is `true`.
pub fn skipped(var: &str, part: &str) -> bool {
    if std::env::var_os(var).is_none_or(|v| v != "1") {
        return false;
    }
    assert!(
        std::env::var_os("CI").is_none_or(|v| v != "true"),
        "{var}=1 under CI=true: CI skips nothing, {part} must be installed"
    );
    eprintln!("skipped: needs {part} ({var}=1)");
    true
}
