//! The viewer draws the scene and the link geometry (issue 24 item 4), in headless
//! Chromium: a map of robots/ur5-collision.toml in robots/cell-scene.toml (a table and a
//! box with a margin) and the arm along a trajectory. The page must be ready without
//! errors, report the meshes it put in its scene graph (`<body data-collision>`: 6
//! capsules of 3 meshes each, 2 obstacles, 1 margin shell), and with every cube hidden
//! (`#dmin=1.01`) the screenshot must show the link shapes' blue and the obstacles'
//! orange.
use crate::common;

use super::view::{HEIGHT, WIDTH, browse, console_errors, decode_png, page_status};
use common::{CELL_SCENE as CELL, UR5_COLLISION as UR5, succeeds};

/// The viewer page of a small capsule-UR5 map in the cell, with the arm following a
/// path of that map, written into `dir`; returns the page's path.
fn cell_page(dir: &std::path::Path) -> String {
    let p = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let (map, traj, html) = (p("ur5.dexmap"), p("traj.csv"), p("cell.html"));
    common::ur5_collision_map(&map, "2000");
    succeeds(&[
        "follow",
        "--map",
        &map,
        "--robot",
        UR5,
        "--start",
        "0.3,0.3,0.3",
        "--goal",
        "0.3,-0.3,0.3",
        "--out",
        &traj,
    ]);
    let said = succeeds(&[
        "view",
        "--map",
        &map,
        "--robot",
        UR5,
        "--scene",
        CELL,
        "--trajectory",
        &traj,
        "--out",
        &html,
    ]);
    assert!(said.contains("2 obstacles, 6 links with shapes"), "{said}");
    html
}

#[test]
fn the_cell_and_the_moving_link_shapes_render_in_headless_chromium() {
    if crate::skipped(crate::SKIP_VIEW, "Chromium") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let html = cell_page(dir.path());
    let shot = dir.path().join("cell.png");
    let run = browse(
        &format!("file://{html}#dmin=1.01&sample=3"),
        &dir.path().join("profile"),
        &["--dump-dom".to_string(), format!("--screenshot={}", shot.display())],
    );
    let (status, errors) = page_status(&run.stdout);
    assert_eq!(errors.trim(), "", "the page reported errors");
    assert_eq!(status, "ready", "the page did not finish drawing");
    let console = console_errors(&run.stderr);
    assert!(console.is_empty(), "console errors: {console:#?}");
    assert!(
        run.stdout
            .contains(r#"data-collision="links 18 obstacles 2 margins 1""#),
        "the scene graph lacks collision meshes: {}",
        run.stdout
            .split("<body")
            .nth(1)
            .and_then(|b| b.split('>').next())
            .unwrap_or("")
    );
    for toggle in ["show-link", "show-obstacle", "show-margin"] {
        assert!(run.stdout.contains(&format!(r#"id="{toggle}""#)), "no toggle {toggle}");
    }
    assert!(
        run.stdout.contains("box: box, margin 0.02 m"),
        "the legend lacks the box"
    );
    assert!(run.stdout.contains("(moving with the arm)"));
    let (w, h, px) = decode_png(&shot);
    assert_eq!((w, h), (WIDTH, HEIGHT));
    // Right of the control panel: the drawn shapes under the lights keep their hue.
    let region: Vec<[u8; 3]> = (0..HEIGHT)
        .flat_map(|y| (320..WIDTH - 100).map(move |x| (x, y)))
        .map(|(x, y)| px[(y * w + x) as usize])
        .collect();
    let [r, g, b] = [0, 1, 2];
    let blue = region.iter().filter(|p| i32::from(p[b]) > i32::from(p[r]) + 30).count();
    let orange = region
        .iter()
        .filter(|p| i32::from(p[r]) > i32::from(p[b]) + 50 && i32::from(p[r]) > i32::from(p[g]) + 15)
        .count();
    assert!(
        blue > 500 && orange > 5000,
        "link pixels {blue}, obstacle pixels {orange}"
    );
}
