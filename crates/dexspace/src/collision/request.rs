//! [`CollisionRequest`]: what a user asks to be checked (`--collision`, `--scene`,
//! `--floor`, `--srdf`, the matrix's samples), turned into a [`Checker`] for one
//! robot. Every command that checks collisions builds its checker here.

use super::checker::{Checker, CheckerError, CollisionMode};
use super::matrix::{self, CollisionMatrix};
use super::resolve::PackageResolver;
use super::scene::{Scene, load_scene};
use super::{CollisionError, load_geometry, srdf};
use crate::math::Real;
use crate::model::Model;
use std::path::PathBuf;

/// The collision settings of a request.
#[derive(Debug, Clone)]
pub struct CollisionRequest {
    /// What to check; `None`: `all` when the robot file has geometry or a scene is
    /// given, else `none` ([`CollisionMode::default_for`]).
    pub mode: Option<CollisionMode>,
    /// A scene file of obstacles (world frame = the robot's base frame after `[base]`).
    pub scene: Option<PathBuf>,
    /// The floor: the half-space below this height (m, world frame).
    pub floor: Option<Real>,
    /// An SRDF whose `<disable_collisions>` pairs are not checked.
    pub srdf: Option<PathBuf>,
    /// Random configurations the allowed-collision matrix samples.
    pub acm_samples: usize,
    /// Their seed.
    pub acm_seed: u64,
}

impl Default for CollisionRequest {
    /// Nothing asked for: the mode follows the robot file, no scene, no floor, the
    /// matrix's default samples and seed.
    fn default() -> CollisionRequest {
        CollisionRequest {
            mode: None,
            scene: None,
            floor: None,
            srdf: None,
            acm_samples: matrix::DEFAULT_SAMPLES,
            acm_seed: matrix::DEFAULT_SEED,
        }
    }
}

/// Why a request's checker could not be built.
#[derive(Debug, thiserror::Error)]
pub enum CollisionRequestError {
    /// A geometry, scene or SRDF file is invalid.
    #[error(transparent)]
    File(#[from] CollisionError),
    /// Checks asked for a robot without geometry.
    #[error(transparent)]
    Checker(#[from] CheckerError),
}

impl CollisionRequest {
    /// Whether a scene (file or floor) is given.
    pub fn has_scene(&self) -> bool {
        self.scene.is_some() || self.floor.is_some()
    }

    /// The scene the request names (empty without one).
    pub fn load_scene(&self) -> Result<Scene, CollisionError> {
        let mut scene = match &self.scene {
            Some(path) => load_scene(path)?,
            None => Scene::default(),
        };
        if let Some(z) = self.floor {
            scene.add_floor(z)?;
        }
        Ok(scene)
    }

    /// The checker for `healthy` (the robot as loaded from `robot`, a path or a
    /// built-in name, as [`Model::load`] takes it); `None` when nothing is checked.
    /// Meshes resolve through `resolver`.
    pub fn checker(
        &self,
        robot: &str,
        healthy: &Model,
        resolver: &PackageResolver,
    ) -> Result<Option<Checker>, CollisionRequestError> {
        let scene = self.load_scene()?;
        if self.mode == Some(CollisionMode::None) {
            return Ok(None);
        }
        let geometry = load_geometry(robot, healthy, resolver)?;
        let mode = self
            .mode
            .unwrap_or_else(|| CollisionMode::default_for(geometry.is_some(), self.has_scene()));
        let matrix = match &geometry {
            Some(g) if mode.checks_self() => {
                let pairs = match &self.srdf {
                    Some(path) => srdf::load_srdf(path)?,
                    None => Vec::new(),
                };
                Some(CollisionMatrix::build(g, self.acm_samples, self.acm_seed, &pairs))
            }
            Some(g) => Some(CollisionMatrix::adjacent_only(g)),
            None => None,
        };
        Ok(Checker::new(healthy, geometry, matrix, scene, mode)?)
    }
}
