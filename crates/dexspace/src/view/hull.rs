//! Triangles of a convex polytope's hull, for drawing only: the collision checks use
//! the points' support function and never need faces (see `collision::hull`).
//!
//! Incremental hull: start from a tetrahedron of extreme points, add each point that
//! lies outside, replacing the faces it sees by a fan from their horizon. Coplanar
//! sets get their 2-D hull as a fan of triangles. Each face costs O(faces) per point,
//! so a set of more than [`MAX_DRAWN_POINTS`] points is first reduced to its extreme
//! points along that many directions (a hull inside the checked one).

use crate::math::{Real, Vector3};
use std::collections::HashSet;

/// Most points whose hull is drawn exactly (beyond: extreme points along as many directions).
pub const MAX_DRAWN_POINTS: usize = 2000;

/// Points closer than this fraction of the set's size to a plane count as on it.
const FLAT: Real = 1e-9;

/// The hull of `points` as triangles (indices into the returned vertices), wound
/// counter-clockwise seen from outside. Fewer than 3 non-colinear points: no triangles.
pub fn hull_triangles(points: &[Vector3<Real>]) -> (Vec<Vector3<Real>>, Vec<[u32; 3]>) {
    let p = if points.len() > MAX_DRAWN_POINTS {
        extreme_points(points, MAX_DRAWN_POINTS)
    } else {
        points.to_vec()
    };
    let triangles = triangulate(&p);
    (p, triangles)
}

/// The distinct support points of `points` along `n` directions spread over the sphere
/// (a Fibonacci lattice).
fn extreme_points(points: &[Vector3<Real>], n: usize) -> Vec<Vector3<Real>> {
    let golden = std::f64::consts::PI * (3.0 - (5.0 as Real).sqrt());
    let mut chosen: Vec<usize> = (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as Real + 0.5) / n as Real;
            let r = (1.0 - z * z).sqrt();
            let d = Vector3::new(r * (golden * i as Real).cos(), r * (golden * i as Real).sin(), z);
            (0..points.len())
                .max_by(|&a, &b| points[a].dot(&d).total_cmp(&points[b].dot(&d)))
                .expect("at least one point")
        })
        .collect();
    chosen.sort_unstable();
    chosen.dedup();
    chosen.into_iter().map(|i| points[i]).collect()
}

fn normal(p: &[Vector3<Real>], f: [u32; 3]) -> Vector3<Real> {
    let [a, b, c] = f.map(|i| p[i as usize]);
    (b - a).cross(&(c - a))
}

/// Signed distance-like value of `q` above face `f` (its normal not normalised).
fn above(p: &[Vector3<Real>], f: [u32; 3], q: &Vector3<Real>) -> Real {
    normal(p, f).dot(&(q - p[f[0] as usize]))
}

fn triangulate(p: &[Vector3<Real>]) -> Vec<[u32; 3]> {
    if p.len() < 3 {
        return Vec::new();
    }
    let far = |key: &dyn Fn(&Vector3<Real>) -> Real| {
        (0..p.len())
            .max_by(|&a, &b| key(&p[a]).total_cmp(&key(&p[b])))
            .expect("points")
    };
    let i0 = (0..p.len()).min_by(|&a, &b| p[a].x.total_cmp(&p[b].x)).expect("points");
    let i1 = far(&|q| (q - p[i0]).norm());
    let size = (p[i1] - p[i0]).norm();
    if size == 0.0 {
        return Vec::new();
    }
    let axis = (p[i1] - p[i0]) / size;
    let off_line = |q: &Vector3<Real>| (q - p[i0]).cross(&axis).norm();
    let i2 = far(&off_line);
    if off_line(&p[i2]) <= FLAT * size {
        return Vec::new();
    }
    let n = (p[i1] - p[i0]).cross(&(p[i2] - p[i0])).normalize();
    let i3 = far(&|q| n.dot(&(q - p[i0])).abs());
    if n.dot(&(p[i3] - p[i0])).abs() <= FLAT * size {
        return flat_fan(p, p[i0], n);
    }
    let inside = (p[i0] + p[i1] + p[i2] + p[i3]) / 4.0;
    let eps = FLAT * size * size;
    let oriented = |f: [u32; 3]| {
        if above(p, f, &inside) > 0.0 {
            [f[0], f[2], f[1]]
        } else {
            f
        }
    };
    let [a, b, c, d] = [i0, i1, i2, i3].map(|i| i as u32);
    let mut faces: Vec<[u32; 3]> = [[a, b, c], [a, b, d], [a, c, d], [b, c, d]].map(oriented).to_vec();
    for (i, q) in p.iter().enumerate() {
        let seen: Vec<bool> = faces.iter().map(|&f| above(p, f, q) > eps).collect();
        if !seen.contains(&true) {
            continue;
        }
        let edges: HashSet<(u32, u32)> = faces
            .iter()
            .zip(&seen)
            .filter(|(_, s)| **s)
            .flat_map(|(f, _)| [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])])
            .collect();
        let horizon: Vec<(u32, u32)> = edges
            .iter()
            .filter(|(u, v)| !edges.contains(&(*v, *u)))
            .copied()
            .collect();
        let mut kept: Vec<[u32; 3]> = faces.iter().zip(&seen).filter(|(_, s)| !**s).map(|(f, _)| *f).collect();
        kept.extend(horizon.into_iter().map(|(u, v)| [u, v, i as u32]));
        faces = kept;
    }
    faces
}

/// The 2-D hull of coplanar points (plane through `origin` with unit normal `n`) as a
/// fan, wound counter-clockwise about `n`.
fn flat_fan(p: &[Vector3<Real>], origin: Vector3<Real>, n: Vector3<Real>) -> Vec<[u32; 3]> {
    let u = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let u = n.cross(&u).normalize();
    let v = n.cross(&u);
    let uv: Vec<(Real, Real)> = p.iter().map(|q| ((q - origin).dot(&u), (q - origin).dot(&v))).collect();
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by(|&a, &b| uv[a].0.total_cmp(&uv[b].0).then(uv[a].1.total_cmp(&uv[b].1)));
    let cross = |o: usize, a: usize, b: usize| {
        (uv[a].0 - uv[o].0) * (uv[b].1 - uv[o].1) - (uv[a].1 - uv[o].1) * (uv[b].0 - uv[o].0)
    };
    // Andrew's monotone chain: lower hull then upper hull, counter-clockwise.
    let mut ring: Vec<usize> = Vec::new();
    for pass in [order.clone(), order.iter().rev().copied().collect()] {
        let start = ring.len();
        for i in pass {
            while ring.len() >= start + 2 && cross(ring[ring.len() - 2], ring[ring.len() - 1], i) <= 0.0 {
                ring.pop();
            }
            ring.push(i);
        }
        ring.pop();
    }
    (1..ring.len().saturating_sub(1))
        .map(|k| [ring[0], ring[k], ring[k + 1]].map(|i| i as u32))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Volume of a closed triangle mesh (divergence theorem); positive when wound outward.
    fn volume(p: &[Vector3<Real>], t: &[[u32; 3]]) -> Real {
        t.iter()
            .map(|f| {
                let [a, b, c] = f.map(|i| p[i as usize]);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }

    #[test]
    fn a_cube_with_inner_points_has_twelve_outward_triangles_and_its_volume() {
        // The 8 corners of a 2 × 3 × 4 box plus its centre and a face centre.
        let mut p: Vec<Vector3<Real>> = (0..8)
            .map(|i| {
                Vector3::new(
                    (i & 1) as Real * 2.0,
                    (i >> 1 & 1) as Real * 3.0,
                    (i >> 2) as Real * 4.0,
                )
            })
            .collect();
        p.push(Vector3::new(1.0, 1.5, 2.0));
        p.push(Vector3::new(1.0, 1.5, 4.0));
        let (v, t) = hull_triangles(&p);
        // A box's hull: 6 faces of 2 triangles each (the face centre splits one face
        // into 4 triangles instead when it is taken as a vertex: both are 24 m³).
        assert!(t.len() == 12 || t.len() == 14, "{} triangles", t.len());
        assert!((volume(&v, &t) - 24.0).abs() < 1e-9, "volume {}", volume(&v, &t));
        // Every edge is shared by exactly two triangles, in opposite directions.
        let edges: Vec<(u32, u32)> = t
            .iter()
            .flat_map(|f| [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])])
            .collect();
        for (a, b) in &edges {
            assert_eq!(edges.iter().filter(|e| **e == (*b, *a)).count(), 1);
        }
    }

    #[test]
    fn a_flat_square_is_two_triangles_and_a_segment_none() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]].map(|[x, y]| Vector3::new(x, y, 0.2));
        let (_, t) = hull_triangles(&sq);
        assert_eq!(t.len(), 2);
        let line = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.0, 1.0, 1.0),
            Vector3::new(2.0, 2.0, 2.0),
        ];
        assert!(hull_triangles(&line).1.is_empty());
    }

    #[test]
    fn many_points_on_a_sphere_keep_the_volume_within_the_sampling_error() {
        // 5000 points on the unit sphere: reduced to 2000 extreme points, the hull's
        // volume is below 4π/3 and within 1 % of it.
        let n = 5000;
        let golden = std::f64::consts::PI * (3.0 - (5.0 as Real).sqrt());
        let p: Vec<Vector3<Real>> = (0..n)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as Real + 0.5) / n as Real;
                let r = (1.0 - z * z).sqrt();
                Vector3::new(r * (golden * i as Real).cos(), r * (golden * i as Real).sin(), z)
            })
            .collect();
        let (v, t) = hull_triangles(&p);
        assert!(v.len() <= MAX_DRAWN_POINTS);
        let ball = 4.0 * std::f64::consts::PI / 3.0;
        let vol = volume(&v, &t);
        assert!(vol < ball && vol > 0.99 * ball, "volume {vol}");
    }
}
