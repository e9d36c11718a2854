//! [`WristCheck`] against the base-placed full check and GJK distances.

use super::*;
use crate::collision::{CollisionMode, Scene, signed_gap};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::collision::test_fixtures::{robots, scene, ur5};

/// The smallest gap (m, margin subtracted) of the wrist links (frames 4 and 5)
/// to the non-exempt obstacles, from GJK distances of the base-placed bodies.
fn wrist_gap(c: &Checker, scratch: &super::super::Scratch, dof: usize) -> Real {
    let g = c.geometry();
    let mut best = Real::INFINITY;
    for (li, link) in g.links().iter().enumerate() {
        if link.frame() + 1 != dof && link.frame() + 2 != dof {
            continue;
        }
        for (oi, o) in c.scene().obstacles().iter().enumerate() {
            if c.exempt().contains(&(li, oi)) {
                continue;
            }
            for bi in 0..link.bodies().len() {
                let pose = scratch.body_pose(g, li, bi);
                let gap = signed_gap(&link.bodies()[bi].shape, pose, &o.shape, &o.pose) - o.margin;
                best = best.min(gap);
            }
        }
    }
    best
}

/// Random configurations: where the wrist test blocks, the full check finds a
/// contact and a wrist link's GJK gap is at most the slack; where a wrist link is
/// 1e-4 m deep, the test blocks.
fn agrees_with_the_full_check(scene_text: &str, min_blocked: usize) {
    let (model, g) = ur5();
    let c = Checker::new(&model, Some(g), None, scene(scene_text), CollisionMode::All)
        .unwrap()
        .unwrap();
    let (position, orientation) = (1e-6, 1e-6);
    let w = WristCheck::new(&c, &model, position, orientation).expect("a wrist check");
    let dof = model.dof();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(24);
    let mut s = c.scratch();
    let mut blocked = 0;
    for _ in 0..5000 {
        let q: Vec<Real> = (0..dof)
            .map(|_| rng.random_range(-std::f64::consts::PI..std::f64::consts::PI))
            .collect();
        s.place(c.geometry(), &model, &q);
        let tool = s.frames()[dof + 1];
        let gap = wrist_gap(&c, &s, dof);
        let blocks = w.blocks(&c, &tool, [q[dof - 2], q[dof - 1]]);
        if blocks {
            blocked += 1;
            assert!(c.collides(&mut s, &model, &q).is_some(), "q = {q:?}");
            assert!(gap <= 1e-5, "blocked with a wrist gap of {gap} m at q = {q:?}");
        } else {
            assert!(gap > -1e-4, "not blocked with a wrist gap of {gap} m at q = {q:?}");
        }
    }
    assert!(blocked >= min_blocked, "only {blocked} of 5000 blocked");
}

#[test]
fn the_wrist_test_blocks_only_where_the_full_check_finds_the_wrist_in_contact() {
    agrees_with_the_full_check("[[obstacles]]\nkind = \"half-space\"\nxyz = [0, 0, 0]\n", 100);
    // The cell with a floor under the table (the boxes alone get no wrist test).
    let cell = std::fs::read_to_string(robots().join("cell-scene.toml")).unwrap();
    agrees_with_the_full_check(
        &format!("{cell}\n[[obstacles]]\nkind = \"half-space\"\nxyz = [0, 0, -0.05]\n"),
        100,
    );
}

#[test]
fn the_wrist_test_needs_a_scene_and_an_unlocked_arm() {
    let (model, g) = ur5();
    let c = Checker::new(&model, Some(g.clone()), None, Scene::default(), CollisionMode::All)
        .unwrap()
        .unwrap();
    assert!(WristCheck::new(&c, &model, 1e-6, 1e-6).is_none(), "no scene");
    let cell = std::fs::read_to_string(robots().join("cell-scene.toml")).unwrap();
    let c = Checker::new(&model, Some(g.clone()), None, scene(&cell), CollisionMode::All)
        .unwrap()
        .unwrap();
    assert!(WristCheck::new(&c, &model, 1e-6, 1e-6).is_none(), "boxes only");
    let floor = scene("[[obstacles]]\nkind = \"half-space\"\nxyz = [0, 0, 0]\n");
    let c = Checker::new(&model, Some(g.clone()), None, floor.clone(), CollisionMode::SelfOnly)
        .unwrap()
        .unwrap();
    assert!(WristCheck::new(&c, &model, 1e-6, 1e-6).is_none(), "self only");
    let c = Checker::new(&model, Some(g), None, floor, CollisionMode::All)
        .unwrap()
        .unwrap();
    let locked = crate::fault::lock_one(&model, 1, 0.0).unwrap();
    assert!(WristCheck::new(&c, &locked, 1e-6, 1e-6).is_none(), "locked");
}
