use super::*;
use crate::ik::redundant::RedundantChain;
use crate::ik::test_poses::{random_q, shifted_pose};
use crate::ik::{IkOptions, IkSolver};
use crate::math::{Rotation3, Translation3};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// LM's random restarts per rejected pose: the independent reference.
const LM_RESTARTS: usize = 300;
/// Joints 2 and 6's limit in the pybullet iiwa URDF (rad): `upper="2.09439510239"`.
const IIWA_BEND: Real = 2.094_395_102_39;

fn iiwa() -> Model {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../dexspace-cli/tests/fixtures/pybullet_kuka_iiwa.urdf"
    );
    Model::load(path).unwrap()
}

/// By hand from the URDF: at zero the iiwa stands straight up along axis 1, and
/// joints 2 and 6 turn about horizontal axes through the shoulder and the wrist,
/// so the upper arm's angle to axis 1 is `|θ₂|` and the forearm's to the tool
/// axis `|θ₆|`: both `[0, 120°]`. The Panda's elbow offsets and the paper arm's
/// parallel axes give no cones.
#[test]
fn the_iiwas_cones_are_its_joint_limits() {
    let chain = RedundantChain::new(&iiwa()).unwrap();
    let cones = chain.cones().expect("shoulder, elbow and wrist points");
    for (lo, hi) in cones.intervals() {
        assert!(lo.abs() < 1e-7 && (hi - IIWA_BEND).abs() < 1e-9, "[{lo}, {hi}]");
    }
    for name in ["panda", "paper-7r"] {
        assert!(
            RedundantChain::new(&Model::load(name).unwrap())
                .unwrap()
                .cones()
                .is_none()
        );
    }
}

/// A pose within `(p, r)` of `pose`: moved up to 0.9 p, turned up to 0.9 r.
fn nudged(pose: &Pose, p: Real, r: Real, rng: &mut Xoshiro256PlusPlus) -> Pose {
    let unit = |rng: &mut Xoshiro256PlusPlus| {
        Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
        .normalize()
    };
    let d = unit(rng) * 0.9 * p * rng.random_range(0.0..1.0);
    let turn = Rotation3::new(unit(rng) * 0.9 * r * rng.random_range(0.0..1.0));
    Pose::from_parts(Translation3::from(pose.translation.vector + d), turn * pose.rotation)
}

/// Every configuration within the limits is admitted (checked at its FK pose and
/// at poses within loose tolerances of it: the widening is sound).
#[test]
fn the_cones_admit_every_configuration_within_limits() {
    let arm = iiwa();
    let chain = RedundantChain::new(&arm).unwrap();
    let cones = chain.cones().unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    for (p, r) in [(1e-6, 1e-6), (1e-3, 1e-3), (2e-2, 2e-2)] {
        let ik = chain.solver(p, r).unwrap();
        for k in 0..10_000 {
            let q = random_q(&arm, &mut rng);
            let target = nudged(&tool_pose(&arm, &q), p, r, &mut rng);
            let six_target = ik.at(&ik.moved(&target), 0.0);
            assert!(cones.admits(&six_target, p, r), "tolerance {p}: {k} {q:?} rejected");
        }
    }
}

/// Poses the cones reject (FK poses moved up to 0.3 m and turned) have no
/// solution: LM from many restarts converges on none, and the closed form at no
/// grid lock value; and they are a good share of the unreachable poses.
#[test]
fn a_pose_the_cones_reject_has_no_solution() {
    let arm = iiwa();
    let chain = RedundantChain::new(&arm).unwrap();
    let ik = chain.solver(1e-6, 1e-6).unwrap();
    let cones = chain.cones().unwrap();
    let options = IkOptions {
        random_restarts: LM_RESTARTS,
        ..IkOptions::default()
    };
    let mut lm = IkSolver::with_options(&arm, &options).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(17);
    let (mut rejected, mut unreached) = (0, 0);
    for k in 0..150 {
        let target = shifted_pose(&tool_pose(&arm, &random_q(&arm, &mut rng)), 0.3, &mut rng);
        let m = ik.moved(&target);
        let reached = chain.grid.iter().any(|&[v, ..]| ik.ik.reachable(&ik.at(&m, v)));
        unreached += usize::from(!reached);
        if cones.admits(&ik.at(&m, 0.0), 1e-6, 1e-6) {
            continue;
        }
        rejected += 1;
        assert!(!reached, "pose {k}: rejected, but a grid lock value reaches it");
        let reference = lm.solve_configured_seeded(&target, &[], k as u64).unwrap();
        assert!(!reference.converged, "pose {k}: rejected, but LM reaches it");
    }
    assert!(rejected * 3 > unreached, "rejected {rejected} of {unreached} unreached");
}
