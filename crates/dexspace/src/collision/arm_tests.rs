//! [`ArmCheck`] against the base-placed full check and GJK distances.

use super::*;
use crate::collision::{CollisionMode, Scene, Scratch, SegmentScratch, signed_gap};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::collision::test_fixtures::{robots, scene, ur5};

fn cell() -> String {
    std::fs::read_to_string(robots().join("cell-scene.toml")).unwrap()
}

/// The smallest gap (m, margin subtracted) of the links of frames 2 and 3 to the
/// non-exempt obstacles, from GJK distances of the base-placed bodies.
fn arm_gap(c: &Checker, s: &Scratch) -> Real {
    let g = c.geometry();
    let mut best = Real::INFINITY;
    for (li, link) in g.links().iter().enumerate() {
        if !(2..=3).contains(&link.frame()) {
            continue;
        }
        for (oi, o) in c.scene().obstacles().iter().enumerate() {
            if c.exempt().contains(&(li, oi)) {
                continue;
            }
            for bi in 0..link.bodies().len() {
                let gap = signed_gap(&link.bodies()[bi].shape, s.body_pose(g, li, bi), &o.shape, &o.pose) - o.margin;
                best = best.min(gap);
            }
        }
    }
    best
}

/// `[cos, sin]` of the first three joints' motion angles, by the library's `sin_cos`.
fn turns(model: &Model, q: &[Real]) -> [[Real; 2]; 3] {
    std::array::from_fn(|i| {
        let (s, c) = (q[i] + model.joints()[i].offset).sin_cos();
        [c, s]
    })
}

fn checker(text: &str) -> (Model, Checker) {
    let (model, g) = ur5();
    let c = Checker::new(&model, Some(g), None, scene(text), CollisionMode::All)
        .unwrap()
        .unwrap();
    (model, c)
}

/// Random configurations: where the arm test blocks, the full check finds a
/// contact and an arm link's GJK gap is at most the slack; where an arm link is
/// 1e-4 m deep, the test blocks. Then pairs of a blocked and a free
/// configuration are bisected onto the contact boundary of the arm links (by
/// GJK's gap): just inside and outside it, a block is a contact.
fn agrees_with_the_full_check(text: &str, min_blocked: usize) {
    let (model, c) = checker(text);
    let a = ArmCheck::new(&c, &model, 1e-12).expect("an arm check");
    test_agrees_with_the_full_check(&c, &model, min_blocked, |cs| a.blocks(&c, cs));
}

/// [`agrees_with_the_full_check`] for the test `blocks` of the first three joints'
/// turns.
fn test_agrees_with_the_full_check(
    c: &Checker,
    model: &Model,
    min_blocked: usize,
    mut blocks: impl FnMut([[Real; 2]; 3]) -> bool,
) {
    let dof = model.dof();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2425);
    let mut s = c.scratch();
    let (mut blocked, mut free, mut boundary) = (Vec::new(), Vec::new(), 0);
    for _ in 0..5000 {
        let q: Vec<Real> = (0..dof)
            .map(|_| rng.random_range(-std::f64::consts::PI..std::f64::consts::PI))
            .collect();
        s.place(c.geometry(), model, &q);
        let gap = arm_gap(c, &s);
        if blocks(turns(model, &q)) {
            assert!(c.collides(&mut s, model, &q).is_some(), "q = {q:?}");
            assert!(gap <= 1e-5, "blocked with an arm gap of {gap} m at q = {q:?}");
            blocked.push(q);
        } else {
            assert!(gap > -1e-4, "not blocked with an arm gap of {gap} m at q = {q:?}");
            if gap > 0.01 {
                free.push(q);
            }
        }
    }
    assert!(blocked.len() >= min_blocked, "only {} of 5000 blocked", blocked.len());
    let along =
        |x: &[Real], y: &[Real], t: Real| -> Vec<Real> { x.iter().zip(y).map(|(a, b)| a + t * (b - a)).collect() };
    for (x, y) in blocked.iter().zip(&free).take(300) {
        // The arm links' contact along x → y, by bisection on the GJK gap's sign.
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            s.place(c.geometry(), model, &along(x, y, mid));
            if arm_gap(c, &s) <= 0.0 { lo = mid } else { hi = mid }
        }
        // Just inside (the test blocks only deeper than its 1e-9 m slack) and out.
        for t in [lo, hi, lo - 1e-10, lo - 1e-9, lo - 1e-8, lo - 1e-7, hi + 1e-9] {
            let q = along(x, y, t);
            if blocks(turns(model, &q)) {
                boundary += 1;
                assert!(c.collides(&mut s, model, &q).is_some(), "on the boundary, q = {q:?}");
            }
        }
    }
    assert!(boundary >= 50, "only {boundary} blocks on the boundary");
}

#[test]
fn the_arm_test_blocks_only_where_the_full_check_finds_a_contact() {
    agrees_with_the_full_check(&cell(), 500);
    agrees_with_the_full_check("[[obstacles]]\nkind = \"half-space\"\nxyz = [0, 0, 0]\n", 500);
}

/// The segment-end test ([`ArmCheck::blocks_with`]) passes the full check's and
/// GJK's tests above, its θ1-fixed poses kept across calls.
#[test]
fn the_segment_test_blocks_only_where_the_full_check_finds_a_contact() {
    for text in [
        cell(),
        "[[obstacles]]\nkind = \"half-space\"\nxyz = [0, 0, 0]\n".to_string(),
    ] {
        let (model, c) = checker(&text);
        let a = ArmCheck::new(&c, &model, 1e-12).expect("an arm check");
        assert!(a.on_segments(), "capsules against boxes and half-spaces");
        let mut scratch = SegmentScratch::default();
        test_agrees_with_the_full_check(&c, &model, 500, |cs| a.blocks_with(&c, &mut scratch, cs));
    }
}

/// Configurations sharing θ1 in runs (as an IK branch's candidates come), the
/// segment test against the posed test: the same verdict wherever the GJK gap of
/// the arm links is beyond 1e-6 m of contact, every block a contact of the full
/// check; and most verdicts are blocks and frees, so the comparison can fail.
#[test]
fn the_segment_test_keeps_the_posed_verdicts_across_shared_first_turns() {
    let (model, c) = checker(&cell());
    let a = ArmCheck::new(&c, &model, 1e-12).expect("an arm check");
    let mut scratch = SegmentScratch::default();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2427);
    let mut s = c.scratch();
    let (mut blocked, mut free) = (0, 0);
    let pi = std::f64::consts::PI;
    for _ in 0..1500 {
        let q1 = rng.random_range(-pi..pi);
        for _ in 0..4 {
            let q: Vec<Real> = std::iter::once(q1)
                .chain((1..model.dof()).map(|_| rng.random_range(-pi..pi)))
                .collect();
            let cs = turns(&model, &q);
            let fast = a.blocks_with(&c, &mut scratch, cs);
            s.place(c.geometry(), &model, &q);
            let gap = arm_gap(&c, &s);
            if fast {
                assert!(c.collides(&mut s, &model, &q).is_some(), "q = {q:?}");
            }
            if gap.abs() > 1e-6 {
                assert_eq!(fast, a.blocks(&c, cs), "q = {q:?}, arm gap {gap}");
            }
            blocked += usize::from(fast);
            free += usize::from(!fast);
        }
    }
    assert!(blocked >= 1000 && free >= 1000, "{blocked} blocked, {free} free");
}

#[test]
fn the_arm_test_needs_a_scene_and_an_unlocked_arm() {
    let (model, g) = ur5();
    let c = Checker::new(&model, Some(g.clone()), None, Scene::default(), CollisionMode::All)
        .unwrap()
        .unwrap();
    assert!(ArmCheck::new(&c, &model, 1e-12).is_none(), "no scene");
    let c = Checker::new(&model, Some(g.clone()), None, scene(&cell()), CollisionMode::SelfOnly)
        .unwrap()
        .unwrap();
    assert!(ArmCheck::new(&c, &model, 1e-12).is_none(), "self only");
    let c = Checker::new(&model, Some(g), None, scene(&cell()), CollisionMode::All)
        .unwrap()
        .unwrap();
    assert!(ArmCheck::new(&c, &model, 1e-12).is_some(), "the cell");
    let locked = crate::fault::lock_one(&model, 1, 0.0).unwrap();
    assert!(ArmCheck::new(&c, &locked, 1e-12).is_none(), "locked");
}
