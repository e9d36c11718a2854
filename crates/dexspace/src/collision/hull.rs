//! The points a convex polytope keeps, and their support function.
//!
//! A polytope is used only through its support function, and the support of a
//! point set is that of its convex hull: any superset of the hull's vertices gives
//! the exact hull. This keeps each distinct point once (sorted, so the result is
//! deterministic); a mesh's hull is then exact and conservative (it holds the
//! mesh).
//!
//! The support scans the points; for hulls of [`TABLE_MIN_POINTS`] or more a
//! cube-map table ([`SupportTable`]) first narrows the scan to the points that can be
//! extreme for some direction of the query's cell. The narrowed scan returns the same
//! point, bit for bit, as the full one (the first point of largest `p · d`): every
//! point it skips is provably below the maximum by more than the rounding of a dot
//! product.

use crate::math::{Real, Vector3};
use std::sync::Arc;

/// Cells per edge of each cube face of the support table (6·32² = 6144 cells): on
/// pybullet's iiwa link hulls (584–1512 points) a cell keeps 2.5–3.3 % of the points
/// (19–43), against 6–7 % at 16 and 14–17 % at 8; `bench collision` on the iiwa:
/// 3.4 µs per link pair at 32, 4.4 µs at 16 (18 µs with the full scan).
const TABLE_EDGE: usize = 32;
/// Smallest hull given a table: below it the full scan is as fast.
pub const TABLE_MIN_POINTS: usize = 32;
/// Largest hull given a table (the build costs cells × points dot products; a
/// larger hull keeps the full scan).
pub const TABLE_MAX_POINTS: usize = 1 << 16;
/// Margin (rad, on a unit direction) added to each cell's angular radius, for the
/// rounding of a query's cell index.
const CELL_MARGIN: Real = 1e-6;
/// Relative slack (of the hull's distance from the origin plus radius) kept below
/// each cell's bound: far above the rounding of a dot product (~1e-15).
const SLACK: Real = 1e-9;

/// The distinct points of `points`, in lexicographic order.
pub fn hull_vertices(points: &[Vector3<Real>]) -> Vec<Vector3<Real>> {
    let mut v: Vec<Vector3<Real>> = points.to_vec();
    v.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)).then(a.z.total_cmp(&b.z)));
    v.dedup();
    v
}

/// A polytope's points (read as a slice) with its support table, when it has one.
#[derive(Clone)]
pub struct ConvexPoints {
    points: Arc<[Vector3<Real>]>,
    table: Option<Arc<SupportTable>>,
}

impl ConvexPoints {
    /// `points` (already [`hull_vertices`]), with a table when their count is in
    /// [`TABLE_MIN_POINTS`]..=[`TABLE_MAX_POINTS`].
    pub fn new(points: Vec<Vector3<Real>>) -> ConvexPoints {
        let table = (TABLE_MIN_POINTS..=TABLE_MAX_POINTS)
            .contains(&points.len())
            .then(|| Arc::new(SupportTable::new(&points)));
        ConvexPoints {
            points: points.into(),
            table,
        }
    }

    /// The same points without a table (the full scan: the tests' reference).
    pub fn without_table(&self) -> ConvexPoints {
        ConvexPoints {
            points: self.points.clone(),
            table: None,
        }
    }

    /// Whether a table narrows the support's scan.
    pub fn has_table(&self) -> bool {
        self.table.is_some()
    }

    /// The first point of largest `p · d` (`points[0]` when `d` is zero or not finite).
    #[inline]
    pub fn support(&self, d: &Vector3<Real>) -> Vector3<Real> {
        if let Some(t) = &self.table
            && let Some(cell) = cell_of(d)
        {
            let ids = &t.ids[t.start[cell] as usize..t.start[cell + 1] as usize];
            let mut best = self.points[ids[0] as usize];
            let mut best_dot = best.dot(d);
            for &i in &ids[1..] {
                let p = self.points[i as usize];
                let v = p.dot(d);
                if v > best_dot {
                    best_dot = v;
                    best = p;
                }
            }
            return best;
        }
        scan(&self.points, d)
    }
}

/// The full scan: the first point of largest `p · d`.
#[inline]
fn scan(points: &[Vector3<Real>], d: &Vector3<Real>) -> Vector3<Real> {
    let mut best = points[0];
    let mut best_dot = best.dot(d);
    for p in points.iter().skip(1) {
        let v = p.dot(d);
        if v > best_dot {
            best_dot = v;
            best = *p;
        }
    }
    best
}

impl std::ops::Deref for ConvexPoints {
    type Target = [Vector3<Real>];
    fn deref(&self) -> &[Vector3<Real>] {
        &self.points
    }
}

impl PartialEq for ConvexPoints {
    /// The table follows from the points.
    fn eq(&self, other: &ConvexPoints) -> bool {
        self.points == other.points
    }
}

impl std::fmt::Debug for ConvexPoints {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ConvexPoints")
            .field("points", &self.points)
            .field("table", &self.table.is_some())
            .finish()
    }
}

/// For each cube-map cell of directions, the indices (ascending) of the points that
/// can be extreme for a direction in it. With `a` the cell's unit axis, `ε` its
/// angular radius (chord length, every unit `d` of the cell has `|d − a| ≤ ε`), `c`
/// and `R` the points' bounding centre and radius: the extreme point `p*` for `d`
/// has `(p* − c)·a ≥ M − 2Rε` where `M = max (p − c)·a`, so the others are skipped.
struct SupportTable {
    /// `ids[start[k]..start[k + 1]]` are cell `k`'s points.
    start: Vec<u32>,
    ids: Vec<u32>,
}

impl SupportTable {
    fn new(points: &[Vector3<Real>]) -> SupportTable {
        let (lo, hi) = points
            .iter()
            .fold((points[0], points[0]), |(l, h), p| (l.inf(p), h.sup(p)));
        let c = (lo + hi) / 2.0;
        let r = points.iter().map(|p| (p - c).norm()).fold(0.0, Real::max);
        let slack = SLACK * (c.norm() + r);
        let mut start = vec![0u32];
        let mut ids = Vec::new();
        let mut dots = vec![0.0; points.len()];
        for cell in 0..6 * TABLE_EDGE * TABLE_EDGE {
            let (a, eps) = cell_cone(cell);
            let mut max = Real::NEG_INFINITY;
            for (slot, p) in dots.iter_mut().zip(points) {
                *slot = (p - c).dot(&a);
                max = max.max(*slot);
            }
            let floor = max - 2.0 * r * eps - slack;
            ids.extend((0..points.len() as u32).filter(|&i| dots[i as usize] >= floor));
            start.push(ids.len() as u32);
        }
        SupportTable { start, ids }
    }
}

/// The face (0..6: +x, −x, +y, −y, +z, −z) and in-face coordinates (u, v) ∈ [−1, 1]²
/// of a direction's cube-map cell: the dominant axis, the first on ties.
#[inline]
fn cell_of(d: &Vector3<Real>) -> Option<usize> {
    let (ax, ay, az) = (d.x.abs(), d.y.abs(), d.z.abs());
    let (axis, m, u, v) = if ax >= ay && ax >= az {
        (0, d.x, d.y, d.z)
    } else if ay >= az {
        (1, d.y, d.z, d.x)
    } else {
        (2, d.z, d.x, d.y)
    };
    // Zero and non-finite directions take the full scan.
    if m == 0.0 || !(m.is_finite() && u.is_finite() && v.is_finite()) {
        return None;
    }
    let face = 2 * axis + usize::from(m < 0.0);
    let index = |t: Real| {
        let k = ((t / m.abs() + 1.0) * 0.5 * TABLE_EDGE as Real).floor();
        (k.max(0.0) as usize).min(TABLE_EDGE - 1)
    };
    Some((face * TABLE_EDGE + index(u)) * TABLE_EDGE + index(v))
}

/// Cell `cell`'s unit axis and angular radius (chord) with [`CELL_MARGIN`]: the
/// farthest of its corners (a cell is a convex spherical quadrilateral inside a
/// cap about its axis exactly when its corners are).
fn cell_cone(cell: usize) -> (Vector3<Real>, Real) {
    let j = cell % TABLE_EDGE;
    let i = (cell / TABLE_EDGE) % TABLE_EDGE;
    let face = cell / (TABLE_EDGE * TABLE_EDGE);
    let sign = if face % 2 == 0 { 1.0 } else { -1.0 };
    let at = |u: Real, v: Real| -> Vector3<Real> {
        let w = match face / 2 {
            0 => Vector3::new(sign, u, v),
            1 => Vector3::new(v, sign, u),
            _ => Vector3::new(u, v, sign),
        };
        w.normalize()
    };
    let edge = |k: usize| -1.0 + 2.0 * k as Real / TABLE_EDGE as Real;
    let mid = |k: usize| (edge(k) + edge(k + 1)) / 2.0;
    let a = at(mid(i), mid(j));
    let eps = [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)]
        .iter()
        .map(|&(ci, cj)| (at(edge(ci), edge(cj)) - a).norm())
        .fold(0.0, Real::max);
    (a, eps + CELL_MARGIN)
}
