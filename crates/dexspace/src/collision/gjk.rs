//! GJK distance between two convex cores (van den Bergen's formulation, with an
//! exhaustive sub-simplex search for the closest point of the simplex: at most 15
//! small solves per step, robust where Johnson's recursion loses precision).
//!
//! Exact on polytopes (boxes, hulls: the iteration ends on the true closest
//! features); on a cylinder's curved side it stops when the duality gap
//! `|v|² − v·w` is below [`GAP_TOLERANCE`]·`|v|²`, which bounds the distance's
//! relative error by the same factor.

use super::shape::Shape;
use crate::math::{Matrix3, Pose, Real, Vector3};

/// Relative duality gap at which the iteration stops (see the module docs): 1e-12
/// keeps distances within 1e-9 m of coal's (tests/external/collision_oracle.rs) and
/// makes a cylinder pair 2–4× faster than 1e-14 (`bench collision`).
const GAP_TOLERANCE: Real = 1e-12;
/// Squared distance (m²) under which the cores are taken to touch.
const TOUCH_SQUARED: Real = 1e-26;
/// Iteration budget: polytopes end in a few steps, a cylinder's side in tens.
const MAX_ITERATIONS: usize = 256;
/// Margin (m) by which [`apart_along`]'s bound must exceed the distance asked
/// about: far above the rounding of a support point's dot product (~1e-16 m at
/// robot sizes), the same band the closed forms keep (`shortcut::DECIDED_BAND`).
pub const APART_BAND: Real = 1e-9;
/// Relative determinant under which a sub-simplex is degenerate and skipped.
const DEGENERATE: Real = 1e-14;

/// A support point of the Minkowski difference `A − B` (world frame) in direction `d`.
#[inline]
fn support(a: &Shape, pa: &Pose, b: &Shape, pb: &Pose, d: &Vector3<Real>) -> Vector3<Real> {
    let sa = pa * nalgebra::Point3::from(a.core_support(&(pa.rotation.inverse() * d)));
    let sb = pb * nalgebra::Point3::from(b.core_support(&(pb.rotation.inverse() * -d)));
    sa - sb
}

/// The distance (m) between the cores of `a` at `pa` and `b` at `pb` (world from
/// shape); 0 when they touch or overlap. Neither may be a half-space.
///
/// With a finite `stop_above` the iteration ends as soon as the distance is known to
/// exceed it, returning a lower bound above `stop_above` (a yes/no test needs no more).
pub fn core_distance(a: &Shape, pa: &Pose, b: &Shape, pb: &Pose, stop_above: Real) -> Real {
    core_distance_dir(a, pa, b, pb, stop_above).0
}

/// [`core_distance`] and its last iterate `v`, a point of `A − B` (world frame):
/// when the distance is positive, `v` is a separating direction ([`apart_along`]).
pub fn core_distance_dir(a: &Shape, pa: &Pose, b: &Shape, pb: &Pose, stop_above: Real) -> (Real, Vector3<Real>) {
    let mut simplex = [Vector3::zeros(); 4];
    let mut v = support(a, pa, b, pb, &(pb.translation.vector - pa.translation.vector));
    if v.norm_squared() <= TOUCH_SQUARED {
        return (0.0, v);
    }
    // The simplex starts from v itself, so each step's closest point is no farther.
    simplex[0] = v;
    let mut n = 1usize;
    for _ in 0..MAX_ITERATIONS {
        let w = support(a, pa, b, pb, &-v);
        let vv = v.norm_squared();
        // v·w/|v| is a lower bound of the distance (w lies beyond the plane it defines).
        let vw = v.dot(&w);
        if vw > 0.0 && vw * vw > stop_above * stop_above * vv {
            return (vw / vv.sqrt(), v);
        }
        if vv - vw <= GAP_TOLERANCE * vv || simplex[..n].contains(&w) {
            break;
        }
        simplex[n] = w;
        n += 1;
        let (closest, kept) = closest_on_simplex(&simplex[..n]);
        let mut m = 0;
        let old = simplex;
        for (i, p) in old[..n].iter().copied().enumerate() {
            if kept & (1 << i) != 0 {
                simplex[m] = p;
                m += 1;
            }
        }
        n = m;
        let closer = closest.norm_squared();
        if n == 4 || closer <= TOUCH_SQUARED {
            return (0.0, v);
        }
        if closer >= vv {
            // No progress (rounding): v is as close as the arithmetic gets.
            break;
        }
        v = closest;
    }
    (v.norm(), v)
}

/// Whether direction `n` (world frame, any length) proves the cores of `a` at `pa`
/// and `b` at `pb` farther apart than `stop_above` + [`APART_BAND`]: `n · w / |n|`,
/// with `w` the support point of `A − B` in `−n`, is a lower bound of their
/// distance (GJK's own bound). The band keeps every yes far from the rounding of
/// that bound, so a yes is also [`core_distance`]'s answer (a distance above
/// `stop_above`). A zero or non-finite `n` gives no.
#[inline]
pub fn apart_along(a: &Shape, pa: &Pose, b: &Shape, pb: &Pose, n: &Vector3<Real>, stop_above: Real) -> bool {
    let w = support(a, pa, b, pb, &-n);
    let nw = n.dot(&w);
    let floor = stop_above + APART_BAND;
    nw > 0.0 && floor >= 0.0 && nw * nw > floor * floor * n.norm_squared()
}

/// The point of the hull of `pts` (1 to 4 points) closest to the origin, and the
/// bit set of the points whose open face holds it.
fn closest_on_simplex(pts: &[Vector3<Real>]) -> (Vector3<Real>, u32) {
    let mut best = (pts[0], 1u32);
    let mut best_norm = Real::INFINITY;
    for mask in 1u32..(1 << pts.len()) {
        let Some(p) = affine_closest(pts, mask) else {
            continue;
        };
        let norm = p.norm_squared();
        if norm < best_norm {
            best_norm = norm;
            best = (p, mask);
        }
    }
    best
}

/// The origin's projection onto the affine hull of the points in `mask`, when its
/// barycentric weights are all positive (it lies inside that face).
fn affine_closest(pts: &[Vector3<Real>], mask: u32) -> Option<Vector3<Real>> {
    let mut idx = [0usize; 4];
    let mut k = 0;
    for (i, slot) in (0..pts.len()).filter(|i| mask & (1 << i) != 0).zip(0..) {
        idx[slot] = i;
        k += 1;
    }
    let y0 = pts[idx[0]];
    if k == 1 {
        return Some(y0);
    }
    let m = k - 1;
    let mut e = [Vector3::zeros(); 3];
    for (slot, &i) in e.iter_mut().zip(&idx[1..k]) {
        *slot = pts[i] - y0;
    }
    // Unused rows and columns stay identity, so the 3×3 solve serves every size.
    let mut g = Matrix3::identity();
    let mut rhs = Vector3::zeros();
    let mut scale: Real = 0.0;
    for i in 0..m {
        for j in 0..m {
            g[(i, j)] = e[i].dot(&e[j]);
        }
        rhs[i] = -e[i].dot(&y0);
        scale = scale.max(g[(i, i)]);
    }
    let det = g.determinant();
    if det.abs() <= DEGENERATE * scale.powi(m as i32) {
        return None;
    }
    let lambda = g.try_inverse()? * rhs;
    let mut rest = 1.0;
    let mut p = y0;
    for i in 0..m {
        if lambda[i] <= 0.0 {
            return None;
        }
        rest -= lambda[i];
        p += e[i] * lambda[i];
    }
    (rest > 0.0).then_some(p)
}
