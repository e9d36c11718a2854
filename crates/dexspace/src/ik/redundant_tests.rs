use super::*;
use crate::ik::test_poses::{random_q, shifted_pose};
use crate::ik::{IkOptions, IkSolver};
use crate::kinematics::tool_pose;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;

/// LM's random restarts per pose in the agreement test: the independent reference.
const LM_RESTARTS: usize = 300;

fn pose_error(a: &Pose, b: &Pose) -> (Real, Real) {
    let p = (a.translation.vector - b.translation.vector).norm();
    let r = crate::math::orientation_error(a.rotation.matrix(), b.rotation.matrix()).norm();
    (p, r)
}

/// The moved 6R target is the healthy FK with the searched joint turned: the
/// 6R's FK at the other joints equals the 7R's at every lock value.
#[test]
fn the_moved_target_is_the_locked_chains_pose() {
    for name in ["paper-7r", "panda"] {
        let arm = Model::load(name).unwrap();
        let chain = RedundantChain::new(&arm).unwrap_or_else(|| panic!("{name} decomposes"));
        let ik = chain.solver(1e-6, 1e-6).unwrap();
        let (joint, end) = chain.joint();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        for _ in 0..50 {
            let q = random_q(&arm, &mut rng);
            let at = if end == FreeEnd::First { 0 } else { 6 };
            assert_eq!(arm.joints()[at].source_index, joint);
            let mut rest = q.clone();
            let value = rest.remove(at);
            let target = tool_pose(&arm, &q);
            let moved = ik.at(&ik.moved(&target), value);
            let (p, r) = pose_error(&moved, &tool_pose(chain.six(), &rest));
            assert!(p < 1e-9 && r < 1e-9, "{name}: {p} m, {r} rad");
        }
    }
}

/// The paper arm searches over joint 7 (three parallel axes 3–5, axes 5 and 6
/// intersecting: a closed form); the Panda over joint 7 too (spherical shoulder
/// 1–3); a 6R arm has no redundant chain.
#[test]
fn the_search_joint_is_an_end_with_a_closed_form() {
    let paper = RedundantChain::new(&Model::load("paper-7r").unwrap()).unwrap();
    assert_eq!(paper.joint(), (6, FreeEnd::Last));
    assert_eq!(paper.classification.structure, Structure::ThreeParallel);
    assert!(
        paper.describe().starts_with("1-D search over joint 7"),
        "{}",
        paper.describe()
    );
    let panda = RedundantChain::new(&Model::load("panda").unwrap()).unwrap();
    assert_eq!(panda.joint(), (6, FreeEnd::Last));
    assert!(matches!(
        panda.classification.structure,
        Structure::SphericalWrist { .. }
    ));
    assert!(RedundantChain::new(&Model::load("ur5").unwrap()).is_none());
}

/// Random poses, half the FK of random joint vectors (reachable by construction)
/// and half those poses moved by up to `shift` m and turned at random: every pose
/// LM reaches from many restarts (checked by FK) the search reaches, and every
/// pose the search reaches has a solution it returns (checked by FK).
fn agrees_with_lm(name: &str, poses: usize, shift: Real) -> (usize, usize, usize) {
    let arm = Model::load(name).unwrap();
    let chain = RedundantChain::new(&arm).unwrap();
    let ik = chain.solver(1e-6, 1e-6).unwrap();
    let options = IkOptions {
        random_restarts: LM_RESTARTS,
        ..IkOptions::default()
    };
    let mut lm = IkSolver::with_options(&arm, &options).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(25);
    let mut scratch = RedundantScratch::new();
    let (mut both, mut search_only, mut neither) = (0, 0, 0);
    for k in 0..poses {
        let mut target = tool_pose(&arm, &random_q(&arm, &mut rng));
        let constructed = k % 2 == 0;
        if !constructed {
            target = shifted_pose(&target, shift, &mut rng);
        }
        scratch.forget_hint();
        let value = ik.lock_value(&target, &mut scratch);
        if let Some(v) = value {
            let q = ik
                .configuration(&target, v, &mut scratch)
                .expect("a solution at its value");
            let (p, r) = pose_error(&tool_pose(&arm, &q), &target);
            assert!(
                p < 1e-5 && r < 1e-5,
                "{name} pose {k}: the search's solution is off by {p} m, {r} rad"
            );
            let inside = q
                .iter()
                .zip(arm.joints())
                .all(|(v, j)| *v >= j.limits.lower - 1e-9 && *v <= j.limits.upper + 1e-9);
            assert!(inside, "{name} pose {k}: {q:?} leaves the limits");
        }
        let reference = lm.solve_configured_seeded(&target, &[], k as u64).unwrap();
        if reference.converged {
            assert!(
                value.is_some(),
                "{name} pose {k} (constructed: {constructed}): LM reaches it, the search does not"
            );
        }
        assert!(
            !constructed || value.is_some(),
            "{name} pose {k}: the FK of a joint vector is reachable"
        );
        match (value.is_some(), reference.converged) {
            (true, true) => both += 1,
            (true, false) => search_only += 1,
            _ => neither += 1,
        }
    }
    (both, search_only, neither)
}

#[test]
fn the_paper_arms_search_agrees_with_lm_from_many_restarts() {
    // Moves of up to 6 m per axis take about a third of the moved poses out of reach.
    let (both, _, neither) = agrees_with_lm("paper-7r", 240, 6.0);
    assert!(both > 120 && neither > 10, "both {both}, neither {neither}");
}

#[test]
fn the_pandas_search_agrees_with_lm_from_many_restarts() {
    let (both, _, neither) = agrees_with_lm("panda", 240, 0.3);
    assert!(both > 120 && neither > 20, "both {both}, neither {neither}");
}

/// The lock value's target from the per-pose forms in `(cos c, sin c)` is the
/// pose product it replaces, `F R(-c) F⁻¹ target` (first joint) or `target X⁻¹
/// R(-c) X` (last joint), composed with nalgebra's axis-angle rotation, on the
/// paper arm searched over either end (both ends' locks have closed forms).
#[test]
fn the_lock_values_target_is_the_turned_pose_product() {
    let arm = Model::load("paper-7r").unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(13);
    for end in [FreeEnd::First, FreeEnd::Last] {
        let chain = EndLock::new(&arm, end).expect("a closed form").finish(&arm);
        let ik = chain.solver(1e-6, 1e-6).unwrap();
        for _ in 0..50 {
            let target = tool_pose(&arm, &random_q(&arm, &mut rng));
            let m = ik.moved(&target);
            for &[v, cos, sin] in chain.grid.iter().step_by(37) {
                let turn = Pose::from_parts(
                    nalgebra::Translation3::identity(),
                    Rotation3::from_axis_angle(&chain.axis, -v),
                );
                let product = match end {
                    FreeEnd::First => chain.frame * turn * chain.frame.inverse() * target,
                    FreeEnd::Last => target * chain.frame.inverse() * turn * chain.frame,
                };
                let (p, r) = pose_error(&m.at(cos, sin), &product);
                assert!(p < 1e-12 && r < 1e-12, "{end:?} at {v}: {p} m, {r} rad");
            }
        }
    }
}

/// `RedundantChain::applies` (the settings checks' test, without the reach's
/// branch and bound) agrees with building the chain, for `analytic` and `auto`,
/// on every built-in robot, the pybullet iiwa and Panda and locked 6R arms.
#[test]
fn applies_agrees_with_building_the_chain() {
    let fixtures = concat!(env!("CARGO_MANIFEST_DIR"), "/../dexspace-cli/tests/fixtures/");
    let mut arms: Vec<Model> = crate::model::builtin::NAMES
        .iter()
        .map(|n| Model::load(n).unwrap())
        .collect();
    for file in ["pybullet_kuka_iiwa.urdf", "pybullet_franka_panda.urdf"] {
        arms.push(Model::load(&format!("{fixtures}{file}")).unwrap());
    }
    arms.push(fault::lock_one(&arms[0], 2, 0.5).unwrap());
    let mut chains = 0;
    for arm in &arms {
        let built = RedundantChain::new(arm);
        chains += built.is_some() as usize;
        assert_eq!(RedundantChain::applies(arm, false), built.is_some(), "{}", arm.name());
        assert_eq!(
            RedundantChain::applies(arm, true),
            built.as_ref().is_some_and(RedundantChain::chosen_by_auto),
            "{}",
            arm.name()
        );
    }
    assert!(chains >= 4, "{chains} chains");
}

/// The refinement's closed form at loose tolerances answers "reached" exactly as
/// the strict closed form does (looser pruning skips a subset and finds the same
/// solutions), on the paper arm's three-parallel 6R and the Panda's spherical one,
/// at targets on, near and off the reach (shifted in position).
#[test]
fn the_near_test_reaches_where_the_strict_closed_form_does() {
    for name in ["paper-7r", "panda"] {
        let arm = Model::load(name).unwrap();
        let chain = RedundantChain::new(&arm).unwrap();
        let ik = chain.solver(1e-6, 1e-6).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let mut reached = 0;
        for t in 0..600 {
            let q = random_q(chain.six(), &mut rng);
            let exact = tool_pose(chain.six(), &q);
            let shift = [0.0, 1e-7, 1e-4, 1e-2][t % 4];
            let mut target = shifted_pose(&exact, 1e-9, &mut rng);
            // A position-only shift: the refinement's misses are positional.
            target.translation.vector += Vector3::new(shift, -shift, shift);
            let answer = ik.near.reachable_or_near(&target, ik.tolerances, refine::NEAR_EXCESS);
            assert_eq!(answer.reached, ik.ik.reachable(&target), "{name} target {t}");
            reached += answer.reached as usize;
            assert!(answer.reached || answer.miss > 0.0, "{name} target {t}");
        }
        assert!(reached > 100, "{name}: {reached} reached");
    }
    // Near the reach: the paper arm at (−2, 0, −10) m, euler:72 attitude 89, whose
    // joint-7 interval (147.663°–147.762°, scanned) lies 0.007° above grid value
    // 466 (147.656°): not reached there, but within the loose tolerances.
    let arm = Model::load("paper-7r").unwrap();
    let chain = RedundantChain::new(&arm).unwrap();
    let ik = chain.solver(1e-6, 1e-6).unwrap();
    let rotation = crate::attitude::AttitudeSet::parse("euler:72").unwrap().rotations()[89];
    let pose = Pose::from_parts(nalgebra::Translation3::new(-2.0, 0.0, -10.0), rotation);
    let at = |v: Real| ik.at(&ik.moved(&pose), v);
    let grid = -PI + TAU * 466.0 / 512.0;
    let answer = ik.near.reachable_or_near(&at(grid), ik.tolerances, refine::NEAR_EXCESS);
    assert!(!answer.reached && answer.miss < 1.0, "{answer:?}");
    assert!(ik.ik.reachable(&at(147.7f64.to_radians())));
}
