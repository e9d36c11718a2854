//! Collision geometry and distances (issue 24): shapes and their exact distances,
//! a robot's link geometry from URDF `<collision>` elements or TOML `[[links]]`,
//! the allowed-collision matrix and self-collision checks. docs/collision.md has
//! the frames, units and rules.
//!
//! Like [`crate::kinematics`], the checks are free functions over an immutable
//! [`RobotGeometry`] (validated once) and a per-thread [`Scratch`]; after
//! [`Scratch::new`] no check allocates.

pub mod arm;
mod arm_segments;
pub mod checker;
pub mod distance;
mod early;
#[cfg(test)]
mod free_tests;
mod gjk;
pub mod hull;
#[cfg(test)]
mod hull_tests;
pub mod matrix;
pub mod robot;
pub mod shape;
mod shortcut;

pub use arm::{ArmCheck, ArmGate};
pub use arm_segments::SegmentScratch;
pub use checker::{Checker, CheckerError, Clearance, CollisionMode, Contact};
pub use distance::{distance, intersects, signed_gap};
pub use matrix::{CollisionMatrix, PairEntry, PairRule, self_clearance, self_collision};
pub use robot::{Body, GeometryError, Link, LinkSpec, RobotGeometry, Scratch};
pub use shape::{Shape, ShapeError};

mod mesh;
pub mod request;
pub mod resolve;
pub mod scene;
pub mod srdf;
pub mod sweep;
pub mod target;
#[cfg(test)]
pub(crate) mod test_fixtures;
mod toml_geometry;
mod urdf;
pub mod wrist;

pub use request::{CollisionRequest, CollisionRequestError};
pub use resolve::PackageResolver;
pub use scene::{Obstacle, Scene, load_scene, parse_scene, scene_clearance};
pub use sweep::{MIN_SWEEP_STEP, Motion, MotionCheck, SweepBound, certify_motion};
pub use target::TargetCheck;
pub use toml_geometry::{capsule_between, toml_geometry};
pub use urdf::urdf_geometry;
pub use wrist::{WristCheck, WristGate};

use crate::model::Model;
use std::path::Path;

/// Errors raised while reading collision geometry: one line naming the file and
/// the field or element.
#[derive(Debug, thiserror::Error)]
pub enum CollisionError {
    /// A file could not be read (missing, too large, …).
    #[error(transparent)]
    Input(#[from] crate::io::IoError),
    /// A field of a TOML file has an invalid value.
    #[error("{source_name}: field `{field}`: {message}")]
    Field {
        /// The file.
        source_name: String,
        /// The field, e.g. `links[2].radius`.
        field: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// A URDF element is invalid.
    #[error("{path}: {message}")]
    Urdf {
        /// The URDF file.
        path: String,
        /// What is wrong, naming the link and element.
        message: String,
    },
    /// A mesh file is invalid.
    #[error("{path}: {message}")]
    Mesh {
        /// The mesh file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

pub(crate) fn bad_field(source: &str, field: &str, message: String) -> CollisionError {
    CollisionError::Field {
        source_name: source.to_string(),
        field: field.to_string(),
        message,
    }
}

/// The collision geometry of the robot `robot` names (a path, as [`Model::load`]
/// takes it) for `model`, the robot as loaded from it: `None` for a built-in robot
/// or a file without geometry. TOML files give `[[links]]`, URDF files
/// `<collision>` elements (xacro files are not read for geometry yet).
pub fn load_geometry(
    robot: &str,
    model: &Model,
    resolver: &PackageResolver,
) -> Result<Option<RobotGeometry>, CollisionError> {
    let Some(path) = Model::file_of(robot) else {
        return Ok(None);
    };
    let name = path.to_string_lossy().to_ascii_lowercase();
    let shown = path.display().to_string();
    if name.ends_with(".toml") {
        let text = crate::io::input::read_to_string(path, crate::io::input::InputKind::RobotToml)?;
        toml_geometry(&text, &shown, model)
    } else if name.ends_with(".urdf") {
        let text = crate::io::input::read_to_string(path, crate::io::input::InputKind::Urdf)?;
        urdf_geometry(&text, Path::new(path), model, resolver)
    } else {
        Ok(None)
    }
}
