//! Scalar, pose and rotation helpers shared by every module, and the stable hash
//! ([`Fnv1a`]) of fingerprints and file checksums.
//!
//! Conventions: lengths in metres, angles in radians inside the library (files
//! and the command line use degrees). A [`Pose`] `a_from_b` maps coordinates in
//! frame `b` to frame `a`.

pub use nalgebra::{Matrix3, Matrix6, Rotation3, Translation3, Unit, UnitQuaternion, Vector3, Vector6};

/// The scalar type used everywhere.
pub type Real = f64;

/// A rigid transform `a_from_b`, stored as a rotation matrix and a translation.
pub type Pose = nalgebra::IsometryMatrix3<Real>;

/// A dynamically sized joint vector (radians for revolute, metres for prismatic joints).
pub type JointVector = nalgebra::DVector<Real>;

/// Builds a pose from a translation `[x, y, z]` (m) and a rotation.
pub fn pose(translation: Vector3<Real>, rotation: Rotation3<Real>) -> Pose {
    Pose::from_parts(Translation3::from(translation), rotation)
}

/// Rotation about x by `angle` (rad).
pub fn rot_x(angle: Real) -> Rotation3<Real> {
    Rotation3::from_axis_angle(&Vector3::x_axis(), angle)
}

/// Rotation about y by `angle` (rad).
pub fn rot_y(angle: Real) -> Rotation3<Real> {
    Rotation3::from_axis_angle(&Vector3::y_axis(), angle)
}

/// Rotation about z by `angle` (rad).
pub fn rot_z(angle: Real) -> Rotation3<Real> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), angle)
}

/// Z-Y-X Euler angles (rad) to a rotation: `R = Rz(alpha) · Ry(beta) · Rx(gamma)`
/// (docs/conventions.md §4, the paper's attitude convention).
pub fn euler_zyx(alpha: Real, beta: Real, gamma: Real) -> Rotation3<Real> {
    rot_z(alpha) * rot_y(beta) * rot_x(gamma)
}

/// Inverse of [`euler_zyx`]: returns `(alpha, beta, gamma)` in radians with
/// `beta ∈ [-π/2, π/2]`. At gimbal lock (`|beta| = π/2`) `gamma` is set to 0.
pub fn euler_zyx_from_rotation(r: &Rotation3<Real>) -> (Real, Real, Real) {
    let m = r.matrix();
    let beta = (-m[(2, 0)]).clamp(-1.0, 1.0).asin();
    if m[(2, 0)].abs() < 1.0 - 1e-12 {
        let alpha = m[(1, 0)].atan2(m[(0, 0)]);
        let gamma = m[(2, 1)].atan2(m[(2, 2)]);
        (alpha, beta, gamma)
    } else {
        let alpha = (-m[(0, 1)]).atan2(m[(1, 1)]);
        (alpha, beta, 0.0)
    }
}

/// URDF roll-pitch-yaw (rad) to a rotation: `R = Rz(yaw) · Ry(pitch) · Rx(roll)`.
pub fn rpy(roll: Real, pitch: Real, yaw: Real) -> Rotation3<Real> {
    euler_zyx(yaw, pitch, roll)
}

/// The rotation angle (rad, in `[0, π]`) between two rotations.
pub fn rotation_distance(a: &Rotation3<Real>, b: &Rotation3<Real>) -> Real {
    orientation_error(a.matrix(), b.matrix()).norm()
}

/// Orientation error vector (rad, world frame) taking `current` to `target`: the
/// angle-axis vector of `target · currentᵀ`. Unlike `Rotation3::scaled_axis` (whose
/// `acos` of the trace gives NaN when rounding pushes the trace of a near-identity
/// matrix above 3, and whose axis is inaccurate near π), it is finite and accurate
/// for every angle in [0, π].
#[inline]
pub fn orientation_error(target: &Matrix3<Real>, current: &Matrix3<Real>) -> Vector3<Real> {
    let r = target * current.transpose();
    // 2·sin(θ)·axis from the skew part, cos(θ) from the trace.
    let v = Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]);
    let sin = 0.5 * v.norm();
    let cos = 0.5 * (r.trace() - 1.0);
    let angle = sin.atan2(cos);
    if cos > -0.99 {
        // θ below about 172°: the skew part fixes the axis well.
        return if sin > 0.0 {
            v * (angle / (2.0 * sin))
        } else {
            Vector3::zeros()
        };
    }
    // Near π the axis comes from the symmetric part: (R + Rᵀ)/2 - cos·I = (1 - cos)·a·aᵀ.
    let b = (r + r.transpose()) * 0.5 - Matrix3::identity() * cos;
    let k = (0..3).max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)])).unwrap_or(0);
    let column = b.column(k).into_owned();
    let norm = column.norm();
    if norm == 0.0 {
        return Vector3::zeros();
    }
    let axis = column / norm;
    // sin(θ) ≥ 0, so the axis points along the skew part.
    let sign = if axis.dot(&v) < 0.0 { -1.0 } else { 1.0 };
    axis * (sign * angle)
}

/// `atan(k/16)` for `k = 0..=16` (rad, correctly rounded), the table of [`fast_atan2`].
const ATAN_SIXTEENTHS: [Real; 17] = [
    0.0,
    0.06241880999595735,
    0.12435499454676144,
    0.18534794999569476,
    0.24497866312686414,
    0.3028848683749714,
    0.35877067027057225,
    0.4124104415973873,
    0.4636476090008061,
    0.5123894603107377,
    0.5585993153435624,
    0.6022873461349642,
    0.6435011087932844,
    0.6823165548747481,
    0.7188299996216245,
    0.7531512809621944,
    std::f64::consts::FRAC_PI_4,
];

/// `1.5·2⁵²`: adding it to `|x| < 2⁵¹` rounds `x` to an integer, held in the low mantissa bits.
const ROUNDING_MAGIC: Real = 6_755_399_441_055_744.0;

/// `atan2(y, x)` (rad, in `[-π, π]`) within a few ulp of `f64::atan2`, several
/// times faster than the C library's on this project's machines (used where a
/// solver turns many `(cos, sin)` pairs into angles). `t = min(|x|,|y|)/max(|x|,|y|)`
/// is split at the nearest `c = k/16`, `atan t = atan c + atan r` with
/// `r = (t - c)/(1 + t c)`, `|r| ≤ 1/32`, and `atan r` from six terms of its
/// series (the first omitted term is below 1e-19 relative). `(0, 0)` gives 0;
/// a zero `y` of either sign with negative `x` gives π.
#[inline(always)]
pub fn fast_atan2(y: Real, x: Real) -> Real {
    // Selects rather than branches: the octant of a solver's angle is random,
    // so branches on it would mispredict about half the time.
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let num = if swap { ax } else { ay };
    let den = if swap { ay } else { ax };
    if den == 0.0 {
        return 0.0;
    }
    let t = num / den;
    // Nearest k by the round-to-nearest of adding 1.5·2⁵² (no float-to-int
    // conversion); a NaN stays NaN through c and r (its index is clamped).
    let m = t * 16.0 + ROUNDING_MAGIC;
    let k = ((m.to_bits() & 31) as usize).min(16);
    let c = (m - ROUNDING_MAGIC) / 16.0;
    let r = (t - c) / (1.0 + t * c);
    let r2 = r * r;
    // The series in r² by Estrin's scheme (a shorter dependency chain than Horner's).
    let r4 = r2 * r2;
    let low = 1.0 + r2 * (-1.0 / 3.0);
    let mid = 1.0 / 5.0 + r2 * (-1.0 / 7.0);
    let high = 1.0 / 9.0 + r2 * (-1.0 / 11.0);
    let series = r * (low + r4 * (mid + r4 * high));
    let a = ATAN_SIXTEENTHS[k] + series;
    let a = if swap { std::f64::consts::FRAC_PI_2 - a } else { a };
    let a = if x < 0.0 { std::f64::consts::PI - a } else { a };
    // The sign by a bit flip: `if y < 0 { -a }` compiles to a branch taken for
    // half of the random angles (a misprediction each).
    Real::from_bits(a.to_bits() ^ (u64::from(y < 0.0) << 63))
}

/// The rotation matrix `R(k, θ)` about the unit axis `k` by Rodrigues' formula,
/// from `s = sin θ`, `c = cos θ`: `c I + s [k]× + (1 − c) k kᵀ`. Inlined into the FK
/// and the subproblems.
#[inline(always)]
pub fn rodrigues(k: &Vector3<Real>, s: Real, c: Real) -> Matrix3<Real> {
    let (x, y, z) = (k.x, k.y, k.z);
    let v = 1.0 - c;
    Matrix3::new(
        v * x * x + c,
        v * x * y - s * z,
        v * x * z + s * y,
        v * x * y + s * z,
        v * y * y + c,
        v * y * z - s * x,
        v * x * z - s * y,
        v * y * z + s * x,
        v * z * z + c,
    )
}

/// Angle (rad, in `[0, π]`) between unit vectors `a` and `b`, accurate near 0 and π.
#[inline]
pub fn axis_angle(a: &Vector3<Real>, b: &Vector3<Real>) -> Real {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Wraps an angle (rad) into `(-π, π]`.
pub fn wrap_angle(angle: Real) -> Real {
    let two_pi = std::f64::consts::TAU;
    let mut a = angle % two_pi;
    if a > std::f64::consts::PI {
        a -= two_pi;
    } else if a <= -std::f64::consts::PI {
        a += two_pi;
    }
    a
}

/// FNV-1a, 64 bit: a tiny stable hash (std's hasher is not stable across releases).
#[derive(Debug, Clone)]
pub struct Fnv1a(u64);

impl Fnv1a {
    /// A new hasher.
    pub fn new() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }
    /// Feeds bytes.
    pub fn bytes(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    /// Feeds a float by its bits (with -0.0 normalised to 0.0).
    pub fn f64(&mut self, v: f64) {
        let v = if v == 0.0 { 0.0 } else { v };
        self.bytes(&v.to_bits().to_le_bytes());
    }
    /// The hash.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

impl Default for Fnv1a {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn wrap_angle_range() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-15);
        assert!((wrap_angle(-0.5 - 2.0 * PI) + 0.5).abs() < 1e-12);
    }

    #[test]
    fn fast_atan2_agrees_with_the_library_atan2() {
        // Every octant, both table ends, tiny and huge ratios, axis directions.
        let mut worst: Real = 0.0;
        for i in 0..20_000 {
            let angle = -PI + TAU_FOR_TESTS * (i as Real + 0.5) / 20_000.0;
            for scale in [1e-9, 1.0, 3e4] {
                let (y, x) = (scale * angle.sin(), scale * angle.cos());
                let d = (fast_atan2(y, x) - y.atan2(x)).abs();
                worst = worst.max(d);
            }
        }
        assert!(worst <= 8.0 * Real::EPSILON, "worst difference {worst:e}");
        for (y, x) in [
            (0.0, 1.0),
            (1.0, 0.0),
            (0.0, -1.0),
            (-1.0, 0.0),
            (1.0, 1.0),
            (-1e-300, 1.0),
            (1.0, 16.0),
            (1.0, 1.0 / 0.0),
        ] {
            assert!(
                (fast_atan2(y, x) - Real::atan2(y, x)).abs() <= 4.0 * Real::EPSILON,
                "({y}, {x})"
            );
        }
        assert_eq!(fast_atan2(0.0, 0.0), 0.0);
        assert!(fast_atan2(Real::NAN, 1.0).is_nan());
    }

    const TAU_FOR_TESTS: Real = 2.0 * PI;

    #[test]
    fn euler_zyx_round_trip() {
        let (a, b, g) = (0.3, -0.7, 2.1);
        let r = euler_zyx(a, b, g);
        let (a2, b2, g2) = euler_zyx_from_rotation(&r);
        assert!((a - a2).abs() < 1e-12 && (b - b2).abs() < 1e-12 && (g - g2).abs() < 1e-12);
    }

    #[test]
    fn euler_zyx_matches_hand_product() {
        // Rz(90°) maps x to y; Ry(90°) maps z to x; composition order checked on a vector.
        let r = euler_zyx(PI / 2.0, PI / 2.0, 0.0);
        let v = r * Vector3::z();
        // Ry(90°)·z = x, then Rz(90°)·x = y.
        assert!((v - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn orientation_error_is_angle_axis() {
        let a = rot_z(0.4);
        let e = orientation_error(a.matrix(), Rotation3::identity().matrix());
        assert!((e - Vector3::new(0.0, 0.0, 0.4)).norm() < 1e-12);
    }

    #[test]
    fn rotation_error_is_the_angle_axis_vector() {
        let axes = [Vector3::x(), Vector3::new(0.3, -0.5, 0.8), Vector3::new(-1.0, 2.0, 0.5)];
        for axis in axes {
            let axis = Unit::new_normalize(axis);
            for angle in [0.0, 1e-12, 1e-7, 0.4, 2.0, 3.0, PI - 0.05, PI - 1e-6, PI - 1e-12] {
                let current = Rotation3::from_axis_angle(&Vector3::y_axis(), 0.7);
                let target = Rotation3::from_axis_angle(&axis, angle) * current;
                let e = orientation_error(target.matrix(), current.matrix());
                let expected = axis.into_inner() * angle;
                assert!(
                    (e - expected).norm() < 1e-9 * (1.0 + angle),
                    "angle {angle}: {e} vs {expected}"
                );
            }
        }
        // Exactly π about z: either sign of the axis is the same rotation.
        let half_turn = Rotation3::from_axis_angle(&Vector3::z_axis(), PI);
        let e = orientation_error(half_turn.matrix(), &Matrix3::identity());
        let on_z = (e.z.abs() - PI).abs() < 1e-12 && e.x.abs() < 1e-12 && e.y.abs() < 1e-12;
        assert!(on_z, "{e}");
    }

    #[test]
    fn rotation_error_is_finite_when_rounding_lifts_the_trace_above_three() {
        // Regression: a near-identity product with trace 3 + 4 ulp made `scaled_axis` NaN.
        let mut r = Matrix3::identity();
        r[(0, 0)] += 4.0 * f64::EPSILON;
        r[(1, 0)] = 1e-15;
        let e = orientation_error(&r, &Matrix3::identity());
        assert!(e.iter().all(|v| v.is_finite()) && e.norm() < 1e-14, "{e}");
    }
}
