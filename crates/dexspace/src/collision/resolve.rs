//! Where a URDF's mesh file names point: `package://NAME/PATH`, `file://PATH`, or a
//! path relative to the URDF's folder.
//!
//! A package's folder is the one given by [`PackageResolver::add`] (the CLI's
//! `--package NAME=DIR`), else the nearest folder named `NAME` that is the URDF's
//! folder, one of its ancestors, or a child of one of them (the layout of a ROS
//! description package and of a workspace's `src/`). `PATH` must stay inside the
//! package folder: `..` that leaves it, or a symbolic link that points out of it,
//! is refused.

use std::path::{Component, Path, PathBuf};

/// Package folders given by name (`--package NAME=DIR`).
#[derive(Debug, Clone, Default)]
pub struct PackageResolver {
    packages: Vec<(String, PathBuf)>,
}

impl PackageResolver {
    /// No package given: every package is searched for (see the module docs).
    pub fn new() -> PackageResolver {
        PackageResolver::default()
    }

    /// Names `dir` as package `name`'s folder (a later entry for a name wins).
    pub fn add(&mut self, name: &str, dir: &Path) {
        self.packages.push((name.to_string(), dir.to_path_buf()));
    }

    /// Parses `NAME=DIR` (the CLI's `--package`).
    pub fn add_spec(&mut self, spec: &str) -> Result<(), String> {
        match spec.split_once('=') {
            Some((name, dir)) if !name.is_empty() && !dir.is_empty() && !name.contains('/') => {
                self.add(name, Path::new(dir));
                Ok(())
            }
            _ => Err(format!(
                "--package `{}`: expected NAME=DIR",
                crate::text::terminal_safe(spec)
            )),
        }
    }

    fn package_dir(&self, name: &str, urdf_dir: &Path) -> Option<PathBuf> {
        if let Some((_, d)) = self.packages.iter().rev().find(|(n, _)| n == name) {
            return Some(d.clone());
        }
        for dir in urdf_dir.ancestors() {
            if dir.file_name().is_some_and(|f| f == name) {
                return Some(dir.to_path_buf());
            }
            let child = dir.join(name);
            if child.is_dir() {
                return Some(child);
            }
        }
        None
    }

    /// The file `uri` names, for a URDF in folder `urdf_dir`.
    pub fn resolve(&self, uri: &str, urdf_dir: &Path) -> Result<PathBuf, String> {
        let shown = crate::text::terminal_safe(uri);
        if let Some(rest) = uri.strip_prefix("package://") {
            let (name, path) = rest.split_once('/').unwrap_or((rest, ""));
            let dir = self.package_dir(name, urdf_dir).ok_or_else(|| {
                format!(
                    "mesh `{shown}`: package `{}` not found (give --package NAME=DIR)",
                    crate::text::terminal_safe(name)
                )
            })?;
            let inside = lexical_inside(Path::new(path)).ok_or_else(|| {
                format!(
                    "mesh `{shown}`: the path escapes package `{}`'s folder",
                    crate::text::terminal_safe(name)
                )
            })?;
            let full = dir.join(inside);
            // A symbolic link may still lead out: compare the real paths when both exist.
            if let (Ok(real_dir), Ok(real)) = (dir.canonicalize(), full.canonicalize())
                && !real.starts_with(&real_dir)
            {
                return Err(format!(
                    "mesh `{shown}`: the path escapes package `{}`'s folder",
                    crate::text::terminal_safe(name)
                ));
            }
            return Ok(full);
        }
        if let Some(path) = uri.strip_prefix("file://") {
            return Ok(PathBuf::from(path));
        }
        if uri.contains("://") {
            return Err(format!(
                "mesh `{shown}`: only package:// and file:// URIs or paths are read"
            ));
        }
        Ok(urdf_dir.join(uri))
    }
}

/// `path` with `.` dropped and `..` applied, when it stays below its start.
fn lexical_inside(path: &Path) -> Option<PathBuf> {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::Normal(p) => out.push(p),
            Component::CurDir => {}
            Component::ParentDir => {
                if !out.pop() {
                    return None;
                }
            }
            Component::RootDir | Component::Prefix(_) => return None,
        }
    }
    Some(out)
}
