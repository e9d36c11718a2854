//! Collision meshes (STL binary and ASCII, OBJ, COLLADA) read through the input
//! policy ([`crate::io::input`], [`InputKind::Mesh`]: at most 64 MiB) and parsed by
//! `mesh-loader`; each becomes the convex hull of its vertices.

use super::CollisionError;
use crate::io::input::{self, InputKind};
use crate::math::{Real, Vector3};
use std::path::Path;

/// Header and triangle sizes of a binary STL file (bytes).
const STL_HEADER: usize = 80;
const STL_COUNT_END: usize = 84;
const STL_TRIANGLE: usize = 50;

fn mesh_error(path: &Path, message: String) -> CollisionError {
    CollisionError::Mesh {
        path: path.display().to_string(),
        message,
    }
}

/// Whether `bytes` is a binary STL by its size: its triangle count, and the
/// count the size holds. An ASCII STL starts with `solid` and is no exact binary size.
fn binary_stl(bytes: &[u8]) -> Option<(u64, u64)> {
    if bytes.len() < STL_COUNT_END {
        return None;
    }
    let count = u32::from_le_bytes(bytes[STL_HEADER..STL_COUNT_END].try_into().ok()?) as u64;
    let holds = (bytes.len() - STL_COUNT_END) as u64 / STL_TRIANGLE as u64;
    let exact = (bytes.len() - STL_COUNT_END) as u64 == count * STL_TRIANGLE as u64;
    let ascii = bytes.starts_with(b"solid") && !exact;
    (!ascii).then_some((count, holds))
}

/// The vertices (m, after `scale`) of the mesh file at `path`.
pub fn load_mesh_points(path: &Path, scale: [Real; 3]) -> Result<Vec<Vector3<Real>>, CollisionError> {
    let bytes = input::read(path, InputKind::Mesh)?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if ext == "stl"
        && let Some((count, holds)) = binary_stl(&bytes)
        && count > holds
    {
        return Err(mesh_error(
            path,
            format!("truncated binary STL: its header claims {count} triangles, the file holds {holds}"),
        ));
    }
    if !matches!(ext.as_str(), "stl" | "obj" | "dae") {
        return Err(mesh_error(
            path,
            format!(
                "unsupported mesh type `.{}` (STL, OBJ or COLLADA .dae)",
                crate::text::terminal_safe(&ext)
            ),
        ));
    }
    // OBJ material libraries are not read: a collision hull needs no materials.
    let no_materials =
        |p: &Path| -> std::io::Result<Vec<u8>> { Err(std::io::Error::other(format!("{}: not read", p.display()))) };
    let scene = mesh_loader::Loader::default()
        .load_from_slice_with_reader(&bytes, path, no_materials)
        .map_err(|e| {
            mesh_error(
                path,
                format!("malformed mesh: {}", crate::text::one_line(&e.to_string())),
            )
        })?;
    let mut points = Vec::new();
    for m in &scene.meshes {
        for v in &m.vertices {
            let p = Vector3::new(
                Real::from(v[0]) * scale[0],
                Real::from(v[1]) * scale[1],
                Real::from(v[2]) * scale[2],
            );
            if !p.iter().all(|c| c.is_finite()) {
                return Err(mesh_error(path, format!("vertex {:?} is not finite", v)));
            }
            points.push(p);
        }
    }
    if points.is_empty() {
        return Err(mesh_error(path, "the mesh has no vertices (empty or truncated)".into()));
    }
    Ok(points)
}
