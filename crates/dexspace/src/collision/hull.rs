//! The points a convex polytope keeps.
//!
//! A polytope is used only through its support function, and the support of a
//! point set is that of its convex hull: any superset of the hull's vertices gives
//! the exact hull. This keeps each distinct point once (sorted, so the result is
//! deterministic); a mesh's hull is then exact and conservative (it holds the
//! mesh). Removing interior points would only make the support faster.

use crate::math::{Real, Vector3};

/// The distinct points of `points`, in lexicographic order.
pub fn hull_vertices(points: &[Vector3<Real>]) -> Vec<Vector3<Real>> {
    let mut v: Vec<Vector3<Real>> = points.to_vec();
    v.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)).then(a.z.total_cmp(&b.z)));
    v.dedup();
    v
}
