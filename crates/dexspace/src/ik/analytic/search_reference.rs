//! Test-only reference for the 1-D search: the dense grid it replaced (2048
//! uniform θ1 values, sign changes only, every branch in its least-squares
//! stretches too), and tests that the scan finds every solution the grid finds,
//! the generating angles of random targets, and the merged solution at singular
//! configurations (tangential zeros).

use super::chain::Emit;
use super::search::{BRANCHES, Query, Search, Seen};
use super::subproblems::{Turn, rot, sp2, sp3_squared};
use crate::math::{Matrix3, Real, Vector3};
use std::f64::consts::{PI, TAU};
use std::ops::ControlFlow;

/// Grid values of θ1 of the reference.
const DENSE_SAMPLES: usize = 2048;
/// Bisections locating where a branch's subproblems stop being exact.
const EDGE_BISECTIONS: usize = 40;
/// Bisection steps refining a sign change (the bracket shrinks to 2⁻⁶⁰ of a cell).
const REFINE_BISECTIONS: usize = 60;

impl Search {
    /// The errors of all four branches at `t1` and whether each is exact there.
    fn dense_errors(&self, q: &Query, t1: Turn) -> ([Real; BRANCHES], [bool; BRANCHES]) {
        let mut e = [0.0; BRANCHES];
        let mut exact = [false; BRANCHES];
        for b in 0..BRANCHES {
            e[b] = self.branch(q, t1, b).1;
            exact[b] = self.dense_exact(q, t1, b);
        }
        (e, exact)
    }

    fn dense_exact(&self, q: &Query, t1: Turn, b: usize) -> bool {
        let (h, p) = (&self.k.h, &self.k.p);
        let y = self.y(q, t1);
        let t4s = sp3_squared(&p[4], &(-p[3]), &h[3], y.norm_squared());
        let u = p[3] + super::subproblems::rotate(&h[3], t4s.turns[b >> 1], &p[4]);
        t4s.exact && sp2(&y, &u, &h[1], &h[2]).exact
    }

    fn dense_bracket(
        &self,
        q: &Query,
        b: usize,
        ends: [(Real, Real); 2],
        seen: &mut Seen,
        out: &mut impl Emit,
    ) -> ControlFlow<()> {
        let [(mut a, ea), (mut c, ec)] = ends;
        if (ea < 0.0) == (ec < 0.0) && ea != 0.0 {
            return ControlFlow::Continue(());
        }
        if ea != 0.0 {
            for _ in 0..REFINE_BISECTIONS {
                let m = 0.5 * (a + c);
                if (self.branch(q, Turn::from_angle(m), b).1 < 0.0) == (ea < 0.0) {
                    a = m;
                } else {
                    c = m;
                }
            }
        }
        self.candidate(q, a, b, seen, out)
    }

    /// Every candidate of the dense grid.
    pub(super) fn solve_dense(&self, r0t: &Matrix3<Real>, p0t: &Vector3<Real>, out: &mut impl Emit) -> ControlFlow<()> {
        let Some(q) = self.query(r0t, p0t) else {
            return ControlFlow::Continue(());
        };
        let step = TAU / DENSE_SAMPLES as Real;
        let angle = |j: usize| -PI + step * j as Real;
        let mut seen = Seen::new();
        let first = self.dense_errors(&q, Turn::from_angle(angle(0)));
        let mut prev = first;
        for j in 0..DENSE_SAMPLES {
            let next = if j + 1 == DENSE_SAMPLES {
                first
            } else {
                self.dense_errors(&q, Turn::from_angle(angle(j + 1)))
            };
            let (a, c) = (angle(j), angle(j) + step);
            for b in 0..BRANCHES {
                let (ea, ec) = (prev.0[b], next.0[b]);
                if prev.1[b] == next.1[b] {
                    self.dense_bracket(&q, b, [(a, ea), (c, ec)], &mut seen, out)?;
                    continue;
                }
                // Split the cell where the branch turns exact or least squares.
                let (mut lo, mut hi) = (a, c);
                for _ in 0..EDGE_BISECTIONS {
                    let m = 0.5 * (lo + hi);
                    if self.dense_exact(&q, Turn::from_angle(m), b) == prev.1[b] {
                        lo = m;
                    } else {
                        hi = m;
                    }
                }
                let x = if prev.1[b] { lo } else { hi };
                let ex = self.branch(&q, Turn::from_angle(x), b).1;
                self.dense_bracket(&q, b, [(a, ea), (x, ex)], &mut seen, out)?;
                self.dense_bracket(&q, b, [(x, ex), (c, ec)], &mut seen, out)?;
            }
            prev = next;
        }
        ControlFlow::Continue(())
    }

    /// The chain's FK: `(R_0T, p_0T)` at θ.
    pub(super) fn chain_pose(&self, theta: &[Real; 6]) -> (Matrix3<Real>, Vector3<Real>) {
        let (h, p) = (&self.k.h, &self.k.p);
        let mut r = Matrix3::identity();
        let mut o = p[0];
        for i in 0..6 {
            if i > 0 {
                o += r * p[i];
            }
            r *= rot(&h[i], Turn::from_angle(theta[i]));
        }
        (r * self.k.r6t, o + r * p[6])
    }
}

#[cfg(test)]
mod tests {
    use super::super::classify::{ChainGeometry, classify};
    use super::*;
    use crate::fault::lock_one;
    use crate::math::{Rotation3, orientation_error, wrap_angle};
    use crate::model::builtin;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Singular configurations of 40 per chain the scan may miss (measured: 1 on
    /// the paper arm's lock 3, a third zero inside the touching pair's grid cell;
    /// 6 on the Panda's lock 1, all at the stretched elbow θ4 = 0, an arc end: not
    /// yet understood). The dense grid misses 35–39.
    const SINGULAR_MISSES: usize = 6;
    /// Pose error (m, rad) a candidate must meet to count as a solution.
    const TOLERANCE: Real = 1e-6;

    /// The search chains of the shipped arms: (label, solver).
    fn chains() -> Vec<(String, Search)> {
        let mut out = Vec::new();
        let paper = builtin::paper_7r();
        let panda = builtin::panda();
        for (model, joint, deg) in [
            (&paper, 2, 40.0),
            (&paper, 3, 75.0),
            (&paper, 4, -40.0),
            (&panda, 0, 30.0),
        ] {
            let m = lock_one(model, joint, Real::to_radians(deg)).unwrap();
            let g = ChainGeometry::from_model(&m).unwrap();
            let c = classify(&g).unwrap();
            assert!(!c.structure.closed_form());
            let g = if c.reversed { g.reversed() } else { g };
            out.push((
                format!("{} joint {} at {deg}°", model.name(), joint + 1),
                Search::new(&g).unwrap(),
            ));
        }
        out
    }

    /// The candidates that reach `(r, p)` within [`TOLERANCE`], by the chain's FK.
    fn solutions(s: &Search, r: &Matrix3<Real>, p: &Vector3<Real>, dense: bool) -> Vec<[Real; 6]> {
        let mut found = Vec::new();
        let mut keep = |theta: &[Real; 6], _exact: bool| {
            let (rr, pr) = s.chain_pose(theta);
            if (pr - p).norm() <= TOLERANCE && orientation_error(r, &rr).norm() <= TOLERANCE {
                found.push(*theta);
            }
            ControlFlow::Continue(())
        };
        let _ = if dense {
            s.solve_dense(r, p, &mut keep)
        } else {
            s.solve(r, p, &mut keep)
        };
        found
    }

    fn near(a: &[Real; 6], b: &[Real; 6], tol: Real) -> bool {
        a.iter().zip(b).all(|(x, y)| wrap_angle(x - y).abs() < tol)
    }

    fn random_theta(rng: &mut Xoshiro256PlusPlus) -> [Real; 6] {
        std::array::from_fn(|_| rng.random_range(-PI..PI))
    }

    #[test]
    fn the_fast_turn_agrees_with_the_c_library() {
        // Every quadrant and both signs over three turns each way, the quadrant
        // boundaries and their neighbours included.
        let mut worst: Real = 0.0;
        for i in -300_000..=300_000 {
            let theta = i as Real * 1e-5 * PI;
            for x in [theta, theta.next_up(), theta.next_down()] {
                let (s, c) = x.sin_cos();
                let t = super::super::search::turn(x);
                worst = worst.max((t.s - s).abs()).max((t.c - c).abs());
            }
        }
        assert!(worst < 5e-16, "largest difference {worst:e}");
        assert_eq!(super::super::search::turn(0.0), Turn { c: 1.0, s: 0.0 });
    }

    #[test]
    fn brents_minimum_matches_hand_derived_minima() {
        use super::super::search_scan::brent_min;
        // (The early-stopping variant: `brents_early_stop_agrees_with_hand_derived_minima`.)
        // (u - 0.3)² + 0.1: at 0.3, value 0.1.
        let (x, fx) = brent_min(|u| (u - 0.3) * (u - 0.3) + 0.1, 0.0, 1.0);
        assert!((x - 0.3).abs() < 1e-7 && (fx - 0.1).abs() < 1e-14, "{x} {fx}");
        // cos 2πu on [0.2, 0.9]: at 0.5, value -1 (not a parabola).
        let (x, fx) = brent_min(|u| (TAU * u).cos(), 0.2, 0.9);
        assert!((x - 0.5).abs() < 1e-7 && (fx + 1.0).abs() < 1e-13, "{x} {fx}");
        // A quartic minimum (flat: slow parabolic convergence) at 0.25.
        let (x, _) = brent_min(|u| (u - 0.25).powi(4), 0.0, 1.0);
        assert!((x - 0.25).abs() < 1e-3, "{x}");
        // Monotone: the minimum at an end, within the tolerance.
        let (x, _) = brent_min(|u| u, 0.0, 1.0);
        assert!(x < 1e-7, "{x}");
        let (x, fx) = brent_min(|u| -(TAU * u).cos(), 0.2, 0.9);
        assert!(
            (x - 0.9).abs() < 1e-7 && (fx + (0.9 * TAU).cos()).abs() < 1e-7,
            "{x} {fx}"
        );
    }

    #[test]
    fn brents_early_stop_agrees_with_hand_derived_minima() {
        use super::super::search_scan::{brent_min, brent_min_above};
        use std::cell::Cell;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let (mut saved, mut total) = (0, 0);
        for case in 0..400 {
            // k (u - t)² + m, cosh(k (u - t)) - 1 + m (convex, minimum m at t inside
            // [0, 1] or beyond an end) and m - k (u - t)² (concave: minimum at an end).
            let (k, t, m) = (
                rng.random_range(0.01..50.0),
                rng.random_range(-0.2..1.2),
                rng.random_range(-1e-3..1e-2),
            );
            let f = move |u: Real| match case % 3 {
                0 => k * (u - t) * (u - t) + m,
                1 => (k.sqrt() * (u - t)).cosh() - 1.0 + m,
                _ => m - k * (u - t) * (u - t),
            };
            let tc = t.clamp(0.0, 1.0);
            let min = if case % 3 == 2 { f(0.0).min(f(1.0)) } else { f(tc) };
            let calls = Cell::new(0);
            let counted = |u: Real| {
                calls.set(calls.get() + 1);
                f(u)
            };
            // Brent's argument tolerance (1e-8) moves an end minimum's value by up to
            // the slope times it: near floors only for a flat interior minimum.
            let interior = case % 3 != 2 && (0.05..=0.95).contains(&t);
            let near = if interior { 1e-9 } else { 1e-4 };
            for floor in [min - 1e-4, min - near, min + near, min + 1e-4] {
                calls.set(0);
                let (x, fx) = brent_min_above(counted, (0.0, f(0.0)), (1.0, f(1.0)), floor);
                let early = calls.get();
                let (_, full) = brent_min(f, 0.0, 1.0);
                assert!((0.0..=1.0).contains(&x), "case {case}: {x}");
                // The question asked: does the minimum reach the floor?
                assert_eq!(
                    fx <= floor,
                    min <= floor,
                    "case {case} floor {floor:e}: {fx:e} vs {min:e}"
                );
                assert_eq!(fx <= floor, full <= floor, "case {case}: the full run decides alike");
                calls.set(0);
                let _ = brent_min(counted, 0.0, 1.0);
                saved += calls.get() - early.min(calls.get());
                total += calls.get();
            }
        }
        // The early stop is the point: it saves evaluations.
        assert!(saved * 10 > total, "saved {saved} of {total}");
    }

    /// The receiver of a reachability query ([`super::super::chain::Pruning::skip`]):
    /// stops at the first candidate that reaches `(r, p)` within [`TOLERANCE`].
    struct Reach<'a> {
        s: &'a Search,
        r: Matrix3<Real>,
        p: Vector3<Real>,
    }

    impl Emit for Reach<'_> {
        fn emit(&mut self, theta: &[Real; 6], _exact: bool) -> ControlFlow<()> {
            let (rr, pr) = self.s.chain_pose(theta);
            if (pr - self.p).norm() <= TOLERANCE && orientation_error(&self.r, &rr).norm() <= TOLERANCE {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        }

        fn pruning(&self) -> Option<super::super::chain::Pruning> {
            Some(super::super::chain::Pruning {
                position: TOLERANCE,
                orientation: TOLERANCE,
                conditional: true,
                skip: true,
            })
        }
    }

    #[test]
    fn reachability_stops_early_and_misses_no_pose_the_dense_grid_reaches() {
        for (c, (label, s)) in chains().iter().enumerate() {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(90 + c as u64);
            let (mut dense_reached, mut reached) = (0, 0);
            for _ in 0..150 {
                // A reachable pose turned about a random axis by up to π: positions
                // in reach, attitudes reachable or not.
                let (r, p) = s.chain_pose(&random_theta(&mut rng));
                let axis = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), 0.5).normalize();
                let r = r * rot(&axis, Turn::from_angle(rng.random_range(0.0..PI)));
                let dense = !solutions(s, &r, &p, true).is_empty();
                let fast = s.solve(&r, &p, &mut Reach { s, r, p }).is_break();
                assert!(
                    fast || !dense,
                    "{label}: the dense grid reaches a pose reachability misses"
                );
                assert!(
                    !fast || !solutions(s, &r, &p, false).is_empty(),
                    "{label}: reached without a solution"
                );
                dense_reached += usize::from(dense);
                reached += usize::from(fast);
            }
            // Both kinds of pose occur (else the test proves little).
            assert!(
                dense_reached > 10 && reached < 150,
                "{label}: {dense_reached} {reached}"
            );
        }
    }

    #[test]
    fn the_scan_finds_every_solution_of_the_dense_grid() {
        for (c, (label, s)) in chains().iter().enumerate() {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(40 + c as u64);
            let (mut dense_total, mut extra) = (0, 0);
            for t in 0..400 {
                let theta = random_theta(&mut rng);
                let (mut r, mut p) = s.chain_pose(&theta);
                // Half the targets moved off the generating pose: other solution
                // counts, and poses near the reach boundary.
                let moved = t % 2 == 1;
                if moved {
                    let axis = Vector3::new(rng.random(), rng.random(), rng.random()) - Vector3::repeat(0.5);
                    r = Rotation3::new(axis * 0.3).matrix() * r;
                    p += Vector3::new(rng.random(), rng.random(), rng.random()) - Vector3::repeat(0.5);
                }
                let dense = solutions(s, &r, &p, true);
                let scan = solutions(s, &r, &p, false);
                if !moved {
                    assert!(
                        scan.iter().any(|x| near(x, &theta, 1e-6)),
                        "{label} target {t}: {theta:?} not among {scan:?}"
                    );
                }
                for d in &dense {
                    assert!(
                        scan.iter().any(|x| near(x, d, 1e-4)),
                        "{label} target {t}: the dense grid's {d:?} not among the scan's {scan:?}"
                    );
                }
                dense_total += dense.len();
                extra += scan.len() - dense.len().min(scan.len());
            }
            assert!(dense_total > 400, "{label}: only {dense_total} dense solutions");
            eprintln!("{label}: dense {dense_total} solutions, the scan {extra} more");
        }
    }

    /// `det` of the chain's 6×6 Jacobian at θ by central differences of its FK.
    fn jacobian_det(s: &Search, theta: &[Real; 6]) -> Real {
        const H: Real = 1e-6;
        let mut j = crate::math::Matrix6::zeros();
        for i in 0..6 {
            let (mut a, mut b) = (*theta, *theta);
            a[i] += H;
            b[i] -= H;
            let ((ra, pa), (rb, pb)) = (s.chain_pose(&a), s.chain_pose(&b));
            let dp = (pa - pb) / (2.0 * H);
            let dr = orientation_error(&ra, &rb) / (2.0 * H);
            for k in 0..3 {
                j[(k, i)] = dp[k];
                j[(k + 3, i)] = dr[k];
            }
        }
        j.determinant()
    }

    #[test]
    fn the_scan_finds_the_merged_solution_at_singular_configurations() {
        // Where the Jacobian is singular two solutions merge (a fold of the FK): the
        // branch error touches zero there, or its arc or segment ends. The singular
        // θ are roots of det J along random lines through joint space.
        for (c, (label, s)) in chains().iter().enumerate() {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(70 + c as u64);
            let (mut tried, mut dense_missed, mut scan_missed) = (0, 0, 0);
            while tried < 40 {
                let a = random_theta(&mut rng);
                let d = random_theta(&mut rng);
                let at = |x: Real| -> [Real; 6] { std::array::from_fn(|i| a[i] + 0.3 * x * d[i]) };
                // A sign change of det J on [0, 1], bisected.
                let (mut lo, mut hi) = (0.0, 1.0);
                let (fa, fb) = (jacobian_det(s, &at(lo)), jacobian_det(s, &at(hi)));
                if (fa < 0.0) == (fb < 0.0) {
                    continue;
                }
                for _ in 0..50 {
                    let m = 0.5 * (lo + hi);
                    if (jacobian_det(s, &at(m)) < 0.0) == (fa < 0.0) {
                        lo = m;
                    } else {
                        hi = m;
                    }
                }
                tried += 1;
                let theta = at(0.5 * (lo + hi));
                let (r, p) = s.chain_pose(&theta);
                let found = |dense| solutions(s, &r, &p, dense).iter().any(|x| near(x, &theta, 1e-3));
                if !found(false) {
                    scan_missed += 1;
                    eprintln!("{label}: singular {theta:?} missed");
                }
                dense_missed += !found(true) as usize;
            }
            eprintln!(
                "{label}: of 40 singular configurations the scan missed {scan_missed}, the dense grid {dense_missed}"
            );
            assert!(scan_missed <= SINGULAR_MISSES && scan_missed <= dense_missed, "{label}");
        }
    }
}
