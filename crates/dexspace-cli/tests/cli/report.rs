//! Figures: every function writes a real PNG, decoded here by an independent decoder
//! (chunk walk with CRC check, zlib inflate, scanline unfiltering), and checked for size,
//! content and colour; plus the error paths and the atomic write.
//!
//! Set `DEXSPACE_KEEP_FIGURES=/some/dir` to keep the sample figures for viewing.

use crate::common;

use common::png::{assert_plausible, decode_png, ihdr_size, near, read_image};
use std::path::PathBuf;

use dexspace::io::policy::{Outputs, Replace};
use dexspace::report::colormap::{PALETTE, luminance, viridis, viridis_scaled};
use dexspace::report::{self, FigureOptions, PathsOptions, RGBColor, ScatterOptions, SeriesOptions, TableOptions};

/// The CLI's default output policy, for the figures these tests write (it protects
/// no input).
pub(super) static OUT: Outputs = Outputs::new(Replace::SameKind);

// ---------------------------------------------------------------------------------------
// Fixtures

pub(super) struct Output {
    _temporary: Option<tempfile::TempDir>,
    dir: PathBuf,
}

impl Output {
    pub(super) fn new(test: &str) -> Self {
        match std::env::var_os("DEXSPACE_KEEP_FIGURES") {
            Some(dir) => {
                let dir = PathBuf::from(dir).join(test);
                std::fs::create_dir_all(&dir).unwrap();
                Self { _temporary: None, dir }
            }
            None => {
                let temporary = common::temp_dir();
                let dir = temporary.path().to_path_buf();
                Self {
                    _temporary: Some(temporary),
                    dir,
                }
            }
        }
    }

    pub(super) fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }
}

/// Points on a sphere shell of radius 10 m centred at (0, 0, 5) (a workspace-like cloud),
/// with a deterministic spiral, and D = height fraction.
pub(super) fn shell(count: usize) -> (Vec<[f64; 3]>, Vec<f64>) {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let points: Vec<[f64; 3]> = (0..count)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / count as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            let radius = 6.0 + 4.0 * ((i * 7919) % 1000) as f64 / 1000.0;
            [radius * r * phi.cos(), radius * r * phi.sin(), 5.0 + radius * z]
        })
        .collect();
    let values = points.iter().map(|p| ((p[2] + 5.0) / 20.0).clamp(0.0, 1.0)).collect();
    (points, values)
}

pub(super) fn x_shaped_section() -> Vec<(f64, f64, f64)> {
    let mut cells = Vec::new();
    for i in -10..=10 {
        for j in -10..=10 {
            let (u, v) = (f64::from(i), f64::from(j));
            if u * u + v * v <= 100.0 {
                let d = (1.0 - (u.abs() - v.abs()).abs() / 10.0).clamp(0.0, 1.0);
                cells.push((u, v, d));
            }
        }
    }
    cells
}

const VIRIDIS_LOW: RGBColor = RGBColor(0x44, 0x01, 0x54);
const VIRIDIS_HIGH: RGBColor = RGBColor(0xfd, 0xe7, 0x25);

// ---------------------------------------------------------------------------------------
// Colour map

#[test]
fn viridis_endpoints_are_the_published_ones() {
    assert_eq!(viridis(0.0), VIRIDIS_LOW);
    assert_eq!(viridis(1.0), VIRIDIS_HIGH);
    // Entry 64 of the published 256-entry table is (0.229739, 0.322361, 0.545706).
    assert_eq!(viridis(64.0 / 255.0), RGBColor(59, 82, 139));
    assert_eq!(viridis_scaled(0.75, (0.5, 1.0)), viridis(0.5));
}

#[test]
fn viridis_lightness_increases_monotonically() {
    // Viridis is designed with monotonically increasing lightness.
    let mut previous = -1.0;
    for k in 0..=64 {
        let l = luminance(viridis(f64::from(k) / 64.0));
        assert!(l > previous, "luminance not increasing at {k}/64");
        previous = l;
    }
}

// ---------------------------------------------------------------------------------------
// Each figure writes a valid, non-trivial PNG

#[test]
fn scatter3d_workspace_writes_a_valid_png() {
    let out = Output::new("scatter3d_workspace");
    let (points, _) = shell(5000);
    let path = out.path("fig5_workspace.png");
    report::scatter3d(
        &path,
        "Degraded workspace (joint 4 locked at 75°)",
        &points,
        None,
        &ScatterOptions::default(),
        &OUT,
    )
    .unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(ihdr_size(&bytes), (900, 700));
    let image = decode_png(&bytes);
    assert_plausible(&image, 900, 700);
}

#[test]
fn scatter3d_colours_follow_the_values() {
    let out = Output::new("scatter3d_values");
    let (points, graded) = shell(3000);
    let options = ScatterOptions::default();
    let graded_path = out.path("fig6_dexterity.png");
    report::scatter3d(
        &graded_path,
        "Dexterity space",
        &points,
        Some((&graded, "dexterity D", (0.0, 1.0))),
        &options,
        &OUT,
    )
    .unwrap();
    let graded_image = read_image(&graded_path);
    assert_plausible(&graded_image, 900, 700);
    // The colour bar shows both ends of the map.
    assert!(graded_image.count_near(VIRIDIS_LOW, 6) > 0);
    assert!(graded_image.count_near(VIRIDIS_HIGH, 6) > 0);

    let all_high = vec![1.0; points.len()];
    let all_low = vec![0.0; points.len()];
    let high_path = out.path("all_high.png");
    let low_path = out.path("all_low.png");
    report::scatter3d(
        &high_path,
        "All high",
        &points,
        Some((&all_high, "D", (0.0, 1.0))),
        &options,
        &OUT,
    )
    .unwrap();
    report::scatter3d(
        &low_path,
        "All low",
        &points,
        Some((&all_low, "D", (0.0, 1.0))),
        &options,
        &OUT,
    )
    .unwrap();
    let (high, low) = (read_image(&high_path), read_image(&low_path));
    // Only the colour bar is yellow in the low figure; the points add many yellow pixels.
    let yellow = (high.count_near(VIRIDIS_HIGH, 2), low.count_near(VIRIDIS_HIGH, 2));
    assert!(yellow.0 > yellow.1 + 2000, "yellow pixels high/low: {yellow:?}");
    let purple = (high.count_near(VIRIDIS_LOW, 2), low.count_near(VIRIDIS_LOW, 2));
    assert!(purple.1 > purple.0 + 2000, "purple pixels high/low: {purple:?}");
    // Values beyond the range take the end colours.
    let beyond = vec![7.0; points.len()];
    let beyond_path = out.path("beyond.png");
    report::scatter3d(
        &beyond_path,
        "All high",
        &points,
        Some((&beyond, "D", (0.0, 1.0))),
        &options,
        &OUT,
    )
    .unwrap();
    assert_eq!(std::fs::read(&beyond_path).unwrap(), std::fs::read(&high_path).unwrap());
}

#[test]
fn scatter3d_subsamples_large_clouds_deterministically() {
    let out = Output::new("scatter3d_subsample");
    let (points, values) = shell(120_000);
    let options = ScatterOptions {
        max_points: 20_000,
        ..ScatterOptions::default()
    };
    let first = out.path("first.png");
    let second = out.path("second.png");
    report::scatter3d(
        &first,
        "Subsampled",
        &points,
        Some((&values, "D", (0.0, 1.0))),
        &options,
        &OUT,
    )
    .unwrap();
    report::scatter3d(
        &second,
        "Subsampled",
        &points,
        Some((&values, "D", (0.0, 1.0))),
        &options,
        &OUT,
    )
    .unwrap();
    assert_eq!(
        std::fs::read(&first).unwrap(),
        std::fs::read(&second).unwrap(),
        "same input, same file"
    );
    assert_plausible(&read_image(&first), 900, 700);
    let all = out.path("all.png");
    let everything = ScatterOptions {
        max_points: 200_000,
        ..ScatterOptions::default()
    };
    report::scatter3d(
        &all,
        "Subsampled",
        &points,
        Some((&values, "D", (0.0, 1.0))),
        &everything,
        &OUT,
    )
    .unwrap();
    assert_ne!(std::fs::read(&first).unwrap(), std::fs::read(&all).unwrap());
}

#[test]
fn scatter3d_honours_the_image_size_and_view() {
    let out = Output::new("scatter3d_size");
    let (points, _) = shell(1000);
    let options = ScatterOptions {
        figure: FigureOptions {
            width: 640,
            height: 480,
            font_scale: 1.0,
        },
        ..ScatterOptions::default()
    };
    let path = out.path("small.png");
    report::scatter3d(&path, "Small", &points, None, &options, &OUT).unwrap();
    assert_eq!(ihdr_size(&std::fs::read(&path).unwrap()), (640, 480));
    assert_plausible(&read_image(&path), 640, 480);
    let turned = ScatterOptions {
        view: report::View {
            azimuth: 30f64.to_radians(),
            elevation: 10f64.to_radians(),
        },
        ..options
    };
    let other = out.path("turned.png");
    report::scatter3d(&other, "Small", &points, None, &turned, &OUT).unwrap();
    assert_ne!(std::fs::read(&path).unwrap(), std::fs::read(&other).unwrap());
}

#[test]
fn heatmap_section_writes_square_cells() {
    let out = Output::new("heatmap_section");
    let path = out.path("fig7_section_x0.png");
    report::heatmap_section(
        &path,
        "Section x = 0",
        ["y [m]", "z [m]"],
        &x_shaped_section(),
        1.0,
        ("dexterity D", (0.0, 1.0)),
        &FigureOptions::default(),
        &OUT,
    )
    .unwrap();
    let image = read_image(&path);
    assert_plausible(&image, 900, 700);
    assert!(
        image.count_near(VIRIDIS_HIGH, 6) > 500,
        "the diagonals of the X are at D = 1"
    );

    // A 4 m × 2 m block of one colour must come out twice as wide as tall (equal aspect),
    // whatever the image's proportions.
    let mid = viridis(0.5);
    let block: Vec<(f64, f64, f64)> = (0..4)
        .flat_map(|i| (0..2).map(move |j| (f64::from(i) + 0.5, f64::from(j) + 0.5, 0.5)))
        .collect();
    for (width, height) in [(900, 700), (700, 900)] {
        let block_path = out.path(&format!("block_{width}x{height}.png"));
        let options = FigureOptions {
            width,
            height,
            font_scale: 1.0,
        };
        report::heatmap_section(
            &block_path,
            "Block",
            ["u [m]", "v [m]"],
            &block,
            1.0,
            ("D", (0.0, 1.0)),
            &options,
            &OUT,
        )
        .unwrap();
        let image = read_image(&block_path);
        // Exclude the colour bar strip at the right edge (about 130 px wide at this size).
        let (mut x0, mut x1, mut y0, mut y1) = (u32::MAX, 0, u32::MAX, 0);
        for y in 0..image.height {
            for x in 0..image.width - 160 {
                if near(image.at(x, y), mid, 0) {
                    (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
                }
            }
        }
        assert!(x1 > x0 && y1 > y0, "block not found");
        let ratio = f64::from(x1 - x0 + 1) / f64::from(y1 - y0 + 1);
        assert!(
            (ratio - 2.0).abs() < 0.03,
            "block aspect {ratio} in a {width}x{height} image"
        );
    }
}

#[test]
fn heatmap_section_leaves_missing_cells_white() {
    let out = Output::new("heatmap_section_nan");
    let mut cells = x_shaped_section();
    let with_nan = out.path("with_nan.png");
    let without = out.path("without.png");
    let options = FigureOptions::default();
    let centre = cells.iter().position(|c| c.0 == 0.0 && c.1 == 0.0).unwrap();
    let removed: Vec<_> = cells.iter().copied().filter(|c| !(c.0 == 0.0 && c.1 == 0.0)).collect();
    cells[centre].2 = f64::NAN;
    report::heatmap_section(
        &with_nan,
        "S",
        ["y [m]", "z [m]"],
        &cells,
        1.0,
        ("D", (0.0, 1.0)),
        &options,
        &OUT,
    )
    .unwrap();
    report::heatmap_section(
        &without,
        "S",
        ["y [m]", "z [m]"],
        &removed,
        1.0,
        ("D", (0.0, 1.0)),
        &options,
        &OUT,
    )
    .unwrap();
    // A NaN cell and an absent cell are both blank (the caption's cell count is the same too).
    assert_eq!(std::fs::read(&with_nan).unwrap(), std::fs::read(&without).unwrap());
}

#[test]
fn paths3d_writes_paths_markers_and_background() {
    let out = Output::new("paths3d");
    let (cloud, values) = shell(4000);
    let plain: Vec<[f64; 3]> = (0..=9)
        .map(|k| [0.0, 6.0 - f64::from(k), -3.0 + f64::from(k.min(4))])
        .collect();
    let improved: Vec<[f64; 3]> = (0..=11)
        .map(|k| {
            [
                f64::from(k.min(11 - k).min(2)),
                6.0 - 9.0 * f64::from(k) / 11.0,
                -3.0 + 4.0 * f64::from(k) / 11.0,
            ]
        })
        .collect();
    let plain_colour = RGBColor(200, 30, 160);
    let improved_colour = RGBColor(20, 120, 255);
    let path = out.path("fig10_paths.png");
    report::paths3d(
        &path,
        "Plain and improved A* (joint 6 locked at 149°)",
        Some((&cloud, &values)),
        &[
            ("plain A* (10.66 m)", &plain, plain_colour),
            ("improved A* (11.32 m)", &improved, improved_colour),
        ],
        [0.0, 6.0, -3.0],
        [0.0, -3.0, 1.0],
        &PathsOptions::default(),
        &OUT,
    )
    .unwrap();
    let image = read_image(&path);
    assert_plausible(&image, 900, 700);
    // Lines 3 px wide over several hundred px, far more than the legend samples.
    assert!(
        image.count_near(plain_colour, 0) > 400,
        "plain path pixels: {}",
        image.count_near(plain_colour, 0)
    );
    assert!(image.count_near(improved_colour, 0) > 400);
    assert!(image.count_near(report::START_COLOR, 0) > 60, "start marker");
    assert!(image.count_near(report::GOAL_COLOR, 0) > 60, "goal marker");

    let bare = out.path("no_background.png");
    report::paths3d(
        &bare,
        "Paths",
        None,
        &[("plain", &plain, plain_colour)],
        [0.0, 6.0, -3.0],
        [0.0, -3.0, 1.0],
        &PathsOptions::default(),
        &OUT,
    )
    .unwrap();
    assert_plausible(&read_image(&bare), 900, 700);
}

#[test]
fn series_writes_lines_with_gaps_and_legend() {
    let out = Output::new("series");
    let plain: Vec<(f64, f64)> = (0..10)
        .map(|k| (f64::from(k), 0.4 + 0.1 * (f64::from(k) * 0.7).sin()))
        .collect();
    let mut improved: Vec<(f64, f64)> = (0..12)
        .map(|k| (f64::from(k), 0.62 + 0.08 * (f64::from(k) * 0.5).cos()))
        .collect();
    improved[5].1 = f64::NAN;
    let path = out.path("fig11_dexterity.png");
    let options = SeriesOptions {
        y_range: Some((0.0, 1.0)),
        ..SeriesOptions::default()
    };
    report::series(
        &path,
        "Dexterity along the paths",
        "path node",
        "dexterity D",
        &[("plain A*", &plain), ("improved A*", &improved)],
        &options,
        &OUT,
    )
    .unwrap();
    let image = read_image(&path);
    assert_plausible(&image, 900, 700);
    assert!(image.count_near(PALETTE[0], 0) > 300);
    assert!(image.count_near(PALETTE[1], 0) > 300);

    // Joint angles along a trajectory: seven long series, no markers.
    let joints: Vec<Vec<(f64, f64)>> = (0..7)
        .map(|j| {
            (0..500)
                .map(|t| (f64::from(t) * 0.01, (f64::from(t) * 0.01 + f64::from(j)).sin() * 90.0))
                .collect()
        })
        .collect();
    let labels: Vec<String> = (1..=7).map(|j| format!("joint {j}")).collect();
    let named: Vec<(&str, &[(f64, f64)])> = labels
        .iter()
        .map(String::as_str)
        .zip(joints.iter().map(Vec::as_slice))
        .collect();
    let joints_path = out.path("joint_angles.png");
    report::series(
        &joints_path,
        "Joint angles along the trajectory",
        "time [s]",
        "angle [deg]",
        &named,
        &SeriesOptions::default(),
        &OUT,
    )
    .unwrap();
    let image = read_image(&joints_path);
    assert_plausible(&image, 900, 700);
    for colour in &PALETTE[..7] {
        assert!(image.count_near(*colour, 0) > 200, "series colour {colour:?} missing");
    }
}

#[test]
fn heatmap_table_writes_cells_and_annotations() {
    let out = Output::new("heatmap_table");
    let rows: Vec<String> = (1..=7).map(|j| format!("joint {j}")).collect();
    let cols: Vec<String> = (0..13).map(|k| format!("{}", -180 + 30 * k)).collect();
    let mut values: Vec<Vec<f64>> = (0..7)
        .map(|r| {
            (0..13)
                .map(|c| (f64::from(r) * 0.13 + f64::from(c) * 0.05) % 1.0)
                .collect()
        })
        .collect();
    values[2][4] = f64::NAN;
    values[0][0] = 1.0;
    values[0][1] = 0.0;
    let options = TableOptions {
        value_range: Some((0.0, 1.0)),
        row_title: "locked joint".to_string(),
        col_title: "lock angle [deg]".to_string(),
        ..TableOptions::default()
    };
    let annotated = out.path("survey_annotated.png");
    let plain = out.path("survey_plain.png");
    report::heatmap_table(
        &annotated,
        "Mean dexterity after a lock",
        &rows,
        &cols,
        &values,
        "mean D",
        &options,
        &OUT,
    )
    .unwrap();
    let unannotated = TableOptions {
        annotate: false,
        ..options.clone()
    };
    report::heatmap_table(
        &plain,
        "Mean dexterity after a lock",
        &rows,
        &cols,
        &values,
        "mean D",
        &unannotated,
        &OUT,
    )
    .unwrap();
    let (annotated_image, plain_image) = (read_image(&annotated), read_image(&plain));
    assert_plausible(&annotated_image, 900, 700);
    assert_plausible(&plain_image, 900, 700);
    // Cells are large: the D = 1 and D = 0 cells hold thousands of end-colour pixels.
    assert!(plain_image.count_near(VIRIDIS_HIGH, 0) > 1000);
    assert!(plain_image.count_near(VIRIDIS_LOW, 0) > 1000);
    assert_ne!(
        std::fs::read(&annotated).unwrap(),
        std::fs::read(&plain).unwrap(),
        "annotations drawn"
    );
    // Text covers some cell pixels.
    assert!(annotated_image.count_near(VIRIDIS_HIGH, 0) < plain_image.count_near(VIRIDIS_HIGH, 0));

    // Without a range the data's own range is used.
    let auto = out.path("survey_auto_range.png");
    report::heatmap_table(
        &auto,
        "Auto range",
        &rows,
        &cols,
        &values,
        "mean D",
        &TableOptions::default(),
        &OUT,
    )
    .unwrap();
    assert_plausible(&read_image(&auto), 900, 700);
}

// ---------------------------------------------------------------------------------------
// Errors: typed, no panic, nothing left behind
