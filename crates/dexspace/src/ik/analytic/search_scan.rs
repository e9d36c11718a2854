//! The scan of the 1-D search ([`super::search`]): every zero of every branch
//! error on the arcs of θ1 where subproblem 3 is exact.
//!
//! Each arc is sampled at `cells + 1` uniform values of its parameter `u`. Per
//! branch, the samples where its subproblem 2 is exact form segments, closed by
//! the roots of the discriminant (located by the Illinois method and added as
//! points). On a segment a zero is
//! - a sign change between neighbouring points (refined by the Illinois method), or
//! - near a local minimum of `|e|` that does not cross zero at the points: if the
//!   rise to the neighbours (`dip`) is large enough for the error to reach zero in
//!   between (a parabola through three points dips at most `dip / 8` below the
//!   smallest; [`DIP_MARGIN`] allows far more), the minimum is refined by Brent's
//!   method; a crossing gives two sign changes, and a minimum within
//!   [`TANGENT_ERROR`] of zero (a tangential zero, two solutions merging) is
//!   emitted as it is, for the FK check to decide. Only whether the minimum
//!   reaches [`TANGENT_ERROR`] matters, so Brent stops once a convex lower bound
//!   from its points shows it cannot ([`brent_min_above`]).
//!
//! At a segment's end the branch continues as its partner (the other θ4 root at
//! an arc end, the other subproblem-2 root at a discriminant root): the partner's
//! error at the neighbouring sample stands in for the missing neighbour.
//!
//! Cost (paper arm, l = 1 m, 125 attitudes): most of a map's time goes to poses
//! whose 5–6 point is in reach (so arcs exist) but whose orientation is not
//! (joint 5 at 90°: 34 % of the queries, 85 % of the work before these savings),
//! which sample the whole grid. A grid sample therefore computes a branch's
//! error only where its subproblem 2 is exact (the only errors read), and each
//! discriminant root is located once for both branches of its θ4 root.

use super::chain::Emit;
use super::search::{Arc, BRANCHES, MIN_ARC_SAMPLES, Query, SEARCH_SAMPLES, Sample, Search, Seen, smoothstep, turn};
use super::search_certify::Certified;
use crate::math::{Matrix3, Real, Vector3};
use std::f64::consts::TAU;
use std::ops::ControlFlow;

/// Points of one arc at most.
const MAX_POINTS: usize = SEARCH_SAMPLES + MIN_ARC_SAMPLES + 1;
/// The refinements stop when the bracket in `u` is this narrow.
const BRACKET_TOLERANCE: Real = 1e-14;
/// For `reachable` (a receiver that skips hopeless branches), the Illinois
/// refinement of a sign change stops once `|e|` is below this: θ1 is then within
/// about 1e-12 rad of the zero, and the Newton polish of the six angles (which
/// stops at 1e-4 of the tolerances) finishes it, usually without a step.
const REACH_ERROR: Real = 1e-12;
/// Illinois iterations at most per bracket.
const MAX_REFINE: usize = 80;
/// Tolerance of a refined local minimum's argument, relative to the bracket:
/// below it the minimum's value moves by rounding only (the golden section it
/// replaced went to 0.618³⁵ ≈ 5e-8, spending ~37 evaluations).
const MIN_TOLERANCE: Real = 1e-8;
/// Iterations at most of Brent's minimisation (typically 10–15; golden-section
/// steps alone would need about 40).
const MAX_MIN_ITERATIONS: usize = 60;
/// A local minimum is refined when `|e| ≤ DIP_MARGIN · dip` (16× the parabola's bound).
const DIP_MARGIN: Real = 2.0;
/// Cells of `reachable`'s coarse first pass over an arc ([`Search::sample_grid`]).
const COARSE_CELLS: usize = 4;
/// Segments with fewer points are resampled at this many.
const MIN_SEGMENT_POINTS: usize = 9;
/// A refined minimum this close to zero that does not cross it is emitted.
const TANGENT_ERROR: Real = 1e-7;

/// A point of a segment: parameter `u` and error `e`.
#[derive(Debug, Clone, Copy, Default)]
struct Point {
    u: Real,
    e: Real,
}

/// Branch `b` of query `q` on one arc: what each step of the scan passes down.
#[derive(Clone, Copy)]
struct OnArc<'a> {
    q: &'a Query,
    arc: &'a Arc,
    b: usize,
}

/// The final bracket of an Illinois iteration on `f` from `(a, fa)`, `(c, fc)`
/// of opposite signs: the end points and their values.
/// It also stops at an end with `|f| < small`.
fn illinois(f: impl Fn(Real) -> Real, (a, fa): (Real, Real), (c, fc): (Real, Real), small: Real) -> [(Real, Real); 2] {
    let (mut a, mut fa, mut c, mut fc) = (a, fa, c, fc);
    let mut side = 0i8;
    for _ in 0..MAX_REFINE {
        if (c - a).abs() < BRACKET_TOLERANCE || fa == 0.0 || fc == 0.0 || fa.abs() < small || fc.abs() < small {
            break;
        }
        let x = (a * fc - c * fa) / (fc - fa);
        let x = if x > a.min(c) && x < a.max(c) { x } else { 0.5 * (a + c) };
        let fx = f(x);
        if (fx < 0.0) == (fc < 0.0) {
            c = x;
            fc = fx;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = x;
            fa = fx;
            if side == 1 {
                fc *= 0.5;
            }
            side = 1;
        }
    }
    [(a, fa), (c, fc)]
}

/// The minimum of `f` on `[a, c]` by Brent's method (golden section with
/// parabolic steps; R. P. Brent, "Algorithms for minimization without
/// derivatives", ch. 5): its argument and value, the argument within
/// [`MIN_TOLERANCE`] of `c - a`.
#[cfg(test)]
pub(super) fn brent_min(f: impl Fn(Real) -> Real, a: Real, c: Real) -> (Real, Real) {
    brent_min_above(f, (a, Real::INFINITY), (c, Real::INFINITY), Real::INFINITY)
}

/// [`brent_min`] from the end values `fa = f(a)`, `fc = f(c)`, stopping early once
/// the minimum provably lies above `floor` for a convex `f` (its point and value
/// are then the best so far, above `floor`): the caller only asks whether the
/// minimum reaches `floor`, so a long run to the argument's tolerance is wasted
/// there. Bound: [`convex_floor`].
pub(super) fn brent_min_above(
    f: impl Fn(Real) -> Real,
    (mut a, mut fa): (Real, Real),
    (mut c, mut fc): (Real, Real),
    floor: Real,
) -> (Real, Real) {
    const G: Real = 0.381_966_011_250_105_1;
    let mut x = a + G * (c - a);
    let (mut w, mut v) = (x, x);
    let mut fx = f(x);
    let (mut fw, mut fv) = (fx, fx);
    let (mut d, mut e): (Real, Real) = (0.0, 0.0);
    let tol = MIN_TOLERANCE * (c - a);
    for _ in 0..MAX_MIN_ITERATIONS {
        let m = 0.5 * (a + c);
        let t2 = 2.0 * tol;
        if (x - m).abs() <= t2 - 0.5 * (c - a) {
            break;
        }
        if convex_floor([(a, fa), (c, fc), (v, fv), (w, fw)], (x, fx)) > floor {
            break;
        }
        let (mut p, mut q) = (0.0, 0.0);
        let mut r = 0.0;
        if e.abs() > tol {
            // The parabola through (v, fv), (w, fw), (x, fx).
            r = (x - w) * (fx - fv);
            q = (x - v) * (fx - fw);
            p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            r = e;
            e = d;
        }
        if p.abs() < (0.5 * q * r).abs() && p > q * (a - x) && p < q * (c - x) {
            d = p / q;
            let u = x + d;
            if u - a < t2 || c - u < t2 {
                d = if x < m { tol } else { -tol };
            }
        } else {
            e = if x < m { c - x } else { a - x };
            d = G * e;
        }
        let u = if d.abs() >= tol { x + d } else { x + tol.copysign(d) };
        let fu = f(u);
        if fu <= fx {
            if u < x {
                (c, fc) = (x, fx);
            } else {
                (a, fa) = (x, fx);
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                (a, fa) = (u, fu);
            } else {
                (c, fc) = (u, fu);
            }
            if fu <= fw || w == x {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    (x, fx)
}

/// Safety factor on the slopes of [`convex_floor`]'s bound.
const FLOOR_SAFETY: Real = 2.0;

/// A lower bound of a convex `f` on `[a, c]` from its values at the ends (the
/// first two points), other points inside, and the best point `(x, fx)`: a convex
/// function lies above each secant's extension, so right of `x` it is at least
/// `fx + s_l (u - x)` with `s_l` the slope from the nearest point left of `x`,
/// and left of `x` at least `fx - s_r (x - u)`; the slopes are taken
/// [`FLOOR_SAFETY`] times steeper, and the ends' own values bound a concave `f`.
fn convex_floor(points: [(Real, Real); 4], (x, fx): (Real, Real)) -> Real {
    let [(a, fa), (c, fc), ..] = points;
    // The nearest points on each side of x (the ends are on their sides or at x).
    let (mut l, mut r) = ((a, fa), (c, fc));
    for (u, fu) in points {
        if u < x && u > l.0 {
            l = (u, fu);
        } else if u > x && u < r.0 {
            r = (u, fu);
        }
    }
    let left = if x > l.0 {
        ((l.1 - fx) / (x - l.0)).max(0.0) * (c - x)
    } else {
        0.0
    };
    let right = if r.0 > x {
        ((r.1 - fx) / (r.0 - x)).max(0.0) * (x - a)
    } else {
        0.0
    };
    let bound = fx - FLOOR_SAFETY * left.max(right);
    // NaN (an infinite end value) gives no bound.
    if bound.is_nan() {
        Real::NEG_INFINITY
    } else {
        bound.min(fa).min(fc)
    }
}

impl Search {
    /// Every candidate for `(R_0T, p_0T)`.
    pub fn solve(&self, r0t: &Matrix3<Real>, p0t: &Vector3<Real>, out: &mut impl Emit) -> ControlFlow<()> {
        let Some(q) = self.query(r0t, p0t) else {
            return ControlFlow::Continue(());
        };
        let (arcs, count) = self.arcs(&q);
        if count == 0 {
            return ControlFlow::Continue(());
        }
        // The certificate's first pass before any sampling: its zeros of `F`
        // are candidates at once; what it leaves open is refined after the
        // first arc's coarse pass, which most reached poses do not get past.
        let refine = match self.certified(&q, true, out)? {
            Certified::Excluded => return ControlFlow::Continue(()),
            Certified::Undecided => false,
            Certified::Unrefined => true,
        };
        let mut seen = Seen::new();
        for (i, arc) in arcs[..count].iter().enumerate() {
            // Certified by the first arc's scan: no more candidates to look for.
            if !self.scan(&q, arc, refine && i == 0, &mut seen, out)? {
                break;
            }
        }
        ControlFlow::Continue(())
    }

    /// Every zero on one arc; `false` when `certify` and the pose is certified
    /// to have no solution within the tolerances ([`Search::certified`]).
    fn scan(&self, q: &Query, arc: &Arc, certify: bool, seen: &mut Seen, out: &mut impl Emit) -> ControlFlow<(), bool> {
        let share = (arc.len / TAU * SEARCH_SAMPLES as Real).ceil();
        let cells = (share as usize).clamp(MIN_ARC_SAMPLES, MAX_POINTS - 1);
        let mut grid = [Sample::default(); MAX_POINTS];
        let mut us = [0.0; MAX_POINTS];
        let Some(done) = self.sample_grid(q, (arc, certify), cells, (&mut grid, &mut us), seen, out)? else {
            return ControlFlow::Continue(false);
        };
        // The discriminant roots per θ4 root and cell, located once for both of
        // its branches (NaN: not yet).
        let mut edges = [[Real::NAN; MAX_POINTS]; 2];
        for (b, &refined) in done.iter().enumerate() {
            self.branch_segments(
                OnArc { q, arc, b },
                (&grid[..=cells], &us[..=cells]),
                (refined, &mut edges[b >> 1]),
                seen,
                out,
            )?;
        }
        ControlFlow::Continue(true)
    }

    /// Samples `cells + 1` grid points of the arc into `(grid, us)`. Sign changes
    /// between grid samples are refined as the samples arrive, so that `reachable`
    /// stops at its first solution before the rest of the scan; for `reachable`
    /// ([`Emit::pruning`] skips), every `cells / COARSE_CELLS`-th point comes first
    /// and its sign changes are refined at once, so a reachable pose usually finds
    /// a solution from a few samples. With `certify`, a pose the coarse pass
    /// does not reach is then put to the certificate's refinement
    /// ([`Search::certified`]). Returns, per branch, the cells refined; `None`
    /// when certified.
    fn sample_grid(
        &self,
        q: &Query,
        (arc, certify): (&Arc, bool),
        cells: usize,
        (grid, us): (&mut [Sample; MAX_POINTS], &mut [Real; MAX_POINTS]),
        seen: &mut Seen,
        out: &mut impl Emit,
    ) -> ControlFlow<(), Option<[u128; BRANCHES]>> {
        // Grid point k, sampled once.
        let mut have = 0u128;
        let mut at = |k: usize| {
            if have & (1 << k) == 0 {
                us[k] = k as Real / cells as Real;
                grid[k] = self.sample(q, turn(arc.theta(us[k])));
                have |= 1 << k;
            }
            (us[k], grid[k])
        };
        if out.pruning().is_some_and(|p| p.skip) && cells >= 2 * COARSE_CELLS {
            let stride = cells / COARSE_CELLS;
            let (mut k, mut prev) = (0, None);
            loop {
                let point = at(k);
                if let Some(left) = prev {
                    for b in 0..BRANCHES {
                        self.bracket(OnArc { q, arc, b }, left, point, seen, out)?;
                    }
                }
                if k == cells {
                    break;
                }
                prev = Some(point);
                k = (k + stride).min(cells);
            }
        }
        if certify && self.certified(q, false, out)? == Certified::Excluded {
            return ControlFlow::Continue(None);
        }
        let mut done = [0u128; BRANCHES];
        let mut left = None;
        for k in 0..=cells {
            let point = at(k);
            if let Some(left) = left {
                for (b, bits) in done.iter_mut().enumerate() {
                    if self.bracket(OnArc { q, arc, b }, left, point, seen, out)? {
                        *bits |= 1 << (k - 1);
                    }
                }
            }
            left = Some(point);
        }
        ControlFlow::Continue(Some(done))
    }

    /// Whether the receiver skips hopeless branches and the [`Certificate`] proves
    /// that no configuration meets its tolerances (the scan then emits nothing
    /// the receiver would keep), with `first` from its first pass alone. Where
    /// the certificate locates zeros of its `F` instead, each is emitted as a
    /// candidate ([`Search::circle_candidate`]) as it is found: a receiver that
    /// keeps one stops there, before any sampling.
    ///
    /// [`Certificate`]: super::search_certify::Certificate
    fn certified(&self, q: &Query, first: bool, out: &mut impl Emit) -> ControlFlow<(), Certified> {
        match (&self.certificate, out.pruning()) {
            (Some(c), Some(tol)) if tol.skip => {
                c.decide((&q.w, &q.r06h6), &tol, first, |t1| self.circle_candidate(q, t1, out))
            }
            _ => ControlFlow::Continue(Certified::Undecided),
        }
    }

    /// The candidate of a zero of the certificate's `F` at θ1 = `t1` (rad): the
    /// branch with the smallest error there, finished and emitted as the scan's
    /// zeros are (remembered in no [`Seen`]: the scan may still emit its own).
    fn circle_candidate(&self, q: &Query, t1: Real, out: &mut impl Emit) -> ControlFlow<()> {
        let turn1 = turn(t1);
        let best = (0..BRANCHES)
            .map(|b| (b, self.error(q, turn1, b).abs()))
            .filter(|(_, e)| e.is_finite())
            .min_by(|x, y| x.1.total_cmp(&y.1));
        match best {
            Some((b, _)) => self.candidate(q, t1, b, &mut Seen::new(), out),
            None => ControlFlow::Continue(()),
        }
    }

    /// Refines the zero of branch `b` between two samples `(u, sample)` if its
    /// subproblem 2 is exact at both and its error changes sign; whether it did.
    fn bracket(
        &self,
        on: OnArc,
        (ul, l): (Real, Sample),
        (ur, r): (Real, Sample),
        seen: &mut Seen,
        out: &mut impl Emit,
    ) -> ControlFlow<(), bool> {
        let b = on.b;
        let ok = l.disc[b >> 1] >= 0.0 && r.disc[b >> 1] >= 0.0;
        if ok && (l.e[b] == 0.0 || (l.e[b] < 0.0) != (r.e[b] < 0.0)) {
            let (lo, hi) = (Point { u: ul, e: l.e[b] }, Point { u: ur, e: r.e[b] });
            self.zero(on, lo, hi, seen, out)?;
            return ControlFlow::Continue(true);
        }
        ControlFlow::Continue(false)
    }

    /// Cuts branch `b`'s grid samples into the segments where its subproblem is exact
    /// (ends located by [`Search::edge`]) and searches each ([`Search::segment`]).
    fn branch_segments(
        &self,
        on: OnArc,
        (grid, us): (&[Sample], &[Real]),
        (refined, edges): (u128, &mut [Real; MAX_POINTS]),
        seen: &mut Seen,
        out: &mut impl Emit,
    ) -> ControlFlow<()> {
        let (b, cells) = (on.b, grid.len() - 1);
        let mut pts = [Point::default(); MAX_POINTS + 1];
        let i4 = b >> 1;
        let ok = |k: usize| grid[k].disc[i4] >= 0.0;
        // The partner across an arc end (other θ4 root) at sample k.
        let across_end = |k: usize| (grid[k].disc[i4 ^ 1] >= 0.0).then_some(grid[k].e[b ^ 2]);
        let mut n = 0;
        let mut left = None;
        for k in 0..=cells {
            if k > 0 && ok(k - 1) != ok(k) {
                let cell = (us[k - 1], grid[k - 1].disc[i4]);
                let (ue, ee) = self.edge(on, cell, (us[k], grid[k].disc[i4]), &mut edges[k]);
                if ok(k - 1) {
                    pts[n] = Point { u: ue, e: ee };
                    n += 1;
                    let right = Some(grid[k - 1].e[b ^ 1]);
                    self.segment(on, &pts[..n], [left, right], (cells, refined), seen, out)?;
                    n = 0;
                } else {
                    left = Some(grid[k].e[b ^ 1]);
                    pts[0] = Point { u: ue, e: ee };
                    n = 1;
                }
            }
            if ok(k) {
                if k == 0 {
                    left = across_end(1);
                }
                pts[n] = Point {
                    u: us[k],
                    e: grid[k].e[b],
                };
                n += 1;
            }
        }
        if n > 0 {
            let mirror = [left, across_end(cells - 1)];
            self.segment(on, &pts[..n], mirror, (cells, refined), seen, out)?;
        }
        ControlFlow::Continue(())
    }

    /// Branch `b`'s error at parameter `u` of `arc`.
    #[inline]
    fn error_at(&self, on: OnArc, u: Real) -> Real {
        self.error(on.q, turn(on.arc.theta(u)), on.b)
    }

    /// Where branch `b`'s subproblem 2 turns exact or inexact between two samples
    /// `(u, discriminant)` of opposite signs: the root on the exact side (kept in
    /// `cached` for the other branch of the same θ4 root, whose discriminant it
    /// is too), and the branch error there.
    fn edge(&self, on: OnArc, a: (Real, Real), c: (Real, Real), cached: &mut Real) -> (Real, Real) {
        if cached.is_nan() {
            let d = |u: Real| self.discriminant(on.q, turn(on.arc.theta(u)), on.b >> 1);
            let [x, y] = illinois(d, a, c, 0.0);
            *cached = if x.1 >= 0.0 { x.0 } else { y.0 };
        }
        (*cached, self.error_at(on, *cached))
    }

    /// Refines and emits the zero of branch `b` between two points of opposite signs.
    fn zero(&self, on: OnArc, lo: Point, hi: Point, seen: &mut Seen, out: &mut impl Emit) -> ControlFlow<()> {
        // A receiver that only asks whether a solution exists: the polish
        // finishes a zero this close (see `REACH_ERROR`).
        let small = if out.pruning().is_some_and(|p| p.skip) {
            REACH_ERROR
        } else {
            0.0
        };
        let [x, y] = illinois(|u| self.error_at(on, u), (lo.u, lo.e), (hi.u, hi.e), small);
        let u = if x.1.abs() <= y.1.abs() { x.0 } else { y.0 };
        self.candidate(on.q, on.arc.theta(u), on.b, seen, out)
    }

    /// The zeros of branch `b` on one segment of points; `mirror` the partner's
    /// errors beyond its ends, if any; `refined` the grid's cell count and the
    /// cells whose sign change the sampling loop already refined.
    fn segment(
        &self,
        on: OnArc,
        pts: &[Point],
        mirror: [Option<Real>; 2],
        refined: (usize, u128),
        seen: &mut Seen,
        out: &mut impl Emit,
    ) -> ControlFlow<()> {
        let f = |u: Real| self.error_at(on, u);
        let (cells, _) = refined;
        if pts.len() < MIN_SEGMENT_POINTS && pts.len() >= 2 {
            // A segment inside a cell or two (between discriminant roots): resampled
            // with the ends' √ behaviour flattened, as the arcs are.
            let (a, c) = (pts[0].u, pts[pts.len() - 1].u);
            let mut fine = [Point::default(); MIN_SEGMENT_POINTS];
            for (k, x) in fine.iter_mut().enumerate() {
                let u = a + (c - a) * smoothstep(k as Real / (MIN_SEGMENT_POINTS - 1) as Real);
                let e = match k {
                    0 => pts[0].e,
                    k if k == MIN_SEGMENT_POINTS - 1 => pts[pts.len() - 1].e,
                    _ => f(u),
                };
                *x = Point { u, e };
            }
            return self.segment(on, &fine, mirror, (cells, 0), seen, out);
        }
        self.sign_changes(on, pts, refined, seen, out)?;
        self.touching_zeros(on, pts, mirror, seen, out)
    }

    /// The zeros of branch `b` at sign changes between consecutive points, except in
    /// grid cells the sampling loop already refined (`refined`: cell count, bits).
    fn sign_changes(
        &self,
        on: OnArc,
        pts: &[Point],
        (cells, bits): (usize, u128),
        seen: &mut Seen,
        out: &mut impl Emit,
    ) -> ControlFlow<()> {
        // Whether points `a`, `c` are grid samples k, k + 1 whose cell was refined.
        let was_refined = |a: &Point, c: &Point| {
            let k = (a.u * cells as Real).round() as usize;
            k < cells
                && a.u == k as Real / cells as Real
                && c.u == (k + 1) as Real / cells as Real
                && bits & (1 << k) != 0
        };
        for w in pts.windows(2) {
            if (w[0].e == 0.0 || (w[0].e < 0.0) != (w[1].e < 0.0)) && !was_refined(&w[0], &w[1]) {
                self.zero(on, w[0], w[1], seen, out)?;
            }
        }
        ControlFlow::Continue(())
    }

    /// Zeros where branch `b`'s error only touches (or dips through) zero between
    /// points: local minima of |e| refined by Brent's method; `mirror` the partner's
    /// errors beyond the segment's ends, if any.
    fn touching_zeros(
        &self,
        on: OnArc,
        pts: &[Point],
        mirror: [Option<Real>; 2],
        seen: &mut Seen,
        out: &mut impl Emit,
    ) -> ControlFlow<()> {
        let f = |u: Real| self.error_at(on, u);
        let n = pts.len();
        for i in 0..n {
            let p = pts[i];
            let s = if p.e < 0.0 { -1.0 } else { 1.0 };
            let left = if i > 0 { Some(pts[i - 1].e) } else { mirror[0] };
            let right = if i + 1 < n { Some(pts[i + 1].e) } else { mirror[1] };
            let mut dip = 0.0;
            let mut sides = 0;
            let mut minimum = true;
            // A neighbour across zero belongs to a sign change (refined above);
            // the other side may still hide a touching zero.
            for v in [left, right].into_iter().flatten().filter(|v| s * v > 0.0) {
                minimum &= s * v >= s * p.e;
                dip += s * v - s * p.e;
                sides += 1;
            }
            if !minimum || p.e == 0.0 {
                continue;
            }
            if sides < 2 {
                dip *= 2.0;
            }
            if n == 1 || s * p.e > DIP_MARGIN * dip {
                if n == 1 && p.e.abs() < TANGENT_ERROR {
                    self.candidate(on.q, on.arc.theta(p.u), on.b, seen, out)?;
                }
                continue;
            }
            let same = |j: usize| if s * pts[j].e > 0.0 { pts[j] } else { p };
            let lo = same(i.saturating_sub(1));
            let hi = same((i + 1).min(n - 1));
            if lo.u == hi.u {
                continue;
            }
            // Only whether the minimum reaches TANGENT_ERROR matters below.
            let (um, em) = brent_min_above(|u| s * f(u), (lo.u, s * lo.e), (hi.u, s * hi.e), TANGENT_ERROR);
            let m = Point { u: um, e: s * em };
            if em <= 0.0 {
                // Crossed: two sign changes (the ends are on the minimum's side).
                if em == 0.0 {
                    self.candidate(on.q, on.arc.theta(um), on.b, seen, out)?;
                    continue;
                }
                if lo.u < um {
                    self.zero(on, lo, m, seen, out)?;
                }
                if um < hi.u {
                    self.zero(on, m, hi, seen, out)?;
                }
            } else if em < TANGENT_ERROR {
                self.candidate(on.q, on.arc.theta(um), on.b, seen, out)?;
            }
        }
        ControlFlow::Continue(())
    }
}
