//! Plans around a scene's obstacles (issue 24, "Plan"): a cube whose centre lies inside
//! an obstacle grown by its margin is blocked. Expected counts by hand from the
//! obstacles' extents and the lattice (centres `key · l`).

use crate::common::{dexspace, s, temp_dir, write_file};
use dexspace::collision::parse_scene;
use dexspace::grid::{GridKey, VoxelGrid};
use dexspace::planner::{DexteritySpace, GridSpace, ObstacleBlocked};
use std::path::Path;

/// A 10 × 10 × 5 block of 0.2 m cubes, keys 0..10 × −5..5 × 0..5, every one D = 1.
fn block() -> GridSpace {
    let grid = VoxelGrid::from_keys(0.2, GridKey::new(0, -5, 0), GridKey::new(9, 4, 4)).unwrap();
    GridSpace::from_fn(grid, |_| Some(1.0)).unwrap()
}

/// A 0.5 × 0.3 × 0.1 m box at (0.4, 0, 0.2) with margin `margin`.
fn slab(margin: f64) -> String {
    format!(
        "[[obstacles]]\nname = \"slab\"\nkind = \"box\"\nsize = [0.5, 0.3, 0.1]\nxyz = [0.4, 0, 0.2]\nmargin = {margin}\n"
    )
}

#[test]
fn a_box_blocks_exactly_the_cubes_whose_centres_it_holds() {
    let space = block();
    // x ∈ [0.15, 0.65] holds the centres 0.2, 0.4, 0.6; y ∈ [−0.15, 0.15] only 0;
    // z ∈ [0.15, 0.25] only 0.2: 3 cubes.
    let bare = parse_scene(&slab(0.0), "slab.toml", Path::new(".")).unwrap();
    let view = ObstacleBlocked::new(&space, &bare);
    assert_eq!(view.blocked(), Some(3));
    let blocked: Vec<GridKey> = (0..view.cube_count())
        .filter(|&n| !view.cube_allowed(n))
        .map(|n| view.cube_key(n))
        .collect();
    let want: Vec<GridKey> = (1..=3).map(|i| GridKey::new(i, 0, 1)).collect();
    assert_eq!(blocked, want);
    // Decided on demand (recover's lazy space): the same cubes, none counted ahead.
    let lazy = ObstacleBlocked::on_demand(&space, &bare);
    assert_eq!(lazy.blocked(), None);
    let asked: Vec<GridKey> = (0..lazy.cube_count())
        .filter(|&n| !lazy.cube_allowed(n))
        .map(|n| lazy.cube_key(n))
        .collect();
    assert_eq!(asked, want);
    // A 6 cm margin reaches y = ±0.2 (0.05 m beyond the faces) but not x = 0.8 or 0
    // (0.15 m) nor z = 0 or 0.4 (0.15 m): 3 × 3 = 9 cubes.
    let grown = parse_scene(&slab(0.06), "slab.toml", Path::new(".")).unwrap();
    assert_eq!(ObstacleBlocked::new(&space, &grown).blocked(), Some(9));
    // A floor at z = 0.1: the 10 × 10 cubes at z = 0.
    let mut floor = parse_scene("", "none.toml", Path::new(".")).unwrap();
    floor.add_floor(0.1).unwrap();
    assert_eq!(ObstacleBlocked::new(&space, &floor).blocked(), Some(100));
}

#[test]
fn plan_with_a_scene_reports_the_blocked_cubes_and_goes_around_them() {
    // The built-in UR5 has no collision geometry: the scene alone blocks tool positions.
    let dir = temp_dir();
    let map = dir.path().join("ur5.dexmap");
    let built = dexspace(&[
        "map",
        "--robot",
        "ur5",
        "--voxel",
        "0.2",
        "--samples",
        "20000",
        "--quiet",
        "--out",
        s(&map),
    ]);
    assert!(built.status.success(), "{}", String::from_utf8_lossy(&built.stderr));
    let loaded = dexspace::dexterity::mapfile::load(&map).unwrap();
    // A 0.1 m cube at (0.4, 0, 0.2): it holds exactly the centre (0.4, 0, 0.2).
    let key = loaded.key_at_point(&[0.4, 0.0, 0.2].into());
    assert!(
        loaded.dexterity(key).is_some(),
        "the test needs that cube in the workspace"
    );
    let scene = write_file(
        dir.path(),
        "cube.toml",
        "[[obstacles]]\nname = \"cube\"\nkind = \"box\"\nsize = [0.1, 0.1, 0.1]\nxyz = [0.4, 0, 0.2]\n",
    );
    let args = [
        "plan",
        "--map",
        s(&map),
        "--start",
        "0.4,-0.4,0.2",
        "--goal",
        "0.4,0.4,0.2",
        "--scene",
        &scene,
        "--json",
    ];
    let out = dexspace(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["blocked_by_obstacles"], 1, "{v}");
    for p in v["path"].as_array().unwrap() {
        let at = [p[0].as_f64().unwrap(), p[1].as_f64().unwrap(), p[2].as_f64().unwrap()];
        let d = (at[0] - 0.4).abs().max(at[1].abs()).max((at[2] - 0.2).abs());
        assert!(d > 1e-9, "the path goes through the blocked cube: {v}");
    }
}
