use super::*;
use crate::ik::redundant::{RedundantChain, RedundantScratch};
use crate::ik::test_poses::{random_q, shifted_pose};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn iiwa() -> Model {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../dexspace-cli/tests/fixtures/pybullet_kuka_iiwa.urdf"
    );
    Model::load(path).unwrap()
}

/// The paper arm's 6R (joint 7 locked), by hand from its DH table: the base point is
/// where axes 1 and 2 meet, the wrist point where axes 5 and 6 meet; between them
/// `1.5 h + ρ e + 0.5 u2` (`h` the parallel axes' direction, `d3 + d4 + d5` along it,
/// `e` and `u2` normal to `h`, `ρ ∈ [0, a3 + a4]`), so `|w - b|` spans
/// `[1.5, √(10.5² + 1.5²)]` m; the branch and bound's budget leaves the bounds
/// within [`BOUND_TIGHTNESS`] of these.
const BOUND_TIGHTNESS: Real = 0.01;

#[test]
fn the_paper_arms_reach_is_its_geometry() {
    let chain = RedundantChain::new(&Model::load("paper-7r").unwrap()).unwrap();
    let reach = chain.reach().expect("axes 1, 2 and 5, 6 meet");
    let (lo, hi) = reach.interval();
    let exact_hi = (10.5f64 * 10.5 + 1.5 * 1.5).sqrt();
    assert!(
        (exact_hi..=exact_hi + BOUND_TIGHTNESS).contains(&hi),
        "hi {hi}, by hand {exact_hi}"
    );
    assert!((1.5 - BOUND_TIGHTNESS..=1.5).contains(&lo), "lo {lo}, by hand 1.5");
}

/// Every configuration within the limits puts the wrist point within the bounds
/// (checked by FK): the bounds are sound, also where joint limits cut the range
/// (the iiwa's elbow, ±120°).
#[test]
fn the_reach_holds_at_random_configurations() {
    for arm in [Model::load("paper-7r").unwrap(), Model::load("panda").unwrap(), iiwa()] {
        let chain = RedundantChain::new(&arm).unwrap();
        let reach = chain.reach().unwrap();
        let (lo, hi) = reach.interval();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let (mut near, mut far) = (Real::INFINITY, 0.0f64);
        for _ in 0..20_000 {
            let q = random_q(chain.six(), &mut rng);
            let d = reach.wrist_of(&tool_pose(chain.six(), &q)).metric_distance(&reach.base);
            assert!(
                d >= lo - 1e-9 && d <= hi + 1e-9,
                "{}: {d} outside [{lo}, {hi}]",
                arm.name()
            );
            near = near.min(d);
            far = far.max(d);
        }
        // Tight: the samples come close to both bounds.
        assert!(
            far > hi - 0.05 && near < lo + 0.2,
            "{}: samples [{near}, {far}], bounds [{lo}, {hi}]",
            arm.name()
        );
    }
}

/// No lock value the reach rejects has a closed-form solution: at random poses
/// (FK poses moved up to `shift` m and turned), every grid value is tried both ways.
#[test]
fn a_rejected_lock_value_has_no_solution() {
    for (arm, shift) in [
        (Model::load("paper-7r").unwrap(), 3.0),
        (Model::load("panda").unwrap(), 0.3),
        (iiwa(), 0.3),
    ] {
        let chain = RedundantChain::new(&arm).unwrap();
        let ik = chain.solver(1e-6, 1e-6).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let mut rejected = 0;
        for k in 0..40 {
            let fk = tool_pose(&arm, &random_q(&arm, &mut rng));
            // Drawn for every pose, so the random stream does not depend on `k`.
            let shifted = shifted_pose(&fk, shift, &mut rng);
            let target = if k % 4 == 0 { fk } else { shifted };
            let m = ik.moved(&target);
            let admits = ik.admitted(&m);
            for &[v, cos, sin] in &chain.grid {
                if admits.as_ref().is_some_and(|a| a(cos, sin)) {
                    continue;
                }
                rejected += 1;
                assert!(
                    !ik.ik.reachable(&ik.at(&m, v)),
                    "{} pose {k}: lock {v} rejected but reached",
                    arm.name()
                );
            }
            if admits.is_none() {
                assert!(ik.lock_value(&target, &mut RedundantScratch::new()).is_none());
            }
        }
        assert!(rejected > 0, "{}: the test rejects something", arm.name());
    }
}
