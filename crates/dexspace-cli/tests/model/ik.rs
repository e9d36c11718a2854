//! Inverse kinematics (issue "IK engine"): FK∘IK round trips on every built-in robot,
//! healthy and with each single joint locked, checked against the independent
//! homogeneous-matrix FK `tool_pose_reference`; unreachable poses; determinism;
//! warm starts; bad input; position-only tasks; `project`.
//!
//! Targets are FK of uniformly random in-limit configurations, so every target is
//! reachable by construction (no expected value comes from the solver itself).

use crate::common;

use common::random_q;
use dexspace::fault::{LockedJoint, lock, lock_one};
use dexspace::ik::{IkError, IkOptions, IkSolution, IkSolver, TaskMask, project};
use dexspace::kinematics::tool_pose_reference;
use dexspace::math::{Pose, Real, Rotation3, Translation3, UnitQuaternion, Vector3, euler_zyx, rot_x};
use dexspace::model::{JointKind, Model, builtin};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Targets per round-trip case (400: the 5-DOF locked UR5 fails about 0.2 % of
/// reachable targets at 30 restarts, so 99 % needs some room).
const TARGETS_PER_CASE: usize = 400;
/// Smallest accepted fraction of converged solves on reachable targets.
const MIN_SUCCESS_RATE: f64 = 0.99;
/// Slack between the solver's FK and the reference FK (rounding only).
const FK_SLACK: Real = 1e-12;

/// `(q, world_from_tool)` pairs, the pose computed by the reference FK.
fn reachable_targets(model: &Model, count: usize, seed: u64) -> Vec<(Vec<Real>, Pose)> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let q = random_q(model, &mut rng);
            let pose = tool_pose_reference(model, &q);
            (q, pose)
        })
        .collect()
}

/// Position (m) and orientation (rad) error of `q` for `target`, by the reference FK.
/// The angle comes from a quaternion, `2·atan2(|imag|, |w|)`: an independent path
/// from the solver's matrix formula, accurate at every angle.
fn reference_errors(model: &Model, q: &[Real], target: &Pose) -> (Real, Real) {
    let reached = tool_pose_reference(model, q);
    let position = (target.translation.vector - reached.translation.vector).norm();
    let relative = UnitQuaternion::from_rotation_matrix(&(target.rotation * reached.rotation.inverse()));
    let orientation = 2.0 * relative.imag().norm().atan2(relative.w.abs());
    (position, orientation)
}

fn within_limits(model: &Model, q: &[Real]) -> bool {
    q.len() == model.dof() && model.joints().iter().zip(q).all(|(j, v)| j.limits.contains(*v, 0.0))
}

/// An upper bound on the distance from the world origin to the tool (m): every
/// constant translation along the chain plus the largest prismatic travel.
fn reach_bound(model: &Model) -> Real {
    let travel = |j: &dexspace::model::Joint| match j.kind {
        JointKind::Revolute => 0.0,
        JointKind::Prismatic => j.limits.lower.abs().max(j.limits.upper.abs()) + j.offset.abs(),
    };
    model.base().translation.vector.norm()
        + model
            .joints()
            .iter()
            .map(|j| j.origin.translation.vector.norm() + travel(j))
            .sum::<Real>()
        + model.tool().translation.vector.norm()
}

/// Checks one converged solution independently; returns a description of what is wrong.
fn verify(model: &Model, sol: &IkSolution, target: &Pose, options: &IkOptions) -> Result<(), String> {
    if !within_limits(model, &sol.q) {
        return Err(format!("q {:?} is outside the limits", sol.q));
    }
    let (position, orientation) = reference_errors(model, &sol.q, target);
    if position > options.position_tolerance + FK_SLACK {
        return Err(format!("reference position error {position:e} m"));
    }
    if options.mask == TaskMask::Full && orientation > options.orientation_tolerance + FK_SLACK {
        return Err(format!("reference orientation error {orientation:e} rad"));
    }
    if (position - sol.position_error).abs() > 1e-9 || (orientation - sol.orientation_error).abs() > 1e-9 {
        return Err(format!(
            "reported errors ({:e}, {:e}) differ from the reference ({position:e}, {orientation:e})",
            sol.position_error, sol.orientation_error
        ));
    }
    Ok(())
}

/// Solves every target from random starts; asserts each converged solution and the
/// success rate. `label` names the case in failures.
fn round_trip(model: &Model, label: &str, seed: u64) {
    let options = IkOptions::default();
    let targets = reachable_targets(model, TARGETS_PER_CASE, seed);
    let mut solver = IkSolver::new(model);
    let mut converged = 0;
    for (i, (_, target)) in targets.iter().enumerate() {
        let sol = solver
            .solve_seeded(target, &[], &options, seed ^ ((i as u64) << 20))
            .unwrap();
        if sol.converged {
            converged += 1;
            if let Err(e) = verify(model, &sol, target, &options) {
                panic!("{label}: target {i}: converged but {e}");
            }
        }
    }
    let rate = converged as f64 / targets.len() as f64;
    assert!(
        rate >= MIN_SUCCESS_RATE,
        "{label}: success rate {rate} < {MIN_SUCCESS_RATE}"
    );
}

#[test]
fn round_trips_on_every_builtin_robot_healthy_and_with_each_joint_locked() {
    assert!(!builtin::NAMES.is_empty());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    for (r, name) in builtin::NAMES.iter().enumerate() {
        let model = Model::load(name).unwrap();
        round_trip(&model, &format!("{name} healthy"), 100 + r as u64);
        for joint in 0..model.dof() {
            let limits = model.joints()[joint].limits;
            let value = limits.lower + rng.random::<Real>() * limits.span();
            let locked = lock_one(&model, joint, value).unwrap();
            assert_eq!(locked.dof(), model.dof() - 1);
            let label = format!("{name} with joint {} locked at {value} rad", joint + 1);
            round_trip(&locked, &label, 1000 * (r as u64 + 1) + joint as u64);
        }
    }
}

#[test]
fn paper_case_joint_6_locked_at_149_degrees() {
    let model = builtin::paper_7r();
    let locked = lock_one(&model, 5, 149f64.to_radians()).unwrap();
    round_trip(&locked, "paper-7r joint 6 at 149°", 149);
}

#[test]
fn pose_far_outside_the_reach_is_not_converged() {
    for name in builtin::NAMES {
        let model = Model::load(name).unwrap();
        let reach = reach_bound(&model);
        let mut solver = IkSolver::new(&model);
        for (k, direction) in [Vector3::x(), -Vector3::z(), Vector3::new(1.0, -2.0, 0.5).normalize()]
            .iter()
            .enumerate()
        {
            let target = Pose::from_parts(Translation3::from(direction * 10.0 * reach), euler_zyx(0.3, -0.2, 1.1));
            let sol = solver
                .solve_seeded(&target, &[], &IkOptions::default(), k as u64)
                .unwrap();
            assert!(!sol.converged, "{name}: a point 10x beyond the reach converged");
            // No tool point is farther than `reach` from the origin.
            assert!(
                sol.position_error >= 9.0 * reach - 1e-9,
                "{name}: position error {}",
                sol.position_error
            );
            assert!(within_limits(&model, &sol.q), "{name}: best q outside the limits");
            let (position, orientation) = reference_errors(&model, &sol.q, &target);
            assert!((position - sol.position_error).abs() < 1e-9);
            assert!((orientation - sol.orientation_error).abs() < 1e-9);
            assert_eq!(
                sol.searches,
                IkOptions::default().random_restarts,
                "{name}: every restart is tried"
            );
        }
    }
}

#[test]
fn same_seed_gives_identical_solutions_and_seeds_matter() {
    let model = builtin::paper_7r();
    let options = IkOptions::default();
    let targets = reachable_targets(&model, 20, 5);
    let mut reused = IkSolver::new(&model);
    let mut differing = 0;
    for (i, (_, target)) in targets.iter().enumerate() {
        let a = IkSolver::new(&model).solve_seeded(target, &[], &options, 42).unwrap();
        // A solver that already solved other targets must give the same answer.
        let b = reused.solve_seeded(target, &[], &options, 42).unwrap();
        assert_eq!(a, b, "target {i}: same seed, different solution");
        assert!(a.converged, "target {i}");
        let c = reused.solve_seeded(target, &[], &options, 43).unwrap();
        if c.q != a.q {
            differing += 1;
        }
        // The generator form with the same seed is the same computation.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
        assert_eq!(reused.solve(target, &[], &options, &mut rng).unwrap(), a);
    }
    // A redundant 7R arm has infinitely many solutions: other starts land elsewhere.
    assert!(differing > 0, "seeds 42 and 43 gave the same 20 solutions");
}

#[test]
fn a_seed_that_already_solves_takes_one_search_and_no_iterations() {
    let model = builtin::paper_7r();
    let options = IkOptions::default();
    let mut solver = IkSolver::new(&model);
    for (i, (q, target)) in reachable_targets(&model, 20, 9).iter().enumerate() {
        let sol = solver.solve_seeded(target, &[q], &options, 1).unwrap();
        assert!(sol.converged, "target {i}");
        assert_eq!((sol.searches, sol.iterations), (1, 0), "target {i}");
        assert_eq!(&sol.q, q, "target {i}: the seed is returned unchanged");

        // The same seed shifted by 2π on one joint is wrapped back into the limits.
        let mut shifted = q.clone();
        shifted[i % model.dof()] += if shifted[i % model.dof()] > 0.0 { -TAU } else { TAU };
        let sol = solver.solve_seeded(target, &[&shifted], &options, 1).unwrap();
        assert!(
            sol.converged && sol.searches == 1 && sol.iterations == 0,
            "target {i}: {sol:?}"
        );
        for (a, b) in sol.q.iter().zip(q) {
            assert!((a - b).abs() < 1e-12, "target {i}: {a} vs {b}");
        }

        // A nearby seed is refined without a restart.
        let near: Vec<Real> = q.iter().map(|v| (v + 1e-3).min(PI)).collect();
        let sol = solver.solve_seeded(target, &[&near], &options, 1).unwrap();
        assert!(
            sol.converged && sol.searches == 1 && sol.iterations > 0,
            "target {i}: {sol:?}"
        );
        verify(&model, &sol, target, &options).unwrap();

        // Seeds are tried in order: a solving second seed ends the query by the second search.
        let far = vec![0.0; model.dof()];
        let sol = solver.solve_seeded(target, &[&far, q], &options, 1).unwrap();
        assert!(sol.converged && sol.searches <= 2, "target {i}: {sol:?}");
    }
}

#[test]
fn zero_restarts_without_seeds_still_searches_once() {
    let model = builtin::paper_7r();
    let options = IkOptions {
        random_restarts: 0,
        ..IkOptions::default()
    };
    let (_, target) = reachable_targets(&model, 1, 3).remove(0);
    let sol = IkSolver::new(&model).solve_seeded(&target, &[], &options, 1).unwrap();
    assert_eq!(sol.searches, 1);
    assert!(sol.iterations > 0);
    let (position, _) = reference_errors(&model, &sol.q, &target);
    assert!((position - sol.position_error).abs() < 1e-9);
}

#[test]
fn bad_seeds_are_errors() {
    let model = builtin::paper_7r();
    let options = IkOptions::default();
    let (q, target) = reachable_targets(&model, 1, 4).remove(0);
    let mut solver = IkSolver::new(&model);

    let short = &q[..6];
    let e = solver.solve_seeded(&target, &[short], &options, 1).unwrap_err();
    assert!(matches!(e, IkError::Seed { index: 0, .. }), "{e:?}");
    assert!(
        e.to_string().contains("6 values") && e.to_string().contains("7 joints"),
        "{e}"
    );
    let long = [q.as_slice(), &[0.0]].concat();
    let e = solver.solve_seeded(&target, &[&q, &long], &options, 1).unwrap_err();
    assert!(matches!(e, IkError::Seed { index: 1, .. }), "{e:?}");

    for bad in [Real::NAN, Real::INFINITY, Real::NEG_INFINITY] {
        let mut seed = q.clone();
        seed[3] = bad;
        let e = solver.solve_seeded(&target, &[&seed], &options, 1).unwrap_err();
        assert!(matches!(e, IkError::Seed { index: 0, .. }), "{e:?}");
        assert!(e.to_string().contains(&bad.to_string()), "{e}");
    }
}

#[test]
fn non_finite_targets_are_errors() {
    let model = builtin::paper_7r();
    let options = IkOptions::default();
    let mut solver = IkSolver::new(&model);
    let nan_translation = Pose::from_parts(Translation3::new(1.0, Real::NAN, 2.0), Rotation3::identity());
    let mut inf_rotation = nalgebra::Matrix3::identity();
    inf_rotation[(1, 2)] = Real::INFINITY;
    let inf_rotation = Pose::from_parts(
        Translation3::new(1.0, 0.0, 2.0),
        Rotation3::from_matrix_unchecked(inf_rotation),
    );
    for t in [nan_translation, inf_rotation] {
        assert_eq!(solver.solve_seeded(&t, &[], &options, 1).unwrap_err(), IkError::Target);
    }
}

#[test]
fn bad_options_are_errors() {
    let model = builtin::paper_7r();
    let (_, target) = reachable_targets(&model, 1, 4).remove(0);
    let mut solver = IkSolver::new(&model);
    for (o, field) in invalid_options() {
        let e = solver.solve_seeded(&target, &[], &o, 1).unwrap_err();
        assert!(
            matches!(e, IkError::Option { field: f, .. } if f == field),
            "{field}: {e:?}"
        );
        assert!(e.to_string().contains(field), "{e}");
        assert_eq!(o.validate().unwrap_err(), e);
    }
    assert_eq!(IkOptions::default().validate(), Ok(()));
}

/// Options each invalid in one field, and that field's name (the one the error names).
fn invalid_options() -> Vec<(IkOptions, &'static str)> {
    let d = IkOptions::default;
    vec![
        (
            IkOptions {
                position_tolerance: 0.0,
                ..d()
            },
            "position_tolerance",
        ),
        (
            IkOptions {
                position_tolerance: -1e-6,
                ..d()
            },
            "position_tolerance",
        ),
        (
            IkOptions {
                position_tolerance: Real::NAN,
                ..d()
            },
            "position_tolerance",
        ),
        (
            IkOptions {
                position_tolerance: Real::INFINITY,
                ..d()
            },
            "position_tolerance",
        ),
        (
            IkOptions {
                orientation_tolerance: 0.0,
                ..d()
            },
            "orientation_tolerance",
        ),
        (
            IkOptions {
                orientation_tolerance: Real::NAN,
                ..d()
            },
            "orientation_tolerance",
        ),
        (
            IkOptions {
                max_iterations: 0,
                ..d()
            },
            "max_iterations",
        ),
        (IkOptions { max_step: 0.0, ..d() }, "max_step"),
        (
            IkOptions {
                max_step: Real::INFINITY,
                ..d()
            },
            "max_step",
        ),
        (
            IkOptions {
                stall_iterations: 0,
                ..d()
            },
            "stall_iterations",
        ),
    ]
}

/// A planar 3R arm (standard DH, links 1, 0.8, 0.5 m, all axes along world z): its
/// tool moves in the plane z = 0 and can only turn about z.
fn planar_3r() -> Model {
    common::fixture_robot("planar_3r.toml")
}

#[test]
fn planar_3r_position_task_converges_and_unreachable_full_pose_reports_its_residual() {
    let model = planar_3r();
    // Hand check of the fixture: stretched out along x, the tool is at (2.3, 0, 0).
    let p = tool_pose_reference(&model, &[0.0; 3]).translation.vector;
    assert!((p - Vector3::new(2.3, 0.0, 0.0)).norm() < 1e-12);

    let position_only = IkOptions {
        mask: TaskMask::Position,
        ..IkOptions::default()
    };
    let mut solver = IkSolver::new(&model);
    let targets = reachable_targets(&model, TARGETS_PER_CASE, 33);
    let mut converged = 0;
    for (i, (_, reachable)) in targets.iter().enumerate() {
        // Ask for the reachable position with an orientation the arm cannot take.
        let target = Pose::from_parts(reachable.translation, rot_x(0.5) * reachable.rotation);
        let sol = solver.solve_seeded(&target, &[], &position_only, i as u64).unwrap();
        if sol.converged {
            converged += 1;
            verify(&model, &sol, &target, &position_only).unwrap_or_else(|e| panic!("target {i}: {e}"));
            // Orientation is measured though not required: any Rz differs from Rx(0.5)·Rz by ≥ 0.5 rad.
            assert!(
                sol.orientation_error >= 0.5 - 1e-9,
                "target {i}: {}",
                sol.orientation_error
            );
        }
    }
    assert!(
        converged as f64 >= MIN_SUCCESS_RATE * targets.len() as f64,
        "{converged} of {}",
        targets.len()
    );

    // The same targets as full poses are unreachable: not converged, residual reported.
    for (i, (_, reachable)) in targets.iter().take(20).enumerate() {
        let target = Pose::from_parts(reachable.translation, rot_x(0.5) * reachable.rotation);
        let sol = solver
            .solve_seeded(&target, &[], &IkOptions::default(), i as u64)
            .unwrap();
        assert!(!sol.converged, "target {i}");
        assert!(within_limits(&model, &sol.q));
        let (position, orientation) = reference_errors(&model, &sol.q, &target);
        assert!((position - sol.position_error).abs() < 1e-9 && (orientation - sol.orientation_error).abs() < 1e-9);
        assert!(
            sol.orientation_error >= 0.5 - 1e-9,
            "target {i}: {}",
            sol.orientation_error
        );
    }

    // A position off the plane is unreachable even as a position task.
    let off_plane = Pose::from_parts(Translation3::new(1.0, 0.5, 0.25), Rotation3::identity());
    let sol = solver.solve_seeded(&off_plane, &[], &position_only, 7).unwrap();
    assert!(!sol.converged);
    assert!(sol.position_error >= 0.25 - 1e-9, "{}", sol.position_error);
}

#[test]
fn paper_7r_locked_to_three_joints_solves_positions_but_not_arbitrary_poses() {
    let model = builtin::paper_7r();
    // Keep joints 2, 3 and 4 free (a shoulder yaw and two pitches): a 3-DOF positioning arm.
    let locks: Vec<LockedJoint> = [(0, 10.0), (4, 30.0), (5, 120.0), (6, -45.0)]
        .iter()
        .map(|&(joint, deg): &(usize, f64)| LockedJoint::new(&model, joint, deg.to_radians()).unwrap())
        .collect();
    let arm = lock(&model, &locks).unwrap();
    assert_eq!(arm.dof(), 3);
    let position_only = IkOptions {
        mask: TaskMask::Position,
        ..IkOptions::default()
    };
    let mut solver = IkSolver::new(&arm);
    let targets = reachable_targets(&arm, TARGETS_PER_CASE, 77);
    let mut converged = 0;
    for (i, (_, target)) in targets.iter().enumerate() {
        let sol = solver.solve_seeded(target, &[], &position_only, i as u64).unwrap();
        if sol.converged {
            converged += 1;
            verify(&arm, &sol, target, &position_only).unwrap_or_else(|e| panic!("target {i}: {e}"));
        }
    }
    assert!(
        converged as f64 >= MIN_SUCCESS_RATE * targets.len() as f64,
        "{converged} of {}",
        targets.len()
    );

    // A 3-DOF arm reaches a given point in finitely many orientations; a tilted one is not among them.
    for (i, (_, reachable)) in targets.iter().take(10).enumerate() {
        let target = Pose::from_parts(reachable.translation, euler_zyx(0.7, -0.4, 0.9) * reachable.rotation);
        let sol = solver
            .solve_seeded(&target, &[], &IkOptions::default(), i as u64)
            .unwrap();
        assert!(!sol.converged, "target {i}");
        let (position, orientation) = reference_errors(&arm, &sol.q, &target);
        assert!((position - sol.position_error).abs() < 1e-9 && (orientation - sol.orientation_error).abs() < 1e-9);
        assert!(
            sol.position_error > 1e-6 || sol.orientation_error > 1e-6,
            "target {i}: {sol:?}"
        );
    }
}

#[test]
fn project_wraps_by_two_pi_towards_the_middle_then_clamps() {
    let model = common::fixture_robot("limits_mix.toml");
    assert_eq!(model.joints()[4].kind, JointKind::Prismatic);
    // (input, expected) per joint, derived by hand.
    let cases: [[(Real, Real); 5]; 3] = [
        [
            // [-π, π]: 3π/2 ≡ -π/2.
            (1.5 * PI, -FRAC_PI_2),
            // [0, 2π] (middle π): -π/2 ≡ 3π/2.
            (-FRAC_PI_2, 1.5 * PI),
            // [-π/2, π/2]: 2π + 1 ≡ 1 rad (57°), inside: a plain clamp would give π/2.
            (TAU + 1.0, 1.0),
            // [-2π, 2π] (middle 0): 5 ≡ 5 - 2π, the representative nearest the middle.
            (5.0, 5.0 - TAU),
            // prismatic: never wrapped, only clamped.
            (TAU + 0.1, 0.5),
        ],
        [
            (-3.5 * PI, FRAC_PI_2),
            (3.5 * PI, 1.5 * PI),
            // 3 rad: nearest to the middle already, outside: clamped.
            (3.0, FRAC_PI_2),
            (-5.0, TAU - 5.0),
            (-3.0, -0.5),
        ],
        [
            // In-limit values are unchanged.
            (0.3, 0.3),
            (0.3, 0.3),
            (-2.5, -FRAC_PI_2),
            (1.0, 1.0),
            (0.2, 0.2),
        ],
    ];
    for (row, case) in cases.iter().enumerate() {
        let mut q: Vec<Real> = case.iter().map(|c| c.0).collect();
        project(&model, &mut q);
        for (k, (v, (input, expected))) in q.iter().zip(case).enumerate() {
            assert!(
                (v - expected).abs() < 1e-12,
                "row {row} joint {}: project({input}) = {v}, expected {expected}",
                k + 1
            );
        }
        // Projecting twice changes nothing.
        let mut again = q.clone();
        project(&model, &mut again);
        assert_eq!(again, q);
        assert!(within_limits(&model, &q));
    }
}
