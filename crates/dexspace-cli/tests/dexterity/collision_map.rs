//! Collision checks in maps and IK (issue 24), on arms whose answers follow by hand:
//! the expected cubes and solutions are derived in the comments from the geometry,
//! never taken from the code under test.
use crate::common;

use common::{dexspace, stdout_of, temp_dir};
use dexspace::dexterity::{DexterityMap, mapfile};
use dexspace::grid::GridKey;
use std::path::Path;

/// A planar 3R arm (modified DH, unit links along x at q = 0, joints about z, ±180°)
/// with a sphere of radius 0.3 m on the base (row 1's empty segments), a thin
/// capsule over the upper arm (row 2; it only makes the base and the tool
/// non-adjacent) and a sphere of radius 0.15 m on the tool, 1 m past joint 3.
const PLANAR_SPHERES: &str = r#"name = "planar-spheres"
convention = "modified-dh"
[[joints]]
a = 0.0
alpha = 0.0
d = 0.0
theta = 0.0
[[joints]]
a = 1.0
alpha = 0.0
d = 0.0
theta = 0.0
[[joints]]
a = 1.0
alpha = 0.0
d = 0.0
theta = 0.0
[tool]
xyz = [1, 0, 0]
[[links]]
radius = 0.3
[[links]]
radius = 0.001
[[links]]
[tool_shape]
kind = "sphere"
radius = 0.15
"#;

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

fn build(args: &[&str], out: &Path) -> DexterityMap {
    let o = dexspace(&[args, &["--quiet", "--out", out.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    mapfile::load(out).expect("the map just written")
}

#[test]
fn self_collision_blocks_exactly_the_cubes_where_the_tool_meets_the_base() {
    // Every solution puts the tool sphere's centre on the target p, so the base
    // sphere (0.3 m) and the tool sphere (0.15 m) touch iff |p| ≤ 0.45 m: those
    // targets are reached kinematically (|p| ≤ 3 m with unit links and full-turn
    // joints) and blocked only by self-collision. The only checked pair is
    // base–tool (`--acm-samples 0`: the matrix disables only the adjacent pairs
    // base–upper arm and upper arm–tool, and none touches at q = 0, tool at (3, 0, 0)).
    // With 0.25 m cubes the centres at z = 0 with |p| ≤ 0.45 are the keys with
    // i² + j² ≤ 3.24: (0, 0), (±1, 0), (0, ±1), (±1, ±1), 9 cubes; the next ring
    // (|p| = 0.5 m) clears by 0.05 m.
    let dir = temp_dir();
    let robot = write(dir.path(), "planar.toml", PLANAR_SPHERES);
    let common = [
        "map",
        "--robot",
        &robot,
        "--voxel",
        "0.25",
        "--attitudes",
        "position",
        "--samples",
        "20000",
    ];
    let free = build(
        &[&common[..], &["--collision", "none"]].concat(),
        &dir.path().join("n.dexmap"),
    );
    let checked = build(
        &[&common[..], &["--collision", "self", "--acm-samples", "0"]].concat(),
        &dir.path().join("s.dexmap"),
    );
    assert!(free.header().collision.is_none() && free.blocked().is_none());
    assert_eq!(checked.header().collision.as_ref().unwrap().mode.to_string(), "self");
    let near = |k: GridKey| k.k == 0 && k.i * k.i + k.j * k.j <= 3;
    let mut blocked_cubes = 0;
    for (n, cell) in free.cells().iter().enumerate() {
        let key = cell.key;
        let kinematic = free.cell_dexterity(n);
        if near(key) {
            assert_eq!(kinematic, 1.0, "cube {key}: reachable kinematically");
            assert_eq!(checked.dexterity(key), Some(0.0), "cube {key}");
            assert_eq!(checked.cell_blocked(key), Some(1), "cube {key}");
            blocked_cubes += 1;
        } else {
            assert_eq!(checked.dexterity(key), Some(kinematic), "cube {key}");
            assert_eq!(checked.cell_blocked(key), Some(0), "cube {key}");
        }
    }
    assert_eq!(blocked_cubes, 9);
    assert_eq!(checked.stats().collision_blocked, 9);
}

#[test]
fn a_floor_removes_exactly_the_cubes_below_it() {
    // The gantry with the Z-Y-Z wrist (tests/fixtures/gantry_zyz.toml): the tool is
    // at (q3, -q2, q1) with every |q| ≤ 1.6 m and the wrist turns it freely, so D = 1
    // at the 1 m cube centres with |coordinate| ≤ 1 and 0 outside. A 0.1 m sphere on
    // the tool (the only geometry: no self pairs) and a floor at z = -0.5: the sphere
    // at a centre with z = -1 spans [-1.1, -0.9], below the floor's top, for every
    // solution and attitude; at z = 0 it spans [-0.1, 0.1], 0.4 m clear (so it is not
    // exempt either: at q = 0 the tool is at the origin). So exactly the 9 reachable
    // cubes of the layer z = -1 lose every attitude, all of them blocked by
    // collision, and every other cube keeps its D.
    let dir = temp_dir();
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/gantry_zyz.toml");
    let text = std::fs::read_to_string(fixture).unwrap()
        + "[[links]]\n[[links]]\n[[links]]\n[[links]]\n[[links]]\n[[links]]\n"
        + "[tool_shape]\nkind = \"sphere\"\nradius = 0.1\n";
    let robot = write(dir.path(), "gantry.toml", &text);
    let common = [
        "map",
        "--robot",
        &robot,
        "--voxel",
        "1",
        "--attitudes",
        "euler:120",
        "--samples",
        "20000",
    ];
    let free = build(
        &[&common[..], &["--collision", "none"]].concat(),
        &dir.path().join("n.dexmap"),
    );
    let floor = build(
        &[&common[..], &["--floor", "-0.5"]].concat(),
        &dir.path().join("f.dexmap"),
    );
    let attitudes = 27;
    assert_eq!(floor.attitude_count(), attitudes);
    assert_eq!(floor.header().collision.as_ref().unwrap().mode.to_string(), "all");
    let inside = |k: GridKey| k.i.abs() <= 1 && k.j.abs() <= 1 && k.k.abs() <= 1;
    let mut removed = 0;
    for (n, cell) in free.cells().iter().enumerate() {
        let key = cell.key;
        assert_eq!(
            free.cell_dexterity(n),
            if inside(key) { 1.0 } else { 0.0 },
            "cube {key}"
        );
        if inside(key) && key.k == -1 {
            assert_eq!(floor.dexterity(key), Some(0.0), "cube {key}");
            assert_eq!(floor.cell_blocked(key), Some(attitudes as u32), "cube {key}");
            removed += 1;
        } else {
            assert_eq!(floor.dexterity(key), Some(free.cell_dexterity(n)), "cube {key}");
            assert_eq!(floor.cell_blocked(key), Some(0), "cube {key}");
        }
    }
    assert_eq!(removed, 9);
    assert_eq!(floor.stats().collision_blocked, 9 * attitudes as u64);
    // `query` reports a cube's blocked count (the map file keeps it).
    let f = dir.path().join("f.dexmap");
    let q = common::json_of(&["query", "--map", f.to_str().unwrap(), "--point", "0,0,-1", "--json"]);
    assert_eq!(q["dexterity"], 0.0);
    assert_eq!(q["blocked_by_collision"], attitudes);
}

#[test]
fn shards_built_with_other_collision_checks_do_not_merge() {
    // Two shards of one map, one built with a floor at -0.5 m and one at -0.6 m:
    // their headers record different checker fingerprints, so `merge` refuses them
    // (one error line naming the differing field, exit 2); with the same floor they merge.
    let dir = temp_dir();
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/gantry_zyz.toml");
    let text = std::fs::read_to_string(fixture).unwrap() + "[tool_shape]\nkind = \"sphere\"\nradius = 0.1\n";
    let robot = write(dir.path(), "gantry.toml", &text);
    let part = |shard: &str, floor: &str, name: &str| {
        let out = dir.path().join(name);
        let args = [
            "map",
            "--robot",
            &robot,
            "--voxel",
            "1",
            "--attitudes",
            "euler:120",
            "--samples",
            "5000",
            "--quiet",
            "--shard",
            shard,
            "--floor",
            floor,
            "--out",
            out.to_str().unwrap(),
        ];
        let o = dexspace(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out.to_str().unwrap().to_string()
    };
    let (a, b, c) = (
        part("0/2", "-0.5", "a"),
        part("1/2", "-0.6", "b"),
        part("1/2", "-0.5", "c"),
    );
    let merged = dir.path().join("m.dexmap");
    let o = dexspace(&["merge", "--out", merged.to_str().unwrap(), &a, &b]);
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("collision"), "{stderr}");
    assert!(!merged.exists());
    let o = dexspace(&["merge", "--out", merged.to_str().unwrap(), &a, &c]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn ik_all_drops_the_elbow_branch_that_passes_through_an_obstacle() {
    // The planar arm at the tool pose (2, 1, 0), tool x along world x: the wrist
    // (joint 3) is at (1, 1), 1 m back along x, and the elbow at a unit distance
    // from the origin and from the wrist: (1, 0) or (0, 1). Branch A (elbow (1, 0)):
    // q = (0°, 90°, -90°); branch B (elbow (0, 1)): q = (90°, -90°, 0°). A sphere
    // obstacle of radius 0.1 m at (0, 0.5, 0) lies on B's upper arm capsule (the
    // segment (0, 0)–(0, 1)) and 0.5 m from A's (the segment (0, 0)–(1, 0)); the
    // base sphere clears it by 0.5 - 0.3 - 0.1 = 0.1 m and the tool sphere at (2, 1)
    // by more; at q = 0 (the arm along x) the same 0.5 m and 0.1 m, so nothing is
    // exempt. Only the scene is checked: one of the two solutions is dropped, the
    // one kept is A.
    let dir = temp_dir();
    let robot = write(dir.path(), "planar.toml", PLANAR_SPHERES);
    let scene = write(
        dir.path(),
        "scene.toml",
        "[[obstacles]]\nname = \"post\"\nkind = \"sphere\"\nradius = 0.1\nxyz = [0, 0.5, 0]\n",
    );
    let args = [
        "ik",
        "--robot",
        &robot,
        "--pose",
        "2,1,0,0,0,0",
        "--ik",
        "numeric",
        "--restarts",
        "32",
        "--all",
    ];
    let free = dexspace(&[&args[..], &["--collision", "none"]].concat());
    assert!(free.status.success());
    let all: serde_json::Value = serde_json::from_str(&stdout_of(&free)).unwrap();
    assert_eq!(all.as_array().unwrap().len(), 2, "{all}");
    let o = dexspace(&[&args[..], &["--collision", "scene", "--scene", &scene]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let kept: serde_json::Value = serde_json::from_str(&stdout_of(&o)).unwrap();
    let kept = kept.as_array().unwrap();
    assert_eq!(kept.len(), 1, "{kept:?}");
    let q: Vec<f64> = kept[0]["q_deg"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for (got, want) in q.iter().zip([0.0, 90.0, -90.0]) {
        assert!((got - want).abs() < 1e-3, "{q:?}");
    }
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("dropped_in_collision: 1 of 2 solutions") && stderr.contains("obstacle `post`"),
        "{stderr}"
    );
    // The single answer keeps searching past the colliding branch: it is A.
    let one = [
        "ik",
        "--robot",
        &robot,
        "--pose",
        "2,1,0,0,0,0",
        "--ik",
        "numeric",
        "--collision",
        "scene",
    ];
    let o = dexspace(&[&one[..], &["--scene", &scene, "--json"]].concat());
    assert!(o.status.success(), "{}", stdout_of(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout_of(&o)).unwrap();
    assert_eq!(v["converged"], true);
    for (got, want) in v["q_deg"].as_array().unwrap().iter().zip([0.0, 90.0, -90.0]) {
        assert!((got.as_f64().unwrap() - want).abs() < 1e-3, "{v}");
    }
    // A post at (2, 1.2, 0) touches the tool sphere at the target (0.2 m apart,
    // radii 0.1 + 0.15), so every solution collides; at q = 0 the tool at (3, 0, 0)
    // is 1.56 m from it and the upper arm over 1 m: nothing is exempt.
    let at_tool = write(
        dir.path(),
        "at_tool.toml",
        "[[obstacles]]\nname = \"tool post\"\nkind = \"sphere\"\nradius = 0.1\nxyz = [2, 1.2, 0]\n",
    );
    let o = dexspace(&[&one[..], &["--scene", &at_tool]].concat());
    assert_eq!(o.status.code(), Some(1), "{}", stdout_of(&o));
    let text = stdout_of(&o);
    assert!(text.starts_with("no collision-free solution"), "{text}");
    assert!(text.contains("link `tool` and obstacle `tool post`"), "{text}");
}

#[test]
fn the_paper_arm_without_geometry_maps_as_before() {
    // The paper arm has no geometry: the default mode is `none`, so the map is the
    // kinematic one byte for byte (no collision key in its header, no blocked
    // section), and asking for checks on it is one error line, exit 2.
    let dir = temp_dir();
    let (a, b) = (dir.path().join("a.dexmap"), dir.path().join("b.dexmap"));
    let args = ["map", "--lock", "6=149", "--voxel", "2", "--samples", "20000"];
    build(&args, &a);
    build(&[&args[..], &["--collision", "none"]].concat(), &b);
    let (ba, bb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(ba, bb);
    let text = String::from_utf8_lossy(&ba);
    assert!(!text.contains("\"collision\"") && !text.contains("\"blocked\""));
    let o = dexspace(
        &[
            &args[..],
            &[
                "--collision",
                "all",
                "--out",
                dir.path().join("c.dexmap").to_str().unwrap(),
            ],
        ]
        .concat(),
    );
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("no collision geometry"), "{stderr}");
}
