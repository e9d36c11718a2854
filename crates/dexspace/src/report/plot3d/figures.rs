//! The two 3D figures: point clouds and paths.

use crate::io::policy::Sink;
use std::path::Path;

use super::camera::Bounds;
use super::scene::{Dot, Scene, draw_dots};
use super::{PathsOptions, ScatterOptions};
use crate::report::colormap::viridis_scaled;
use crate::report::draw::{
    Fonts, LegendEntry, LegendLayout, MISSING, Marker, check_range, draw_endpoints, draw_marker, draw_title,
    draw_valued_path, endpoint_entries, format_short, title_height,
};
use crate::report::output::{Canvas, DrawResult, render_png};
use crate::report::{FigureOptions, ReportError};
use plotters::prelude::*;

/// A 3D scatter plot of `points` (m), e.g. the degraded workspace (Fig. 5) or, with
/// `values`, the dexterity space coloured by D (Fig. 6).
///
/// - `values`: `(values, colour-bar label, (low, high))`, one value per point; colours
///   follow viridis over `(low, high)` (clamped), NaN values are drawn grey. Points are
///   painted far-to-near so that the near side of the cloud is what shows.
/// - Without `values` the points take `options.color`, semi-transparent.
/// - Above `options.max_points` points, every (n / max)-th point is drawn; the caption
///   under the title always states how many points are shown.
///
/// Errors: empty `points`, a non-finite coordinate, a length mismatch or bad range, a
/// path not ending in `.png`, and any failure to write (nothing is left behind).
pub fn scatter3d(
    path: impl AsRef<Path>,
    title: &str,
    points: &[[f64; 3]],
    values: Option<(&[f64], &str, (f64, f64))>,
    options: &ScatterOptions,
    out: &impl Sink,
) -> Result<(), ReportError> {
    const FIGURE: &str = "scatter3d";
    if points.is_empty() {
        return Err(ReportError::EmptyInput {
            figure: FIGURE,
            what: "points".to_string(),
        });
    }
    check_points(FIGURE, "points", points)?;
    if let Some((values, _, range)) = values {
        check_values(FIGURE, "values", values, points.len())?;
        check_range(FIGURE, "value range", range)?;
    }
    if options.max_points == 0 {
        return Err(invalid(FIGURE, "max_points must be at least 1".to_string()));
    }
    let shown = subsample(points.len(), options.max_points);
    let caption = if shown.len() < points.len() {
        format!("showing {} of {} points (evenly subsampled)", shown.len(), points.len())
    } else {
        format!("{} points", points.len())
    };
    let radius = options
        .point_radius
        .unwrap_or_else(|| auto_radius(shown.len(), &options.figure))
        .clamp(0.5, 50.0);
    let bounds = Bounds::of(points.iter());
    render_png(out, FIGURE, path.as_ref(), &options.figure, |canvas| {
        let fonts = Fonts::new(&options.figure);
        let (head, body) = canvas.split_vertically(title_height(&fonts, true));
        draw_title(&head, title, Some(&caption), &fonts)?;
        let plot = body;
        let scene = Scene::new(&plot, &bounds, options.view, &fonts, values.is_some());
        if let Some((_, label, range)) = values {
            scene.draw_colorbar(&plot, range, label)?;
        }
        scene.draw_back(&plot)?;
        let dots: Vec<Dot> = shown
            .iter()
            .map(|&i| {
                let color = match values {
                    Some((values, _, _)) if values[i].is_nan() => MISSING.to_rgba(),
                    Some((values, _, range)) => viridis_scaled(values[i], range).to_rgba(),
                    None => options.color.mix(0.55),
                };
                scene.dot(points[i], color)
            })
            .collect();
        draw_dots(&plot, dots, radius)?;
        scene.draw_front(&plot)
    })
}

/// Paths in 3D (Fig. 10): each path a polyline with its label in the legend, markers for
/// `start` and `goal`, and optionally a faint background cloud `(points, values)` coloured
/// by value (e.g. the dexterity space) with a colour bar.
///
/// `paths` are `(label, nodes in m, colour)`; nodes are drawn as small markers when a path
/// has at most 300 of them. A path without nodes still appears in the legend. With
/// `options.path_values` (one value per node of each path) the paths are coloured by
/// value instead, over `options.background_range`, each cased in its own colour.
///
/// Errors: no path has a node, non-finite coordinates or values (NaN background values are
/// allowed and drawn grey), mismatched background or path-value lengths, a bad range, an
/// invalid path.
#[expect(
    clippy::too_many_arguments,
    reason = "the figure's data and options, then where it is written"
)]
pub fn paths3d(
    path: impl AsRef<Path>,
    title: &str,
    background: Option<(&[[f64; 3]], &[f64])>,
    paths: &[(&str, &[[f64; 3]], RGBColor)],
    start: [f64; 3],
    goal: [f64; 3],
    options: &PathsOptions,
    out: &impl Sink,
) -> Result<(), ReportError> {
    const FIGURE: &str = "paths3d";
    check_paths(FIGURE, background, paths, [start, goal], options)?;
    let background = background.filter(|(points, _)| !points.is_empty());
    let bounds = frame(paths, [start, goal], background, options.fit_to_paths);
    // Background points inside the box, then evenly subsampled.
    let inside: Vec<usize> = background.map_or_else(Vec::new, |(points, _)| {
        (0..points.len()).filter(|&i| bounds.contains(points[i])).collect()
    });
    let shown: Vec<usize> = subsample(inside.len(), options.max_background_points.max(1))
        .into_iter()
        .map(|k| inside[k])
        .collect();
    let mut entries: Vec<LegendEntry> = paths
        .iter()
        .map(|(label, _, color)| LegendEntry {
            label: label.to_string(),
            color: *color,
            line: true,
            marker: Marker::None,
        })
        .collect();
    entries.extend(endpoint_entries(
        format!("start {}", format_point(start)),
        format!("goal {}", format_point(goal)),
    ));
    let caption = (shown.len() < inside.len()).then(|| {
        format!(
            "background: showing {} of {} points (evenly subsampled)",
            shown.len(),
            inside.len()
        )
    });
    let coloured = background.is_some() || !options.path_values.is_empty();
    render_png(out, FIGURE, path.as_ref(), &options.figure, |canvas| {
        let fonts = Fonts::new(&options.figure);
        let (head, rest) = canvas.split_vertically(title_height(&fonts, caption.is_some()));
        draw_title(&head, title, caption.as_deref(), &fonts)?;
        let width = rest.dim_in_pixel().0 as i32;
        let legend = LegendLayout::new(&rest, &entries, width - 2 * (fonts.unit * 2.0) as i32, &fonts)?;
        let (legend_strip, plot) = rest.split_vertically(legend.height());
        legend.draw(&legend_strip, &entries, &fonts)?;
        let scene = Scene::new(&plot, &bounds, options.view, &fonts, coloured);
        if coloured {
            scene.draw_colorbar(&plot, options.background_range, &options.background_label)?;
        }
        scene.draw_back(&plot)?;
        if let Some((points, values)) = background {
            draw_background(&plot, &scene, (points, values), &shown, options)?;
        }
        draw_paths(&plot, &scene, paths, options, &fonts)?;
        draw_endpoints(&plot, scene.camera.pixel(start), scene.camera.pixel(goal), &fonts)?;
        scene.draw_front(&plot)
    })
}

/// The input checks of [`paths3d`].
fn check_paths(
    figure: &'static str,
    background: Option<(&[[f64; 3]], &[f64])>,
    paths: &[(&str, &[[f64; 3]], RGBColor)],
    ends: [[f64; 3]; 2],
    options: &PathsOptions,
) -> Result<(), ReportError> {
    if paths.iter().all(|(_, nodes, _)| nodes.is_empty()) {
        return Err(ReportError::EmptyInput {
            figure,
            what: "paths (no path has a node)".to_string(),
        });
    }
    for (label, nodes, _) in paths {
        check_points(figure, &format!("path `{label}`"), nodes)?;
    }
    check_points(figure, "start/goal", &ends)?;
    if let Some((points, values)) = background {
        check_points(figure, "background points", points)?;
        check_values(figure, "background values", values, points.len())?;
        check_range(figure, "background range", options.background_range)?;
    }
    if !options.path_values.is_empty() {
        if options.path_values.len() != paths.len() {
            return Err(invalid(
                figure,
                format!(
                    "path_values has {} entries but there are {} paths",
                    options.path_values.len(),
                    paths.len()
                ),
            ));
        }
        for ((label, nodes, _), values) in paths.iter().zip(&options.path_values) {
            check_values(figure, &format!("values of path `{label}`"), values, nodes.len())?;
        }
        check_range(figure, "background range", options.background_range)?;
    }
    Ok(())
}

/// The box drawn: the paths and ends with a margin (see [`PathsOptions::fit_to_paths`]),
/// or everything including the background.
fn frame(
    paths: &[(&str, &[[f64; 3]], RGBColor)],
    ends: [[f64; 3]; 2],
    background: Option<(&[[f64; 3]], &[f64])>,
    fit_to_paths: bool,
) -> Bounds {
    let route = || paths.iter().flat_map(|(_, nodes, _)| nodes.iter()).chain(ends.iter());
    match background {
        Some((points, _)) if !fit_to_paths => Bounds::of(route().chain(points.iter())),
        _ => {
            let tight = Bounds::of_with_margin(route(), 0.0);
            let largest = (0..3).map(|a| tight.high[a] - tight.low[a]).fold(0.0, f64::max);
            Bounds::of_with_margin(route(), (0.25 * largest).max(1.0))
        }
    }
}

/// The faint background cloud of [`paths3d`]: the points `shown`, far to near.
fn draw_background(
    plot: &Canvas,
    scene: &Scene,
    (points, values): (&[[f64; 3]], &[f64]),
    shown: &[usize],
    options: &PathsOptions,
) -> DrawResult {
    let dots: Vec<Dot> = shown
        .iter()
        .map(|&i| {
            let color = if values[i].is_nan() {
                MISSING
            } else {
                viridis_scaled(values[i], options.background_range)
            };
            scene.dot(points[i], color.mix(0.28))
        })
        .collect();
    draw_dots(plot, dots, (auto_radius(shown.len(), &options.figure) * 0.8).max(1.0))
}

/// The paths of [`paths3d`]: in their colours, or coloured by `options.path_values`.
fn draw_paths(
    plot: &Canvas,
    scene: &Scene,
    paths: &[(&str, &[[f64; 3]], RGBColor)],
    options: &PathsOptions,
    fonts: &Fonts,
) -> DrawResult {
    let node_radius = (fonts.unit * 0.45).round().max(2.0) as i32;
    for (index, (_, nodes, color)) in paths.iter().enumerate() {
        let pixels: Vec<(i32, i32)> = nodes.iter().map(|&p| scene.camera.pixel(p)).collect();
        if let Some(values) = options.path_values.get(index) {
            draw_valued_path(plot, &pixels, values, options.background_range, *color, fonts)?;
            continue;
        }
        plot.draw(&PathElement::new(pixels.clone(), color.stroke_width(3)))?;
        if nodes.len() <= 300 {
            for &pixel in &pixels {
                draw_marker(plot, Marker::Circle, pixel, node_radius, *color, None)?;
            }
        }
    }
    Ok(())
}

fn invalid(figure: &'static str, message: String) -> ReportError {
    ReportError::InvalidInput { figure, message }
}

fn check_points(figure: &'static str, what: &str, points: &[[f64; 3]]) -> Result<(), ReportError> {
    match points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        Some(i) => Err(invalid(
            figure,
            format!("{what}[{i}] = {:?} has a non-finite coordinate", points[i]),
        )),
        None => Ok(()),
    }
}

/// Values may be NaN ("no value") but not infinite, and must match the points one to one.
fn check_values(figure: &'static str, what: &str, values: &[f64], expected: usize) -> Result<(), ReportError> {
    if values.len() != expected {
        return Err(invalid(
            figure,
            format!("{what} has {} entries but there are {expected} points", values.len()),
        ));
    }
    match values.iter().position(|v| v.is_infinite()) {
        Some(i) => Err(invalid(figure, format!("{what}[{i}] = {} is infinite", values[i]))),
        None => Ok(()),
    }
}

/// Indices of at most `cap` of `count` items, evenly spread and always the same.
fn subsample(count: usize, cap: usize) -> Vec<usize> {
    if count <= cap {
        (0..count).collect()
    } else {
        (0..cap)
            .map(|k| ((k as u128 * count as u128) / cap as u128) as usize)
            .collect()
    }
}

/// Radius (px) keeping 1e3–1e5 points readable: in a 900×700 image 3.5 px at 1 000
/// points, ∝ 1/√n, at least 1; proportional to the image size.
fn auto_radius(count: usize, figure: &FigureOptions) -> f64 {
    /// The reference image (px) and the radius (px) at [`REFERENCE_COUNT`] points in it.
    const REFERENCE_SIZE: (f64, f64) = (900.0, 700.0);
    const REFERENCE_RADIUS: f64 = 3.5;
    const REFERENCE_COUNT: f64 = 1000.0;
    /// Largest radius (px) in the reference image.
    const MAX_RADIUS: f64 = 4.0;
    let grow = (f64::from(figure.width) / REFERENCE_SIZE.0).min(f64::from(figure.height) / REFERENCE_SIZE.1);
    (REFERENCE_RADIUS * grow * (REFERENCE_COUNT / count.max(1) as f64).sqrt()).clamp(1.0, MAX_RADIUS * grow.max(1.0))
}

/// `(x, y, z)` with at most two decimals, trailing zeros dropped, e.g. "(0, 6, -3)".
pub fn format_point(p: [f64; 3]) -> String {
    format!(
        "({}, {}, {})",
        format_short(p[0], 2),
        format_short(p[1], 2),
        format_short(p[2], 2)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsample_is_even_and_within_bounds() {
        assert_eq!(subsample(5, 10), vec![0, 1, 2, 3, 4]);
        assert_eq!(subsample(10, 5), vec![0, 2, 4, 6, 8]);
        let picked = subsample(1_000_003, 50_000);
        assert_eq!(picked.len(), 50_000);
        assert!(picked.windows(2).all(|w| w[0] < w[1]));
        assert!(*picked.last().unwrap() < 1_000_003);
    }

    #[test]
    fn format_point_drops_trailing_zeros() {
        assert_eq!(format_point([0.0, 6.0, -3.0]), "(0, 6, -3)");
        assert_eq!(format_point([0.25, -1.5, 2.126]), "(0.25, -1.5, 2.13)");
    }
}
