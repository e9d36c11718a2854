//! Drawing a 3D scene: depth-sorted dots, the back panels of the box and its labelled
//! front axes.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::camera::{Bounds, Camera, View, corners};
use crate::report::draw::{
    Fonts, GRID, INK, PANEL, Ticks, colorbar_width, draw_colorbar, nice_ticks, text, text_width,
};
use crate::report::output::{Canvas, DrawResult};

/// A point to paint: pixel, depth and colour.
pub(super) struct Dot {
    pub(super) pixel: (i32, i32),
    pub(super) depth: f64,
    pub(super) color: RGBAColor,
}

pub(super) fn draw_dots(canvas: &Canvas, mut dots: Vec<Dot>, radius: f64) -> DrawResult {
    dots.sort_by(|a, b| a.depth.total_cmp(&b.depth));
    for dot in &dots {
        let (x, y) = dot.pixel;
        if radius < 1.6 {
            // A 3×3 square: a circle this small would render as a plus sign.
            canvas.draw(&Rectangle::new([(x - 1, y - 1), (x + 1, y + 1)], dot.color.filled()))?;
        } else {
            canvas.draw(&Circle::new((x, y), radius.round() as i32, dot.color.filled()))?;
        }
    }
    Ok(())
}

/// The box, its camera and ticks: draws the back panels and the labelled front axes.
pub(super) struct Scene {
    bounds: Bounds,
    pub(super) camera: Camera,
    ticks: [Ticks; 3],
    fonts: Fonts,
    /// For each axis, true when the panel farther from the viewer is at the high end.
    far_high: [bool; 3],
    /// Left edge (px) of the colour bar strip, just right of the box.
    colorbar_left: i32,
    /// Vertical pixel extent of the projected box.
    box_top: i32,
    box_bottom: i32,
}

const AXIS_NAMES: [&str; 3] = ["x [m]", "y [m]", "z [m]"];

impl Scene {
    /// Fits the box into `plot`, leaving room on the right for a colour bar when asked,
    /// and centres box (and bar) horizontally.
    pub(super) fn new(plot: &Canvas, bounds: &Bounds, view: View, fonts: &Fonts, colorbar: bool) -> Self {
        let (width, height) = plot.dim_in_pixel();
        let bar_width = if colorbar {
            f64::from(colorbar_width(fonts))
        } else {
            0.0
        };
        // Room around the box for tick labels and axis titles.
        let margin_side = fonts.tick * 3.2 + fonts.label * 2.2;
        let margin_vertical = fonts.tick * 1.5 + fonts.label * 2.0;
        let region = (
            margin_side,
            margin_vertical * 0.5,
            (f64::from(width) - bar_width - 2.0 * margin_side).max(10.0),
            (f64::from(height) - 1.5 * margin_vertical).max(10.0),
        );
        let mut camera = Camera::new(view, bounds, region);
        let projected: Vec<(f64, f64)> = corners().map(|pick| camera.pixel_f(bounds.corner(pick))).collect();
        let left = projected.iter().map(|p| p.0).fold(f64::MAX, f64::min);
        let right = projected.iter().map(|p| p.0).fold(f64::MIN, f64::max);
        let top = projected.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        let bottom = projected.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let used = (right - left) + 2.0 * margin_side + bar_width;
        let shift = (f64::from(width) - used) / 2.0 + margin_side - left;
        camera.centre_pixel.0 += shift;
        let ticks = [0, 1, 2].map(|a| nice_ticks(bounds.low[a], bounds.high[a], 5));
        let far_high = [0, 1, 2].map(|a| camera.toward_viewer[a] < 0.0);
        Self {
            bounds: *bounds,
            camera,
            ticks,
            fonts: *fonts,
            far_high,
            colorbar_left: (right + shift + margin_side * 0.8).round() as i32,
            box_top: top.round() as i32,
            box_bottom: bottom.round() as i32,
        }
    }

    /// The colour bar right of the box, spanning the middle 80 % of the box's height.
    pub(super) fn draw_colorbar(&self, plot: &Canvas, range: (f64, f64), label: &str) -> DrawResult {
        let (_, height) = plot.dim_in_pixel();
        let strip = plot
            .clone()
            .shrink((self.colorbar_left.max(0), 0), (colorbar_width(&self.fonts), height));
        let inset = (self.box_bottom - self.box_top) / 10;
        draw_colorbar(
            &strip,
            range,
            label,
            &self.fonts,
            self.box_top + inset,
            self.box_bottom - inset,
        )
    }

    pub(super) fn dot(&self, p: [f64; 3], color: RGBAColor) -> Dot {
        Dot {
            pixel: self.camera.pixel(p),
            depth: self.camera.depth(p),
            color,
        }
    }

    /// The three panels behind the data, with grid lines at the ticks.
    pub(super) fn draw_back(&self, canvas: &Canvas) -> DrawResult {
        let border = RGBColor(0xa8, 0xa8, 0xa8);
        for axis in 0..3 {
            let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
            let at = |u: f64, v: f64| {
                let mut p = [0.0; 3];
                p[axis] = if self.far_high[axis] {
                    self.bounds.high[axis]
                } else {
                    self.bounds.low[axis]
                };
                p[a] = u;
                p[b] = v;
                self.camera.pixel(p)
            };
            let (lo_a, hi_a, lo_b, hi_b) = (
                self.bounds.low[a],
                self.bounds.high[a],
                self.bounds.low[b],
                self.bounds.high[b],
            );
            let outline = vec![at(lo_a, lo_b), at(hi_a, lo_b), at(hi_a, hi_b), at(lo_a, hi_b)];
            canvas.draw(&Polygon::new(outline.clone(), PANEL.filled()))?;
            for &t in &self.ticks[a].values {
                canvas.draw(&PathElement::new(vec![at(t, lo_b), at(t, hi_b)], GRID.stroke_width(1)))?;
            }
            for &t in &self.ticks[b].values {
                canvas.draw(&PathElement::new(vec![at(lo_a, t), at(hi_a, t)], GRID.stroke_width(1)))?;
            }
            let mut closed = outline;
            closed.push(closed[0]);
            canvas.draw(&PathElement::new(closed, border.stroke_width(1)))?;
        }
        Ok(())
    }

    /// Axis lines with ticks, tick labels and titles: x and y along the front edges of the
    /// floor panel, z along the leftmost vertical edge.
    pub(super) fn draw_front(&self, canvas: &Canvas) -> DrawResult {
        let floor_z = if self.far_high[2] {
            self.bounds.high[2]
        } else {
            self.bounds.low[2]
        };
        let near = |axis: usize| {
            if self.far_high[axis] {
                self.bounds.low[axis]
            } else {
                self.bounds.high[axis]
            }
        };
        let far = |axis: usize| {
            if self.far_high[axis] {
                self.bounds.high[axis]
            } else {
                self.bounds.low[axis]
            }
        };
        // Outward direction of an edge: the screen image of stepping from the far to the
        // near side along `across`.
        let outward = |across: usize, base: [f64; 3]| {
            let mut moved = base;
            moved[across] += near(across) - far(across);
            let (x0, y0) = self.camera.pixel_f(base);
            let (x1, y1) = self.camera.pixel_f(moved);
            let (dx, dy) = (x1 - x0, y1 - y0);
            let length = (dx * dx + dy * dy).sqrt();
            if length < 1e-6 {
                (0.0, 1.0)
            } else {
                (dx / length, dy / length)
            }
        };
        let mut placed = Vec::new();
        let x_base = [self.bounds.low[0], near(1), floor_z];
        self.draw_axis(canvas, 0, x_base, outward(1, x_base), &mut placed)?;
        let y_base = [near(0), self.bounds.low[1], floor_z];
        self.draw_axis(canvas, 1, y_base, outward(0, y_base), &mut placed)?;
        let leftmost = corners()
            .filter(|pick| !pick[2])
            .map(|pick| self.bounds.corner(pick))
            .min_by(|a, b| self.camera.pixel_f(*a).0.total_cmp(&self.camera.pixel_f(*b).0))
            .unwrap_or(self.bounds.low);
        let z_base = [leftmost[0], leftmost[1], self.bounds.low[2]];
        self.draw_axis(canvas, 2, z_base, (-1.0, 0.0), &mut placed)
    }

    /// One axis: `base` is the edge's low end; `axis` varies along it; labels go `outward`.
    /// A tick label that would overlap one in `placed` (where the axes meet) is left out.
    fn draw_axis(
        &self,
        canvas: &Canvas,
        axis: usize,
        base: [f64; 3],
        outward: (f64, f64),
        placed: &mut Vec<[i32; 4]>,
    ) -> DrawResult {
        let fonts = &self.fonts;
        let at = |value: f64| {
            let mut p = base;
            p[axis] = value;
            self.camera.pixel_f(p)
        };
        let round = |(x, y): (f64, f64)| (x.round() as i32, y.round() as i32);
        canvas.draw(&PathElement::new(
            vec![round(at(self.bounds.low[axis])), round(at(self.bounds.high[axis]))],
            INK.stroke_width(1),
        ))?;
        let h = if outward.0 < -0.3 {
            HPos::Right
        } else if outward.0 > 0.3 {
            HPos::Left
        } else {
            HPos::Center
        };
        let v = if outward.1 > 0.3 {
            VPos::Top
        } else if outward.1 < -0.3 {
            VPos::Bottom
        } else {
            VPos::Center
        };
        let tick_length = fonts.unit * 0.7;
        let gap = fonts.unit * 0.6;
        let shift = |(x, y): (f64, f64), distance: f64| (x + outward.0 * distance, y + outward.1 * distance);
        let ticks = &self.ticks[axis];
        let mut widest = 0;
        for &value in &ticks.values {
            let p = at(value);
            canvas.draw(&PathElement::new(
                vec![round(p), round(shift(p, tick_length))],
                INK.stroke_width(1),
            ))?;
            let label = ticks.label(value);
            let label_width = text_width(canvas, &label, fonts.tick)?;
            widest = widest.max(label_width);
            let anchor = round(shift(p, tick_length + gap));
            let rect = label_rect(anchor, label_width, fonts.tick.round() as i32, h, v);
            let pad = 2;
            let overlaps = placed
                .iter()
                .any(|r| rect[0] < r[2] + pad && r[0] < rect[2] + pad && rect[1] < r[3] + pad && r[1] < rect[3] + pad);
            if !overlaps {
                placed.push(rect);
                text(canvas, &label, anchor, fonts.tick, INK, h, v)?;
            }
        }
        // Clear the tick labels: their extent along `outward`.
        let extent = f64::from(widest) * outward.0.abs() + fonts.tick * 0.9 * outward.1.abs();
        let middle = at((self.bounds.low[axis] + self.bounds.high[axis]) / 2.0);
        let title_at = shift(middle, tick_length + 2.0 * gap + extent + fonts.unit);
        text(canvas, AXIS_NAMES[axis], round(title_at), fonts.label, INK, h, v)
    }
}

/// Pixel rectangle `[x0, y0, x1, y1]` of a label `width` × `height` anchored at `at`.
fn label_rect(at: (i32, i32), width: i32, height: i32, h: HPos, v: VPos) -> [i32; 4] {
    let x0 = match h {
        HPos::Left => at.0,
        HPos::Center => at.0 - width / 2,
        HPos::Right => at.0 - width,
    };
    let y0 = match v {
        VPos::Top => at.1,
        VPos::Center => at.1 - height / 2,
        VPos::Bottom => at.1 - height,
    };
    [x0, y0, x0 + width, y0 + height]
}
