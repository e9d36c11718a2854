//! Path geometry: the waypoint polyline with its arc lengths, how finely a segment is
//! sampled, and the slerp of attitudes between its ends.

use super::{FollowOptions, MAX_SAMPLES, TrajectoryError};
use crate::math::{Real, Rotation3, Vector3, orientation_error, rotation_distance};
use std::f64::consts::PI;

/// Slack that keeps an exact multiple of the step from gaining a piece to rounding.
const PIECE_SLACK: Real = 1e-9;

/// The polyline of waypoints (m, world frame) and the arc length (m) at each.
#[derive(Debug, Clone)]
pub(super) struct Polyline {
    /// The waypoints.
    pub(super) points: Vec<Vector3<Real>>,
    /// Arc length from the first waypoint to each (m).
    pub(super) arc: Vec<Real>,
}

impl Polyline {
    /// The polyline through `waypoints`, checked to need at most [`MAX_SAMPLES`] samples.
    pub(super) fn new(waypoints: &[[Real; 3]], options: &FollowOptions) -> Result<Polyline, TrajectoryError> {
        let points: Vec<Vector3<Real>> = waypoints.iter().map(|p| Vector3::new(p[0], p[1], p[2])).collect();
        let mut arc = vec![0.0; points.len()];
        for k in 1..points.len() {
            arc[k] = arc[k - 1] + (points[k] - points[k - 1]).norm();
        }
        // Upper bound of the samples (attitude changes at most π per segment).
        let bound: u128 = (1..points.len())
            .map(|k| pieces((points[k] - points[k - 1]).norm(), PI, options) as u128)
            .sum::<u128>()
            + 1;
        if bound > MAX_SAMPLES as u128 {
            return Err(TrajectoryError::TooManySamples {
                samples: bound,
                limit: MAX_SAMPLES,
            });
        }
        Ok(Polyline { points, arc })
    }

    /// Path length (m).
    pub(super) fn length(&self) -> Real {
        *self.arc.last().expect("at least one waypoint")
    }

    /// Samples of segment `k` (waypoint `k` to `k + 1`) from attitude `from` to `to`:
    /// `(position, arc length, attitude)` of pieces `1..=n`, the last exactly at waypoint `k + 1`.
    pub(super) fn segment_samples(
        &self,
        k: usize,
        from: Rotation3<Real>,
        to: Rotation3<Real>,
        options: &FollowOptions,
    ) -> impl Iterator<Item = (Vector3<Real>, Real, Rotation3<Real>)> + '_ {
        let (a, b) = (self.points[k], self.points[k + 1]);
        let length = (b - a).norm();
        let n = pieces(length, attitude_angle(&from, &to), options);
        let slerp = Slerp::new(from, to);
        (1..=n).map(move |i| {
            let t = i as Real / n as Real;
            let (position, s) = if i == n {
                (b, self.arc[k + 1])
            } else {
                (a + (b - a) * t, self.arc[k] + length * t)
            };
            (position, s, slerp.at(t))
        })
    }
}

/// Pieces a segment of length `length` (m) with an attitude change `angle` (rad) is cut into.
pub(super) fn pieces(length: Real, angle: Real, options: &FollowOptions) -> usize {
    let by_length = (length / options.step - PIECE_SLACK).ceil().max(0.0);
    let by_angle = (angle / options.max_rotation_step - PIECE_SLACK).ceil().max(0.0);
    by_length.max(by_angle) as usize
}

/// Angle (rad) between two rotations.
pub(super) fn attitude_angle(a: &Rotation3<Real>, b: &Rotation3<Real>) -> Real {
    rotation_distance(a, b)
}

/// Spherical linear interpolation from `from` to `to` (the shorter way round): a
/// rotation about one fixed axis at a constant rate.
pub(super) struct Slerp {
    from: Rotation3<Real>,
    to: Rotation3<Real>,
    /// Rotation vector (rad, world frame) of `to · fromᵀ`.
    rotation: Vector3<Real>,
}

impl Slerp {
    pub(super) fn new(from: Rotation3<Real>, to: Rotation3<Real>) -> Slerp {
        let rotation = orientation_error(to.matrix(), from.matrix());
        Slerp { from, to, rotation }
    }

    /// The attitude at fraction `t` ∈ [0, 1] of the way; exactly `to` at 1.
    pub(super) fn at(&self, t: Real) -> Rotation3<Real> {
        if t >= 1.0 {
            return self.to;
        }
        Rotation3::new(self.rotation * t) * self.from
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{euler_zyx, rot_x, rot_z};

    #[test]
    fn slerp_ends_and_midpoint() {
        let a = euler_zyx(0.3, -0.2, 1.0);
        let b = a * rot_x(1.2);
        let s = Slerp::new(a, b);
        assert!(attitude_angle(&s.at(0.0), &a) < 1e-12);
        assert_eq!(s.at(1.0), b);
        // Halfway about the body x axis: a · Rx(0.6).
        assert!(attitude_angle(&s.at(0.5), &(a * rot_x(0.6))) < 1e-12);
        // A half turn interpolates too.
        let c = a * rot_z(PI);
        let h = Slerp::new(a, c).at(0.5);
        assert!((attitude_angle(&a, &h) - PI / 2.0).abs() < 1e-9);
        assert!((attitude_angle(&h, &c) - PI / 2.0).abs() < 1e-9);
    }

    #[test]
    fn pieces_cover_length_and_angle() {
        let o = FollowOptions::default();
        assert_eq!(pieces(1.0, 0.0, &o), 100);
        assert_eq!(pieces(1.005, 0.0, &o), 101);
        assert_eq!(pieces(0.0, 0.0, &o), 0);
        assert_eq!(pieces(0.1, 90f64.to_radians(), &o), 90);
    }
}
