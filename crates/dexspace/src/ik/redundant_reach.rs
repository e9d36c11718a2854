//! A sound rejection of lock values before the closed form: the reach of the 6R
//! between a base point and a wrist point.
//!
//! Of the 6R's free axes `L_1..L_6`, the leading ones that meet at one point
//! `b` (at least `L_1`) and the trailing ones that meet at one point `w` (at
//! least `L_6`; `w` fixed in the tool frame) leave `|w - b|` unchanged when they
//! turn: a turn about a line through a point fixes that point and moves what is
//! beyond it rigidly. So `|w - b|` depends on the middle joints alone, and its
//! range `[r_lo, r_hi]` over their limits is a property of the chain, bounded by
//! branch and bound with a Lipschitz constant (below).
//!
//! A lock value `c` moves the 6R target rigidly about the searched joint's line,
//! so the target's wrist point runs on a circle: `|w(c) - b|² = A + B cos c +
//! C sin c`. Where that lies outside `[r_lo, r_hi]` (widened by the tolerances:
//! a solution's wrist point is within `p + r·|w|` of the target's) no 6R solution
//! exists, and the closed form is not run.
//!
//! **The bound.** Turning middle joint `i` moves `w` at speed
//! `dist(w, L_i) ≤ |w - c_i|`, `c_i` a point of `L_i`; `c_k` and `c_{k+1}` are
//! fixed in link `k`, and `w` and `c_6` in the tool frame, so
//! `|w - c_i| ≤ Σ_{k ≥ i} |c_{k+1} - c_k| + |w - c_6| = M_i` at every
//! configuration. That bounds the second derivatives of `|w - b|²`, and a box
//! holds no value beyond the second-order Taylor bound about its centre
//! (`Problem`): boxes that cannot beat the best sample by more than
//! [`REACH_SLACK`] are dropped, the others halved.

use crate::kinematics::tool_pose;
use crate::math::{Pose, Real, Vector3};
use crate::model::Model;
use std::f64::consts::TAU;

/// The branch and bound stops refining a box once it cannot beat the best sample
/// by more than this times the chain's length scale (m).
pub const REACH_SLACK: Real = 1e-4;
/// Rounding allowance of the test, times the chain's length scale (m).
const ROUNDING: Real = 1e-8;
/// Two lines closer than this times the length scale meet.
const MEET: Real = 1e-10;
/// Most boxes the branch and bound evaluates; past it the bound is the largest
/// (smallest) of the open boxes' bounds, still sound, only looser.
const MAX_BOXES: usize = 1 << 14;

/// The 6R's wrist-to-base reach (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Reach {
    /// The base point `b` (world, m).
    base: Vector3<Real>,
    /// The wrist point `w` in the 6R's tool frame (m).
    wrist: Vector3<Real>,
    /// The bounds of `|w - b|` over the middle joints' limits (m).
    lo: Real,
    hi: Real,
    /// Length scale (m), at least 1.
    scale: Real,
}

/// The axis lines (point, unit direction) of `model`'s free joints at `q`, world frame.
pub(super) fn lines(model: &Model, q: &[Real]) -> Vec<(Vector3<Real>, Vector3<Real>)> {
    let mut frame = *model.base();
    let mut out = Vec::with_capacity(model.dof());
    for (j, &qi) in model.joints().iter().zip(q) {
        frame *= j.origin;
        out.push((
            frame.translation.vector,
            (frame.rotation * j.axis.into_inner()).normalize(),
        ));
        frame *= j.motion(qi);
    }
    out
}

/// The points of lines `(p, u)` and `(q, v)` nearest each other; `None` if parallel.
fn nearest(p: &Vector3<Real>, u: &Vector3<Real>, q: &Vector3<Real>, v: &Vector3<Real>) -> Option<[Vector3<Real>; 2]> {
    let b = u.dot(v);
    let denom = 1.0 - b * b;
    if denom <= 1e-12 {
        return None;
    }
    let w0 = p - q;
    let (d, e) = (u.dot(&w0), v.dot(&w0));
    let s = (b * e - d) / denom;
    let t = (e - b * d) / denom;
    Some([p + u * s, q + v * t])
}

pub(super) fn off_line(x: &Vector3<Real>, (p, u): &(Vector3<Real>, Vector3<Real>)) -> Real {
    let r = x - p;
    (r - u * u.dot(&r)).norm()
}

/// The point where `a` and `b` meet, if they do (within `tol`).
pub(super) fn meet(
    a: &(Vector3<Real>, Vector3<Real>),
    b: &(Vector3<Real>, Vector3<Real>),
    tol: Real,
) -> Option<Vector3<Real>> {
    let [x, y] = nearest(&a.0, &a.1, &b.0, &b.1)?;
    (x.metric_distance(&y) <= tol).then_some((x + y) * 0.5)
}

impl Reach {
    /// The reach of the 6R `six`; `None` unless it has six joints. Without meeting
    /// axes, `b` is a point of `L_1` and `w` one of `L_6`: still sound, only wider.
    pub fn new(six: &Model) -> Option<Reach> {
        if !Reach::applies(six) {
            return None;
        }
        let n = six.dof();
        let zero = vec![0.0; n];
        let l = lines(six, &zero);
        let tool = tool_pose(six, &zero);
        let scale = l
            .windows(2)
            .map(|w| w[1].0.metric_distance(&w[0].0))
            .sum::<Real>()
            .max(1.0)
            + tool.translation.vector.metric_distance(&l[n - 1].0);
        let tol = MEET * scale;
        let (base, first) = match meet(&l[0], &l[1], tol) {
            Some(b) => (b, 2 + l[2..].iter().take_while(|a| off_line(&b, a) <= tol).count()),
            None => (l[0].0, 1),
        };
        let (wrist_world, last) = match meet(&l[n - 1], &l[n - 2], tol) {
            Some(w) => (
                w,
                n - 2 - l[..n - 2].iter().rev().take_while(|a| off_line(&w, a) <= tol).count(),
            ),
            None => (l[n - 1].0, n - 1),
        };
        let wrist = tool.inverse() * nalgebra::Point3::from(wrist_world);
        let mut reach = Reach {
            base,
            wrist: wrist.coords,
            lo: 0.0,
            hi: 0.0,
            scale,
        };
        let middle: Vec<usize> = (first..last.max(first)).collect();
        let (lo, hi) = reach.bounds(six, &l, &middle, wrist_world);
        reach.lo = lo;
        reach.hi = hi;
        Some(reach)
    }

    /// Whether [`Reach::new`] gives a reach for `six` (without its bounds).
    pub fn applies(six: &Model) -> bool {
        six.dof() == 6
    }

    /// Bounds (m) of `|w - b|` over the `middle` joints' limits (the others at 0).
    fn bounds(
        &self,
        six: &Model,
        l: &[(Vector3<Real>, Vector3<Real>)],
        middle: &[usize],
        wrist_world: Vector3<Real>,
    ) -> (Real, Real) {
        let n = l.len();
        // M_i = Σ_{k ≥ i} |c_{k+1} - c_k| + |w - c_6|.
        let mut speed = vec![0.0; n];
        let mut acc = wrist_world.metric_distance(&l[n - 1].0);
        for i in (0..n).rev() {
            speed[i] = acc;
            if i > 0 {
                acc += l[i].0.metric_distance(&l[i - 1].0);
            }
        }
        let radius = speed[0] + l[0].0.metric_distance(&self.base);
        let box_of = |i: usize| {
            let lim = six.joints()[i].limits;
            let span = lim.span().min(TAU);
            (lim.lower + span / 2.0, span / 2.0)
        };
        // g = |w - b|² and its gradient, ∂_i w = u_i × (w - p_i).
        let g = |q: &[Real], grad: &mut Vec<Real>| {
            let x = (tool_pose(six, q) * nalgebra::Point3::from(self.wrist)).coords;
            let r = x - self.base;
            let at = lines(six, q);
            grad.clear();
            grad.extend(middle.iter().map(|&i| 2.0 * r.dot(&at[i].1.cross(&(x - at[i].0)))));
            r.norm_squared()
        };
        let eps = REACH_SLACK * self.scale;
        let problem = Problem {
            middle,
            speed: &speed,
            radius,
            n,
            eps: eps * (eps + 2.0 * radius),
        };
        let hi = problem.upper(&box_of, &g, 1.0).max(0.0).sqrt();
        let lo = (-problem.upper(&box_of, &g, -1.0)).max(0.0).sqrt();
        (lo, hi)
    }

    /// `(A, B, C)` of `|w(c) - b|² = A + B cos c + C sin c` (m²) for a wrist point
    /// on the circle `w(c) = k + cos c · u + sin c · v` (`u ⟂ v`, `|u| = |v|`:
    /// the target turned about a fixed line).
    pub fn circle(&self, k: &Vector3<Real>, u: &Vector3<Real>, v: &Vector3<Real>) -> [Real; 3] {
        let r = k - self.base;
        [r.norm_squared() + u.norm_squared(), 2.0 * r.dot(u), 2.0 * r.dot(v)]
    }

    /// The admitted interval of `|w(c) - b|²` (m²) at tolerances (m, rad).
    pub fn window(&self, position_tolerance: Real, orientation_tolerance: Real) -> (Real, Real) {
        let slack = position_tolerance + orientation_tolerance * self.wrist.norm() + ROUNDING * self.scale;
        let lo = (self.lo - slack).max(0.0);
        (lo * lo, (self.hi + slack) * (self.hi + slack))
    }

    /// The base point `b` (world) and the wrist point `w` (tool frame), m.
    pub fn points(&self) -> (Vector3<Real>, Vector3<Real>) {
        (self.base, self.wrist)
    }

    /// The chain's length scale (m), at least 1.
    pub fn scale(&self) -> Real {
        self.scale
    }

    /// The bounds of `|w - b|` (m).
    pub fn interval(&self) -> (Real, Real) {
        (self.lo, self.hi)
    }

    /// The target's wrist point (world) for a 6R target pose.
    pub fn wrist_of(&self, target: &Pose) -> Vector3<Real> {
        (target * nalgebra::Point3::from(self.wrist)).coords
    }
}

/// A box of middle-joint values: its bound, centre and half-widths.
struct Cell {
    bound: Real,
    centre: Vec<Real>,
    half: Vec<Real>,
}

impl PartialEq for Cell {
    fn eq(&self, other: &Cell) -> bool {
        self.bound.total_cmp(&other.bound).is_eq()
    }
}
impl Eq for Cell {}
impl PartialOrd for Cell {
    fn partial_cmp(&self, other: &Cell) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Cell {
    fn cmp(&self, other: &Cell) -> std::cmp::Ordering {
        self.bound.total_cmp(&other.bound)
    }
}

/// The branch and bound of `g = |w - b|²` over the middle joints' box.
///
/// Taylor's theorem about a box's centre `q₀` (half-widths `h_i`) gives
/// `g(q) ≤ g(q₀) + Σ |∂_i g(q₀)| h_i + ½ Σ_ij K_ij h_i h_j` with `K_ij ≥ |∂_ij g|`
/// everywhere: `∂_ij g = 2 (∂_i w · ∂_j w + (w - b) · ∂_ij w)`, `|∂_i w| ≤ M_i`,
/// `|∂_ij w| ≤ M_max(i,j)` (`u_i × (u_j × (w - p_j))` for `i ≤ j`, `|w - p_j| ≤ M_j`
/// and the later joint's `M` is the smaller) and `|w - b| ≤ R = M_1 + |c_1 - b|`.
struct Problem<'a> {
    middle: &'a [usize],
    speed: &'a [Real],
    radius: Real,
    n: usize,
    /// Stop refining within this of the best sample (m²).
    eps: Real,
}

impl Problem<'_> {
    /// A sound upper bound of `sign · g` over the box: best first, so the largest
    /// open bound is the answer when the budget runs out.
    fn upper(
        &self,
        box_of: &dyn Fn(usize) -> (Real, Real),
        g: &dyn Fn(&[Real], &mut Vec<Real>) -> Real,
        sign: Real,
    ) -> Real {
        let (middle, speed) = (self.middle, self.speed);
        let curvature = |a: usize, b: usize| {
            let (i, j) = (middle[a], middle[b]);
            2.0 * (speed[i] * speed[j] + self.radius * speed[i.max(j)])
        };
        let mut q = vec![0.0; self.n];
        let mut grad = Vec::with_capacity(middle.len());
        let mut best = Real::NEG_INFINITY;
        let mut cell = |centre: Vec<Real>, half: Vec<Real>, best: &mut Real| {
            for (&i, &x) in middle.iter().zip(&centre) {
                q[i] = x;
            }
            let f = sign * g(&q, &mut grad);
            *best = best.max(f);
            let linear: Real = grad.iter().zip(&half).map(|(d, h)| d.abs() * h).sum();
            let mut quadratic = 0.0;
            for a in 0..half.len() {
                for b in 0..half.len() {
                    quadratic += 0.5 * curvature(a, b) * half[a] * half[b];
                }
            }
            Cell {
                bound: f + linear + quadratic,
                centre,
                half,
            }
        };
        let (centre, half): (Vec<Real>, Vec<Real>) = middle.iter().map(|&i| box_of(i)).unzip();
        let mut open = std::collections::BinaryHeap::new();
        open.push(cell(centre, half, &mut best));
        let mut evaluated = 1;
        while let Some(Cell { bound, centre, half }) = open.pop() {
            if bound <= best + self.eps {
                // Every open box is bounded by this one.
                return best + self.eps;
            }
            if evaluated >= MAX_BOXES {
                return bound;
            }
            // Halve the side that moves `w` most.
            let Some(j) =
                (0..half.len()).max_by(|&a, &b| (speed[middle[a]] * half[a]).total_cmp(&(speed[middle[b]] * half[b])))
            else {
                return best + self.eps;
            };
            for s in [-0.5, 0.5] {
                let mut c2 = centre.clone();
                let mut h2 = half.clone();
                h2[j] *= 0.5;
                c2[j] += s * half[j];
                open.push(cell(c2, h2, &mut best));
            }
            evaluated += 2;
        }
        best + self.eps
    }
}

#[cfg(test)]
#[path = "redundant_reach_tests.rs"]
mod tests;
