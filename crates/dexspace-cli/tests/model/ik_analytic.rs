//! Analytic IK by subproblem decomposition (issue 11): the classification of the
//! shipped arms against hand readings of their DH tables, FK of every returned
//! solution against the independent reference FK, solution counts, agreement with
//! the numeric solver, "unreachable" near the reach boundary, and a property test
//! (random q → FK → the solution set contains q).

use crate::common;

use common::{locked, random_q};
use dexspace::ik::analytic::classify::{PositionCase, Structure};
use dexspace::ik::analytic::{AnalyticIk, SolutionSet, classify_model, describe_model_axes};
use dexspace::ik::{IkOptions, IkSolver};
use dexspace::kinematics::tool_pose_reference;
use dexspace::math::{Pose, Real, Translation3, UnitQuaternion, wrap_angle};
use dexspace::model::{Model, builtin};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Largest FK error of a returned solution: position (m) and orientation (rad).
const FK_TOLERANCE: Real = 1e-9;
/// Two joint vectors within this (rad, every joint, modulo 2π) are the same solution.
const SAME_Q: Real = 1e-7;
/// Random targets per analytic case.
const TARGETS: usize = 300;

/// Position (m) and orientation (rad, from a quaternion) error by the reference FK.
fn reference_errors(model: &Model, q: &[Real], target: &Pose) -> (Real, Real) {
    let reached = tool_pose_reference(model, q);
    let position = (target.translation.vector - reached.translation.vector).norm();
    let relative = UnitQuaternion::from_rotation_matrix(&(target.rotation * reached.rotation.inverse()));
    (position, 2.0 * relative.imag().norm().atan2(relative.w.abs()))
}

/// Whether an LM solution `q` is one of the analytic set's (within 1e-5 rad, modulo 2π).
fn among(set: &SolutionSet, q: &[Real]) -> bool {
    set.solutions()
        .iter()
        .any(|s| s.iter().zip(q).all(|(x, y)| wrap_angle(x - y).abs() < 1e-5))
}

/// A JSON array of numbers.
fn numbers(v: &serde_json::Value) -> Vec<Real> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

fn same_q(a: &[Real], b: &[Real]) -> bool {
    a.iter().zip(b).all(|(x, y)| wrap_angle(x - y).abs() < SAME_Q)
}

fn within_limits(model: &Model, q: &[Real]) -> bool {
    model.joints().iter().zip(q).all(|(j, v)| j.limits.contains(*v, 0.0))
}

/// Every analytic case among the shipped arms: the model and a label.
pub(crate) fn analytic_cases() -> Vec<(Model, String)> {
    let paper = builtin::paper_7r();
    let panda = builtin::panda();
    let mut cases = vec![(builtin::ur5(), "ur5".to_string())];
    for (joint, deg) in [(0, 30.0), (1, -60.0), (5, 149.0), (6, 75.0)] {
        cases.push((
            locked(&paper, joint, deg),
            format!("paper-7r joint {} at {deg}°", joint + 1),
        ));
    }
    for (joint, deg) in [(3, -75.0), (5, 100.0), (6, 40.0)] {
        cases.push((
            locked(&panda, joint, deg),
            format!("panda joint {} at {deg}°", joint + 1),
        ));
    }
    cases.extend(search_cases());
    cases
}

/// The shipped chains solved by the 1-D search (no closed form).
fn search_cases() -> Vec<(Model, String)> {
    let paper = builtin::paper_7r();
    let panda = builtin::panda();
    let mut cases = Vec::new();
    for (joint, deg) in [(2, 40.0), (3, 75.0), (4, -40.0)] {
        cases.push((
            locked(&paper, joint, deg),
            format!("paper-7r joint {} at {deg}°", joint + 1),
        ));
    }
    cases.push((locked(&panda, 0, 30.0), "panda joint 1 at 30°".to_string()));
    cases
}

#[test]
fn shipped_arms_classify_as_their_dh_tables_say() {
    // Hand readings of the DH tables (robots/*.toml). paper-7r (modified DH): a = 0
    // between axes 1-2, 2-3, 5-6, 6-7 (they intersect, at points 0.5 m apart along the
    // middle axis), alpha = 0 between 3-4 and 4-5 (parallel). Locking a joint merges
    // its neighbours' links; the remaining relations stay.
    let paper = builtin::paper_7r();
    assert!(classify_model(&paper).is_none(), "7 joints");
    let three_parallel = |reversed| Some((Structure::ThreeParallel, reversed));
    let search = |reversed| Some((Structure::TwoIntersecting, reversed));
    let expected = [
        // Lock 1: 2∩3, 3∥4∥5, 6∩7 → axes 2-4 of the 6R chain parallel, 5∩6.
        (0, three_parallel(false)),
        // Lock 2: 1, 3∥4∥5, 6∩7.
        (1, three_parallel(false)),
        // Lock 3: only 4∥5 stays parallel; no three axes meet: no closed form. Read
        // from the tool (7, 6, 5, 4, 2, 1): chain axes 2∩3 (6∩5) and 5∩6 (2∩1).
        (2, search(true)),
        // Lock 4: 3∥5 (two parallel), 5∩6, 6∩7 at different points: no closed
        // form; as given, chain axes 2∩3 (2∩3) and 5∩6 (6∩7): 1-D search.
        (3, search(false)),
        // Lock 5: 3∥4 only; as given 2∩3 and 5∩6 (6∩7): 1-D search.
        (4, search(false)),
        // Lock 6: 3∥4∥5 are chain axes 3-5; read from the tool (7, 5, 4, 3, 2, 1)
        // they are axes 2-4 and 2∩1 are axes 5, 6.
        (5, three_parallel(true)),
        // Lock 7: the same read from the tool (6, 5, 4, 3, 2, 1).
        (6, three_parallel(true)),
    ];
    for (joint, want) in expected {
        for deg in [149.0, 75.0, -20.0] {
            let m = locked(&paper, joint, deg);
            let got = classify_model(&m).map(|c| (c.structure, c.reversed));
            assert_eq!(got, want, "paper-7r joint {} at {deg}°", joint + 1);
        }
    }

    // ur5 (standard DH): a = 0 for rows 1, 4, 5 (axes 1∩2, 4∩5, 5∩6), alpha = 0 for
    // rows 2, 3 (axes 2∥3∥4): UR-type.
    let ur5 = builtin::ur5();
    let c = classify_model(&ur5).unwrap();
    assert_eq!((c.structure, c.reversed), (Structure::ThreeParallel, false));
    assert_eq!(describe_model_axes(&ur5).unwrap(), "1∩2 2∥3 3∥4 4∩5 5∩6");

    // panda (modified DH): axes 1, 2, 3 meet at the shoulder (a = 0, d2 = 0); 5∩6;
    // 3-4, 4-5 and 6-7 are offset by 0.0825 and 0.088 m.
    let panda = builtin::panda();
    let spherical = |position| Some((Structure::SphericalWrist { position }, true));
    let search = |reversed| Some((Structure::TwoIntersecting, reversed));
    let expected = [
        // Locks 1, 2, 3: read from the tool, chain axes 2∩3 are joints 6∩5 and chain
        // axes 5∩6 meet at the shoulder (any two of joints 1, 2, 3): 1-D search.
        (0, search(true)),
        (1, search(true)),
        (2, search(true)),
        // Lock 4: read from the tool (7, 6, 5, 3, 2, 1): the shoulder is a wrist,
        // chain axes 2∩3 (joints 6∩5).
        (3, spherical(PositionCase::LastTwoIntersect)),
        (4, None),
        // Lock 6: (7, 5, 4, 3, 2, 1). Axes 5 and 7 both lie in the plane normal to
        // axis 6 through the 5∩6 point (a6 = 0.088 runs along x6, normal to axis 6),
        // so with 6 held they meet: chain axes 1∩2.
        (5, spherical(PositionCase::FirstTwoIntersect)),
        // Lock 7: (6, 5, 4, 3, 2, 1): chain axes 1∩2 (joints 6∩5).
        (6, spherical(PositionCase::FirstTwoIntersect)),
    ];
    for (joint, want) in expected {
        let limits = panda.joints()[joint].limits;
        let value = 0.3 * limits.lower + 0.7 * limits.upper;
        let m = locked(&panda, joint, value.to_degrees());
        let got = classify_model(&m).map(|c| (c.structure, c.reversed));
        assert_eq!(got, want, "panda joint {} locked", joint + 1);
    }
}

#[test]
fn chains_that_do_not_decompose_have_no_analytic_solver() {
    // Seven joints, five joints, a prismatic joint.
    assert!(AnalyticIk::new(&builtin::paper_7r()).is_none());
    assert!(AnalyticIk::new(&locked(&builtin::ur5(), 0, 10.0)).is_none());
    let m = common::fixture_robot("prismatic_6.toml");
    assert_eq!(m.dof(), 6);
    assert!(AnalyticIk::new(&m).is_none());
    // Invalid tolerances.
    assert!(AnalyticIk::with_tolerances(&builtin::ur5(), 0.0, 1e-6).is_none());
    assert!(AnalyticIk::with_tolerances(&builtin::ur5(), 1e-6, Real::NAN).is_none());
}

#[test]
fn every_solution_reproduces_the_target_and_the_generating_q_is_among_them() {
    let mut set = SolutionSet::new();
    for (c, (model, label)) in analytic_cases().iter().enumerate() {
        let ik = AnalyticIk::new(model).unwrap_or_else(|| panic!("{label}: not analytic"));
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(500 + c as u64);
        // The 1-D search could miss a zero pair closing in inside one grid cell
        // (a near-tangential zero): counted, and required to be none.
        let search = !ik.classification().structure.closed_form();
        let mut missed = 0;
        for t in 0..TARGETS {
            let q = random_q(model, &mut rng);
            let target = tool_pose_reference(model, &q);
            ik.solve_all(&target, &mut set);
            if search && !set.solutions().iter().any(|s| same_q(s, &q)) {
                missed += 1;
                assert_eq!(ik.reachable(&target), !set.is_empty(), "{label} target {t}");
                continue;
            }
            assert!(!set.is_empty(), "{label} target {t}: no solution for FK({q:?})");
            assert!(ik.reachable(&target), "{label} target {t}");
            for s in set.solutions() {
                assert!(within_limits(model, s), "{label} target {t}: {s:?} outside the limits");
                let (p, o) = reference_errors(model, s, &target);
                // A search candidate whose Newton polish stalls (near a singular
                // configuration) is accepted at the solver's own tolerances.
                let tol = if search {
                    dexspace::ik::analytic::DEFAULT_POSITION_TOLERANCE
                } else {
                    FK_TOLERANCE
                };
                assert!(
                    p <= tol && o <= tol,
                    "{label} target {t}: FK error {p:e} m, {o:e} rad at {s:?}"
                );
            }
            assert!(
                set.solutions().iter().any(|s| same_q(s, &q)),
                "{label} target {t}: {q:?} missing among {:?}",
                set.branches()
            );
            // Solutions are distinct.
            for (i, a) in set.solutions().iter().enumerate() {
                for b in &set.solutions()[..i] {
                    assert!(
                        a.iter().zip(b).any(|(x, y)| (x - y).abs() > 1e-6),
                        "{label}: repeated solution"
                    );
                }
            }
        }
        // The arc scan misses none of 300 per chain (the old 2048-sample
        // sign-change grid missed 0–1).
        assert_eq!(
            missed, 0,
            "{label}: the generating q missing for {missed} of {TARGETS} targets"
        );
    }
}

#[test]
fn ur5_has_eight_branches_at_a_generic_pose_each_in_64_turn_copies() {
    let ur5 = builtin::ur5();
    let ik = AnalyticIk::new(&ur5).unwrap();
    let mut set = SolutionSet::new();
    // A generic configuration: no joint near a singular value (θ3, θ5 ≠ 0, π; the
    // wrist centre off the base axis).
    let q = [0.4, -1.1, 1.3, -0.7, 0.9, 2.1];
    let target = tool_pose_reference(&ur5, &q);
    ik.solve_all(&target, &mut set);
    // A 6R arm has at most 8 solutions for UR geometry (shoulder, elbow, wrist flips).
    assert_eq!(set.branches().len(), 8, "{:?}", set.branches());
    // Limits ±360°: each of the 6 joint values has exactly two copies (θ and θ ∓ 2π).
    assert_eq!(set.len(), 8 * 64);
    for b in set.branches() {
        let (p, o) = reference_errors(&ur5, b, &target);
        assert!(p < FK_TOLERANCE && o < FK_TOLERANCE);
    }
    // The eight are pairwise different modulo 2π.
    for (i, a) in set.branches().iter().enumerate() {
        for b in &set.branches()[..i] {
            assert!(!same_q(a, b));
        }
    }
    // The paper arm with joint 6 locked: ±180° limits, one copy per branch.
    let paper = locked(&builtin::paper_7r(), 5, 149.0);
    let ik = AnalyticIk::new(&paper).unwrap();
    let q = [0.3, 1.2, -0.8, 1.1, 0.5, -2.0];
    ik.solve_all(&tool_pose_reference(&paper, &q), &mut set);
    assert_eq!(set.branches().len(), 8);
    assert_eq!(set.len(), 8);
}

#[test]
fn every_numeric_solution_is_among_the_analytic_ones() {
    // Tight tolerances, so that a converged LM answer pins its joint values even
    // near a singular configuration, where 1e-6 in the pose allows ~1e-4 rad.
    let options = IkOptions {
        position_tolerance: 1e-11,
        orientation_tolerance: 1e-11,
        ..IkOptions::default()
    };
    for (c, (model, label)) in analytic_cases().iter().enumerate() {
        let ik = AnalyticIk::new(model).unwrap();
        let mut lm = IkSolver::new(model);
        let mut set = SolutionSet::new();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(900 + c as u64);
        let mut converged = 0;
        for t in 0..40 {
            let q = random_q(model, &mut rng);
            let target = tool_pose_reference(model, &q);
            ik.solve_all(&target, &mut set);
            for start in 0..5u64 {
                let sol = lm.solve_seeded(&target, &[], &options, start * 1000 + t).unwrap();
                converged += sol.converged as usize;
                if sol.converged {
                    assert!(
                        among(&set, &sol.q),
                        "{label} target {t}: LM found {:?}, not among {:?}",
                        sol.q,
                        set.branches()
                    );
                }
            }
        }
        // Most of the 200 searches converge even at 1e-11: the check is not vacuous.
        assert!(
            converged >= 150,
            "{label}: only {converged} of 200 LM searches converged"
        );
    }
}

/// Moves a target's position outward from the base (world origin) by `step` m.
fn pushed_out(target: &Pose, step: Real) -> Pose {
    let p = target.translation.vector;
    Pose::from_parts(Translation3::from(p + p.normalize() * step), target.rotation)
}

#[test]
fn unreachable_near_the_boundary_agrees_with_many_lm_restarts() {
    let options = IkOptions {
        random_restarts: 60,
        ..IkOptions::default()
    };
    let paper = locked(&builtin::paper_7r(), 5, 149.0);
    let ur5 = builtin::ur5();
    // A 1-D search chain: near the boundary two zeros of a branch error close in.
    let paper4 = locked(&builtin::paper_7r(), 3, 75.0);
    let (mut agree, mut lm_missed, mut total, mut unreachable) = (0, 0, 0, 0);
    for (model, seed) in [(&paper, 1u64), (&ur5, 2), (&paper4, 3)] {
        let ik = AnalyticIk::new(model).unwrap();
        let mut lm = IkSolver::new(model);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        for t in 0..60 {
            // A nearly stretched arm (elbow joints small) pushed out by 0–4 cm.
            let mut q = random_q(model, &mut rng);
            for v in q.iter_mut().skip(1).take(3) {
                *v *= 0.05;
            }
            let step = 0.04 * rng.random::<Real>();
            let target = pushed_out(&tool_pose_reference(model, &q), step);
            let analytic = ik.reachable(&target);
            let sol = lm.solve_seeded(&target, &[], &options, t).unwrap();
            total += 1;
            unreachable += !analytic as usize;
            // Never: LM reaches a pose the analytic solver calls unreachable.
            assert!(
                !sol.converged || analytic,
                "{} target {t}: LM converged (errors {:e}, {:e}) where analytic says unreachable",
                model.name(),
                sol.position_error,
                sol.orientation_error
            );
            if sol.converged == analytic {
                agree += 1;
            } else {
                lm_missed += 1;
            }
        }
    }
    // The sample has both kinds, and LM with 60 restarts misses few reachable ones.
    assert!(
        unreachable > 10 && unreachable < total - 10,
        "{unreachable} of {total} unreachable"
    );
    assert!(
        lm_missed * 20 <= total,
        "LM missed {lm_missed} reachable of {total} (agree {agree})"
    );
}

/// `det` of the 6×6 Jacobian of the reference FK at `q` (central differences).
fn jacobian_det(model: &Model, q: &[Real]) -> Real {
    const H: Real = 1e-6;
    let mut j = nalgebra::Matrix6::<Real>::zeros();
    for i in 0..6 {
        let (mut a, mut b) = (q.to_vec(), q.to_vec());
        a[i] += H;
        b[i] -= H;
        let (pa, pb) = (tool_pose_reference(model, &a), tool_pose_reference(model, &b));
        let dp = (pa.translation.vector - pb.translation.vector) / (2.0 * H);
        let dr = (pa.rotation * pb.rotation.inverse()).scaled_axis() / (2.0 * H);
        for k in 0..3 {
            j[(k, i)] = dp[k];
            j[(k + 3, i)] = dr[k];
        }
    }
    j.determinant()
}

#[test]
fn the_search_finds_the_merged_solution_where_two_solutions_meet() {
    // At a singular configuration q* (det J = 0, a root along a random line in
    // joint space) two solutions merge: the search's branch error only touches
    // zero there, or the elbow is at its reach (an arc end). FK(q*) must still
    // give q* among the solutions, and every solution must reach the target.
    let mut set = SolutionSet::new();
    let mut missed = 0;
    for (c, (model, label)) in search_cases().iter().take(3).enumerate() {
        let ik = AnalyticIk::new(model).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2100 + c as u64);
        let mut tried = 0;
        while tried < 20 {
            let a = random_q(model, &mut rng);
            let d = random_q(model, &mut rng);
            let at = |x: Real| -> Vec<Real> { a.iter().zip(&d).map(|(a, d)| a + 0.3 * x * d).collect() };
            let (mut lo, mut hi) = (0.0, 1.0);
            let fa = jacobian_det(model, &at(lo));
            if (fa < 0.0) == (jacobian_det(model, &at(hi)) < 0.0) {
                continue;
            }
            for _ in 0..50 {
                let m = 0.5 * (lo + hi);
                if (jacobian_det(model, &at(m)) < 0.0) == (fa < 0.0) {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            tried += 1;
            let q = at(0.5 * (lo + hi));
            let target = tool_pose_reference(model, &q);
            ik.solve_all(&target, &mut set);
            for s in set.solutions() {
                let (p, o) = reference_errors(model, s, &target);
                let tol = dexspace::ik::analytic::DEFAULT_POSITION_TOLERANCE;
                assert!(p <= tol && o <= tol, "{label}: FK error {p:e} m, {o:e} rad");
            }
            // The merged solution is ill-conditioned: ~√(rounding) in the angles.
            let near = |s: &[Real; 6]| s.iter().zip(&q).all(|(x, y)| wrap_angle(x - y).abs() < 1e-3);
            missed += !set.solutions().iter().any(near) as usize;
        }
    }
    // Measured: 1 of 60 (a third zero inside the touching pair's grid cell).
    eprintln!("merged solutions missed: {missed} of 60");
    assert!(missed <= 2, "{missed} of 60 merged solutions missed");
}

#[test]
fn far_poses_are_unreachable_with_a_residual() {
    let mut set = SolutionSet::new();
    for (model, label) in analytic_cases() {
        let ik = AnalyticIk::new(&model).unwrap();
        let target = Pose::from_parts(
            Translation3::new(40.0, -30.0, 25.0),
            dexspace::math::euler_zyx(0.3, 0.2, 0.1),
        );
        ik.solve_all(&target, &mut set);
        assert!(set.is_empty(), "{label}");
        assert!(!ik.reachable(&target), "{label}");
        // The 1-D search only refines sign changes: far away it may have no candidate.
        if !ik.classification().structure.closed_form() && set.best_residual().is_none() {
            continue;
        }
        let (r, q) = set.best_residual().expect("a least-squares candidate");
        let (p, o) = reference_errors(&model, q, &target);
        assert!(
            (p - r.position).abs() < 1e-9 && (o - r.orientation).abs() < 1e-9,
            "{label}"
        );
        // No tool point is farther than the chain's length from the base.
        assert!(r.position > 10.0, "{label}: {}", r.position);
    }
}

#[test]
fn limits_exclude_solutions_and_reachable_agrees_with_solve_all() {
    let panda = locked(&builtin::panda(), 6, 40.0);
    let ik = AnalyticIk::new(&panda).unwrap();
    let mut set = SolutionSet::new();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(77);
    let (mut rejected, mut empty) = (0, 0);
    for _ in 0..400 {
        // Targets from configurations that may violate the limits (panda's are tight).
        let q: Vec<Real> = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
        let target = tool_pose_reference(&panda, &q);
        ik.solve_all(&target, &mut set);
        rejected += set.outside_limits();
        empty += set.is_empty() as usize;
        assert_eq!(ik.reachable(&target), !set.is_empty());
        for s in set.solutions() {
            assert!(within_limits(&panda, s));
        }
        if within_limits(&panda, &q) {
            assert!(set.solutions().iter().any(|s| same_q(s, &q)));
        }
    }
    assert!(rejected > 0 && empty > 0, "rejected {rejected}, empty {empty}");
}

#[test]
fn the_search_finds_every_solution_many_lm_restarts_find() {
    // Exhaustive numeric reference: 150 independent LM searches from random starts
    // per target, tight tolerances; every distinct converged answer must be among
    // the analytic solutions.
    let options = IkOptions {
        position_tolerance: 1e-11,
        orientation_tolerance: 1e-11,
        random_restarts: 0,
        ..IkOptions::default()
    };
    let mut set = SolutionSet::new();
    for (c, (model, label)) in search_cases().iter().enumerate() {
        let ik = AnalyticIk::new(model).unwrap();
        assert!(!ik.classification().structure.closed_form(), "{label}");
        let mut lm = IkSolver::new(model);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1300 + c as u64);
        let (mut lm_distinct, mut analytic_total) = (0, 0);
        for t in 0..6u64 {
            let q = random_q(model, &mut rng);
            let target = tool_pose_reference(model, &q);
            ik.solve_all(&target, &mut set);
            analytic_total += set.len();
            let mut found: Vec<Vec<Real>> = Vec::new();
            for start in 0..150u64 {
                let sol = lm.solve_seeded(&target, &[], &options, 10_000 * t + start).unwrap();
                if !sol.converged || found.iter().any(|f| same_q(f, &sol.q)) {
                    continue;
                }
                assert!(
                    among(&set, &sol.q),
                    "{label} target {t}: LM found {:?}, not among the {} analytic {:?}",
                    sol.q,
                    set.len(),
                    set.branches()
                );
                found.push(sol.q);
            }
            lm_distinct += found.len();
        }
        // Several solutions per pose: the comparison is not vacuous.
        assert!(lm_distinct >= 6, "{label}: LM found only {lm_distinct} solutions");
        assert!(analytic_total >= lm_distinct, "{label}");
    }
}

fn proptest_config() -> Config {
    Config {
        cases: 256,
        rng_seed: RngSeed::Fixed(0x0a11_5017),
        failure_persistence: None,
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(proptest_config())]

    #[test]
    fn prop_solve_all_contains_the_generating_q(case in 0usize..11, unit in prop::collection::vec(0.0..=1.0f64, 6)) {
        let cases = analytic_cases();
        let (model, label) = &cases[case % cases.len()];
        let q: Vec<Real> = model
            .joints()
            .iter()
            .zip(&unit)
            .map(|(j, u)| j.limits.lower + u * j.limits.span())
            .collect();
        let target = tool_pose_reference(model, &q);
        let ik = AnalyticIk::new(model).unwrap();
        let mut set = SolutionSet::new();
        ik.solve_all(&target, &mut set);
        prop_assert!(set.solutions().iter().any(|s| same_q(s, &q)), "{}: {:?} not among {:?}", label, q, set.branches());
    }
}

fn dexspace(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_dexspace"))
        .args(args)
        .output()
        .expect("the dexspace binary runs")
}

/// `target` as `ik --pose` text: x,y,z (m) and Z-Y-X Euler angles (deg), 15 decimals.
fn pose_text(target: &Pose) -> String {
    let t = target.translation.vector;
    let (a, b, g) = dexspace::math::euler_zyx_from_rotation(&target.rotation);
    format!(
        "{:.15},{:.15},{:.15},{:.15},{:.15},{:.15}",
        t.x,
        t.y,
        t.z,
        a.to_degrees(),
        b.to_degrees(),
        g.to_degrees()
    )
}

#[test]
fn cli_lists_every_analytic_solution_and_refuses_analytic_on_other_chains() {
    let paper = locked(&builtin::paper_7r(), 5, 149.0);
    let q = [0.3, 1.2, -0.8, 1.1, 0.5, -2.0];
    let target = tool_pose_reference(&paper, &q);
    let pose = pose_text(&target);
    let out = dexspace(&["ik", "--lock", "6=149", "--pose", &pose, "--ik", "analytic", "--all"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let all: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let all = all.as_array().unwrap();
    assert_eq!(all.len(), 8);
    for s in all {
        // `q` holds every joint of the robot file, joint 6 at its lock value; `q_free` the six.
        let full = numbers(&s["q"]);
        assert_eq!(full.len(), 7);
        assert!((full[5] - 149f64.to_radians()).abs() < 1e-12, "{full:?}");
        let qs = numbers(&s["q_free"]);
        assert_eq!([&full[..5], &full[6..]].concat(), qs);
        // The pose text has 15 decimals: the FK error is that rounding, not more.
        let (p, o) = reference_errors(&paper, &qs, &target);
        assert!(p < 1e-9 && o < 1e-9, "{p:e} {o:e}");
    }
    assert!(all.iter().any(|s| same_q(&numbers(&s["q_free"]), &q)));
    // Auto picks the analytic solver here; one solution in the usual JSON form.
    let out = dexspace(&["ik", "--lock", "6=149", "--pose", &pose, "--ik", "auto", "--json"]);
    assert_eq!(out.status.code(), Some(0));
    let one: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(one["method"], "analytic");
    assert_eq!(one["solutions"], 8);
    assert_eq!(one["converged"], true);
    // Out of reach: no solution is a result (exit 1), an empty array.
    let out = dexspace(&[
        "ik",
        "--lock",
        "6=149",
        "--pose",
        "100,0,0,0,0,0",
        "--ik",
        "analytic",
        "--all",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "[]");
    // Panda with joint 5 locked does not decompose: analytic is malformed input,
    // one line, exit 2.
    let out = dexspace(&[
        "ik", "--robot", "panda", "--lock", "5=10", "--pose", &pose, "--ik", "analytic",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("--ik analytic") && err.contains("no analytic decomposition"),
        "{err}"
    );
    // The benchmark checks every query's solutions contain the generating q.
    let out = dexspace(&[
        "bench",
        "ik",
        "--lock",
        "6=149",
        "--ik",
        "analytic",
        "--targets",
        "50",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0));
    let bench: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(bench["success_rate"], 1.0);
    assert_eq!(bench["method"], "analytic");
}
