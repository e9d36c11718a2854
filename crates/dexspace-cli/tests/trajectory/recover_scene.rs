//! `recover` plans around the scene's obstacles as `plan --scene` does (issue 24), its
//! lazy space's cubes blocked as the search reaches them: an obstacle at a cube the
//! unobstructed recovery passes through sends the new plan around that cube.

use crate::common::{temp_dir, write_file};
use dexspace::collision::{CollisionMode, CollisionRequest, PackageResolver};
use dexspace::grid::GridKey;
use dexspace::math::Real;
use dexspace::model::Model;
use dexspace::recover::{self, Failure, RecoverRequest, Recovered};
use std::path::Path;
use std::sync::Arc;

/// The paper arm's DH table with thin capsules over its segments (the checker needs
/// geometry; only the scene is checked).
fn paper_with_capsules(dir: &Path) -> String {
    let table = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/paper-7r.toml")).unwrap();
    let links = "\n[[links]]\nradius = 0.05\n".repeat(7);
    write_file(dir, "paper-capsules.toml", &(table + &links))
}

/// The README's recovery: joint 6 fails at the initial configuration, goal (0, −3, 1) m.
fn recovered(arm: &Model, request: &RecoverRequest) -> Recovered {
    let failure = Failure {
        q: [0.0, 90.0, 0.0, 0.0, 0.0, 90.0, 0.0]
            .map(|d: Real| d.to_radians())
            .to_vec(),
        joint: 5,
        goal: [0.0, -3.0, 1.0],
        goal_attitude: None,
    };
    let recovery = recover::recover(arm, &failure, request).expect("valid input");
    recovery.outcome.unwrap_or_else(|no| panic!("not recovered: {no}"))
}

#[test]
fn recover_plans_around_a_scene_obstacle() {
    let d = temp_dir();
    let robot = paper_with_capsules(d.path());
    let arm = Model::load(&robot).unwrap();
    let free = recovered(&arm, &RecoverRequest::default());
    let keys = &free.plan.keys;
    assert!(keys.len() > 4, "{} cubes", keys.len());
    // A 0.2 m ball at the centre of a cube in the middle of the free plan (l = 1 m:
    // centre = key · 1 m), far from its start and goal cubes.
    let middle: GridKey = keys[keys.len() / 2];
    let scene = write_file(
        d.path(),
        "ball.toml",
        &format!(
            "[[obstacles]]\nname = \"ball\"\nkind = \"sphere\"\nradius = 0.2\nxyz = [{}, {}, {}]\n",
            middle.i, middle.j, middle.k
        ),
    );
    let checks = CollisionRequest {
        mode: Some(CollisionMode::Scene),
        scene: Some(scene.into()),
        ..CollisionRequest::default()
    };
    let checker = checks
        .checker(&robot, &arm, &PackageResolver::new())
        .unwrap()
        .expect("checked");
    let request = RecoverRequest {
        checker: Some(Arc::new(checker)),
        ..RecoverRequest::default()
    };
    let around = recovered(&arm, &request);
    assert!(!around.plan.keys.contains(&middle), "the plan avoids the blocked cube");
    assert_ne!(around.plan.keys, free.plan.keys);
    // The follower checked the scene: every sample is clear of the ball.
    let clearance = around.follow.clearance.as_ref().expect("checked");
    assert!(clearance.certified && clearance.min_gap > 0.0, "{clearance:?}");
}
