//! Collision shapes in their own frame, validated once ([`Shape::new_*`]), and their
//! support functions.
//!
//! Local frames (metres): a sphere and a box are centred at the origin; a capsule
//! and a cylinder run along z from `-half_length` to `+half_length` (URDF's
//! convention); a half-space is `{p : p.z ≤ 0}` (its boundary plane is z = 0, its
//! outward normal +z). A convex polytope is the convex hull of its points.
//!
//! For the distance routines every bounded shape is a *core* swept by a sphere of
//! radius [`Shape::radius`]: a sphere is a point, a capsule a segment, the others
//! are their own core with radius 0.

use super::hull::ConvexPoints;
use crate::math::{Real, Vector3};

/// Largest size (m) of any shape dimension: beyond it a value is a typo.
pub const MAX_SIZE: Real = 1e4;
/// Largest number of points of one convex polytope (after the hull).
pub const MAX_HULL_POINTS: usize = 1 << 20;

/// Why a shape was refused (the caller adds the file and field).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShapeError {
    /// A dimension is NaN or infinite.
    #[error("{what} {value} is not finite")]
    NotFinite {
        /// Which dimension.
        what: &'static str,
        /// Its value.
        value: Real,
    },
    /// A dimension is negative (or zero where it must be positive).
    #[error("{what} {value} must be positive")]
    NotPositive {
        /// Which dimension.
        what: &'static str,
        /// Its value.
        value: Real,
    },
    /// A dimension beyond [`MAX_SIZE`].
    #[error("{what} {value} is beyond the {MAX_SIZE} m bound")]
    TooLarge {
        /// Which dimension.
        what: &'static str,
        /// Its value.
        value: Real,
    },
    /// A polytope with no points, or more than [`MAX_HULL_POINTS`].
    #[error("a convex polytope needs 1 to {MAX_HULL_POINTS} points, not {0}")]
    PointCount(usize),
}

/// One collision shape in its own frame (see the module docs). Build it with the
/// checked constructors; the fields are read-only.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A ball of `radius`.
    Sphere {
        /// Radius (m).
        radius: Real,
    },
    /// The points within `radius` of the segment z ∈ [-half_length, half_length].
    Capsule {
        /// Radius (m).
        radius: Real,
        /// Half the length of the axis segment (m).
        half_length: Real,
    },
    /// An axis-aligned box with half extents `half`.
    Cuboid {
        /// Half extents along x, y, z (m).
        half: Vector3<Real>,
    },
    /// A solid cylinder of `radius` along z ∈ [-half_length, half_length].
    Cylinder {
        /// Radius (m).
        radius: Real,
        /// Half its length (m).
        half_length: Real,
    },
    /// The convex hull of `points` (shared: meshes are loaded once).
    Convex {
        /// The hull's vertices (m), with their support table.
        points: ConvexPoints,
    },
    /// `{p : p.z ≤ 0}`.
    HalfSpace,
}

fn check_len(what: &'static str, value: Real, zero_ok: bool) -> Result<Real, ShapeError> {
    if !value.is_finite() {
        return Err(ShapeError::NotFinite { what, value });
    }
    if value < 0.0 || (value == 0.0 && !zero_ok) {
        return Err(ShapeError::NotPositive { what, value });
    }
    if value > MAX_SIZE {
        return Err(ShapeError::TooLarge { what, value });
    }
    Ok(value)
}

impl Shape {
    /// A sphere; `radius` > 0.
    pub fn sphere(radius: Real) -> Result<Shape, ShapeError> {
        Ok(Shape::Sphere {
            radius: check_len("radius", radius, false)?,
        })
    }

    /// A capsule of `radius` > 0 whose axis segment is `length` ≥ 0 long.
    pub fn capsule(radius: Real, length: Real) -> Result<Shape, ShapeError> {
        Ok(Shape::Capsule {
            radius: check_len("radius", radius, false)?,
            half_length: check_len("length", length, true)? / 2.0,
        })
    }

    /// A box of full `size` (x, y, z), each > 0.
    pub fn cuboid(size: Vector3<Real>) -> Result<Shape, ShapeError> {
        for (what, v) in [("size x", size.x), ("size y", size.y), ("size z", size.z)] {
            check_len(what, v, false)?;
        }
        Ok(Shape::Cuboid { half: size / 2.0 })
    }

    /// A cylinder of `radius` > 0 and `length` > 0.
    pub fn cylinder(radius: Real, length: Real) -> Result<Shape, ShapeError> {
        Ok(Shape::Cylinder {
            radius: check_len("radius", radius, false)?,
            half_length: check_len("length", length, false)? / 2.0,
        })
    }

    /// The convex hull of `points` (finite, within [`MAX_SIZE`] of the origin).
    /// Points inside the hull are dropped ([`super::hull::hull_vertices`]).
    pub fn convex(points: &[Vector3<Real>]) -> Result<Shape, ShapeError> {
        if points.is_empty() || points.len() > MAX_HULL_POINTS {
            return Err(ShapeError::PointCount(points.len()));
        }
        for p in points {
            for (what, v) in [("point x", p.x), ("point y", p.y), ("point z", p.z)] {
                if !v.is_finite() {
                    return Err(ShapeError::NotFinite { what, value: v });
                }
                if v.abs() > MAX_SIZE {
                    return Err(ShapeError::TooLarge { what, value: v });
                }
            }
        }
        let hull = super::hull::hull_vertices(points);
        Ok(Shape::Convex {
            points: ConvexPoints::new(hull),
        })
    }

    /// The radius swept around the core (see the module docs).
    #[inline]
    pub fn radius(&self) -> Real {
        match self {
            Shape::Sphere { radius } | Shape::Capsule { radius, .. } => *radius,
            _ => 0.0,
        }
    }

    /// The shape's kind, for messages and JSON.
    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Sphere { .. } => "sphere",
            Shape::Capsule { .. } => "capsule",
            Shape::Cuboid { .. } => "box",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Convex { .. } => "convex",
            Shape::HalfSpace => "half-space",
        }
    }

    /// The core's support point in direction `d` (local frame): a point of the core
    /// maximising `d · p`. `d` need not be unit; `d = 0` gives some core point. A
    /// half-space has no bounded support: its callers never ask.
    #[inline]
    pub fn core_support(&self, d: &Vector3<Real>) -> Vector3<Real> {
        let sign = |v: Real, h: Real| if v < 0.0 { -h } else { h };
        match self {
            Shape::Sphere { .. } | Shape::HalfSpace => Vector3::zeros(),
            Shape::Capsule { half_length, .. } => Vector3::new(0.0, 0.0, sign(d.z, *half_length)),
            Shape::Cuboid { half } => Vector3::new(sign(d.x, half.x), sign(d.y, half.y), sign(d.z, half.z)),
            Shape::Cylinder { radius, half_length } => {
                let r = (d.x * d.x + d.y * d.y).sqrt();
                let z = sign(d.z, *half_length);
                if r > 0.0 {
                    Vector3::new(d.x * radius / r, d.y * radius / r, z)
                } else {
                    Vector3::new(0.0, 0.0, z)
                }
            }
            Shape::Convex { points } => points.support(d),
        }
    }

    /// A sphere that holds the shape: its centre (local frame) and radius (m); the
    /// radius is infinite for a half-space. The broad phase's bound.
    pub fn bounding_sphere(&self) -> (Vector3<Real>, Real) {
        let zero = Vector3::zeros();
        match self {
            Shape::Sphere { radius } => (zero, *radius),
            Shape::Capsule { radius, half_length } => (zero, radius + half_length),
            Shape::Cuboid { half } => (zero, half.norm()),
            Shape::Cylinder { radius, half_length } => (zero, radius.hypot(*half_length)),
            Shape::Convex { points } => {
                let (mut lo, mut hi) = (points[0], points[0]);
                for p in points.iter() {
                    lo = lo.inf(p);
                    hi = hi.sup(p);
                }
                let c = (lo + hi) / 2.0;
                (c, points.iter().map(|p| (p - c).norm()).fold(0.0, Real::max))
            }
            Shape::HalfSpace => (zero, Real::INFINITY),
        }
    }
}
