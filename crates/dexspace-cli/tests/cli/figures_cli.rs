//! Figures through the binary: sections at any plane, the colour range fitted to the map
//! (or fixed), file names prefixed with the map's stem, folders created, and Figs. 10–11
//! of `plan --plot` / `compare --plot` (2D in the paths' plane, else 3D); and the 2D path
//! figure of the library. Every PNG is decoded by the tests' own decoder.

use crate::common;

use common::png::{assert_plausible, read_image};
use common::{exits, json_of, s, succeeds};
use dexspace::io::policy::{Outputs, Replace};
use dexspace::report::colormap::viridis;
use dexspace::report::{self, FigureOptions, PlaneFigure, PlanePath, RGBColor};
use std::path::{Path, PathBuf};

/// The CLI's default output policy, for the figures these tests write (it protects
/// no input).
static OUT: Outputs = Outputs::new(Replace::SameKind);

/// Fill of the 3D figures' axis panels (report's `PANEL`): a 2D figure has none.
const PANEL: RGBColor = RGBColor(0xf3, 0xf3, 0xf3);

/// One small joint-6 map (2 m cubes, 27 attitudes) shared by the tests of this binary.
fn small_map() -> &'static Path {
    common::shared_small_j6_map()
}

/// `plot --map <the small map> --out OUT EXTRA…`.
fn plot_args<'a>(out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    [&["plot", "--map", s(small_map()), "--out", s(out)][..], extra].concat()
}

/// The map's cube centres and D, read back through `export` (not through the figures).
fn exported(dir: &Path) -> Vec<[f64; 4]> {
    let csv = dir.join("cubes.csv");
    succeeds(&["export", "--map", s(small_map()), "--out", s(&csv)]);
    std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3]]
        })
        .collect()
}

/// The numbers of `colour range of D: LOW to HIGH (…)` in `plot`'s output.
fn printed_range(text: &str) -> (f64, f64) {
    let line = text
        .lines()
        .find_map(|l| l.strip_prefix("colour range of D: "))
        .unwrap_or_else(|| panic!("no colour-range line in {text}"));
    let mut words = line.split_whitespace();
    let low = words.next().unwrap().parse().unwrap();
    assert_eq!(words.next(), Some("to"));
    (low, words.next().unwrap().parse().unwrap())
}

#[test]
fn sections_at_any_plane_differ_and_the_colour_range_fits_the_map() {
    let dir = common::temp_dir();
    let cubes = exported(dir.path());
    let low = cubes.iter().map(|c| c[3]).fold(f64::INFINITY, f64::min);
    let high = cubes.iter().map(|c| c[3]).fold(f64::NEG_INFINITY, f64::max);
    assert!(cubes.iter().any(|c| c[0] == 2.0), "the map has cubes at x = 2");
    assert!(high < 1.0 && low < high, "precondition: D spans {low}..{high}, below 1");

    // A nested folder that does not exist yet is created, as `demo` does.
    let fit_dir = dir.path().join("figs").join("fit");
    let text = succeeds(&plot_args(&fit_dir, &["--section", "x=0", "--section", "x=2"]));
    assert_eq!(printed_range(&text), (low, high), "{text}");
    let x0 = fit_dir.join("j6_section_x0.png");
    let x2 = fit_dir.join("j6_section_x2.png");
    for f in [&x0, &x2, &fit_dir.join("j6_dexterity_space.png")] {
        assert!(text.contains(s(f)), "{text}");
        assert_plausible(&read_image(f), 900, 700);
    }
    assert!(
        !fit_dir.join("j6_section_y0.png").exists(),
        "only the asked-for sections"
    );
    let (a, b) = (read_image(&x0), read_image(&x2));
    let differing = a.pixels.iter().zip(&b.pixels).filter(|(p, q)| p != q).count();
    assert!(differing > 5000, "x = 0 and x = 2 differ in only {differing} pixels");

    // A plane between cube centres draws the layer holding it: x = 1.2 is in the x = 2 layer
    // (floor(1.2 / 2 + 1/2) = 1), so only the title differs from x = 2.
    succeeds(&plot_args(&fit_dir, &["--section", "x=1.2"]));
    assert_plausible(&read_image(&fit_dir.join("j6_section_x1.2.png")), 900, 700);

    // Fitted, the best cube is viridis(1); fixed at 0–1 (max D < 1) only the colour bar is.
    let fixed_dir = dir.path().join("fixed");
    let text = succeeds(&plot_args(&fixed_dir, &["--section", "x=0", "--colour-range", "fixed"]));
    assert_eq!(printed_range(&text), (0.0, 1.0));
    let fixed = read_image(&fixed_dir.join("j6_section_x0.png"));
    let top = viridis(1.0);
    let (fit_top, fixed_top) = (a.count_near(top, 3), fixed.count_near(top, 3));
    assert!(
        fit_top > fixed_top + 100,
        "viridis(1) pixels: fit {fit_top}, fixed {fixed_top}"
    );

    // A plane with no cube is bad input naming the map's extent.
    let err = exits(&plot_args(&fixed_dir, &["--section", "x=99"]), 2);
    assert!(err.is_empty());
    let out = common::dexspace(&plot_args(&fixed_dir, &["--section", "q=1"]));
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn map_plot_and_plot_write_different_files_into_one_folder() {
    let dir = common::temp_dir();
    let figs = dir.path().join("figs");
    let a = dir.path().join("a.dexmap");
    common::build_small_j6_map(&a, &["--step", "120", "--plot", s(&figs)]);
    let a_space = figs.join("a_dexterity_space.png");
    let before = std::fs::read(&a_space).unwrap();
    assert!(figs.join("a_section_x0.png").exists());
    succeeds(&["plot", "--map", s(small_map()), "--out", s(&figs)]);
    assert!(figs.join("j6_dexterity_space.png").exists());
    assert_eq!(std::fs::read(&a_space).unwrap(), before, "map --plot's figure kept");
    let names: Vec<String> = std::fs::read_dir(&figs)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| n.starts_with("a_") || n.starts_with("j6_")),
        "{names:?}"
    );
}

/// Whether every node of a JSON path `[[x,y,z,D],…]` shares one coordinate.
fn planar(path: &serde_json::Value) -> bool {
    let nodes: Vec<Vec<f64>> = path
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect())
        .collect();
    (0..3).any(|a| nodes.iter().all(|n| (n[a] - nodes[0][a]).abs() < 1e-9))
}

/// `plan --json` on `map` from `start` to `goal` (points, m) with `extra` flags, its
/// figures drawn into `figs`.
fn plan_plotted(map: &str, (start, goal): (&str, &str), extra: &[&str], figs: &Path) -> serde_json::Value {
    let args = [
        "plan",
        "--map",
        map,
        "--start",
        start,
        "--goal",
        goal,
        "--plot",
        s(figs),
        "--json",
    ];
    json_of(&[&args[..], extra].concat())
}

#[test]
fn plan_and_compare_draw_figs_10_and_11() {
    let dir = common::temp_dir();
    let figs = dir.path().join("plan figs");
    let map = s(small_map());
    // Start and goal differ in every coordinate, so no axis plane holds the path: 3D.
    let v = plan_plotted(map, ("0,6,-3", "2,-2,2"), &[], &figs);
    assert!(!planar(&v["path"]));
    let files: Vec<PathBuf> = v["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| PathBuf::from(f.as_str().unwrap()))
        .collect();
    assert_eq!(
        files,
        [
            figs.join("j6_plan_fig10_paths.png"),
            figs.join("j6_plan_fig11_dexterity_along_paths.png")
        ]
    );
    let fig10 = read_image(&files[0]);
    assert_plausible(&fig10, 900, 700);
    assert!(fig10.count_near(PANEL, 0) > 10_000, "a 3D figure has axis panels");
    assert_plausible(&read_image(&files[1]), 900, 700);

    // Plain A* between two points of the plane x = 0: drawn in 2D when its path stays there.
    let v = plan_plotted(map, ("0,6,-2", "0,-2,2"), &["--cost", "plain"], &figs);
    let fig10 = read_image(&figs.join("j6_plan_fig10_paths.png"));
    assert_plausible(&fig10, 900, 700);
    let panels = fig10.count_near(PANEL, 0);
    if planar(&v["path"]) {
        assert!(panels < 2_000, "a 2D figure has no 3D panels ({panels} px)");
    } else {
        assert!(panels > 10_000);
    }

    let text = succeeds(&[
        "compare",
        "--map",
        map,
        "--start",
        "0,6,-3",
        "--goal",
        "0,-3,1",
        "--plot",
        s(&figs),
    ]);
    for name in [
        "j6_compare_fig10_paths.png",
        "j6_compare_fig11_dexterity_along_paths.png",
    ] {
        let f = figs.join(name);
        assert!(text.contains(s(&f)), "{text}");
        assert_plausible(&read_image(&f), 900, 700);
    }
    assert!(
        figs.join("j6_plan_fig10_paths.png").exists(),
        "compare keeps plan's figures"
    );
}

#[test]
fn paths_in_a_plane_are_cased_in_their_colour_and_filled_by_value() {
    let dir = common::temp_dir();
    let path = dir.path().join("plane.png");
    let cells: Vec<(f64, f64, f64)> = (-4..=4)
        .flat_map(|u| (-4..=4).map(move |v| (f64::from(u), f64::from(v), 0.1 * f64::from(u + 4))))
        .collect();
    let nodes: Vec<[f64; 2]> = (0..=8)
        .map(|k| [f64::from(k) - 4.0, 0.5 * f64::from(k) - 2.0])
        .collect();
    // D = 0 on the first four nodes, 1 on the rest: segments of both end colours.
    let values: Vec<f64> = (0..=8).map(|k| if k < 4 { 0.0 } else { 1.0 }).collect();
    let casing = RGBColor(200, 30, 160);
    report::paths2d(
        &path,
        &PlaneFigure {
            title: "Paths in the plane x = 0",
            caption: "test",
            axis_labels: ["y [m]", "z [m]"],
            background: Some((&cells, 1.0)),
            paths: &[PlanePath {
                label: "a path",
                nodes: &nodes,
                values: &values,
                color: casing,
            }],
            start: ([-4.0, 3.0], "start"),
            goal: ([4.0, -3.0], "goal"),
            colorbar: ("dexterity D", (0.0, 1.0)),
        },
        &FigureOptions::default(),
        &OUT,
    )
    .unwrap();
    let image = read_image(&path);
    assert_plausible(&image, 900, 700);
    assert!(
        image.count_near(casing, 0) > 300,
        "casing: {}",
        image.count_near(casing, 0)
    );
    assert!(image.count_near(report::START_COLOR, 0) > 60, "start marker");
    assert!(image.count_near(report::GOAL_COLOR, 0) > 60, "goal marker");
    // The value-coloured segments, far more pixels of either end colour than the colour bar has.
    for end in [viridis(0.0), viridis(1.0)] {
        assert!(image.count_near(end, 0) > 500, "{end:?}: {}", image.count_near(end, 0));
    }

    let mismatched = report::paths2d(
        dir.path().join("bad.png"),
        &PlaneFigure {
            title: "bad",
            caption: "",
            axis_labels: ["y", "z"],
            background: None,
            paths: &[PlanePath {
                label: "short",
                nodes: &nodes,
                values: &values[..3],
                color: casing,
            }],
            start: ([0.0, 0.0], "start"),
            goal: ([1.0, 1.0], "goal"),
            colorbar: ("D", (0.0, 1.0)),
        },
        &FigureOptions::default(),
        &OUT,
    );
    assert!(matches!(mismatched, Err(report::ReportError::InvalidInput { .. })));
    assert!(!dir.path().join("bad.png").exists());
}
