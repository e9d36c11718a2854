//! 2D chart axes: a linear axis with our own ticks, and a chart layout with label areas
//! sized to their text (shared by the sections, the series and the 2D path figure).

use std::error::Error;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::prelude::*;

use super::draw::{Fonts, GRID, INK, Ticks, nice_ticks, text_width, ticks_with_step};
use super::output::Canvas;

/// A linear f64 axis whose grid lines and labels are exactly `ticks` (plotters' own choice
/// of key points ignores our tick spacing and formatting).
pub(super) struct TickedAxis {
    low: f64,
    high: f64,
    ticks: Vec<f64>,
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        // The same rounding as plotters' f64 axes, so shared cell edges land on one pixel.
        let fraction = (value - self.low) / (self.high - self.low);
        let length = f64::from(limit.1 - limit.0);
        if length >= 0.0 {
            limit.0 + (length * fraction + 1e-3).floor() as i32
        } else {
            limit.0 + (length * fraction - 1e-3).ceil() as i32
        }
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.low..self.high
    }
}

/// Layout of a 2D chart: label areas sized to their text, ticks chosen for the pixel size.
pub(super) struct Axes2d {
    margin: u32,
    margin_right: u32,
    x_label_area: u32,
    y_label_area: u32,
    x: (f64, f64),
    y: (f64, f64),
    x_ticks: Ticks,
    y_ticks: Ticks,
}

impl Axes2d {
    /// With `equal_aspect`, the shorter span is widened so one unit has the same length
    /// on both axes.
    pub(super) fn new(
        area: &Canvas,
        fonts: &Fonts,
        x: (f64, f64),
        y: (f64, f64),
        equal_aspect: bool,
    ) -> Result<Self, Box<dyn Error>> {
        let (width, height) = area.dim_in_pixel();
        let margin = (fonts.unit * 2.0).round() as u32;
        let margin_right = (fonts.unit * 4.0).round() as u32;
        let x_label_area = (fonts.tick * 1.3 + fonts.unit * 1.5 + fonts.label * 1.6).round() as u32;
        let approximate_height = f64::from(height.saturating_sub(2 * margin + x_label_area).max(1));
        let y_count = (approximate_height / (fonts.tick * 3.2)).clamp(3.0, 10.0) as usize;
        let mut widest = 0;
        for value in nice_ticks(y.0, y.1, y_count).values {
            widest = widest.max(text_width(
                area,
                &nice_ticks(y.0, y.1, y_count).label(value),
                fonts.tick,
            )?);
        }
        let y_label_area = (f64::from(widest) + fonts.unit * 1.5 + fonts.label * 1.7).round() as u32;
        let plot_w = f64::from(width.saturating_sub(margin + margin_right + y_label_area).max(1));
        let plot_h = f64::from(height.saturating_sub(2 * margin + x_label_area).max(1));
        let (x, y) = if equal_aspect {
            let per_px = ((x.1 - x.0) / plot_w).max((y.1 - y.0) / plot_h);
            let (cx, cy) = ((x.0 + x.1) / 2.0, (y.0 + y.1) / 2.0);
            let (hx, hy) = (plot_w * per_px / 2.0, plot_h * per_px / 2.0);
            ((cx - hx, cx + hx), (cy - hy, cy + hy))
        } else {
            (x, y)
        };
        let y_ticks = nice_ticks(y.0, y.1, y_count);
        let probe = nice_ticks(x.0, x.1, 8);
        let widest_x =
            text_width(area, &probe.label(x.0), fonts.tick)?.max(text_width(area, &probe.label(x.1), fonts.tick)?);
        let x_count = (plot_w / (f64::from(widest_x) + fonts.tick * 3.0)).clamp(3.0, 10.0) as usize;
        let mut x_ticks = nice_ticks(x.0, x.1, x_count);
        let mut y_ticks = y_ticks;
        if equal_aspect && x_ticks.step > 0.0 && y_ticks.step > 0.0 {
            // One grid spacing on both axes, or the squares would not look square.
            let step = x_ticks.step.max(y_ticks.step);
            x_ticks = ticks_with_step(x.0, x.1, step);
            y_ticks = ticks_with_step(y.0, y.1, step);
        }
        Ok(Self {
            margin,
            margin_right,
            x_label_area,
            y_label_area,
            x,
            y,
            x_ticks,
            y_ticks,
        })
    }

    /// Builds the chart on `area` and draws its mesh, axes and labels.
    pub(super) fn chart<'a, 'b>(
        &self,
        area: &'a Canvas<'b>,
        fonts: &Fonts,
        xlabel: &str,
        ylabel: &str,
    ) -> Result<ChartContext<'a, BitMapBackend<'b>, Cartesian2d<TickedAxis, TickedAxis>>, Box<dyn Error>> {
        let mut chart = ChartBuilder::on(area)
            .margin(self.margin)
            .margin_right(self.margin_right)
            .x_label_area_size(self.x_label_area)
            .y_label_area_size(self.y_label_area)
            .build_cartesian_2d(
                TickedAxis {
                    low: self.x.0,
                    high: self.x.1,
                    ticks: self.x_ticks.values.clone(),
                },
                TickedAxis {
                    low: self.y.0,
                    high: self.y.1,
                    ticks: self.y_ticks.values.clone(),
                },
            )?;
        let format_x = |v: &f64| self.x_ticks.label(*v);
        let format_y = |v: &f64| self.y_ticks.label(*v);
        chart
            .configure_mesh()
            .x_desc(xlabel)
            .y_desc(ylabel)
            .label_style(("sans-serif", fonts.tick).into_font().color(&INK))
            .axis_desc_style(("sans-serif", fonts.label).into_font().color(&INK))
            .bold_line_style(GRID.mix(0.7))
            .light_line_style(TRANSPARENT)
            .axis_style(INK)
            .x_label_formatter(&format_x)
            .y_label_formatter(&format_y)
            .draw()?;
        Ok(chart)
    }
}
