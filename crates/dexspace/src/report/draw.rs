//! Drawing helpers shared by the figures: fonts, text placement, ticks, colour bar, legend.
//!
//! Everything here works in pixel coordinates of a [`Canvas`].

use plotters::prelude::*;
use plotters::style::FontTransform;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::FigureOptions;
use super::colormap::viridis;
use super::output::{Canvas, DrawResult};
use crate::text::one_line;

/// Dark grey used for axes, ticks and text (softer than pure black, still high contrast).
pub(crate) const INK: RGBColor = RGBColor(0x22, 0x22, 0x22);
/// Light grey for grid lines.
pub(crate) const GRID: RGBColor = RGBColor(0xd0, 0xd0, 0xd0);
/// Fill of 3D axis panels.
pub(crate) const PANEL: RGBColor = RGBColor(0xf3, 0xf3, 0xf3);
/// Colour of points whose value is NaN.
pub(crate) const MISSING: RGBColor = RGBColor(0xb4, 0xb4, 0xb4);

/// Font sizes (px) for one figure, grown with the image (base sizes are for 900×700).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Fonts {
    pub title: f64,
    pub label: f64,
    pub tick: f64,
    pub caption: f64,
    /// Generic length unit (px) for gaps and marks, proportional to the fonts.
    pub unit: f64,
}

impl Fonts {
    pub fn new(options: &FigureOptions) -> Self {
        let grow = (f64::from(options.width) / 900.0)
            .min(f64::from(options.height) / 700.0)
            .max(0.3);
        let scale = grow * options.font_scale;
        let size = |base: f64| even_size(base * scale).max(10.0);
        Self {
            title: size(24.0),
            label: size(18.0),
            tick: size(14.0),
            caption: size(14.0),
            unit: (scale * 8.0).max(3.0),
        }
    }
}

/// `size` rounded to an even number of pixels (at least 8). plotters' ab_glyph renderer
/// truncates `size / 2 + glyph top` per glyph; with an even size both terms are whole
/// pixels, so every glyph sits on the same baseline (odd sizes put "." and "," 1 px high).
pub(crate) fn even_size(size: f64) -> f64 {
    (2.0 * (size / 2.0).round()).max(8.0)
}

fn style(size: f64, color: RGBColor) -> TextStyle<'static> {
    ("sans-serif", even_size(size)).into_font().color(&color)
}

/// Draws `content` with its anchor `(h, v)` at `at`.
///
/// The ab_glyph renderer puts the baseline half a font size below the layout box top, which
/// makes vertically centred text sit about 0.2 em too high; this corrects for it.
pub(crate) fn text(
    canvas: &Canvas,
    content: &str,
    at: (i32, i32),
    size: f64,
    color: RGBColor,
    h: HPos,
    v: VPos,
) -> DrawResult {
    let size = even_size(size);
    let y = if matches!(v, VPos::Center) {
        at.1 + (0.2 * size).round() as i32
    } else {
        at.1
    };
    canvas.draw_text(&one_line(content), &style(size, color).pos(Pos::new(h, v)), (at.0, y))?;
    Ok(())
}

/// Draws `content` rotated to read bottom-to-top, centred on `at`.
pub(crate) fn text_vertical(canvas: &Canvas, content: &str, at: (i32, i32), size: f64, color: RGBColor) -> DrawResult {
    let size = even_size(size);
    let rotated = style(size, color)
        .transform(FontTransform::Rotate270)
        .pos(Pos::new(HPos::Center, VPos::Center));
    canvas.draw_text(&one_line(content), &rotated, (at.0 + (0.2 * size).round() as i32, at.1))?;
    Ok(())
}

/// Width (px) of `content` at `size`.
pub(crate) fn text_width(canvas: &Canvas, content: &str, size: f64) -> Result<i32, Box<dyn std::error::Error>> {
    if content.is_empty() {
        return Ok(0);
    }
    Ok(canvas.estimate_text_size(&one_line(content), &style(size, INK))?.0 as i32)
}

/// Height (px) of the title strip: the title line, plus a caption line when there is one.
pub(crate) fn title_height(fonts: &Fonts, has_caption: bool) -> u32 {
    let title = fonts.title * 1.9;
    let caption = if has_caption { fonts.caption * 1.4 } else { 0.0 };
    (title + caption).round() as u32
}

/// Draws the title (and caption below it) centred at the top of `canvas`; a line too wide
/// for the image is drawn smaller (down to 9 px) rather than clipped.
pub(crate) fn draw_title(canvas: &Canvas, title: &str, caption: Option<&str>, fonts: &Fonts) -> DrawResult {
    let width = canvas.dim_in_pixel().0 as i32;
    let fitted = |content: &str, size: f64| -> Result<f64, Box<dyn std::error::Error>> {
        let available = f64::from(width) - 2.0 * fonts.unit;
        let needed = f64::from(text_width(canvas, content, size)?);
        Ok(if needed > available {
            (size * available / needed).max(9.0)
        } else {
            size
        })
    };
    // (text, font size, centre height, colour) of the title and the caption below it.
    let title_line = (title, fonts.title, fonts.title * 0.95, INK);
    let caption_line = caption.map(|c| {
        let y = fonts.title * 1.9 + fonts.caption * 0.45;
        (c, fonts.caption, y, RGBColor(0x55, 0x55, 0x55))
    });
    for (content, size, y, colour) in std::iter::once(title_line).chain(caption_line) {
        let at = (width / 2, y.round() as i32);
        text(
            canvas,
            content,
            at,
            fitted(content, size)?,
            colour,
            HPos::Center,
            VPos::Center,
        )?;
    }
    Ok(())
}

/// Tick positions on an axis and the decimals needed to print them.
#[derive(Clone, Debug)]
pub(crate) struct Ticks {
    pub values: Vec<f64>,
    pub decimals: usize,
    /// Distance between consecutive ticks (0 when there is a single tick).
    pub step: f64,
}

impl Ticks {
    pub fn label(&self, value: f64) -> String {
        format_number(value, self.decimals)
    }
}

/// About `target` "nice" ticks (steps 1, 2 or 5 × 10^k) inside `[low, high]`.
pub(crate) fn nice_ticks(low: f64, high: f64, target: usize) -> Ticks {
    let span = high - low;
    if !(span.is_finite() && span > 0.0) {
        return Ticks {
            values: vec![low],
            decimals: decimals_for(low.abs().max(1.0)),
            step: 0.0,
        };
    }
    let raw = span / target.max(1) as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|&s| s >= raw)
        .unwrap_or(10.0 * magnitude);
    ticks_with_step(low, high, step)
}

/// Every multiple of `step` (> 0) inside `[low, high]`.
pub(crate) fn ticks_with_step(low: f64, high: f64, step: f64) -> Ticks {
    let first = (low / step - 1e-9).ceil() as i64;
    let last = (high / step + 1e-9).floor() as i64;
    let values = (first..=last).map(|k| k as f64 * step).collect();
    Ticks {
        values,
        decimals: decimals_for(step),
        step,
    }
}

/// The fewest decimals (up to 6) that print multiples of `step` exactly.
fn decimals_for(step: f64) -> usize {
    (0..=6)
        .find(|&d| {
            let scaled = step * 10f64.powi(d as i32);
            (scaled - scaled.round()).abs() < 1e-6 * scaled.abs().max(1.0)
        })
        .unwrap_or(6)
}

/// `value` with `decimals` decimals, never printing "-0".
pub(crate) fn format_number(value: f64, decimals: usize) -> String {
    let text = format!("{value:.decimals$}");
    if text.starts_with('-') && text[1..].chars().all(|c| c == '0' || c == '.') {
        text[1..].to_string()
    } else {
        text
    }
}

/// `value` with at most `decimals` decimals and no trailing zeros ("6", "0.25", "-1.5").
pub(crate) fn format_short(value: f64, decimals: usize) -> String {
    let text = format_number(value, decimals);
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// Width (px) of the strip [`draw_colorbar`] needs.
pub(crate) fn colorbar_width(fonts: &Fonts) -> u32 {
    (fonts.unit * 3.0 + fonts.tick * 3.2 + fonts.label * 2.2 + fonts.unit * 2.0).round() as u32
}

/// A vertical viridis colour bar filling the height of `strip` (minus margins): `range.0`
/// at the bottom, `range.1` at the top, ticks on the right and `label` rotated beside them.
pub(crate) fn draw_colorbar(
    strip: &Canvas,
    range: (f64, f64),
    label: &str,
    fonts: &Fonts,
    top: i32,
    bottom: i32,
) -> DrawResult {
    let bar_left = fonts.unit.round() as i32;
    let bar_right = bar_left + (fonts.unit * 3.0).round() as i32;
    let height = (bottom - top).max(2);
    for row in 0..height {
        // Row 0 is the top of the bar, i.e. the high end of the range.
        let t = 1.0 - (f64::from(row) + 0.5) / f64::from(height);
        let y = top + row;
        strip.draw(&Rectangle::new(
            [(bar_left, y), (bar_right, y + 1)],
            viridis(t).filled(),
        ))?;
    }
    strip.draw(&Rectangle::new(
        [(bar_left, top), (bar_right, bottom)],
        INK.stroke_width(1),
    ))?;
    let ticks = nice_ticks(range.0, range.1, 5);
    let tick_length = (fonts.unit * 0.6).round() as i32;
    let mut widest = 0;
    for &value in &ticks.values {
        let fraction = (value - range.0) / (range.1 - range.0);
        let y = bottom - (fraction * f64::from(height)).round() as i32;
        strip.draw(&PathElement::new(
            vec![(bar_right, y), (bar_right + tick_length, y)],
            INK.stroke_width(1),
        ))?;
        let label = ticks.label(value);
        widest = widest.max(text_width(strip, &label, fonts.tick)?);
        text(
            strip,
            &label,
            (bar_right + tick_length + 3, y),
            fonts.tick,
            INK,
            HPos::Left,
            VPos::Center,
        )?;
    }
    let label_x = bar_right + tick_length + 3 + widest + (fonts.label * 0.9).round() as i32;
    text_vertical(strip, label, (label_x, (top + bottom) / 2), fonts.label, INK)?;
    Ok(())
}

/// Marker shapes for legends, path nodes and start/goal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Marker {
    None,
    Circle,
    Diamond,
}

/// Draws a filled `marker` of half-size `radius` (px) centred at `at`, with an `outline`.
pub(crate) fn draw_marker(
    canvas: &Canvas,
    marker: Marker,
    at: (i32, i32),
    radius: i32,
    fill: RGBColor,
    outline: Option<RGBColor>,
) -> DrawResult {
    let (x, y) = at;
    let r = radius.max(1);
    match marker {
        Marker::None => {}
        Marker::Circle => {
            canvas.draw(&Circle::new(at, r, fill.filled()))?;
            if let Some(outline) = outline {
                canvas.draw(&Circle::new(at, r, outline.stroke_width(1)))?;
            }
        }
        Marker::Diamond => {
            let d = (f64::from(r) * 1.35).round() as i32;
            let corners = vec![(x, y - d), (x + d, y), (x, y + d), (x - d, y)];
            canvas.draw(&Polygon::new(corners.clone(), fill.filled()))?;
            if let Some(outline) = outline {
                let mut closed = corners;
                closed.push((x, y - d));
                canvas.draw(&PathElement::new(closed, outline.stroke_width(1)))?;
            }
        }
    }
    Ok(())
}

/// One legend entry: a line sample and/or a marker in `color`, then `label`.
#[derive(Clone, Debug)]
pub(crate) struct LegendEntry {
    pub label: String,
    pub color: RGBColor,
    pub line: bool,
    pub marker: Marker,
}

/// Entries packed into rows that fit `width` px, as index lists.
pub(crate) struct LegendLayout {
    rows: Vec<Vec<(usize, i32)>>,
    row_height: i32,
    sample_width: i32,
    gap: i32,
}

impl LegendLayout {
    pub fn new(
        canvas: &Canvas,
        entries: &[LegendEntry],
        width: i32,
        fonts: &Fonts,
    ) -> Result<Self, Box<dyn std::error::Error>> {
        let sample_width = (fonts.unit * 4.0).round() as i32;
        let gap = (fonts.unit * 0.8).round() as i32;
        let spacing = (fonts.unit * 3.0).round() as i32;
        let mut rows: Vec<Vec<(usize, i32)>> = Vec::new();
        let mut used = 0;
        for (index, entry) in entries.iter().enumerate() {
            let entry_width = sample_width + gap + text_width(canvas, &entry.label, fonts.caption)?;
            let needed = if used == 0 {
                entry_width
            } else {
                used + spacing + entry_width
            };
            match rows.last_mut() {
                Some(row) if needed <= width => {
                    row.push((index, entry_width));
                    used = needed;
                }
                _ => {
                    rows.push(vec![(index, entry_width)]);
                    used = entry_width;
                }
            }
        }
        Ok(Self {
            rows,
            row_height: (fonts.caption * 1.6).round() as i32,
            sample_width,
            gap,
        })
    }

    /// Height (px) of the legend strip.
    pub fn height(&self) -> u32 {
        (self.rows.len() as i32 * self.row_height) as u32
    }

    /// Draws the rows centred horizontally in `strip`.
    pub fn draw(&self, strip: &Canvas, entries: &[LegendEntry], fonts: &Fonts) -> DrawResult {
        let strip_width = strip.dim_in_pixel().0 as i32;
        let spacing = (fonts.unit * 3.0).round() as i32;
        for (row_index, row) in self.rows.iter().enumerate() {
            let row_width: i32 = row.iter().map(|(_, w)| w).sum::<i32>() + spacing * (row.len() as i32 - 1);
            let mut x = (strip_width - row_width) / 2;
            let y = row_index as i32 * self.row_height + self.row_height / 2;
            for &(index, entry_width) in row {
                let entry = &entries[index];
                if entry.line {
                    strip.draw(&PathElement::new(
                        vec![(x, y), (x + self.sample_width, y)],
                        entry.color.stroke_width(3),
                    ))?;
                }
                let radius = (fonts.caption * 0.32).round() as i32;
                // Outlined like the start/goal markers; markers on a line are plain, as in the plot.
                let outline = if entry.line { None } else { Some(INK) };
                draw_marker(
                    strip,
                    entry.marker,
                    (x + self.sample_width / 2, y),
                    radius,
                    entry.color,
                    outline,
                )?;
                text(
                    strip,
                    &entry.label,
                    (x + self.sample_width + self.gap, y),
                    fonts.caption,
                    INK,
                    HPos::Left,
                    VPos::Center,
                )?;
                x += entry_width + spacing;
            }
        }
        Ok(())
    }
}

/// The legend entries of the start (circle) and goal (diamond) markers.
pub(crate) fn endpoint_entries(start: String, goal: String) -> [LegendEntry; 2] {
    [
        LegendEntry {
            label: start,
            color: super::START_COLOR,
            line: false,
            marker: Marker::Circle,
        },
        LegendEntry {
            label: goal,
            color: super::GOAL_COLOR,
            line: false,
            marker: Marker::Diamond,
        },
    ]
}

/// Draws the start (circle) and goal (diamond) markers at pixels `start` and `goal`.
pub(crate) fn draw_endpoints(canvas: &Canvas, start: (i32, i32), goal: (i32, i32), fonts: &Fonts) -> DrawResult {
    let radius = (fonts.unit * 0.9).round() as i32;
    draw_marker(canvas, Marker::Circle, start, radius, super::START_COLOR, Some(INK))?;
    draw_marker(canvas, Marker::Diamond, goal, radius, super::GOAL_COLOR, Some(INK))
}

/// Line width (px) of a path's casing in its own colour, under the segments coloured by value.
const CASING_WIDTH: u32 = 8;
/// Line width (px) of the segments coloured by value.
const VALUE_LINE_WIDTH: u32 = 4;

/// A path coloured by value: a casing in `color` (which tells paths apart), each segment
/// in the viridis colour of its two nodes' mean value over `range`, and, for at most
/// `max_markers` nodes, a marker per node in its own value's colour outlined in `color`.
/// `pixels` and `values` correspond one to one (checked by the callers).
pub(crate) fn draw_valued_path(
    canvas: &Canvas,
    pixels: &[(i32, i32)],
    values: &[f64],
    range: (f64, f64),
    color: RGBColor,
    fonts: &Fonts,
) -> DrawResult {
    /// Paths with more nodes than this get no node markers (they would merge into a line).
    const MAX_MARKERS: usize = 300;
    canvas.draw(&PathElement::new(pixels.to_vec(), color.stroke_width(CASING_WIDTH)))?;
    for (pair, value) in pixels.windows(2).zip(values.windows(2)) {
        let mean = 0.5 * (value[0] + value[1]);
        let ink = if mean.is_nan() {
            MISSING
        } else {
            super::colormap::viridis_scaled(mean, range)
        };
        canvas.draw(&PathElement::new(pair.to_vec(), ink.stroke_width(VALUE_LINE_WIDTH)))?;
    }
    if pixels.len() <= MAX_MARKERS {
        let radius = (fonts.unit * 0.6).round().max(3.0) as i32;
        for (&pixel, &value) in pixels.iter().zip(values) {
            let fill = if value.is_nan() {
                MISSING
            } else {
                super::colormap::viridis_scaled(value, range)
            };
            draw_marker(canvas, Marker::Circle, pixel, radius, fill, Some(color))?;
        }
    }
    Ok(())
}

/// Checks a colour range: finite with `low < high`.
pub(crate) fn check_range(figure: &'static str, what: &str, range: (f64, f64)) -> Result<(), super::ReportError> {
    if range.0.is_finite() && range.1.is_finite() && range.0 < range.1 {
        Ok(())
    } else {
        Err(super::ReportError::InvalidInput {
            figure,
            message: format!("{what} ({}, {}) must be finite with low < high", range.0, range.1),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_ticks_on_a_unit_range() {
        let ticks = nice_ticks(0.0, 1.0, 5);
        assert_eq!(ticks.values.len(), 6);
        assert_eq!(ticks.decimals, 1);
        assert_eq!(ticks.label(ticks.values[5]), "1.0");
    }

    #[test]
    fn nice_ticks_on_a_metre_range() {
        let ticks = nice_ticks(-11.3, 12.2, 5);
        assert_eq!(ticks.values, vec![-10.0, -5.0, 0.0, 5.0, 10.0]);
        assert_eq!(ticks.decimals, 0);
    }

    #[test]
    fn steps_are_one_two_or_five() {
        assert_eq!(nice_ticks(0.0, 1.0, 4).step, 0.5);
        assert_eq!(ticks_with_step(0.0, 1.0, 0.25).decimals, 2);
    }

    #[test]
    fn negative_zero_prints_as_zero() {
        assert_eq!(format_number(-0.0001, 2), "0.00");
        assert_eq!(format_number(-0.5, 1), "-0.5");
    }
}
