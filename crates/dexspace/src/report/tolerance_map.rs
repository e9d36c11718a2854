//! The tolerance heat map: failing joint × path fraction, each failure coloured by its
//! recovery's extra length, the unrecoverable ones in a colour of their own.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use std::path::Path;

use super::colormap::{fit_range, viridis_scaled};
use super::draw::{Fonts, INK, colorbar_width, draw_colorbar, draw_title, nice_ticks, text, text_width, title_height};
use super::output::{Canvas, DrawResult, render_png};
use super::{FigureOptions, ReportError};
use crate::io::policy::Sink;
use crate::recover::Tolerance;

/// Fill of an unrecoverable failure: a red no viridis colour comes near.
pub const UNRECOVERABLE_COLOR: RGBColor = RGBColor(0xd6, 0x27, 0x28);
/// Path-fraction ticks under the map.
const FRACTION_TICKS: usize = 5;

/// Draws `tolerance`'s cells: one row per failing joint (first at the top), one column
/// per instant spanning the path fractions halfway to its neighbours (the first from 0,
/// the last to 1), filled with viridis of the extra length (m) over the recoverable
/// cells' range, [`UNRECOVERABLE_COLOR`] where the goal cannot be recovered.
///
/// Errors: no cells, a path not ending in `.png`, any failure to write.
pub fn tolerance_map(
    path: impl AsRef<Path>,
    tolerance: &Tolerance,
    options: &FigureOptions,
    out: &impl Sink,
) -> Result<(), ReportError> {
    const FIGURE: &str = "tolerance_map";
    let summary = &tolerance.summary;
    if tolerance.cells.is_empty() || summary.joints.is_empty() {
        return Err(ReportError::EmptyInput {
            figure: FIGURE,
            what: "cells".to_string(),
        });
    }
    let range = fit_range(tolerance.cells.iter().filter_map(|c| c.extra), (0.0, 1.0));
    let title = format!("{}: extra length of recovering from each failure", summary.robot);
    let caption = format!(
        "{} of {} failures survived ({:.1} %); red: not recoverable",
        summary.survived,
        summary.cells,
        100.0 * summary.surviving_fraction
    );
    render_png(out, FIGURE, path.as_ref(), options, |canvas| {
        let fonts = Fonts::new(options);
        let (head, body) = canvas.split_vertically(title_height(&fonts, true));
        draw_title(&head, &title, Some(&caption), &fonts)?;
        let width = body.dim_in_pixel().0;
        let (table, strip) = body.split_horizontally(width.saturating_sub(colorbar_width(&fonts)));
        let frame = Frame::new(&table, tolerance, &fonts)?;
        draw_cells(&table, &frame, tolerance, range)?;
        draw_labels(&table, &frame, tolerance, &fonts)?;
        draw_colorbar(&strip, range, "extra length [m]", &fonts, frame.top, frame.bottom)
    })
}

/// The map's rectangle (px in the table area).
struct Frame {
    left: i32,
    right: i32,
    top: i32,
    bottom: i32,
    rows: usize,
}

impl Frame {
    fn new(table: &Canvas, tolerance: &Tolerance, fonts: &Fonts) -> Result<Frame, Box<dyn std::error::Error>> {
        let (w, h) = table.dim_in_pixel();
        let mut label = 0;
        for j in &tolerance.summary.joints {
            label = label.max(text_width(table, &row_label(j.joint, &j.name), fonts.tick)?);
        }
        Ok(Frame {
            left: (fonts.unit * 2.0).round() as i32 + label,
            right: w as i32 - (fonts.unit * 1.5).round() as i32,
            top: (fonts.unit * 1.5).round() as i32,
            bottom: h as i32 - (fonts.tick * 1.8 + fonts.label * 2.2 + fonts.unit).round() as i32,
            rows: tolerance.summary.joints.len(),
        })
    }

    fn x(&self, s: f64) -> i32 {
        self.left + (s.clamp(0.0, 1.0) * f64::from(self.right - self.left)).round() as i32
    }

    fn y(&self, row: usize) -> i32 {
        self.top + ((row as f64 / self.rows as f64) * f64::from(self.bottom - self.top)).round() as i32
    }
}

fn row_label(joint: usize, name: &str) -> String {
    format!("joint {joint} ({name})")
}

/// The cells, row by row; each spans halfway to its neighbours along s.
fn draw_cells(table: &Canvas, frame: &Frame, tolerance: &Tolerance, range: (f64, f64)) -> DrawResult {
    for (row, joint) in tolerance.summary.joints.iter().enumerate() {
        let cells: Vec<_> = tolerance.cells.iter().filter(|c| c.joint == joint.joint).collect();
        for (i, cell) in cells.iter().enumerate() {
            let from = if i == 0 { 0.0 } else { (cells[i - 1].s + cell.s) / 2.0 };
            let to = cells.get(i + 1).map_or(1.0, |next| (cell.s + next.s) / 2.0);
            let fill = match cell.extra {
                Some(extra) if cell.recoverable => viridis_scaled(extra, range),
                _ => UNRECOVERABLE_COLOR,
            };
            let (x0, x1) = (frame.x(from), frame.x(to).max(frame.x(from) + 1));
            table.draw(&Rectangle::new(
                [(x0, frame.y(row)), (x1, frame.y(row + 1))],
                fill.filled(),
            ))?;
        }
        if row > 0 {
            let y = frame.y(row);
            table.draw(&PathElement::new(
                vec![(frame.left, y), (frame.right, y)],
                WHITE.stroke_width(2),
            ))?;
        }
    }
    table.draw(&Rectangle::new(
        [(frame.left, frame.top), (frame.right, frame.bottom)],
        INK.stroke_width(1),
    ))?;
    Ok(())
}

/// Joint labels, the path-fraction ticks and the axis title.
fn draw_labels(table: &Canvas, frame: &Frame, tolerance: &Tolerance, fonts: &Fonts) -> DrawResult {
    let gap = (fonts.unit * 0.8).round() as i32;
    for (row, j) in tolerance.summary.joints.iter().enumerate() {
        let y = (frame.y(row) + frame.y(row + 1)) / 2;
        let label = row_label(j.joint, &j.name);
        text(
            table,
            &label,
            (frame.left - gap, y),
            fonts.tick,
            INK,
            HPos::Right,
            VPos::Center,
        )?;
    }
    let ticks = nice_ticks(0.0, 1.0, FRACTION_TICKS);
    for &value in &ticks.values {
        let x = frame.x(value);
        table.draw(&PathElement::new(
            vec![(x, frame.bottom), (x, frame.bottom + gap)],
            INK.stroke_width(1),
        ))?;
        text(
            table,
            &ticks.label(value),
            (x, frame.bottom + gap),
            fonts.tick,
            INK,
            HPos::Center,
            VPos::Top,
        )?;
    }
    let y = frame.bottom + gap + (fonts.tick * 1.6 + fonts.label * 0.4).round() as i32;
    let title = "path fraction s (tool arc length so far / total)";
    text(
        table,
        title,
        ((frame.left + frame.right) / 2, y),
        fonts.label,
        INK,
        HPos::Center,
        VPos::Top,
    )
}
