//! Orthographic camera: the padded box around the data and the projection of
//! metres to pixels (z up, one scale on every axis).

/// Viewing direction of a 3D figure (radians). The camera looks at the centre of the
/// data from azimuth `azimuth` (about +z, from +x towards +y) and elevation `elevation`
/// (above the x-y plane); the projection is orthographic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Azimuth (rad) of the camera about +z, measured from +x towards +y.
    pub azimuth: f64,
    /// Elevation (rad) of the camera above the x-y plane, in [-π/2, π/2].
    pub elevation: f64,
}

impl Default for View {
    /// Azimuth -60°, elevation 25° (close to matplotlib's default 3D view): x runs
    /// towards the viewer's lower left, y to the right, z up, and the floor is visible.
    fn default() -> Self {
        Self {
            azimuth: (-60f64).to_radians(),
            elevation: 25f64.to_radians(),
        }
    }
}

/// Padding of the data's box, as a fraction of its largest extent.
const PADDING: f64 = 0.04;
/// Smallest half-thickness of the box on any axis, as a fraction of its largest extent.
const MIN_HALF_THICKNESS: f64 = 0.05;

/// Axis-aligned box around the data, padded, with a minimum thickness per axis so that
/// flat data (e.g. a section) still gets a visible box.
#[derive(Clone, Copy, Debug)]
pub(super) struct Bounds {
    pub(super) low: [f64; 3],
    pub(super) high: [f64; 3],
}

impl Bounds {
    /// The data's box, padded by 4 % of its largest extent.
    pub(super) fn of<'a>(points: impl Iterator<Item = &'a [f64; 3]>) -> Self {
        let tight = Self::of_with_margin(points, 0.0);
        let largest = (0..3).map(|a| tight.high[a] - tight.low[a]).fold(0.0, f64::max);
        Self::widened(tight, PADDING * largest)
    }

    /// The data's box, padded by `margin` (m) on every side.
    pub(super) fn of_with_margin<'a>(points: impl Iterator<Item = &'a [f64; 3]>, margin: f64) -> Self {
        let mut low = [f64::INFINITY; 3];
        let mut high = [f64::NEG_INFINITY; 3];
        for p in points {
            for a in 0..3 {
                low[a] = low[a].min(p[a]);
                high[a] = high[a].max(p[a]);
            }
        }
        Self::widened(Self { low, high }, margin)
    }

    /// Adds `margin` on every side, after giving each axis at least 10 % of the largest
    /// extent (1 m for a single point) so that flat data still gets a visible box.
    pub(super) fn widened(mut self, margin: f64) -> Self {
        let largest = (0..3).map(|a| self.high[a] - self.low[a]).fold(0.0, f64::max);
        let largest = if largest > 0.0 { largest } else { 1.0 };
        for a in 0..3 {
            let half = ((self.high[a] - self.low[a]) / 2.0).max(MIN_HALF_THICKNESS * largest) + margin;
            let mid = (self.low[a] + self.high[a]) / 2.0;
            self.low[a] = mid - half;
            self.high[a] = mid + half;
        }
        self
    }

    pub(super) fn contains(&self, p: [f64; 3]) -> bool {
        (0..3).all(|a| self.low[a] <= p[a] && p[a] <= self.high[a])
    }

    pub(super) fn corner(&self, pick: [bool; 3]) -> [f64; 3] {
        [0, 1, 2].map(|a| if pick[a] { self.high[a] } else { self.low[a] })
    }
}

fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Orthographic camera mapping metres to pixels of one drawing area.
pub(super) struct Camera {
    pub(super) right: [f64; 3],
    pub(super) up: [f64; 3],
    pub(super) toward_viewer: [f64; 3],
    pub(super) centre: [f64; 3],
    pub(super) scale: f64,
    pub(super) centre_pixel: (f64, f64),
}

impl Camera {
    pub(super) fn new(view: View, bounds: &Bounds, region: (f64, f64, f64, f64)) -> Self {
        let (sin_az, cos_az) = view.azimuth.sin_cos();
        let (sin_el, cos_el) = view
            .elevation
            .clamp(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2)
            .sin_cos();
        let right = [-sin_az, cos_az, 0.0];
        let up = [-sin_el * cos_az, -sin_el * sin_az, cos_el];
        let toward_viewer = [cos_el * cos_az, cos_el * sin_az, sin_el];
        let centre = [0, 1, 2].map(|a| (bounds.low[a] + bounds.high[a]) / 2.0);
        let mut camera = Self {
            right,
            up,
            toward_viewer,
            centre,
            scale: 1.0,
            centre_pixel: (0.0, 0.0),
        };
        // Fit the projected box into the region, same scale in both screen directions.
        let (mut min_x, mut max_x, mut min_y, mut max_y) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for pick in corners() {
            let (x, y) = camera.screen(bounds.corner(pick));
            min_x = min_x.min(x);
            max_x = max_x.max(x);
            min_y = min_y.min(y);
            max_y = max_y.max(y);
        }
        let (left, top, width, height) = region;
        camera.scale = (width / (max_x - min_x).max(1e-12)).min(height / (max_y - min_y).max(1e-12));
        let mid = ((min_x + max_x) / 2.0, (min_y + max_y) / 2.0);
        camera.centre_pixel = (
            left + width / 2.0 - camera.scale * mid.0,
            top + height / 2.0 + camera.scale * mid.1,
        );
        camera
    }

    /// Unscaled screen coordinates (right, up) of `p` relative to the centre.
    pub(super) fn screen(&self, p: [f64; 3]) -> (f64, f64) {
        let d = [p[0] - self.centre[0], p[1] - self.centre[1], p[2] - self.centre[2]];
        (dot3(d, self.right), dot3(d, self.up))
    }

    pub(super) fn pixel_f(&self, p: [f64; 3]) -> (f64, f64) {
        let (x, y) = self.screen(p);
        (
            self.centre_pixel.0 + self.scale * x,
            self.centre_pixel.1 - self.scale * y,
        )
    }

    pub(super) fn pixel(&self, p: [f64; 3]) -> (i32, i32) {
        let (x, y) = self.pixel_f(p);
        (x.round() as i32, y.round() as i32)
    }

    /// Larger is nearer to the viewer.
    pub(super) fn depth(&self, p: [f64; 3]) -> f64 {
        dot3(p, self.toward_viewer)
    }
}

pub(super) fn corners() -> impl Iterator<Item = [bool; 3]> {
    (0..8).map(|k| [k & 1 != 0, k & 2 != 0, k & 4 != 0])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_view_puts_z_up_and_y_to_the_right() {
        let bounds = Bounds {
            low: [-1.0; 3],
            high: [1.0; 3],
        };
        let camera = Camera::new(View::default(), &bounds, (0.0, 0.0, 100.0, 100.0));
        let origin = camera.pixel_f([0.0, 0.0, 0.0]);
        let z = camera.pixel_f([0.0, 0.0, 1.0]);
        let y = camera.pixel_f([0.0, 1.0, 0.0]);
        assert!(
            (z.0 - origin.0).abs() < 1e-9 && z.1 < origin.1,
            "+z must go straight up"
        );
        assert!(y.0 > origin.0, "+y must go right");
        // The viewer sits at azimuth -60°, so the corner (1, -1, 1) is the nearest one.
        assert!(camera.depth([1.0, -1.0, 1.0]) > camera.depth([-1.0, 1.0, -1.0]));
    }
}
