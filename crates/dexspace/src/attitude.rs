//! Attitude sets: the finite sets of tool orientations at which dexterity is
//! measured (docs/conventions.md §4, paper Eqs. 2–3).
//!
//! Two kinds are offered:
//!
//! - [`AttitudeSet::euler_grid`], the paper's grid: Z-Y-X Euler angles
//!   `R = Rz(alpha) · Ry(beta) · Rx(gamma)` (rad), each angle taking the values
//!   `0, Δ, 2Δ, …, 2π - Δ`, so `(2π/Δ)^3` attitudes (125 for `Δ = 72°`). Order:
//!   `alpha` outermost, `gamma` innermost, i.e. index
//!   `i = (ia · n + ib) · n + ig` for `alpha = ia·Δ, beta = ib·Δ, gamma = ig·Δ`.
//!   This grid is **not uniform** on SO(3): the Haar measure in these coordinates
//!   has density `∝ |cos beta|`, so rotations near `beta = ±90°` are packed far more
//!   densely than near `beta = 0`. It also **contains duplicates** whenever `Δ`
//!   divides 180°: `(a, b, c)` and `(a + π, π - b, c + π)` are the same rotation,
//!   and at gimbal lock (`b = ±90°`, when `Δ` divides 90°) the rotation only depends
//!   on `a ∓ c`. For `Δ = 90°` the 64 triples hold only the 24 rotations of the
//!   cube's symmetry group. [`AttitudeSet::quality`] reports both effects.
//! - [`AttitudeSet::uniform`], super-Fibonacci spirals (M. Alexa, "Super-Fibonacci
//!   Spirals: Fast, Low-Discrepancy Sampling of SO(3)", CVPR 2022): a deterministic,
//!   low-discrepancy set of any size with nearly equal Voronoi cells and no
//!   duplicates.
//!
//! Rotations are `world_from_tool` orientations (the tool frame's axes in the world
//! frame). Internally each rotation is also kept as a unit quaternion, which gives
//! angles between rotations accurate down to 1e-15 rad (the trace formula loses
//! precision below about 1e-8 rad).

use crate::math::{Fnv1a, Real, Rotation3, Vector3, axis_angle, euler_zyx};
use nalgebra::{Quaternion, UnitQuaternion};
use std::f64::consts::PI;
use std::fmt;

/// The largest attitude set either constructor builds (a larger one would take
/// gigabytes and be useless for per-cube IK anyway).
pub const MAX_ATTITUDES: usize = 1_000_000;

/// Two rotations closer than this angle (rad) count as the same rotation in
/// [`AttitudeSet::quality`].
pub const DUPLICATE_ANGLE: Real = 1e-9;

/// Super-Fibonacci constants (Alexa 2022, §4): `phi = √2`, `psi` the real root of
/// `psi^4 = psi + 4`.
const SUPER_FIBONACCI_PHI: Real = std::f64::consts::SQRT_2;
const SUPER_FIBONACCI_PSI: Real = 1.533_751_168_755_204_3;

/// Why an attitude set could not be built or parsed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AttitudeError {
    /// The Euler step is zero, negative or not finite.
    #[error("attitude step {0}° must be a finite angle greater than 0")]
    InvalidStep(Real),
    /// The Euler step does not divide 360°.
    #[error("attitude step {step}° does not divide 360° (360/{step} = {ratio}); use e.g. 30, 45, 60, 72 or 90")]
    StepDoesNotDivide360 {
        /// The step asked for (deg).
        step: Real,
        /// `360 / step`.
        ratio: Real,
    },
    /// A uniform set of zero rotations was asked for.
    #[error("attitude count must be at least 1, got 0")]
    ZeroCount,
    /// The set would be larger than [`MAX_ATTITUDES`].
    #[error("attitude set `{spec}` would hold {count} rotations, more than the limit of {limit}")]
    TooMany {
        /// The set asked for, e.g. `euler:0.5`.
        spec: String,
        /// How many rotations it would hold.
        count: u128,
        /// [`MAX_ATTITUDES`].
        limit: usize,
    },
    /// An attitude-set description could not be parsed.
    #[error("attitude set `{text}`: {message}")]
    Parse {
        /// The text given.
        text: String,
        /// What is wrong.
        message: String,
    },
}

/// How an [`AttitudeSet`] is made: the one parsed form of an attitude-set
/// description (`euler:<step deg>`, a bare `<step deg>`, or `uniform:<count>`),
/// written back by [`fmt::Display`] as `euler:72` or `uniform:500`. Serialised as
/// that string.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum AttitudeKind {
    /// The paper's Z-Y-X Euler grid with step `step_deg` (degrees) on each angle.
    EulerGrid {
        /// The step Δ (deg); divides 360.
        step_deg: Real,
    },
    /// `count` super-Fibonacci rotations (Alexa 2022).
    Uniform {
        /// Number of rotations.
        count: usize,
    },
    /// The targets of the axis task ([`Task::Axis`]): `count` tool z directions of
    /// the spherical Fibonacci set (see [`fibonacci_direction`]), each as a rotation
    /// whose third column is the direction. The roll about it is free.
    Directions {
        /// Number of directions.
        count: usize,
    },
    /// The one target of the position task ([`Task::Position`]): the identity
    /// rotation, whose orientation the task ignores.
    Position,
}

/// What a map's IK queries ask for at a cube centre, decided by its target set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Task {
    /// The full tool pose (6 constraints): the paper's attitudes.
    Pose,
    /// The tool z axis along a direction, the roll about it free (5 constraints).
    Axis,
    /// The tool position only (3 constraints); D ∈ {0, 1}.
    Position,
}

impl Task {
    /// Constraints of the task: 6, 5 or 3.
    pub fn dimensions(self) -> usize {
        match self {
            Task::Pose => 6,
            Task::Axis => 5,
            Task::Position => 3,
        }
    }

    /// The name used on the command line and in headers.
    pub fn name(self) -> &'static str {
        match self {
            Task::Pose => "pose",
            Task::Axis => "axis",
            Task::Position => "position",
        }
    }

    /// The most demanding task an arm with `free_joints` joints can do in general,
    /// if any.
    pub fn fitting(free_joints: usize) -> Option<Task> {
        [Task::Pose, Task::Axis, Task::Position]
            .into_iter()
            .find(|t| t.dimensions() <= free_joints)
    }
}

/// Direction `i` of `n` of the spherical Fibonacci set (unit vector, world frame):
/// `z = 1 - (2i + 1)/n`, `φ = 2π·i/Φ²` with `Φ` the golden ratio (so `φ` advances
/// by the golden angle `π(3 - √5)`), `(x, y) = √(1 - z²)·(cos φ, sin φ)`.
pub fn fibonacci_direction(i: usize, n: usize) -> Vector3<Real> {
    let z = 1.0 - (2.0 * i as Real + 1.0) / n as Real;
    let phi = PI * (3.0 - Real::sqrt(5.0)) * i as Real;
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vector3::new(r * phi.cos(), r * phi.sin(), z)
}

/// A rotation whose third column is the unit vector `d` (its first column is the
/// world axis least aligned with `d`, made orthogonal to it).
fn rotation_with_z(d: &Vector3<Real>) -> Rotation3<Real> {
    let helper = if d.x.abs() <= d.y.abs() && d.x.abs() <= d.z.abs() {
        Vector3::x()
    } else if d.y.abs() <= d.z.abs() {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let x = (helper - d * helper.dot(d)).normalize();
    let y = d.cross(&x);
    Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x, y, *d]))
}

impl fmt::Display for AttitudeKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AttitudeKind::EulerGrid { step_deg } => write!(f, "euler:{step_deg}"),
            AttitudeKind::Uniform { count } => write!(f, "uniform:{count}"),
            AttitudeKind::Directions { count } => write!(f, "directions:{count}"),
            AttitudeKind::Position => write!(f, "position"),
        }
    }
}

impl std::str::FromStr for AttitudeKind {
    type Err = AttitudeError;
    /// Parses a description; the numbers are checked by [`AttitudeSet::new`].
    fn from_str(text: &str) -> Result<AttitudeKind, AttitudeError> {
        let trimmed = text.trim();
        let parse_error = |message: String| AttitudeError::Parse {
            text: text.to_string(),
            message,
        };
        if trimmed.eq_ignore_ascii_case("position") {
            return Ok(AttitudeKind::Position);
        }
        let (kind, value) = match trimmed.split_once(':') {
            Some((kind, value)) => (kind.trim().to_ascii_lowercase(), value.trim()),
            None => ("euler".to_string(), trimmed),
        };
        match kind.as_str() {
            "euler" => {
                let step_deg: Real = value
                    .parse()
                    .map_err(|_| parse_error(format!("step `{value}` is not a number of degrees")))?;
                Ok(AttitudeKind::EulerGrid { step_deg })
            }
            "uniform" => {
                let count: usize = value
                    .parse()
                    .map_err(|_| parse_error(format!("count `{value}` is not a whole number")))?;
                Ok(AttitudeKind::Uniform { count })
            }
            "directions" => {
                let count: usize = value
                    .parse()
                    .map_err(|_| parse_error(format!("count `{value}` is not a whole number")))?;
                Ok(AttitudeKind::Directions { count })
            }
            other => Err(parse_error(format!(
                "unknown kind `{other}` (expected `euler:<step deg>`, `<step deg>` or `uniform:<count>`)"
            ))),
        }
    }
}

impl TryFrom<String> for AttitudeKind {
    type Error = AttitudeError;
    fn try_from(text: String) -> Result<AttitudeKind, AttitudeError> {
        text.parse()
    }
}

impl From<AttitudeKind> for String {
    fn from(kind: AttitudeKind) -> String {
        kind.to_string()
    }
}

/// Quality figures of an attitude set (see [`AttitudeSet::quality`]). Angles in rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeQuality {
    /// Number of distinct rotations (rotations closer than [`DUPLICATE_ANGLE`] count once).
    pub distinct: usize,
    /// Smallest nearest-neighbour angle among the distinct rotations (rad); NaN if
    /// fewer than two distinct rotations.
    pub nn_min: Real,
    /// Mean nearest-neighbour angle among the distinct rotations (rad); NaN if fewer
    /// than two.
    pub nn_mean: Real,
    /// Largest nearest-neighbour angle among the distinct rotations (rad); NaN if
    /// fewer than two.
    pub nn_max: Real,
}

/// A finite, ordered, non-empty set of tool orientations. See the module docs.
#[derive(Debug, Clone)]
pub struct AttitudeSet {
    kind: AttitudeKind,
    rotations: Vec<Rotation3<Real>>,
    quaternions: Vec<UnitQuaternion<Real>>,
    /// `(alpha, beta, gamma)` (rad) per rotation, for the Euler grid only.
    euler: Vec<(Real, Real, Real)>,
}

/// Standard error (absolute) of a dexterity estimate `d ∈ [0, 1]` measured from
/// `n` attitudes: `sqrt(d (1 - d) / n)` (binomial). `d` is clamped into `[0, 1]`;
/// `n = 0` gives infinity.
pub fn dexterity_standard_error(d: Real, n: usize) -> Real {
    if n == 0 {
        return Real::INFINITY;
    }
    let d = d.clamp(0.0, 1.0);
    (d * (1.0 - d) / n as Real).sqrt()
}

/// Angle (rad, in `[0, π]`) between the rotations of two unit quaternions,
/// accurate for tiny angles: `4 · atan2(|p - q|, |p + q|)` with the sign of `q`
/// chosen so that `p · q ≥ 0`.
fn quaternion_angle(p: &UnitQuaternion<Real>, q: &UnitQuaternion<Real>) -> Real {
    let (p, mut q) = (p.as_ref().coords, q.as_ref().coords);
    if p.dot(&q) < 0.0 {
        q = -q;
    }
    4.0 * (p - q).norm().atan2((p + q).norm())
}

impl AttitudeSet {
    /// The paper's Z-Y-X Euler grid with step `step_deg` (degrees; must be finite,
    /// positive and divide 360 to within 1e-9). Rotation `i` is
    /// `Rz(alpha) · Ry(beta) · Rx(gamma)`, alpha outermost, gamma innermost (see the
    /// module docs).
    pub fn euler_grid(step_deg: Real) -> Result<AttitudeSet, AttitudeError> {
        if !step_deg.is_finite() || step_deg <= 0.0 {
            return Err(AttitudeError::InvalidStep(step_deg));
        }
        let ratio = 360.0 / step_deg;
        let per_angle = ratio.round();
        if per_angle < 1.0 || (ratio - per_angle).abs() > 1e-9 {
            return Err(AttitudeError::StepDoesNotDivide360 { step: step_deg, ratio });
        }
        let kind = AttitudeKind::EulerGrid { step_deg };
        // `per_angle` is at most 360/step; a tiny step makes it huge, so count in f64 first.
        if per_angle.powi(3) > MAX_ATTITUDES as Real {
            return Err(AttitudeError::TooMany {
                spec: kind.to_string(),
                count: (per_angle as u128).saturating_pow(3),
                limit: MAX_ATTITUDES,
            });
        }
        let n = per_angle as usize;
        let angle = |k: usize| (k as Real * step_deg).to_radians();
        let mut set = AttitudeSet {
            kind,
            rotations: Vec::with_capacity(n * n * n),
            quaternions: Vec::with_capacity(n * n * n),
            euler: Vec::with_capacity(n * n * n),
        };
        for ia in 0..n {
            for ib in 0..n {
                for ig in 0..n {
                    let (a, b, g) = (angle(ia), angle(ib), angle(ig));
                    let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a)
                        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), b)
                        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), g);
                    set.rotations.push(euler_zyx(a, b, g));
                    set.quaternions.push(q);
                    set.euler.push((a, b, g));
                }
            }
        }
        Ok(set)
    }

    /// `count` rotations spread uniformly over SO(3) by super-Fibonacci spirals
    /// (Alexa 2022, Algorithm 1): deterministic, no randomness. `count ≥ 1`.
    pub fn uniform(count: usize) -> Result<AttitudeSet, AttitudeError> {
        if count == 0 {
            return Err(AttitudeError::ZeroCount);
        }
        let kind = AttitudeKind::Uniform { count };
        if count > MAX_ATTITUDES {
            return Err(AttitudeError::TooMany {
                spec: kind.to_string(),
                count: count as u128,
                limit: MAX_ATTITUDES,
            });
        }
        let n = count as Real;
        let mut set = AttitudeSet {
            kind,
            rotations: Vec::with_capacity(count),
            quaternions: Vec::with_capacity(count),
            euler: Vec::new(),
        };
        for i in 0..count {
            let s = i as Real + 0.5;
            let t = s / n;
            let (r_small, r_big) = (t.sqrt(), (1.0 - t).sqrt());
            let alpha = 2.0 * PI * s / SUPER_FIBONACCI_PHI;
            let beta = 2.0 * PI * s / SUPER_FIBONACCI_PSI;
            // Alexa's point (r sin α, r cos α, R sin β, R cos β) read as (x, y, z, w).
            let q = UnitQuaternion::new_normalize(Quaternion::new(
                r_big * beta.cos(),
                r_small * alpha.sin(),
                r_small * alpha.cos(),
                r_big * beta.sin(),
            ));
            set.rotations.push(q.to_rotation_matrix());
            set.quaternions.push(q);
        }
        Ok(set)
    }

    /// The axis task's targets: `count ≥ 1` spherical Fibonacci directions, each as
    /// a rotation whose z axis is the direction (see [`AttitudeKind::Directions`]).
    pub fn directions(count: usize) -> Result<AttitudeSet, AttitudeError> {
        if count == 0 {
            return Err(AttitudeError::ZeroCount);
        }
        let kind = AttitudeKind::Directions { count };
        if count > MAX_ATTITUDES {
            return Err(AttitudeError::TooMany {
                spec: kind.to_string(),
                count: count as u128,
                limit: MAX_ATTITUDES,
            });
        }
        let rotations: Vec<Rotation3<Real>> = (0..count)
            .map(|i| rotation_with_z(&fibonacci_direction(i, count)))
            .collect();
        Ok(AttitudeSet {
            kind,
            quaternions: rotations.iter().map(UnitQuaternion::from_rotation_matrix).collect(),
            rotations,
            euler: Vec::new(),
        })
    }

    /// The position task's one target (see [`AttitudeKind::Position`]).
    pub fn position() -> AttitudeSet {
        AttitudeSet {
            kind: AttitudeKind::Position,
            rotations: vec![Rotation3::identity()],
            quaternions: vec![UnitQuaternion::identity()],
            euler: Vec::new(),
        }
    }

    /// The task this target set belongs to.
    pub fn task(&self) -> Task {
        match self.kind {
            AttitudeKind::EulerGrid { .. } | AttitudeKind::Uniform { .. } => Task::Pose,
            AttitudeKind::Directions { .. } => Task::Axis,
            AttitudeKind::Position => Task::Position,
        }
    }

    /// The set `kind` describes (its numbers checked as by the constructors).
    pub fn new(kind: AttitudeKind) -> Result<AttitudeSet, AttitudeError> {
        match kind {
            AttitudeKind::EulerGrid { step_deg } => AttitudeSet::euler_grid(step_deg),
            AttitudeKind::Uniform { count } => AttitudeSet::uniform(count),
            AttitudeKind::Directions { count } => AttitudeSet::directions(count),
            AttitudeKind::Position => Ok(AttitudeSet::position()),
        }
    }

    /// Parses a description (see [`AttitudeKind`]) and builds the set.
    pub fn parse(text: &str) -> Result<AttitudeSet, AttitudeError> {
        AttitudeSet::new(text.parse()?)
    }

    /// How the set was made.
    pub fn kind(&self) -> AttitudeKind {
        self.kind
    }

    /// The canonical description, e.g. `euler:72` or `uniform:500`; [`AttitudeSet::parse`]
    /// of it rebuilds the same set.
    pub fn spec_string(&self) -> String {
        self.kind.to_string()
    }

    /// A stable 64-bit fingerprint: FNV-1a of `dexspace-attitudes-v1:` followed by
    /// [`AttitudeSet::spec_string`]. Equal fingerprints mean equal sets.
    pub fn fingerprint(&self) -> u64 {
        let mut h = Fnv1a::new();
        h.bytes(b"dexspace-attitudes-v1:");
        h.bytes(self.spec_string().as_bytes());
        h.finish()
    }

    /// Number of rotations (duplicates included).
    pub fn len(&self) -> usize {
        self.rotations.len()
    }

    /// Always `false`: a set holds at least one rotation.
    pub fn is_empty(&self) -> bool {
        self.rotations.is_empty()
    }

    /// Rotation `i`, if `i < len()`.
    pub fn rotation(&self, i: usize) -> Option<&Rotation3<Real>> {
        self.rotations.get(i)
    }

    /// All rotations in order.
    pub fn rotations(&self) -> &[Rotation3<Real>] {
        &self.rotations
    }

    /// Iterates over the rotations in order.
    pub fn iter(&self) -> std::slice::Iter<'_, Rotation3<Real>> {
        self.rotations.iter()
    }

    /// The Euler angles `(alpha, beta, gamma)` (rad) of rotation `i` for an Euler
    /// grid; `None` for a uniform set or `i ≥ len()`.
    pub fn euler(&self, i: usize) -> Option<(Real, Real, Real)> {
        self.euler.get(i).copied()
    }

    /// The member closest to `rotation`: its index and the angle (rad) between
    /// them. Ties go to the lowest index. Linear scan, `O(len)`.
    pub fn nearest(&self, rotation: &Rotation3<Real>) -> (usize, Real) {
        let target = UnitQuaternion::from_rotation_matrix(rotation);
        let mut best = (0, Real::INFINITY);
        for (i, q) in self.quaternions.iter().enumerate() {
            let angle = quaternion_angle(&target, q);
            if angle < best.1 {
                best = (i, angle);
            }
        }
        best
    }

    /// The member whose tool z axis is closest to the unit vector `z`: its index and
    /// the angle (rad) between the two axes (the roll about z does not count, as in
    /// the axis task). Ties go to the lowest index. Linear scan, `O(len)`.
    pub fn nearest_direction(&self, z: &Vector3<Real>) -> (usize, Real) {
        let mut best = (0, Real::INFINITY);
        for (i, r) in self.rotations.iter().enumerate() {
            let angle = axis_angle(&(r * Vector3::z()), z);
            if angle < best.1 {
                best = (i, angle);
            }
        }
        best
    }

    /// Counts distinct rotations and measures how evenly they cover SO(3): for each
    /// distinct rotation, the angle to its nearest other distinct rotation; the
    /// min / mean / max of those angles. A uniform set has max/min close to 1; the
    /// Euler grid has a much larger ratio (dense near gimbal lock).
    ///
    /// Cost: a sweep over quaternions sorted along one coordinate, roughly
    /// `O(n^(5/3))` for well-spread sets and `O(n^2)` at worst.
    pub fn quality(&self) -> AttitudeQuality {
        let n = self.quaternions.len();
        let sorted = SortedQuaternions::new(&self.quaternions);
        let is_duplicate = sorted.duplicates();
        let distinct = is_duplicate.iter().filter(|d| !**d).count();
        if distinct < 2 {
            return AttitudeQuality {
                distinct,
                nn_min: Real::NAN,
                nn_mean: Real::NAN,
                nn_max: Real::NAN,
            };
        }
        // The nearest other distinct rotation of each distinct rotation.
        let (mut nn_min, mut nn_sum, mut nn_max) = (Real::INFINITY, 0.0, 0.0_f64);
        for i in (0..n).filter(|&i| !is_duplicate[i]) {
            let best_index = sorted.nearest_distinct(i, &is_duplicate);
            let angle = quaternion_angle(&self.quaternions[i], &self.quaternions[best_index]);
            nn_min = nn_min.min(angle);
            nn_max = nn_max.max(angle);
            nn_sum += angle;
        }
        AttitudeQuality {
            distinct,
            nn_min,
            nn_mean: nn_sum / distinct as Real,
            nn_max,
        }
    }
}

/// The search structure of [`AttitudeSet::quality`]. q and -q are the same rotation:
/// both are in the point list, so the nearest rotation is the nearest point in R^4
/// (chordal distance is monotone in the rotation angle). Sorting on x lets each
/// search stop once the x gap alone exceeds the best chord found.
struct SortedQuaternions {
    /// `(point, tag)`: tag `2i` is `+q_i`, `2i + 1` is `-q_i`; sorted on x, then tag.
    points: Vec<(nalgebra::Vector4<Real>, usize)>,
    /// `position_of[i]`: where `+q_i` sits in `points`.
    position_of: Vec<usize>,
}

impl SortedQuaternions {
    fn new(quaternions: &[UnitQuaternion<Real>]) -> SortedQuaternions {
        let n = quaternions.len();
        let mut points: Vec<(nalgebra::Vector4<Real>, usize)> = Vec::with_capacity(2 * n);
        for (i, q) in quaternions.iter().enumerate() {
            points.push((q.as_ref().coords, 2 * i));
            points.push((-q.as_ref().coords, 2 * i + 1));
        }
        points.sort_by(|a, b| a.0.x.total_cmp(&b.0.x).then(a.1.cmp(&b.1)));
        let mut position_of = vec![0usize; n];
        for (pos, (_, tag)) in points.iter().enumerate() {
            if tag % 2 == 0 {
                position_of[tag / 2] = pos;
            }
        }
        SortedQuaternions { points, position_of }
    }

    /// Per rotation: `true` if an earlier-indexed one lies within [`DUPLICATE_ANGLE`].
    fn duplicates(&self) -> Vec<bool> {
        let points = &self.points;
        // Chord length of the duplicate angle: |p - q| = 2 sin(θ/4).
        let duplicate_chord = 2.0 * (DUPLICATE_ANGLE / 4.0).sin();
        (0..self.position_of.len())
            .map(|i| {
                let pos = self.position_of[i];
                let p = points[pos].0;
                let is_earlier_twin = |j: usize| {
                    let (other, tag) = &points[j];
                    tag / 2 < i && (other - p).norm() < duplicate_chord
                };
                let below = (0..pos).rev().take_while(|&j| p.x - points[j].0.x <= duplicate_chord);
                let above = (pos + 1..points.len()).take_while(|&j| points[j].0.x - p.x <= duplicate_chord);
                below.chain(above).any(is_earlier_twin)
            })
            .collect()
    }

    /// The index of the nearest distinct rotation to rotation `i` other than itself
    /// (`i` when there is none). Ties go to the first found, scanning down then up.
    fn nearest_distinct(&self, i: usize, is_duplicate: &[bool]) -> usize {
        let pos = self.position_of[i];
        let p = self.points[pos].0;
        let mut best = (Real::INFINITY, i);
        let mut scan = |candidates: &mut dyn Iterator<Item = &(nalgebra::Vector4<Real>, usize)>| {
            for (other, tag) in candidates {
                if (other.x - p.x).abs() > best.0 {
                    break;
                }
                let k = tag / 2;
                if k != i && !is_duplicate[k] {
                    let chord = (other - p).norm();
                    if chord < best.0 {
                        best = (chord, k);
                    }
                }
            }
        };
        scan(&mut self.points[..pos].iter().rev());
        scan(&mut self.points[pos + 1..].iter());
        best.1
    }
}

impl<'a> IntoIterator for &'a AttitudeSet {
    type Item = &'a Rotation3<Real>;
    type IntoIter = std::slice::Iter<'a, Rotation3<Real>>;
    fn into_iter(self) -> Self::IntoIter {
        self.rotations.iter()
    }
}
