//! Paths that lie in one plane, drawn in that plane (a 2D Fig. 10): over the map's
//! section in that plane, each path coloured by value (e.g. D) with a colour bar.

use crate::io::policy::Sink;
use std::path::Path;

use plotters::prelude::*;

use super::axes::Axes2d;
use super::colormap::viridis_scaled;
use super::draw::{
    Fonts, LegendEntry, LegendLayout, Marker, check_range, colorbar_width, draw_colorbar, draw_endpoints, draw_title,
    draw_valued_path, endpoint_entries, format_short, title_height,
};
use super::output::render_png;
use super::{FigureOptions, ReportError};

/// Opacity of the background section cells, so the paths stand out on them.
const BACKGROUND_OPACITY: f64 = 0.35;

/// A cell of a section: its centre `(u, v)` in the plane (m) and its value.
pub type SectionCell = (f64, f64, f64);

/// One path of [`paths2d`].
#[derive(Clone, Copy, Debug)]
pub struct PlanePath<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Nodes `(u, v)` in the plane (m).
    pub nodes: &'a [[f64; 2]],
    /// One value per node (e.g. D), coloured over the figure's colour-bar range; NaN is grey.
    pub values: &'a [f64],
    /// The path's own colour: its casing and its legend entry.
    pub color: RGBColor,
}

/// What [`paths2d`] draws.
#[derive(Clone, Copy, Debug)]
pub struct PlaneFigure<'a> {
    /// Title line.
    pub title: &'a str,
    /// Caption under the title (e.g. which plane).
    pub caption: &'a str,
    /// Names of the two axes, e.g. `["y [m]", "z [m]"]`.
    pub axis_labels: [&'a str; 2],
    /// Section cells `(u, v, value)` of side `.1` (m), drawn faint under the paths; NaN
    /// cells stay white. `None` draws the paths alone.
    pub background: Option<(&'a [SectionCell], f64)>,
    /// The paths.
    pub paths: &'a [PlanePath<'a>],
    /// Start and goal `(u, v)` (m) and their legend labels.
    pub start: ([f64; 2], &'a str),
    /// See `start`.
    pub goal: ([f64; 2], &'a str),
    /// Colour-bar label and range of the values.
    pub colorbar: (&'a str, (f64, f64)),
}

/// The axis (0 = x, 1 = y, 2 = z) and coordinate of an axis-aligned plane holding every
/// point: the first axis along which all points are within `tolerance` (m) of the first
/// point's coordinate. `None` for no points or when no such axis exists.
pub fn common_plane(points: &[[f64; 3]], tolerance: f64) -> Option<(usize, f64)> {
    let first = points.first()?;
    (0..3).find_map(|axis| {
        points
            .iter()
            .all(|p| (p[axis] - first[axis]).abs() <= tolerance)
            .then_some((axis, first[axis]))
    })
}

/// Paths in a plane (a 2D Fig. 10): equal scale on both axes, framed on the paths, start
/// and goal with a margin of 25 % of their largest extent (at least 1 m); the background
/// section faint, each path cased in its colour with segments and node markers coloured
/// by value; start (circle) and goal (diamond) markers; a legend and a colour bar.
///
/// Errors: no path has a node, a node count different from the value count, non-finite
/// coordinates, infinite values, a background cell size not positive, a bad range, a path
/// not ending in `.png`, any failure to write.
pub fn paths2d(
    path: impl AsRef<Path>,
    figure: &PlaneFigure,
    options: &FigureOptions,
    out: &impl Sink,
) -> Result<(), ReportError> {
    const FIGURE: &str = "paths2d";
    check(FIGURE, figure)?;
    let (colorbar_label, range) = figure.colorbar;
    let (u_span, v_span) = frame(figure);
    let mut entries: Vec<LegendEntry> = figure
        .paths
        .iter()
        .map(|p| LegendEntry {
            label: p.label.to_string(),
            color: p.color,
            line: true,
            marker: Marker::None,
        })
        .collect();
    entries.extend(endpoint_entries(figure.start.1.to_string(), figure.goal.1.to_string()));
    render_png(out, FIGURE, path.as_ref(), options, |canvas| {
        let fonts = Fonts::new(options);
        let (head, rest) = canvas.split_vertically(title_height(&fonts, true));
        draw_title(&head, figure.title, Some(figure.caption), &fonts)?;
        let width = rest.dim_in_pixel().0 as i32;
        let legend = LegendLayout::new(&rest, &entries, width - (fonts.unit * 4.0) as i32, &fonts)?;
        let (legend_strip, body) = rest.split_vertically(legend.height());
        legend.draw(&legend_strip, &entries, &fonts)?;
        let (chart_area, strip) = body.split_horizontally(body.dim_in_pixel().0.saturating_sub(colorbar_width(&fonts)));
        let axes = Axes2d::new(&chart_area, &fonts, u_span, v_span, true)?;
        let [xlabel, ylabel] = figure.axis_labels;
        let mut chart = axes.chart(&chart_area, &fonts, xlabel, ylabel)?;
        if let Some((cells, side)) = figure.background {
            let half = side / 2.0;
            chart.draw_series(cells.iter().filter(|c| !c.2.is_nan()).map(|&(u, v, value)| {
                Rectangle::new(
                    [(u - half, v - half), (u + half, v + half)],
                    viridis_scaled(value, range).mix(BACKGROUND_OPACITY).filled(),
                )
            }))?;
        }
        let origin = chart_area.get_base_pixel();
        let pixel = |p: [f64; 2]| {
            let (x, y) = chart.backend_coord(&(p[0], p[1]));
            (x - origin.0, y - origin.1)
        };
        for p in figure.paths {
            let pixels: Vec<(i32, i32)> = p.nodes.iter().map(|&n| pixel(n)).collect();
            draw_valued_path(&chart_area, &pixels, p.values, range, p.color, &fonts)?;
        }
        draw_endpoints(&chart_area, pixel(figure.start.0), pixel(figure.goal.0), &fonts)?;
        let (_, plot_top) = chart.plotting_area().get_base_pixel();
        let top = plot_top - body.get_base_pixel().1;
        let bottom = top + chart.plotting_area().dim_in_pixel().1 as i32;
        draw_colorbar(&strip, range, colorbar_label, &fonts, top, bottom)
    })
}

/// The input checks of [`paths2d`].
fn check(figure_name: &'static str, figure: &PlaneFigure) -> Result<(), ReportError> {
    let invalid = |message: String| ReportError::InvalidInput {
        figure: figure_name,
        message,
    };
    if figure.paths.iter().all(|p| p.nodes.is_empty()) {
        return Err(ReportError::EmptyInput {
            figure: figure_name,
            what: "paths (no path has a node)".to_string(),
        });
    }
    for p in figure.paths {
        if p.values.len() != p.nodes.len() {
            return Err(invalid(format!(
                "path `{}` has {} nodes but {} values",
                p.label,
                p.nodes.len(),
                p.values.len()
            )));
        }
        let bad_node = p.nodes.iter().position(|n| n.iter().any(|c| !c.is_finite()));
        let bad_value = p.values.iter().position(|v| v.is_infinite());
        if let Some(i) = bad_node.or(bad_value) {
            return Err(invalid(format!(
                "path `{}` node {i} {:?} (value {}) is not finite",
                p.label, p.nodes[i], p.values[i]
            )));
        }
    }
    if [figure.start.0, figure.goal.0].iter().flatten().any(|c| !c.is_finite()) {
        return Err(invalid(format!(
            "start {:?} or goal {:?} is not finite",
            figure.start.0, figure.goal.0
        )));
    }
    if let Some((cells, side)) = figure.background {
        if !(side.is_finite() && side > 0.0) {
            return Err(invalid(format!(
                "background cell size {side} must be positive and finite"
            )));
        }
        if let Some(i) = cells
            .iter()
            .position(|c| !c.0.is_finite() || !c.1.is_finite() || c.2.is_infinite())
        {
            return Err(invalid(format!("background cell {i} {:?} is not finite", cells[i])));
        }
    }
    check_range(figure_name, "colour-bar range", figure.colorbar.1)
}

/// The `(u, v)` spans drawn: the nodes, start and goal with a margin of a quarter of their
/// largest extent, at least 1 m.
fn frame(figure: &PlaneFigure) -> ((f64, f64), (f64, f64)) {
    let points = figure
        .paths
        .iter()
        .flat_map(|p| p.nodes.iter())
        .chain([&figure.start.0, &figure.goal.0]);
    let (mut low, mut high) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in points {
        for axis in 0..2 {
            low[axis] = low[axis].min(p[axis]);
            high[axis] = high[axis].max(p[axis]);
        }
    }
    let largest = (high[0] - low[0]).max(high[1] - low[1]);
    let margin = (0.25 * largest).max(1.0);
    ((low[0] - margin, high[0] + margin), (low[1] - margin, high[1] + margin))
}

/// A plane's name for captions and file names, e.g. "x = 1.5".
pub fn plane_name(axis: usize, value: f64) -> String {
    format!("{} = {}", ["x", "y", "z"][axis.min(2)], format_short(value, 4))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn common_plane_finds_the_shared_coordinate() {
        let points = [[0.0, 6.0, -3.0], [1e-9, 5.0, -2.0], [0.0, -3.0, 1.0]];
        assert_eq!(common_plane(&points, 1e-6), Some((0, 0.0)));
        let points = [[1.0, 2.0, 4.0], [0.0, 3.0, 4.0]];
        assert_eq!(common_plane(&points, 1e-6), Some((2, 4.0)));
        let points = [[1.0, 2.0, 4.0], [0.0, 3.0, 5.0]];
        assert_eq!(common_plane(&points, 1e-6), None);
        assert_eq!(common_plane(&[], 1e-6), None);
    }

    #[test]
    fn plane_names_are_short() {
        assert_eq!(plane_name(0, 1.5), "x = 1.5");
        assert_eq!(plane_name(2, -3.0), "z = -3");
    }
}
