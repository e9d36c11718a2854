//! Figures' error paths and the atomic write: missing folders, empty and malformed
//! inputs, sizes at the limits (the figures themselves are checked in `report`).

use super::report::{OUT, Output, shell, x_shaped_section};
use crate::common;
use common::png::{assert_plausible, decode_png, read_image};
use dexspace::report::colormap::PALETTE;
use dexspace::report::{self, FigureOptions, PathsOptions, ReportError, ScatterOptions, SeriesOptions, TableOptions};
use std::path::{Path, PathBuf};

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn missing_directory_is_an_error_and_leaves_no_file() {
    let out = tempfile::tempdir().unwrap();
    let missing = out.path().join("no_such_dir");
    let path = missing.join("figure.png");
    let (points, values) = shell(200);
    let result = report::scatter3d(
        &path,
        "T",
        &points,
        Some((&values, "D", (0.0, 1.0))),
        &ScatterOptions::default(),
        &OUT,
    );
    assert!(matches!(result, Err(ReportError::Write(_))), "{result:?}");
    assert!(result.unwrap_err().to_string().contains("no_such_dir"));
    assert!(!missing.exists());
    assert!(entries(out.path()).is_empty());

    let series_result = report::series(
        missing.join("s.png"),
        "T",
        "x",
        "y",
        &[("a", &[(0.0, 1.0)])],
        &SeriesOptions::default(),
        &OUT,
    );
    assert!(matches!(series_result, Err(ReportError::Write(_))));
    assert!(entries(out.path()).is_empty());
}

#[test]
fn success_leaves_only_the_figure_and_replaces_an_old_one() {
    let out = tempfile::tempdir().unwrap();
    let path = out.path().join("figure.png");
    // An old figure (the policy refuses to replace a file of another kind).
    let (old_points, _) = shell(200);
    report::scatter3d(&path, "old", &old_points, None, &ScatterOptions::default(), &OUT).unwrap();
    let (points, _) = shell(500);
    report::scatter3d(&path, "T", &points, None, &ScatterOptions::default(), &OUT).unwrap();
    assert_eq!(
        entries(out.path()),
        vec!["figure.png".to_string()],
        "no temporary file left"
    );
    let written = std::fs::read(&path).unwrap();
    // The new figure, whole: it decodes to the default size and shows the cloud.
    assert_plausible(&decode_png(&written), 900, 700);

    // A failing call leaves the existing figure untouched.
    let bad = report::scatter3d(
        &path,
        "T",
        &points,
        Some((&[0.5], "D", (0.0, 1.0))),
        &ScatterOptions::default(),
        &OUT,
    );
    assert!(matches!(bad, Err(ReportError::InvalidInput { .. })), "{bad:?}");
    assert_eq!(std::fs::read(&path).unwrap(), written);
    assert_eq!(entries(out.path()), vec!["figure.png".to_string()]);
}

#[test]
fn empty_inputs_are_errors() {
    let out = tempfile::tempdir().unwrap();
    let p = |name: &str| out.path().join(name);
    let empty = |r: Result<(), ReportError>| matches!(r, Err(ReportError::EmptyInput { .. }));
    assert!(empty(report::scatter3d(
        p("a.png"),
        "T",
        &[],
        None,
        &ScatterOptions::default(),
        &OUT
    )));
    assert!(empty(report::heatmap_section(
        p("b.png"),
        "T",
        ["u", "v"],
        &[],
        1.0,
        ("D", (0.0, 1.0)),
        &FigureOptions::default(),
        &OUT
    )));
    assert!(empty(report::paths3d(
        p("c.png"),
        "T",
        None,
        &[("a", &[], PALETTE[0])],
        [0.0; 3],
        [1.0; 3],
        &PathsOptions::default(),
        &OUT
    )));
    assert!(empty(report::paths3d(
        p("c.png"),
        "T",
        None,
        &[],
        [0.0; 3],
        [1.0; 3],
        &PathsOptions::default(),
        &OUT
    )));
    assert!(empty(report::series(
        p("d.png"),
        "T",
        "x",
        "y",
        &[("a", &[])],
        &SeriesOptions::default(),
        &OUT
    )));
    assert!(empty(report::series(
        p("d.png"),
        "T",
        "x",
        "y",
        &[],
        &SeriesOptions::default(),
        &OUT
    )));
    assert!(empty(report::heatmap_table(
        p("e.png"),
        "T",
        &[],
        &[],
        &[],
        "D",
        &TableOptions::default(),
        &OUT
    )));
    let message = report::scatter3d(p("a.png"), "T", &[], None, &ScatterOptions::default(), &OUT)
        .unwrap_err()
        .to_string();
    assert!(message.contains("points") && message.contains("empty"), "{message}");
    assert!(entries(out.path()).is_empty());
}

/// Whether `r` is an `InvalidInput` error.
fn invalid(r: Result<(), ReportError>) -> bool {
    matches!(r, Err(ReportError::InvalidInput { .. }))
}

/// Two valid points (m), for the checks that fail on something else.
const TWO_POINTS: [[f64; 3]; 2] = [[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]];

/// Non-finite points, values of the wrong count, an inverted range, a zero section
/// voxel: an `InvalidInput` error, and no file.
#[test]
fn malformed_scatter_and_section_inputs_are_errors() {
    let out = tempfile::tempdir().unwrap();
    let p = |name: &str| out.path().join(name);
    let points = TWO_POINTS;
    let options = ScatterOptions::default();
    assert!(invalid(report::scatter3d(
        p("a.png"),
        "T",
        &[[0.0, f64::NAN, 0.0]],
        None,
        &options,
        &OUT
    )));
    assert!(invalid(report::scatter3d(
        p("a.png"),
        "T",
        &points,
        Some((&[1.0], "D", (0.0, 1.0))),
        &options,
        &OUT
    )));
    assert!(invalid(report::scatter3d(
        p("a.png"),
        "T",
        &points,
        Some((&[1.0, 0.0], "D", (1.0, 0.0))),
        &options,
        &OUT
    )));
    assert!(invalid(report::scatter3d(
        p("a.png"),
        "T",
        &points,
        Some((&[1.0, f64::INFINITY], "D", (0.0, 1.0))),
        &options,
        &OUT
    )));
    let figure = FigureOptions::default();
    assert!(invalid(report::heatmap_section(
        p("b.png"),
        "T",
        ["u", "v"],
        &[(0.0, 0.0, 1.0)],
        0.0,
        ("D", (0.0, 1.0)),
        &figure,
        &OUT
    )));
    assert!(invalid(report::heatmap_section(
        p("b.png"),
        "T",
        ["u", "v"],
        &[(f64::NAN, 0.0, 1.0)],
        1.0,
        ("D", (0.0, 1.0)),
        &figure,
        &OUT
    )));
    assert!(entries(out.path()).is_empty());
}

#[test]
fn malformed_path_series_and_table_inputs_are_errors() {
    let out = tempfile::tempdir().unwrap();
    let p = |name: &str| out.path().join(name);
    let points = TWO_POINTS;
    assert!(invalid(report::paths3d(
        p("c.png"),
        "T",
        None,
        &[("a", &points, PALETTE[0])],
        [f64::NAN; 3],
        [1.0; 3],
        &PathsOptions::default(),
        &OUT
    )));
    assert!(invalid(report::paths3d(
        p("c.png"),
        "T",
        Some((&points, &[0.5])),
        &[("a", &points, PALETTE[0])],
        [0.0; 3],
        [1.0; 3],
        &PathsOptions::default(),
        &OUT
    )));
    assert!(invalid(report::series(
        p("d.png"),
        "T",
        "x",
        "y",
        &[("a", &[(f64::NAN, 1.0)])],
        &SeriesOptions::default(),
        &OUT
    )));
    let rows = vec!["r".to_string()];
    let cols = vec!["a".to_string(), "b".to_string()];
    assert!(invalid(report::heatmap_table(
        p("e.png"),
        "T",
        &rows,
        &cols,
        &[vec![1.0]],
        "D",
        &TableOptions::default(),
        &OUT
    )));
    assert!(invalid(report::heatmap_table(
        p("e.png"),
        "T",
        &rows,
        &cols,
        &[vec![1.0, f64::INFINITY]],
        "D",
        &TableOptions::default(),
        &OUT
    )));
    assert!(entries(out.path()).is_empty());
}

/// A side below the minimum, a name without `.png` and a folder as the file.
#[test]
fn bad_sizes_and_paths_are_errors() {
    let out = tempfile::tempdir().unwrap();
    let p = |name: &str| out.path().join(name);
    let points = TWO_POINTS;
    let options = ScatterOptions::default();
    let tiny = ScatterOptions {
        figure: FigureOptions {
            width: 10,
            height: 700,
            font_scale: 1.0,
        },
        ..ScatterOptions::default()
    };
    assert!(matches!(
        report::scatter3d(p("a.png"), "T", &points, None, &tiny, &OUT),
        Err(ReportError::InvalidSize { .. })
    ));
    assert!(matches!(
        report::scatter3d(p("a.jpg"), "T", &points, None, &options, &OUT),
        Err(ReportError::NotPng { .. })
    ));
    assert!(matches!(
        report::scatter3d(out.path(), "T", &points, None, &options, &OUT),
        Err(ReportError::NotPng { .. })
    ));
    assert!(entries(out.path()).is_empty());
}

#[test]
fn all_nan_table_is_a_blank_but_valid_figure() {
    let out = Output::new("heatmap_table_nan");
    let path = out.path("blank.png");
    let rows = vec!["joint 1".to_string()];
    let cols = vec!["0".to_string(), "90".to_string()];
    report::heatmap_table(
        &path,
        "Nothing measured",
        &rows,
        &cols,
        &[vec![f64::NAN, f64::NAN]],
        "D",
        &TableOptions::default(),
        &OUT,
    )
    .unwrap();
    let image = read_image(&path);
    assert_eq!((image.width, image.height), (900, 700));
}

#[test]
fn extreme_sizes_and_font_scales_within_the_limits_are_drawn() {
    let out = tempfile::tempdir().unwrap();
    for (width, height, font_scale) in [(200, 200, 10.0), (200, 200, 0.01), (2000, 200, 1.0), (200, 2000, 3.0)] {
        let figure = FigureOptions {
            width,
            height,
            font_scale,
        };
        // Every size here is within [MIN_SIDE, MAX_SIDE]: each figure must be drawn, and
        // decode to the requested size with a white background and something on it.
        let results = draw_each_kind(out.path(), &figure);
        assert!((report::MIN_SIDE..=report::MAX_SIDE).contains(&width));
        assert!((report::MIN_SIDE..=report::MAX_SIDE).contains(&height));
        for (path, result) in results {
            if let Err(e) = result {
                panic!("{}: {e}", path.display());
            }
            let image = read_image(&path);
            assert_eq!((image.width, image.height), (width, height), "{}", path.display());
            assert_eq!(image.at(0, 0), [255, 255, 255], "{}: white background", path.display());
            assert!(image.distinct_colours() > 2, "{}: blank", path.display());
        }
    }
}

/// One figure of each kind (scatter, section, paths, series, table) drawn with
/// `figure` into `dir`, each file named by its kind and the figure's size and scale.
fn draw_each_kind(dir: &Path, figure: &FigureOptions) -> [(PathBuf, Result<(), ReportError>); 5] {
    let (points, values) = shell(300);
    let line: Vec<(f64, f64)> = (0..20).map(|k| (f64::from(k), f64::from(k).sqrt())).collect();
    let rows = vec!["joint 1".to_string(), "joint 2".to_string()];
    let cols: Vec<String> = (0..5).map(|k| k.to_string()).collect();
    let table = vec![vec![0.1, 0.2, 0.3, 0.4, 0.5], vec![0.5, f64::NAN, 0.7, 0.8, 0.9]];
    let (width, height, font_scale) = (figure.width, figure.height, figure.font_scale);
    let name = |kind: &str| dir.join(format!("{kind}_{width}x{height}_{font_scale}.png"));
    let scatter = ScatterOptions {
        figure: figure.clone(),
        ..ScatterOptions::default()
    };
    let paths = PathsOptions {
        figure: figure.clone(),
        ..PathsOptions::default()
    };
    let series_options = SeriesOptions {
        figure: figure.clone(),
        ..SeriesOptions::default()
    };
    let table_options = TableOptions {
        figure: figure.clone(),
        ..TableOptions::default()
    };
    [
        (
            name("scatter"),
            report::scatter3d(
                name("scatter"),
                "T",
                &points,
                Some((&values, "D", (0.0, 1.0))),
                &scatter,
                &OUT,
            ),
        ),
        (
            name("section"),
            report::heatmap_section(
                name("section"),
                "T",
                ["u", "v"],
                &x_shaped_section(),
                1.0,
                ("D", (0.0, 1.0)),
                figure,
                &OUT,
            ),
        ),
        (
            name("paths"),
            report::paths3d(
                name("paths"),
                "T",
                Some((&points, &values)),
                &[("p", &points[..5], PALETTE[0])],
                points[0],
                points[4],
                &paths,
                &OUT,
            ),
        ),
        (
            name("series"),
            report::series(name("series"), "T", "x", "y", &[("a", &line)], &series_options, &OUT),
        ),
        (
            name("table"),
            report::heatmap_table(name("table"), "T", &rows, &cols, &table, "D", &table_options, &OUT),
        ),
    ]
}

#[test]
fn paths3d_framing_is_optional() {
    let out = Output::new("paths3d_framing");
    let (cloud, values) = shell(3000);
    let route: Vec<[f64; 3]> = (0..6).map(|k| [0.0, f64::from(k) * 0.5, 1.0]).collect();
    let framed = out.path("framed.png");
    let whole = out.path("whole.png");
    let draw = |path: &Path, fit_to_paths: bool| {
        let options = PathsOptions {
            fit_to_paths,
            ..PathsOptions::default()
        };
        report::paths3d(
            path,
            "Short path",
            Some((&cloud, &values)),
            &[("path", &route, PALETTE[3])],
            route[0],
            route[5],
            &options,
            &OUT,
        )
    };
    draw(&framed, true).unwrap();
    draw(&whole, false).unwrap();
    let (framed_image, whole_image) = (read_image(&framed), read_image(&whole));
    // Framed on the path, the same 2.5 m path is drawn much larger.
    assert!(framed_image.count_near(PALETTE[3], 0) > 3 * whole_image.count_near(PALETTE[3], 0) / 2);
}
