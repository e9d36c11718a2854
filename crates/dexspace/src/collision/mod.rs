//! Collision geometry and distances (issue 24): shapes and their exact distances,
//! a robot's link geometry from URDF `<collision>` elements or TOML `[[links]]`,
//! the allowed-collision matrix and self-collision checks. docs/collision.md has
//! the frames, units and rules.
//!
//! Like [`crate::kinematics`], the checks are free functions over an immutable
//! [`RobotGeometry`] (validated once) and a per-thread [`Scratch`]; after
//! [`Scratch::new`] no check allocates.

pub mod distance;
mod gjk;
pub mod hull;
pub mod matrix;
pub mod robot;
pub mod shape;

pub use distance::{distance, intersects, signed_gap};
pub use matrix::{CollisionMatrix, PairEntry, PairRule, self_clearance, self_collision};
pub use robot::{Body, GeometryError, Link, LinkSpec, RobotGeometry, Scratch};
pub use shape::{Shape, ShapeError};
