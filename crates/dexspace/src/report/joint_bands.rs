//! Joint values along a trajectory, one panel per joint with its shaded bands (the
//! tolerant lock ranges R_J of `follow --tolerant`): where the line runs inside a band,
//! a failure of that joint leaves the goal reachable.

use super::axes::Axes2d;
use super::colormap::palette;
use super::draw::{Fonts, draw_title, title_height};
use super::output::render_png;
use super::{FigureOptions, ReportError};
use crate::io::policy::Sink;
use plotters::prelude::*;
use std::path::Path;

const FIGURE: &str = "joint bands";
/// Height of one joint's panel (px): room for four y ticks at the default fonts.
const PANEL_HEIGHT: u32 = 260;
/// Width of the figure (px).
const WIDTH: u32 = 900;
/// Opacity of a band over the white panel.
const BAND_ALPHA: f64 = 0.25;
/// Share of a panel's value span added above and below.
const Y_PADDING: f64 = 0.05;

/// One joint's panel: its label, its points `(x, value)` and its bands `(low, high)`.
pub struct JointPanel<'a> {
    /// The panel's y label (e.g. `6 j6 [deg]`).
    pub label: &'a str,
    /// The joint's values along the trajectory.
    pub points: &'a [(f64, f64)],
    /// Value intervals shaded across the panel.
    pub bands: &'a [(f64, f64)],
}

fn span(panel: &JointPanel<'_>) -> (f64, f64) {
    let values = panel.points.iter().map(|p| p.1);
    let ends = panel.bands.iter().flat_map(|b| [b.0, b.1]);
    let (lo, hi) = values
        .chain(ends)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let pad = ((hi - lo) * Y_PADDING).max(0.5);
    (lo - pad, hi + pad)
}

/// Draws the panels, stacked, sharing the x axis `xlabel`, to the PNG `path` through `out`.
pub fn joint_bands(
    path: impl AsRef<Path>,
    title: &str,
    xlabel: &str,
    panels: &[JointPanel<'_>],
    out: &impl Sink,
) -> Result<(), ReportError> {
    let invalid = |message: String| ReportError::InvalidInput {
        figure: FIGURE,
        message,
    };
    if panels.is_empty() || panels.iter().all(|p| p.points.is_empty()) {
        return Err(ReportError::EmptyInput {
            figure: FIGURE,
            what: "joint panels (no panel has a point)".to_string(),
        });
    }
    for p in panels {
        let bad_point = p.points.iter().any(|q| !(q.0.is_finite() && q.1.is_finite()));
        let bad_band = p
            .bands
            .iter()
            .any(|b| !(b.0.is_finite() && b.1.is_finite() && b.0 <= b.1));
        if bad_point || bad_band {
            return Err(invalid(format!("panel `{}`: a point or band is not finite", p.label)));
        }
    }
    let xs = panels.iter().flat_map(|p| p.points.iter().map(|q| q.0));
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)));
    let x_range = if x1 > x0 { (x0, x1) } else { (x0 - 0.5, x0 + 0.5) };
    let options = FigureOptions {
        width: WIDTH,
        height: PANEL_HEIGHT * panels.len() as u32 + 2 * PANEL_HEIGHT / 3,
        font_scale: 1.0,
    };
    // Fonts sized for a default figure, whatever the stack's height.
    let fonts = Fonts::new(&FigureOptions::default());
    render_png(out, FIGURE, path.as_ref(), &options, |canvas| {
        let (head, rest) = canvas.split_vertically(title_height(&fonts, false));
        draw_title(&head, title, None, &fonts)?;
        let areas = rest.split_evenly((panels.len(), 1));
        for (n, (panel, area)) in panels.iter().zip(&areas).enumerate() {
            let y_range = span(panel);
            let axes = Axes2d::new(area, &fonts, x_range, y_range, false)?;
            let last = n + 1 == panels.len();
            let chart = axes.chart(area, &fonts, if last { xlabel } else { "" }, panel.label)?;
            let plotting = chart.plotting_area();
            let colour = palette(n);
            for &(lo, hi) in panel.bands {
                let rect = Rectangle::new([(x_range.0, lo), (x_range.1, hi)], colour.mix(BAND_ALPHA).filled());
                plotting.draw(&rect)?;
            }
            plotting.draw(&PathElement::new(panel.points.to_vec(), colour.stroke_width(2)))?;
        }
        Ok(())
    })
}
