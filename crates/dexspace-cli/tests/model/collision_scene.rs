//! Scene files (issue 24 item 3): parsed and validated into a `Scene`, bad input named
//! by file, field and value; the floor and a box against robots/ur5-collision.toml
//! at distances derived by hand.
use crate::common;

use common::{temp_dir, write_file};
use dexspace::collision::{
    PackageResolver, Scene, Scratch, Shape, load_geometry, load_scene, parse_scene, scene_clearance,
};
use dexspace::math::{Real, Vector3};
use dexspace::model::Model;
use std::path::Path;

const EPS: Real = 1e-12;

fn error_of(text: &str) -> String {
    parse_scene(text, "s.toml", Path::new(".")).unwrap_err().to_string()
}

#[test]
fn scenes_parse_every_kind_with_pose_and_margin() {
    let dir = temp_dir();
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    std::fs::write(dir.path().join("t.obj"), obj).unwrap();
    let text = r#"
[[obstacles]]
name = "table"
kind = "box"
size = [1.0, 0.6, 0.05]
xyz = [0.5, 0, 0.3]
zyx = [90, 0, 0]
margin = 0.02
[[obstacles]]
kind = "sphere"
radius = 0.1
[[obstacles]]
kind = "capsule"
radius = 0.1
length = 0.4
[[obstacles]]
kind = "cylinder"
radius = 0.1
length = 0.4
[[obstacles]]
kind = "mesh"
file = "t.obj"
scale = [2, 2, 2]
[[obstacles]]
kind = "half-space"
"#;
    let path = write_file(dir.path(), "scene.toml", text);
    let scene = load_scene(Path::new(&path)).unwrap();
    let o = scene.obstacles();
    assert_eq!(o.len(), 6);
    assert_eq!(o[0].name, "table");
    assert_eq!(o[1].name, "obstacle 2");
    assert_eq!(o[0].shape, Shape::cuboid(Vector3::new(1.0, 0.6, 0.05)).unwrap());
    assert!((o[0].margin - 0.02).abs() < EPS);
    // Z-Y-X 90° about z: x maps to y.
    let x = o[0].pose.rotation * Vector3::x();
    assert!((x - Vector3::y()).norm() < EPS);
    assert_eq!(o[5].shape, Shape::HalfSpace);
    assert!(matches!(o[4].shape, Shape::Convex { .. }));
}

#[test]
fn scenes_refuse_nan_negative_sizes_and_unknown_kinds() {
    let msg = error_of("[[obstacles]]\nkind = \"sphere\"\nradius = nan\n");
    assert!(
        msg.contains("s.toml: field `obstacles[1].radius`") && msg.contains("NaN"),
        "{msg}"
    );
    let msg = error_of("[[obstacles]]\nkind = \"box\"\nsize = [1, -2, 1]\n");
    assert!(
        msg.contains("obstacles[1].size") && msg.contains("-2 must be positive"),
        "{msg}"
    );
    let msg = error_of("[[obstacles]]\nkind = \"sphere\"\nradius = 1\n[[obstacles]]\nkind = \"cone\"\n");
    assert!(
        msg.contains("obstacles[2].kind") && msg.contains("unknown kind `cone`"),
        "{msg}"
    );
    let msg = error_of("[[obstacles]]\nkind = \"sphere\"\nradius = 1\nxyz = [0, nan, 0]\n");
    assert!(msg.contains("obstacles[1].xyz"), "{msg}");
    let msg = error_of("[[obstacles]]\nkind = \"sphere\"\nradius = 1\nmargin = -0.1\n");
    assert!(msg.contains("obstacles[1].margin") && msg.contains("-0.1"), "{msg}");
    let msg = error_of("[[obstacles]]\nkind = \"sphere\"\nradius = 1\ncolour = \"red\"\n");
    assert!(msg.contains("colour"), "{msg}");
    let msg = error_of("[[obstacles]]\nkind = \"mesh\"\nfile = \"missing.stl\"\n");
    assert!(msg.contains("missing.stl"), "{msg}");
    assert!(Scene::default().add_floor(Real::NAN).is_err());
}

#[test]
fn the_floor_and_a_box_against_the_ur5_at_hand_computed_gaps() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/ur5-collision.toml");
    let robot = path.to_str().unwrap();
    let model = Model::load(robot).unwrap();
    let g = load_geometry(robot, &model, &PackageResolver::new()).unwrap().unwrap();
    let mut sc = Scratch::new(&g);
    sc.place(&g, &model, &[0.0; 6]);
    // At q = 0 the base column (z from 0 to d1, radius 0.075) reaches lowest, to
    // z = -0.075; link 5's capsule ends higher, at z = d1 - d5 - 0.045 = -0.0505. A
    // floor 0.2 m below the base: gap 0.2 - 0.075.
    let mut scene = Scene::default();
    scene.add_floor(-0.2).unwrap();
    let (gap, pair) = scene_clearance(&g, &sc, &scene);
    assert!((gap - (0.2 - 0.075)).abs() < EPS, "{gap}");
    assert_eq!(pair.map(|p| g.links()[p.0].name()), Some("link1"));
    // The floor at z = 0 touches the column: contact (the base stands on it).
    let mut on_floor = Scene::default();
    on_floor.add_floor(0.0).unwrap();
    assert!((scene_clearance(&g, &sc, &on_floor).0 - (-0.075)).abs() < EPS);
    // A 0.1 m cube centred 0.5 m above the forearm's middle (x = -(a2 + a3/2), z = d1),
    // margin 0.01: gap 0.5 - 0.05 - 0.05 (forearm radius) - 0.01.
    let x = -(0.425 + 0.39225 / 2.0);
    let text = format!(
        "[[obstacles]]\nkind = \"box\"\nsize = [0.1, 0.1, 0.1]\nxyz = [{x}, 0, {}]\nmargin = 0.01\n",
        0.089159 + 0.5
    );
    let boxed = parse_scene(&text, "s.toml", Path::new(".")).unwrap();
    let (gap, pair) = scene_clearance(&g, &sc, &boxed);
    assert!((gap - (0.5 - 0.05 - 0.05 - 0.01)).abs() < 1e-9, "{gap}");
    assert_eq!(pair.map(|p| g.links()[p.0].name()), Some("link3"));
}
