//! Collision-checked following (issue 24, "Follow and recover"): every sample free, the
//! motion between samples certified by the swept bound, the trajectory's clearance.
//!
//! Expected values come from outside the code under test: gaps by hand from the test's
//! own sphere geometry, and the CLI's trajectories re-checked with the library's
//! `Checker` at every sample and densely between samples (joint-space interpolation),
//! independent of the swept bound.

use crate::common::{dexspace, s, temp_dir, write_file};
use dexspace::collision::{Body, Checker, CollisionMode, CollisionRequest, LinkSpec, PackageResolver, RobotGeometry};
use dexspace::collision::{Shape, parse_scene};
use dexspace::math::{Pose, Real, Translation3, rot_z};
use dexspace::model::Model;
use dexspace::trajectory::{AttitudePolicy, FailureReason, FollowOptions, FollowOutcome, follow, follow_checked};
use std::path::Path;

/// The planar 3R arm with unit links (along x at q = 0), a sphere of radius 0.1 on its
/// base and one on its tool, checked against `scene`.
fn planar_arm(scene: &str) -> (Model, Checker) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/planar3r-unit.toml");
    let model = Model::load(path.to_str().unwrap()).unwrap();
    let sphere = || Body {
        shape: Shape::sphere(0.1).unwrap(),
        pose: Pose::from_parts(Translation3::new(0.0, 0.0, 0.0), Default::default()),
    };
    let link = |name: &str, frame, parent| LinkSpec {
        name: name.into(),
        frame,
        bodies: vec![sphere()],
        parent,
    };
    let links = vec![link("base", 0, None), link("tip", model.dof() + 1, Some(0))];
    let geometry = RobotGeometry::new(&model, links).unwrap();
    let scene = parse_scene(scene, "scene.toml", Path::new(".")).unwrap();
    let checker = Checker::new(&model, Some(geometry), None, scene, CollisionMode::All)
        .unwrap()
        .unwrap();
    (model, checker)
}

fn ball(x: Real, y: Real, radius: Real) -> String {
    format!("[[obstacles]]\nname = \"ball\"\nkind = \"sphere\"\nradius = {radius}\nxyz = [{x}, {y}, 0]\n")
}

/// The tool along x from (2, 0, 0) to (2.5, 0, 0), attitude fixed at Rz(0).
const LINE: [[Real; 3]; 2] = [[2.0, 0.0, 0.0], [2.5, 0.0, 0.0]];

#[test]
fn a_motion_through_a_ball_between_two_free_samples_is_refused() {
    // One 0.5 m step (the jump limit raised so two samples suffice): the tip sphere
    // (0.1) is 0.25 − 0.1 − 0.1 = 0.05 m from the ball at (2.25, 0, 0) at both ends.
    let (model, checker) = planar_arm(&ball(2.25, 0.0, 0.1));
    let options = FollowOptions {
        step: 0.5,
        max_joint_jump: 1.5,
        ..FollowOptions::default()
    };
    let plain = follow(&model, &LINE, AttitudePolicy::Fixed(rot_z(0.0)), &options).unwrap();
    assert!(plain.followed() && plain.samples.len() == 2, "{:?}", plain.outcome);
    let mut scratch = checker.scratch();
    for sample in &plain.samples {
        let gap = checker.clearance(&mut scratch, &model, &sample.q).gap;
        assert!((gap - 0.05).abs() < 1e-6, "end gap {gap}");
    }
    // The joint-space midpoint: the tip is within a few cm of the line's middle, inside.
    let mid: Vec<Real> = plain.samples[0]
        .q
        .iter()
        .zip(&plain.samples[1].q)
        .map(|(a, b)| (a + b) / 2.0)
        .collect();
    assert!(checker.collides(&mut scratch, &model, &mid).is_some());
    let checked = follow_checked(
        &model,
        &LINE,
        AttitudePolicy::Fixed(rot_z(0.0)),
        &options,
        Some(&checker),
    )
    .unwrap();
    let FollowOutcome::Failed { reason, s, .. } = &checked.outcome else {
        panic!("followed through the ball: {:?}", checked.clearance)
    };
    assert!((s - 0.5).abs() < 1e-9, "refused at the second sample, s = {s}");
    let FailureReason::Collision { contact, between, .. } = reason else {
        panic!("{reason}")
    };
    assert!(*between, "{reason}");
    assert_eq!(contact, "link `tip` and obstacle `ball`");
}

#[test]
fn the_minimum_clearance_of_a_line_past_a_ball_is_the_hand_computed_one() {
    // The ball 1 m beside the line's middle: the tip is √((x − 2.25)² + 1) − 0.3 from
    // it, least (0.7 m) at x = 2.25, the 26th sample (s = 0.25 m) of 1 cm steps; the
    // base is √(2.25² + 1) − 0.3 ≈ 2.16 m away.
    let (model, checker) = planar_arm(&ball(2.25, 1.0, 0.2));
    let policy = AttitudePolicy::Fixed(rot_z(0.0));
    let result = follow_checked(&model, &LINE, policy, &FollowOptions::default(), Some(&checker)).unwrap();
    assert!(result.followed(), "{:?}", result.outcome);
    let c = result.clearance.expect("a checked trajectory reports its clearance");
    assert!((c.min_gap - 0.7).abs() < 1e-9, "{c:?}");
    assert_eq!(
        (c.sample, c.pair.as_deref()),
        (25, Some("link `tip` and obstacle `ball`"))
    );
    assert!((c.s - 0.25).abs() < 1e-9);
    assert!(
        c.certified && c.swept_lower_bound > 0.0 && c.swept_lower_bound <= 0.7,
        "{c:?}"
    );
    // Without a checker nothing is reported.
    let plain = follow(
        &model,
        &LINE,
        AttitudePolicy::Fixed(rot_z(0.0)),
        &FollowOptions::default(),
    )
    .unwrap();
    assert_eq!(plain.clearance, None);
}

/// The checker `--collision all --scene SCENE` builds for robots/ur5-collision.toml.
fn ur5_checker(scene: &Path) -> (Model, Checker) {
    let robot = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/ur5-collision.toml");
    let model = Model::load(robot).unwrap();
    let request = CollisionRequest {
        mode: Some(CollisionMode::All),
        scene: Some(scene.to_path_buf()),
        ..CollisionRequest::default()
    };
    let checker = request
        .checker(robot, &model, &PackageResolver::new())
        .unwrap()
        .unwrap();
    (model, checker)
}

/// The joint columns (deg → rad) of a trajectory CSV `follow --out` wrote.
fn trajectory_rows(path: &Path, dof: usize) -> Vec<Vec<Real>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .map(|line| {
            let cells: Vec<Real> = line.split(',').map(|c| c.parse().unwrap()).collect();
            cells[cells.len() - dof..].iter().map(|d| d.to_radians()).collect()
        })
        .collect()
}

/// Configurations in contact at the rows and at `between` points between each pair.
fn contacts(checker: &Checker, model: &Model, rows: &[Vec<Real>], between: usize) -> usize {
    let mut scratch = checker.scratch();
    let mut hits = 0;
    for (i, q) in rows.iter().enumerate() {
        hits += usize::from(checker.collides(&mut scratch, model, q).is_some());
        let Some(next) = rows.get(i + 1) else { break };
        for k in 1..between {
            let t = k as Real / between as Real;
            let mid: Vec<Real> = q.iter().zip(next).map(|(a, b)| a + t * (b - a)).collect();
            hits += usize::from(checker.collides(&mut scratch, model, &mid).is_some());
        }
    }
    hits
}

/// `follow` on a map of ur5-collision along y at x = 0.4 m, z = 0.2 m, the tool down.
fn follow_ur5(map: &Path, scene: &str, extra: &[&str]) -> std::process::Output {
    let robot = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/ur5-collision.toml");
    let mut args = vec![
        "follow",
        "--map",
        s(map),
        "--robot",
        robot,
        "--start",
        "0.4,-0.4,0.2",
        "--goal",
        "0.4,0.4,0.2",
    ];
    args.extend(["--attitude", "0,180,0", "--scene", scene]);
    args.extend(extra);
    dexspace(&args)
}

#[test]
fn follow_on_ur5_collision_refuses_a_path_through_a_box_and_certifies_one_past_it() {
    let dir = temp_dir();
    let robot = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/ur5-collision.toml");
    let map = dir.path().join("ur5c.dexmap");
    let built = dexspace(&[
        "map",
        "--robot",
        robot,
        "--voxel",
        "0.2",
        "--samples",
        "20000",
        "--quiet",
        "--out",
        s(&map),
    ]);
    assert!(built.status.success(), "{}", String::from_utf8_lossy(&built.stderr));
    // A 10 cm box (1 cm margin) under the path's middle: the tool, 0.2 m up and
    // pointing down, reaches below its top (0.15 m).
    let scene = write_file(
        dir.path(),
        "box.toml",
        "[[obstacles]]\nname = \"box\"\nkind = \"box\"\nsize = [0.1, 0.1, 0.1]\nxyz = [0.4, 0.0, 0.1]\nmargin = 0.01\n",
    );
    let (model, checker) = ur5_checker(Path::new(&scene));
    let unchecked = dir.path().join("unchecked.csv");
    let out = follow_ur5(&map, &scene, &["--collision", "none", "--out", s(&unchecked)]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rows = trajectory_rows(&unchecked, model.dof());
    assert!(
        contacts(&checker, &model, &rows, 1) > 0,
        "the unchecked path must hit the box"
    );
    let out = follow_ur5(&map, &scene, &["--collision", "all"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(
        text.contains("cannot follow the path") && text.contains("obstacle `box`"),
        "{text}"
    );
    // The same box 0.3 m aside: followed, and free at every row and densely between.
    let aside = write_file(
        dir.path(),
        "aside.toml",
        "[[obstacles]]\nname = \"box\"\nkind = \"box\"\nsize = [0.1, 0.1, 0.1]\nxyz = [0.7, 0.0, 0.1]\nmargin = 0.01\n",
    );
    let (model, checker) = ur5_checker(Path::new(&aside));
    let checked = dir.path().join("checked.csv");
    let out = follow_ur5(&map, &aside, &["--out", s(&checked), "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stdout));
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["clearance"]["certified"], true, "{summary}");
    assert!(summary["clearance"]["min_gap"].as_f64().unwrap() > 0.0);
    let rows = trajectory_rows(&checked, model.dof());
    assert_eq!(contacts(&checker, &model, &rows, 20), 0);
}
