//! 2D figures: voxel-map sections, line series and labelled heat-map tables.

use crate::io::policy::Sink;
use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::axes::Axes2d;
use super::colormap::{luminance, palette, viridis_scaled};
use super::draw::{
    Fonts, GRID, INK, LegendEntry, LegendLayout, Marker, check_range, colorbar_width, draw_colorbar, draw_marker,
    draw_title, format_number, format_short, text, text_vertical, text_width, title_height,
};
use super::output::{Canvas, DrawResult, render_png};
use super::{FigureOptions, ReportError};

/// Options of [`series`].
#[derive(Clone, Debug, PartialEq)]
pub struct SeriesOptions {
    /// Image size and font scale.
    pub figure: FigureOptions,
    /// Fixed x range; `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range (e.g. `(0, 1)` for dexterity); `None` fits the data with 5 % padding.
    pub y_range: Option<(f64, f64)>,
    /// Mark every point (default true); only applied to series of at most 200 points,
    /// longer ones are drawn as plain lines.
    pub markers: bool,
    /// Line colours by series index; missing entries come from [`super::colormap::PALETTE`].
    pub colors: Vec<RGBColor>,
    /// Points to single out (e.g. degenerate survey cases) as large black-edged
    /// diamonds over the lines, with their legend label; none by default.
    pub highlights: Option<(String, Vec<(f64, f64)>)>,
}

impl Default for SeriesOptions {
    fn default() -> Self {
        Self {
            figure: FigureOptions::default(),
            x_range: None,
            y_range: None,
            markers: true,
            colors: Vec::new(),
            highlights: None,
        }
    }
}

/// Options of [`heatmap_table`].
#[derive(Clone, Debug, PartialEq)]
pub struct TableOptions {
    /// Image size and font scale.
    pub figure: FigureOptions,
    /// Colour range; `None` uses the smallest and largest finite value.
    pub value_range: Option<(f64, f64)>,
    /// Decimals of the cell annotations (default 2).
    pub decimals: usize,
    /// Title of the row axis, e.g. "locked joint" (default none).
    pub row_title: String,
    /// Title of the column axis, e.g. "lock angle [deg]" (default none).
    pub col_title: String,
    /// Write each cell's value into it (default true); see [`heatmap_table`].
    pub annotate: bool,
}

impl Default for TableOptions {
    fn default() -> Self {
        Self {
            figure: FigureOptions::default(),
            value_range: None,
            decimals: 2,
            row_title: String::new(),
            col_title: String::new(),
            annotate: true,
        }
    }
}

fn invalid(figure: &'static str, message: String) -> ReportError {
    ReportError::InvalidInput { figure, message }
}

/// A section of a voxel map (Figs. 7–9): each cell `(u, v, value)` — the centre of a
/// square of side `cell_size` (m) in the section plane — is filled with the viridis colour
/// of `value` over the range of `colorbar` (`(label, (low, high))`); positions without a cell stay white, as do cells whose
/// value is NaN. Axes are in metres with equal scale on both; `axis_labels` name them
/// (e.g. "y [m]", "z [m]" for the section x = 0).
///
/// Errors: no cells, non-finite `u`/`v` or infinite values, `cell_size` not positive and
/// finite, a bad range, a path not ending in `.png`, any failure to write.
#[expect(
    clippy::too_many_arguments,
    reason = "the figure's data and options, then where it is written"
)]
pub fn heatmap_section(
    path: impl AsRef<Path>,
    title: &str,
    axis_labels: [&str; 2],
    cells: &[(f64, f64, f64)],
    cell_size: f64,
    colorbar: (&str, (f64, f64)),
    options: &FigureOptions,
    out: &impl Sink,
) -> Result<(), ReportError> {
    let [xlabel, ylabel] = axis_labels;
    let (colorbar_label, value_range) = colorbar;
    const FIGURE: &str = "heatmap_section";
    if cells.is_empty() {
        return Err(ReportError::EmptyInput {
            figure: FIGURE,
            what: "cells".to_string(),
        });
    }
    if !(cell_size.is_finite() && cell_size > 0.0) {
        return Err(invalid(
            FIGURE,
            format!("cell_size {cell_size} must be positive and finite"),
        ));
    }
    check_range(FIGURE, "value range", value_range)?;
    if let Some(i) = cells
        .iter()
        .position(|c| !c.0.is_finite() || !c.1.is_finite() || c.2.is_infinite())
    {
        return Err(invalid(
            FIGURE,
            format!(
                "cells[{i}] = {:?} has a non-finite position or an infinite value",
                cells[i]
            ),
        ));
    }
    let half = cell_size / 2.0;
    let fold = |pick: fn(&(f64, f64, f64)) -> f64| {
        cells
            .iter()
            .map(pick)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)))
    };
    let (u_low, u_high) = fold(|c| c.0);
    let (v_low, v_high) = fold(|c| c.1);
    // Half a cell of white around the occupied cells.
    let u_span = (u_low - 2.0 * half, u_high + 2.0 * half);
    let v_span = (v_low - 2.0 * half, v_high + 2.0 * half);
    let filled = cells.iter().filter(|c| !c.2.is_nan()).count();
    let caption = format!("{filled} cells of {} m", format_short(cell_size, 4));
    render_png(out, FIGURE, path.as_ref(), options, |canvas| {
        let fonts = Fonts::new(options);
        let (head, body) = canvas.split_vertically(title_height(&fonts, true));
        draw_title(&head, title, Some(&caption), &fonts)?;
        let width = body.dim_in_pixel().0;
        let (chart_area, strip) = body.split_horizontally(width.saturating_sub(colorbar_width(&fonts)));
        let axes = Axes2d::new(&chart_area, &fonts, u_span, v_span, true)?;
        let mut chart = axes.chart(&chart_area, &fonts, xlabel, ylabel)?;
        chart.draw_series(cells.iter().filter(|c| !c.2.is_nan()).map(|&(u, v, value)| {
            Rectangle::new(
                [(u - half, v - half), (u + half, v + half)],
                viridis_scaled(value, value_range).filled(),
            )
        }))?;
        // The colour bar spans the plotting area's height.
        let (_, plot_top) = chart.plotting_area().get_base_pixel();
        let top = plot_top - body.get_base_pixel().1;
        let bottom = top + chart.plotting_area().dim_in_pixel().1 as i32;
        draw_colorbar(&strip, value_range, colorbar_label, &fonts, top, bottom)
    })
}

/// The figure name of [`series`] in errors.
const SERIES: &str = "series";
/// Automatic x range of [`series`]: the data's span widened by 2 % on each side.
const X_PADDING: f64 = 0.02;
/// Automatic y range of [`series`]: the data's span widened by 5 % on each side.
const Y_PADDING: f64 = 0.05;
/// A series of more points than this is drawn without markers (they would merge).
const MAX_MARKED_POINTS: usize = 200;

/// The errors [`series`] documents, before anything is drawn.
fn check_series(series: &[(&str, &[(f64, f64)])], options: &SeriesOptions) -> Result<(), ReportError> {
    if series.iter().all(|(_, points)| points.is_empty()) {
        return Err(ReportError::EmptyInput {
            figure: SERIES,
            what: "series (no series has a point)".to_string(),
        });
    }
    for (label, points) in series {
        if let Some(i) = points.iter().position(|p| !p.0.is_finite() || p.1.is_infinite()) {
            return Err(invalid(
                SERIES,
                format!("series `{label}` point {i} = {:?} is not finite", points[i]),
            ));
        }
    }
    let highlights = options.highlights.iter().flat_map(|(_, points)| points);
    if let Some(p) = highlights.into_iter().find(|p| !p.0.is_finite() || !p.1.is_finite()) {
        return Err(invalid(SERIES, format!("highlighted point {p:?} is not finite")));
    }
    if let Some(range) = options.x_range {
        check_range(SERIES, "x range", range)?;
    }
    if let Some(range) = options.y_range {
        check_range(SERIES, "y range", range)?;
    }
    Ok(())
}

/// The x and y ranges of [`series`]: the fixed ones, else the data's padded spans
/// (NaN y values ignored; `0..1` when there is no y value).
fn series_ranges(series: &[(&str, &[(f64, f64)])], options: &SeriesOptions) -> ((f64, f64), (f64, f64)) {
    let all = || series.iter().flat_map(|(_, points)| points.iter());
    let x_range = options.x_range.unwrap_or_else(|| {
        let (lo, hi) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.0), hi.max(p.0))
        });
        padded(lo, hi, X_PADDING)
    });
    let y_range = options.y_range.unwrap_or_else(|| {
        let (lo, hi) = all()
            .filter(|p| !p.1.is_nan())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.1), hi.max(p.1))
            });
        if lo.is_finite() {
            padded(lo, hi, Y_PADDING)
        } else {
            (0.0, 1.0)
        }
    });
    (x_range, y_range)
}

/// A line-and-marker plot (Fig. 11, dexterity along the paths; joint angles along a
/// trajectory): one line per `(label, points)` series with a legend under the title.
///
/// NaN y values break a line (a gap); x values must be finite. An empty series keeps its
/// legend entry.
///
/// Errors: no series has a point, a non-finite x or infinite y, a bad fixed range, a path
/// not ending in `.png`, any failure to write.
pub fn series(
    path: impl AsRef<Path>,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(&str, &[(f64, f64)])],
    options: &SeriesOptions,
    out: &impl Sink,
) -> Result<(), ReportError> {
    check_series(series, options)?;
    let (x_range, y_range) = series_ranges(series, options);
    let color = |index: usize| series_color(options, index);
    let marked = |points: &[(f64, f64)]| series_marked(options, points);
    let entries = series_legend(series, options);
    render_png(out, SERIES, path.as_ref(), &options.figure, |canvas| {
        let fonts = Fonts::new(&options.figure);
        let (head, rest) = canvas.split_vertically(title_height(&fonts, false));
        draw_title(&head, title, None, &fonts)?;
        let width = rest.dim_in_pixel().0 as i32;
        let legend = LegendLayout::new(&rest, &entries, width - (fonts.unit * 4.0) as i32, &fonts)?;
        let (legend_strip, body) = rest.split_vertically(legend.height());
        legend.draw(&legend_strip, &entries, &fonts)?;
        let axes = Axes2d::new(&body, &fonts, x_range, y_range, false)?;
        let chart = axes.chart(&body, &fonts, xlabel, ylabel)?;
        let plotting = chart.plotting_area();
        let radius = (fonts.unit * 0.45).round().max(2.0) as i32;
        for (index, (_, points)) in series.iter().enumerate() {
            let style = color(index).stroke_width(2);
            for segment in points.split(|p| p.1.is_nan()).filter(|s| !s.is_empty()) {
                plotting.draw(&PathElement::new(segment.to_vec(), style))?;
            }
            if marked(points) {
                // Markers go on the enclosing area so that those on the border are not clipped;
                // points outside a fixed range get none (their lines are clipped).
                let origin = body.get_base_pixel();
                let inside =
                    |p: &&(f64, f64)| (x_range.0..=x_range.1).contains(&p.0) && (y_range.0..=y_range.1).contains(&p.1);
                for &(x, y) in points.iter().filter(inside) {
                    let (px, py) = chart.backend_coord(&(x, y));
                    draw_marker(
                        &body,
                        Marker::Circle,
                        (px - origin.0, py - origin.1),
                        radius,
                        color(index),
                        None,
                    )?;
                }
            }
        }
        let origin = body.get_base_pixel();
        for &(x, y) in options.highlights.iter().flat_map(|(_, points)| points) {
            let (px, py) = chart.backend_coord(&(x, y));
            let at = (px - origin.0, py - origin.1);
            draw_marker(
                &body,
                Marker::Diamond,
                at,
                2 * radius,
                HIGHLIGHT,
                Some(RGBColor(255, 255, 255)),
            )?;
        }
        Ok(())
    })
}

/// Series `index`'s colour: the options' own, else the palette's.
fn series_color(options: &SeriesOptions, index: usize) -> RGBColor {
    options.colors.get(index).copied().unwrap_or_else(|| palette(index))
}

/// Whether a series of `points` gets markers: if asked for and not too many.
fn series_marked(options: &SeriesOptions, points: &[(f64, f64)]) -> bool {
    options.markers && points.len() <= MAX_MARKED_POINTS
}

/// The legend of [`series`]: a line per series (with a circle where it has markers),
/// then a diamond for the highlights.
fn series_legend(series: &[(&str, &[(f64, f64)])], options: &SeriesOptions) -> Vec<LegendEntry> {
    series
        .iter()
        .enumerate()
        .map(|(index, (label, points))| LegendEntry {
            label: label.to_string(),
            color: series_color(options, index),
            line: true,
            marker: if series_marked(options, points) {
                Marker::Circle
            } else {
                Marker::None
            },
        })
        .chain(options.highlights.iter().map(|(label, _)| LegendEntry {
            label: label.clone(),
            color: HIGHLIGHT,
            line: false,
            marker: Marker::Diamond,
        }))
        .collect()
}

/// Fill of [`SeriesOptions::highlights`]: black, which no palette colour is.
const HIGHLIGHT: RGBColor = RGBColor(0, 0, 0);

/// `(lo, hi)` widened by `fraction` of its span on both sides; a zero span becomes ±0.5
/// (or ±10 % of the value).
fn padded(lo: f64, hi: f64, fraction: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 0.0 {
        (lo - fraction * span, hi + fraction * span)
    } else {
        let half = (0.1 * lo.abs()).max(0.5);
        (lo - half, hi + half)
    }
}

/// A labelled heat-map table (e.g. joint × lock angle → mean dexterity): `values[row][col]`
/// coloured with viridis over `options.value_range` (or the data's finite range), NaN cells
/// left white. Row 0 is drawn at the top. With `options.annotate`, each cell shows its value with
/// `options.decimals` decimals ("n/a" for NaN) in black or white for contrast; annotations
/// are left out when the cells are too small for text of at least 8 px. Column labels are
/// thinned to every k-th when they would overlap.
///
/// Errors: no rows or no columns, `values` not `rows × cols`, an infinite value, a bad
/// range, a path not ending in `.png`, any failure to write.
#[expect(
    clippy::too_many_arguments,
    reason = "the figure's data and options, then where it is written"
)]
pub fn heatmap_table(
    path: impl AsRef<Path>,
    title: &str,
    row_labels: &[String],
    col_labels: &[String],
    values: &[Vec<f64>],
    colorbar_label: &str,
    options: &TableOptions,
    out: &impl Sink,
) -> Result<(), ReportError> {
    const FIGURE: &str = "heatmap_table";
    check_table(FIGURE, row_labels, col_labels, values)?;
    let range = table_range(FIGURE, values, options)?;
    render_png(out, FIGURE, path.as_ref(), &options.figure, |canvas| {
        let fonts = Fonts::new(&options.figure);
        let (head, body) = canvas.split_vertically(title_height(&fonts, false));
        draw_title(&head, title, None, &fonts)?;
        let width = body.dim_in_pixel().0;
        let (table, strip) = body.split_horizontally(width.saturating_sub(colorbar_width(&fonts)));
        let layout = TableLayout::new(&table, row_labels, col_labels, options, &fonts)?;
        draw_cells(&table, &layout, values, range, options, &fonts)?;
        draw_table_labels(&table, &layout, row_labels, col_labels, options, &fonts)?;
        draw_colorbar(
            &strip,
            range,
            colorbar_label,
            &fonts,
            layout.top,
            layout.y_at(layout.rows),
        )
    })
}

/// The shape checks of [`heatmap_table`]: labels present, `values` is rows × cols, no infinity.
fn check_table(
    figure: &'static str,
    row_labels: &[String],
    col_labels: &[String],
    values: &[Vec<f64>],
) -> Result<(), ReportError> {
    if row_labels.is_empty() || col_labels.is_empty() {
        return Err(ReportError::EmptyInput {
            figure,
            what: "row_labels or col_labels".to_string(),
        });
    }
    if values.len() != row_labels.len() {
        return Err(invalid(
            figure,
            format!(
                "values has {} rows but there are {} row labels",
                values.len(),
                row_labels.len()
            ),
        ));
    }
    for (r, row) in values.iter().enumerate() {
        if row.len() != col_labels.len() {
            return Err(invalid(
                figure,
                format!(
                    "values row {r} has {} entries but there are {} column labels",
                    row.len(),
                    col_labels.len()
                ),
            ));
        }
        if let Some(c) = row.iter().position(|v| v.is_infinite()) {
            return Err(invalid(figure, format!("values[{r}][{c}] = {} is infinite", row[c])));
        }
    }
    Ok(())
}

/// The colour range of [`heatmap_table`]: the option, or the finite range of the data.
fn table_range(figure: &'static str, values: &[Vec<f64>], options: &TableOptions) -> Result<(f64, f64), ReportError> {
    if let Some(range) = options.value_range {
        check_range(figure, "value range", range)?;
        return Ok(range);
    }
    let (lo, hi) = values
        .iter()
        .flatten()
        .filter(|v| !v.is_nan())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    Ok(if !lo.is_finite() {
        (0.0, 1.0)
    } else if lo < hi {
        (lo, hi)
    } else {
        padded(lo, hi, 0.0)
    })
}

/// Where the cells and labels of [`heatmap_table`] go (px in the table area).
struct TableLayout {
    left: i32,
    top: i32,
    gap: i32,
    rows: i32,
    cols: i32,
    cell_w: f64,
    cell_h: f64,
    col_label_width: i32,
}

impl TableLayout {
    fn new(
        table: &Canvas,
        row_labels: &[String],
        col_labels: &[String],
        options: &TableOptions,
        fonts: &Fonts,
    ) -> Result<Self, Box<dyn std::error::Error>> {
        let (table_w, table_h) = {
            let (w, h) = table.dim_in_pixel();
            (w as i32, h as i32)
        };
        let gap = (fonts.unit * 0.8).round() as i32;
        let mut row_label_width = 0;
        for label in row_labels {
            row_label_width = row_label_width.max(text_width(table, label, fonts.tick)?);
        }
        let mut col_label_width = 0;
        for label in col_labels {
            col_label_width = col_label_width.max(text_width(table, label, fonts.tick)?);
        }
        let title_room = |title: &str| {
            if title.is_empty() {
                0
            } else {
                (fonts.label * 1.8).round() as i32
            }
        };
        let left = (fonts.unit * 1.5).round() as i32 + title_room(&options.row_title) + row_label_width + gap;
        let top = (fonts.unit * 1.5).round() as i32;
        let right = table_w - (fonts.unit * 1.5).round() as i32;
        let bottom = table_h - title_room(&options.col_title) - (fonts.tick * 1.8).round() as i32 - gap;
        let (rows, cols) = (row_labels.len() as i32, col_labels.len() as i32);
        let cell_w = f64::from((right - left).max(cols)) / f64::from(cols);
        let cell_h = f64::from((bottom - top).max(rows)) / f64::from(rows);
        Ok(Self {
            left,
            top,
            gap,
            rows,
            cols,
            cell_w,
            cell_h,
            col_label_width,
        })
    }

    fn x_at(&self, c: i32) -> i32 {
        self.left + (f64::from(c) * self.cell_w).round() as i32
    }

    fn y_at(&self, r: i32) -> i32 {
        self.top + (f64::from(r) * self.cell_h).round() as i32
    }

    /// Annotation size: fits the widest annotation in a cell, at most the tick size;
    /// `None` when annotations are off or would be smaller than 8 px.
    fn annotation_size(&self, values: &[Vec<f64>], options: &TableOptions, fonts: &Fonts) -> Option<f64> {
        let longest = values
            .iter()
            .flatten()
            .map(|v| {
                if v.is_nan() {
                    3
                } else {
                    format_number(*v, options.decimals).chars().count()
                }
            })
            .max()
            .unwrap_or(3)
            .max(3);
        let size = fonts
            .tick
            .min(self.cell_h * 0.5)
            .min(self.cell_w * 0.9 / (longest as f64 * 0.62));
        (options.annotate && size >= 8.0).then_some(size)
    }
}

/// The coloured cells of [`heatmap_table`], their grid and annotations, and the frame.
fn draw_cells(
    table: &Canvas,
    layout: &TableLayout,
    values: &[Vec<f64>],
    range: (f64, f64),
    options: &TableOptions,
    fonts: &Fonts,
) -> DrawResult {
    let annotation_size = layout.annotation_size(values, options, fonts);
    for (r, row) in values.iter().enumerate() {
        for (c, &value) in row.iter().enumerate() {
            let (r, c) = (r as i32, c as i32);
            let (x0, y0, x1, y1) = (layout.x_at(c), layout.y_at(r), layout.x_at(c + 1), layout.y_at(r + 1));
            let fill = if value.is_nan() {
                WHITE
            } else {
                viridis_scaled(value, range)
            };
            table.draw(&Rectangle::new([(x0, y0), (x1, y1)], fill.filled()))?;
            table.draw(&Rectangle::new([(x0, y0), (x1, y1)], GRID.stroke_width(1)))?;
            if let Some(size) = annotation_size {
                let (label, ink) = if value.is_nan() {
                    ("n/a".to_string(), RGBColor(0x88, 0x88, 0x88))
                } else {
                    let ink = if luminance(fill) < 0.35 { WHITE } else { INK };
                    (format_number(value, options.decimals), ink)
                };
                text(
                    table,
                    &label,
                    ((x0 + x1) / 2, (y0 + y1) / 2),
                    size,
                    ink,
                    HPos::Center,
                    VPos::Center,
                )?;
            }
        }
    }
    table.draw(&Rectangle::new(
        [
            (layout.left, layout.top),
            (layout.x_at(layout.cols), layout.y_at(layout.rows)),
        ],
        INK.stroke_width(1),
    ))?;
    Ok(())
}

/// Row and column labels of [`heatmap_table`] (columns thinned to every k-th when they
/// would overlap) and the two axis titles.
fn draw_table_labels(
    table: &Canvas,
    layout: &TableLayout,
    row_labels: &[String],
    col_labels: &[String],
    options: &TableOptions,
    fonts: &Fonts,
) -> DrawResult {
    let (gap, bottom) = (layout.gap, layout.y_at(layout.rows));
    for (r, label) in row_labels.iter().enumerate() {
        let y = (layout.y_at(r as i32) + layout.y_at(r as i32 + 1)) / 2;
        text(
            table,
            label,
            (layout.left - gap, y),
            fonts.tick,
            INK,
            HPos::Right,
            VPos::Center,
        )?;
    }
    let every = ((f64::from(layout.col_label_width + gap)) / layout.cell_w)
        .ceil()
        .max(1.0) as usize;
    for (c, label) in col_labels.iter().enumerate().step_by(every) {
        let x = (layout.x_at(c as i32) + layout.x_at(c as i32 + 1)) / 2;
        text(
            table,
            label,
            (x, bottom + gap),
            fonts.tick,
            INK,
            HPos::Center,
            VPos::Top,
        )?;
    }
    if !options.row_title.is_empty() {
        let x = (fonts.unit * 1.5 + fonts.label * 0.6).round() as i32;
        text_vertical(
            table,
            &options.row_title,
            (x, (layout.top + bottom) / 2),
            fonts.label,
            INK,
        )?;
    }
    if !options.col_title.is_empty() {
        let y = bottom + gap + (fonts.tick * 1.6 + fonts.label * 0.4).round() as i32;
        text(
            table,
            &options.col_title,
            ((layout.left + layout.x_at(layout.cols)) / 2, y),
            fonts.label,
            INK,
            HPos::Center,
            VPos::Top,
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_widens_and_handles_zero_span() {
        assert_eq!(padded(0.0, 10.0, 0.1), (-1.0, 11.0));
        assert_eq!(padded(2.0, 2.0, 0.1), (1.5, 2.5));
        assert_eq!(padded(100.0, 100.0, 0.1), (90.0, 110.0));
    }
}
