//! The collision keywords every Python call shares (`collision=`, `scene=`, `floor=`,
//! `srdf=`), as the CLI's `--collision`, `--scene`, `--floor` and `--srdf`
//! (docs/collision.md): the library's [`CollisionRequest`] and its checker.

use crate::errors::{named, not_found, value_error};
use crate::robot::Robot;
use dexspace::collision::{Checker, CollisionError, CollisionRequest, CollisionRequestError, Scene, load_geometry};
use dexspace::io::IoError;
use pyo3::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The keywords as given: `collision` ("none", "self", "scene", "all"; `None`: `all`
/// when the robot file has geometry or a scene is given), `scene` (a TOML file),
/// `floor` (m, world frame) and `srdf` (its `<disable_collisions>` pairs).
pub struct CollisionKw {
    pub collision: Option<String>,
    pub scene: Option<PathBuf>,
    pub floor: Option<f64>,
    pub srdf: Option<PathBuf>,
}

impl CollisionKw {
    /// The keywords of one call, as its signature takes them.
    pub fn new(collision: Option<String>, scene: Option<PathBuf>, floor: Option<f64>, srdf: Option<PathBuf>) -> Self {
        CollisionKw {
            collision,
            scene,
            floor,
            srdf,
        }
    }

    /// The library request, `what` naming the call in errors.
    pub fn request(&self, what: &str) -> PyResult<CollisionRequest> {
        let mode = match &self.collision {
            Some(text) => Some(named(text, &format!("{what}: collision"))?),
            None => None,
        };
        Ok(CollisionRequest {
            mode,
            scene: self.scene.clone(),
            floor: self.floor,
            srdf: self.srdf.clone(),
            ..CollisionRequest::default()
        })
    }

    /// The checker of `robot` (its robot file's geometry, the scene), shared by
    /// threads; `None` when nothing is checked.
    pub fn checker(&self, robot: &Robot, what: &str) -> PyResult<Option<Arc<Checker>>> {
        let request = self.request(what)?;
        let checker = request
            .checker(&robot.origin.robot, &robot.healthy, &robot.origin.resolver)
            .map_err(|e| request_error(e, what))?;
        Ok(checker.map(Arc::new))
    }

    /// [`CollisionKw::checker`] for following a path: without a `collision` mode, a
    /// robot without geometry checks nothing (a scene then only blocks the plan's
    /// cubes), as `dexspace follow` does.
    pub fn follow_checker(&self, robot: &Robot, what: &str) -> PyResult<Option<Arc<Checker>>> {
        if self.collision.is_none() {
            let geometry = load_geometry(&robot.origin.robot, &robot.healthy, &robot.origin.resolver)
                .map_err(|e| collision_error(e, what))?;
            if geometry.is_none() {
                return Ok(None);
            }
        }
        self.checker(robot, what)
    }

    /// The obstacles a plan avoids (the scene and the floor, no robot geometry needed);
    /// `None` without a scene or with `collision="none"|"self"`.
    pub fn plan_scene(&self, what: &str) -> PyResult<Option<Scene>> {
        let request = self.request(what)?;
        if !request.has_scene() || request.mode.is_some_and(|m| !m.checks_scene()) {
            return Ok(None);
        }
        let scene = request.load_scene().map_err(|e| collision_error(e, what))?;
        Ok(Some(scene))
    }
}

/// A checker that cannot be built: a missing file is `FileNotFoundError`, the rest
/// `ValueError` with the CLI's line.
fn request_error(e: CollisionRequestError, what: &str) -> PyErr {
    match e {
        CollisionRequestError::File(e) => collision_error(e, what),
        other => value_error(format!("{what}: {other}")),
    }
}

fn collision_error(e: CollisionError, what: &str) -> PyErr {
    if let CollisionError::Input(IoError::File { path, .. }) = &e {
        let path = Path::new(path);
        if !path.exists() {
            return not_found(path, format!("{what}: {e}"));
        }
    }
    value_error(format!("{what}: {e}"))
}
