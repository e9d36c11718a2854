//! Tests of the 1-D search's certificate of no solution (`search_certify`), in their own
//! file: they drive it through the search, which holds the certificate.

use super::chain::{Emit, Pruning};
use super::classify::{ChainGeometry, classify};
use super::search::Search;
use super::search_certify::{Certificate, Certified, Probe, SIGNS};
use super::subproblems::{Turn, rot};
use crate::fault::lock_one;
use crate::math::{Matrix3, Matrix6, Real, Vector3, Vector6, orientation_error};
use crate::model::builtin;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;
use std::ops::ControlFlow;

/// Pose tolerance (m, rad) of the tests' FK checks.
const TOLERANCE: Real = 1e-6;
/// Restarts of the numeric oracle.
const RESTARTS: usize = 40;

fn tolerance() -> Pruning {
    Pruning {
        position: TOLERANCE,
        orientation: TOLERANCE,
        conditional: true,
        skip: true,
    }
}

/// The search chain of the paper arm with `joint` (0-based) locked at `deg`.
fn paper(joint: usize, deg: Real) -> Search {
    let m = lock_one(&builtin::paper_7r(), joint, deg.to_radians()).unwrap();
    let g = ChainGeometry::from_model(&m).unwrap();
    let c = classify(&g).unwrap();
    let g = if c.reversed { g.reversed() } else { g };
    Search::new(&g).unwrap()
}

fn excludes(s: &Search, r: &Matrix3<Real>, p: &Vector3<Real>, tol: &Pruning) -> bool {
    let q = s.query(r, p).unwrap();
    s.certificate.as_ref().unwrap().excludes(&q.w, &q.r06h6, tol)
}

fn random_theta(rng: &mut Xoshiro256PlusPlus) -> [Real; 6] {
    std::array::from_fn(|_| rng.random_range(-PI..PI))
}

/// A random unit axis.
fn random_axis(rng: &mut Xoshiro256PlusPlus) -> Vector3<Real> {
    loop {
        let v = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        if v.norm() > 0.1 && v.norm() < 1.0 {
            return v.normalize();
        }
    }
}

/// The pose error `(position, orientation)` of θ against `(r, p)`.
fn error(s: &Search, theta: &[Real; 6], r: &Matrix3<Real>, p: &Vector3<Real>) -> Vector6<Real> {
    let (rr, pr) = s.chain_pose(theta);
    let (dp, dr) = (p - pr, orientation_error(r, &rr));
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// Levenberg–Marquardt with a finite-difference Jacobian from random starts:
/// an oracle independent of every closed form (it may miss a solution, never
/// invent one: a hit is checked by FK).
fn numeric_reaches(s: &Search, r: &Matrix3<Real>, p: &Vector3<Real>, rng: &mut Xoshiro256PlusPlus) -> bool {
    const H: Real = 1e-7;
    for _ in 0..RESTARTS {
        let mut theta = random_theta(rng);
        let mut e = error(s, &theta, r, p);
        let mut damping = 1e-2;
        for _ in 0..200 {
            if e.rows(0, 3).norm() <= TOLERANCE && e.rows(3, 3).norm() <= TOLERANCE {
                return true;
            }
            let mut jac = Matrix6::zeros();
            for i in 0..6 {
                let mut t = theta;
                t[i] += H;
                jac.set_column(i, &((e - error(s, &t, r, p)) / H));
            }
            let a = jac.transpose() * jac + Matrix6::identity() * damping;
            let Some(step) = a.lu().solve(&(jac.transpose() * e)) else {
                break;
            };
            let trial: [Real; 6] = std::array::from_fn(|i| theta[i] + step[i]);
            let et = error(s, &trial, r, p);
            if et.norm() < e.norm() {
                (theta, e, damping) = (trial, et, (damping * 0.3).max(1e-12));
            } else {
                damping *= 10.0;
            }
        }
    }
    false
}

#[test]
fn the_certificate_applies_to_the_paper_arms_search_locks() {
    for joint in [2, 3, 4] {
        for deg in [-90.0, 0.0, 75.0, 90.0] {
            assert!(paper(joint, deg).certificate.is_some(), "joint {} at {deg}°", joint + 1);
        }
    }
}

#[test]
fn reached_poses_and_poses_within_the_tolerances_are_never_excluded() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    for (joint, deg) in [(2, 0.0), (2, 75.0), (3, 0.0), (4, -90.0), (4, 0.0), (4, 90.0)] {
        let s = paper(joint, deg);
        for _ in 0..400 {
            let (r, p) = s.chain_pose(&random_theta(&mut rng));
            assert!(!excludes(&s, &r, &p, &tolerance()), "joint {} at {deg}°", joint + 1);
            // Moved to the tolerances' edge: still a pose the FK check keeps.
            let moved = p + random_axis(&mut rng) * (0.99 * TOLERANCE);
            let turned = r * rot(&random_axis(&mut rng), Turn::from_angle(0.99 * TOLERANCE));
            assert!(
                !excludes(&s, &turned, &moved, &tolerance()),
                "joint {} at {deg}°: a pose within the tolerances",
                joint + 1
            );
        }
    }
}

/// A reached pose turned about a random axis (positions in reach, attitudes reachable
/// or not), and whether the dense reference grid reaches it within `TOLERANCE`.
fn turned_pose(s: &Search, rng: &mut Xoshiro256PlusPlus) -> (Matrix3<Real>, Vector3<Real>, bool) {
    let (r, p) = s.chain_pose(&random_theta(rng));
    let r = r * rot(&random_axis(rng), Turn::from_angle(rng.random_range(0.0..PI)));
    let mut dense = false;
    let _ = s.solve_dense(&r, &p, &mut |theta: &[Real; 6], _exact: bool| {
        let e = error(s, theta, &r, &p);
        dense |= e.rows(0, 3).norm() <= TOLERANCE && e.rows(3, 3).norm() <= TOLERANCE;
        ControlFlow::Continue(())
    });
    (r, p, dense)
}

#[test]
fn excluded_poses_are_unreachable_by_the_dense_grid_and_by_numeric_restarts() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(25);
    for (joint, deg) in [(2, 75.0), (3, 0.0), (4, 90.0), (4, -90.0)] {
        let s = paper(joint, deg);
        let (mut excluded, mut unreachable) = (0, 0);
        for _ in 0..120 {
            let (r, p, dense) = turned_pose(&s, &mut rng);
            let numeric = !dense && numeric_reaches(&s, &r, &p, &mut rng);
            let cut = excludes(&s, &r, &p, &tolerance());
            assert!(
                !(cut && (dense || numeric)),
                "joint {} at {deg}°: excluded a reachable pose",
                joint + 1
            );
            excluded += usize::from(cut);
            unreachable += usize::from(!dense && !numeric);
        }
        // The certificate decides most unreachable poses (else it saves little).
        assert!(
            2 * excluded > unreachable,
            "joint {} at {deg}°: {excluded} of {unreachable}",
            joint + 1
        );
    }
}

#[test]
#[ignore = "diagnostic: prints how many unreachable poses each refinement limit decides"]
fn refinement_limits_and_decided_poses() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let limits = [(5, 80), (7, 160), (9, 400), (12, 600), (12, 4000), (16, 100_000)];
    for (joint, deg) in [(4, 90.0), (4, -90.0), (2, 75.0)] {
        let s = paper(joint, deg);
        let c = s.certificate.as_ref().unwrap();
        let mut decided = [(0usize, 0usize); 6];
        let mut unreachable = 0;
        for _ in 0..400 {
            let (r, p, dense) = turned_pose(&s, &mut rng);
            unreachable += usize::from(!dense);
            let q = s.query(&r, &p).unwrap();
            for (i, &(depth, cells)) in limits.iter().enumerate() {
                let (cut, tested) = c.excludes_within(
                    &q.w,
                    &q.r06h6,
                    &tolerance(),
                    super::search_certify::Limits { depth, cells },
                );
                decided[i].0 += usize::from(cut);
                decided[i].1 += tested;
            }
        }
        eprintln!(
            "joint {} at {deg}°: {unreachable} of 400 unreachable; decided (limits, count, cells tested in all): {:?}",
            joint + 1,
            limits.iter().zip(decided).collect::<Vec<_>>()
        );
    }
}

/// Whether θ meets `TOLERANCE` at `(r, p)` by FK.
fn fk_reaches(s: &Search, theta: &[Real; 6], r: &Matrix3<Real>, p: &Vector3<Real>) -> bool {
    let e = error(s, theta, r, p);
    e.rows(0, 3).norm() <= TOLERANCE && e.rows(3, 3).norm() <= TOLERANCE
}

/// A receiver that asks only whether a solution exists (as `reachable` does):
/// each candidate checked by FK, the first kept ends the query.
struct Reach<'a> {
    s: &'a Search,
    r: Matrix3<Real>,
    p: Vector3<Real>,
    hit: bool,
}

impl Emit for Reach<'_> {
    fn emit(&mut self, theta: &[Real; 6], _exact: bool) -> ControlFlow<()> {
        self.hit = fk_reaches(self.s, theta, &self.r, &self.p);
        if self.hit {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }

    fn pruning(&self) -> Option<Pruning> {
        Some(tolerance())
    }
}

fn reached(s: &Search, r: &Matrix3<Real>, p: &Vector3<Real>) -> bool {
    let mut out = Reach {
        s,
        r: *r,
        p: *p,
        hit: false,
    };
    let _ = s.solve(r, p, &mut out);
    out.hit
}

/// θ1 (rad) of every solution the dense reference grid finds within `TOLERANCE`.
fn dense_theta1(s: &Search, r: &Matrix3<Real>, p: &Vector3<Real>) -> Vec<Real> {
    let mut found = Vec::new();
    let _ = s.solve_dense(r, p, &mut |theta: &[Real; 6], _exact: bool| {
        if fk_reaches(s, theta, r, p) {
            found.push(theta[0]);
        }
        ControlFlow::Continue(())
    });
    found
}

#[test]
fn the_zeros_of_f_on_the_circle_are_the_dense_grids_solutions() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(14);
    for (joint, deg) in [(2, 0.0), (2, 75.0), (3, 0.0), (4, -90.0), (4, 90.0), (4, 180.0)] {
        let s = paper(joint, deg);
        let c = s.certificate.as_ref().unwrap();
        let (mut located, mut poses_with_zero) = (0, 0);
        for _ in 0..300 {
            let (r, p) = s.chain_pose(&random_theta(&mut rng));
            let q = s.query(&r, &p).unwrap();
            let mut zeros = Vec::new();
            let flow = c.decide((&q.w, &q.r06h6), &tolerance(), true, |t1| {
                zeros.push(t1);
                ControlFlow::Continue(())
            });
            assert_ne!(
                flow,
                ControlFlow::Continue(Certified::Excluded),
                "joint {} at {deg}°",
                joint + 1
            );
            let dense = dense_theta1(&s, &r, &p);
            for t1 in &zeros {
                let near = dense.iter().any(|d| crate::math::wrap_angle(d - t1).abs() < 1e-6);
                assert!(
                    near,
                    "joint {} at {deg}°: θ1 = {t1} is no solution of the grid's {dense:?}",
                    joint + 1
                );
            }
            located += zeros.len();
            poses_with_zero += usize::from(!zeros.is_empty());
        }
        // The circle finds most reached poses' solutions before any sampling.
        assert!(
            poses_with_zero > 150,
            "joint {} at {deg}°: {poses_with_zero} of 300 ({located} zeros)",
            joint + 1
        );
    }
}

#[test]
fn reachable_through_the_circle_agrees_with_the_dense_grid_and_numeric_restarts() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(41);
    for (joint, deg) in [(2, 0.0), (2, 75.0), (3, 0.0), (4, -90.0), (4, 90.0), (4, 180.0)] {
        let s = paper(joint, deg);
        for _ in 0..300 {
            let (r, p) = s.chain_pose(&random_theta(&mut rng));
            assert!(reached(&s, &r, &p), "joint {} at {deg}°: a reached pose", joint + 1);
        }
        for _ in 0..60 {
            let (r, p, dense) = turned_pose(&s, &mut rng);
            let hit = reached(&s, &r, &p);
            let numeric = !hit && numeric_reaches(&s, &r, &p, &mut rng);
            assert!(
                !dense || hit,
                "joint {} at {deg}°: the dense grid reaches it",
                joint + 1
            );
            assert!(!numeric, "joint {} at {deg}°: numeric restarts reach it", joint + 1);
        }
    }
}

/// A pose of the chain for the bound tests: reached, or turned about a random axis.
fn some_pose(s: &Search, rng: &mut Xoshiro256PlusPlus) -> (Matrix3<Real>, Vector3<Real>) {
    let (r, p) = s.chain_pose(&random_theta(rng));
    if rng.random_bool(0.5) {
        return (r, p);
    }
    (
        r * rot(&random_axis(rng), Turn::from_angle(rng.random_range(0.0..PI))),
        p,
    )
}

/// The most `|F - F(centre)|` of any branch found by sampling the cell's region
/// densely (φ, polar angle, the target moved within its tolerances), each against
/// its bound: `(largest ratio to the first-order bound, to the second-order one)`.
fn sampled_ratio(
    c: &Certificate,
    (w, z): (&Vector3<Real>, &Vector3<Real>),
    p: &Probe,
    (phi, half): (Real, Real),
    rng: &mut Xoshiro256PlusPlus,
) -> (Real, Real) {
    let theta = p.polar.1.atan2(p.polar.0);
    let mut worst: (Real, Real) = (0.0, 0.0);
    for i in 0..400 {
        // The cell's ends and centre line first, then random points.
        let u = if i < 21 {
            -1.0 + 0.1 * i as Real
        } else {
            rng.random_range(-1.0..=1.0)
        };
        let f = phi + u * half;
        let t = theta + rng.random_range(-1.0..=1.0) * p.dtheta;
        let n = p.axis * t.cos() + (p.e[0] * f.cos() + p.e[1] * f.sin()) * t.sin();
        let w2 = w + random_axis(rng) * (rng.random_range(0.0..=1.0) * p.eps.0);
        let z2 = rot(
            &random_axis(rng),
            Turn::from_angle(rng.random_range(0.0..=1.0) * p.eps.1),
        ) * z;
        for (b, signs) in SIGNS.into_iter().enumerate() {
            let d = (c.f_at(&w2, &z2, &n, signs) - p.f[b]).abs();
            worst = (worst.0.max(d / p.first[b]), worst.1.max(d / p.second[b]));
        }
    }
    worst
}

#[test]
fn the_cell_bounds_hold_on_dense_samples_and_the_second_order_one_is_tighter_in_narrow_cells() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(41);
    // Tolerances large enough that the band and the target's motion count.
    let wide = Pruning {
        position: 1e-3,
        orientation: 1e-3,
        ..tolerance()
    };
    let (mut probes, mut tighter) = (0, 0);
    for (joint, deg) in [(2, 0.0), (2, 75.0), (3, 0.0), (4, 90.0), (4, 180.0)] {
        let s = paper(joint, deg);
        let c = s.certificate.as_ref().unwrap();
        for i in 0..300 {
            let (r, p) = some_pose(&s, &mut rng);
            let q = s.query(&r, &p).unwrap();
            let tol = if i % 2 == 0 { wide } else { tolerance() };
            let half = PI / 8.0 / Real::from(2u32.pow(rng.random_range(0..12)));
            let phi = rng.random_range(0.0..std::f64::consts::TAU);
            let Some(probe) = c.probe((&q.w, &q.r06h6), &tol, phi, half) else {
                continue;
            };
            let (first, second) = sampled_ratio(c, (&q.w, &q.r06h6), &probe, (phi, half), &mut rng);
            assert!(
                first <= 1.0 && second <= 1.0,
                "joint {} at {deg}°: ratios {first} {second}",
                joint + 1
            );
            probes += 1;
            tighter += usize::from(half < 0.01 && (0..4).all(|b| probe.second[b] < probe.first[b]));
        }
    }
    assert!(probes > 1000, "{probes} cells probed");
    // In narrow cells the second-order bound is the tighter one (its reason to be).
    assert!(4 * tighter > probes, "{tighter} of {probes}");
}
