//! Scenes: obstacles in the world frame (the robot's base frame after `[base]`),
//! from a TOML file (docs/collision.md) or `--floor Z`, validated into a [`Scene`].
//!
//! ```toml
//! [[obstacles]]
//! name = "table"             # optional, default `obstacle N`
//! kind = "box"               # box, sphere, capsule, cylinder, mesh or half-space
//! size = [1.0, 0.6, 0.05]    # box: full sizes (m)
//! radius = 0.1               # sphere, capsule, cylinder (m)
//! length = 0.4               # capsule, cylinder (m, along the shape's z)
//! file = "part.stl"          # mesh: relative to the scene file's folder
//! scale = [1, 1, 1]          # mesh: per axis
//! xyz = [0.5, 0, 0.3]        # m
//! zyx = [0, 0, 0]            # deg, Z-Y-X Euler: R = Rz(a)·Ry(b)·Rx(c)
//! margin = 0.02              # m ≥ 0: the obstacle counts as this much larger
//! ```
//!
//! A half-space is `z ≤ 0` of its pose: the default pose is the floor `z ≤ 0`.

use super::mesh::load_mesh_points;
use super::shape::{MAX_SIZE, Shape};
use super::{CollisionError, bad_field};
use crate::math::{Pose, Real, Translation3, Vector3, euler_zyx};
use serde::Deserialize;
use std::path::Path;

/// Largest number of obstacles in one scene.
pub const MAX_OBSTACLES: usize = 10_000;

/// One obstacle: a shape placed in the world, with its margin.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// Its name (from the file, or `obstacle N`, or `floor`).
    pub name: String,
    /// The shape in its own frame.
    pub shape: Shape,
    /// `world_from_shape`.
    pub pose: Pose,
    /// Extra clearance it demands (m, ≥ 0).
    pub margin: Real,
}

/// A validated set of obstacles.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    obstacles: Vec<Obstacle>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    #[serde(default)]
    obstacles: Vec<ObstacleEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObstacleEntry {
    name: Option<String>,
    kind: String,
    size: Option<[Real; 3]>,
    radius: Option<Real>,
    length: Option<Real>,
    file: Option<String>,
    scale: Option<[Real; 3]>,
    #[serde(default)]
    xyz: [Real; 3],
    #[serde(default)]
    zyx: [Real; 3],
    #[serde(default)]
    margin: Real,
}

impl Scene {
    /// The obstacles.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// Adds the floor: the half-space below height `z` (m, world frame).
    pub fn add_floor(&mut self, z: Real) -> Result<(), CollisionError> {
        if !z.is_finite() || z.abs() > MAX_SIZE {
            return Err(bad_field(
                "--floor",
                "z",
                format!("value {z} is not a finite height within {MAX_SIZE} m"),
            ));
        }
        self.obstacles.push(Obstacle {
            name: "floor".into(),
            shape: Shape::HalfSpace,
            pose: Pose::from_parts(Translation3::new(0.0, 0.0, z), Default::default()),
            margin: 0.0,
        });
        Ok(())
    }
}

/// Reads a scene file through the input policy ([`crate::io::input::InputKind::Scene`]).
pub fn load_scene(path: &Path) -> Result<Scene, CollisionError> {
    let text = crate::io::input::read_to_string(path, crate::io::input::InputKind::Scene)?;
    parse_scene(
        &text,
        &path.display().to_string(),
        path.parent().unwrap_or(Path::new(".")),
    )
}

/// Parses scene text; `source` names it in errors, mesh files are relative to `folder`.
pub fn parse_scene(text: &str, source: &str, folder: &Path) -> Result<Scene, CollisionError> {
    let file: SceneFile =
        toml::from_str(text).map_err(|e| bad_field(source, "obstacles", crate::text::one_line(e.message())))?;
    if file.obstacles.len() > MAX_OBSTACLES {
        return Err(bad_field(
            source,
            "obstacles",
            format!("{} obstacles, more than {MAX_OBSTACLES}", file.obstacles.len()),
        ));
    }
    let obstacles = file
        .obstacles
        .iter()
        .enumerate()
        .map(|(i, e)| obstacle(e, source, &format!("obstacles[{}]", i + 1), folder, i))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Scene { obstacles })
}

fn obstacle(e: &ObstacleEntry, source: &str, at: &str, folder: &Path, i: usize) -> Result<Obstacle, CollisionError> {
    let need = |v: Option<Real>, what: &str| {
        v.ok_or_else(|| bad_field(source, &format!("{at}.{what}"), format!("a {} needs `{what}`", e.kind)))
    };
    let shaped = |r: Result<Shape, super::ShapeError>, what: &str| {
        r.map_err(|err| bad_field(source, &format!("{at}.{what}"), err.to_string()))
    };
    let shape = match e.kind.as_str() {
        "box" => {
            let s = e
                .size
                .ok_or_else(|| bad_field(source, &format!("{at}.size"), "a box needs `size`".into()))?;
            shaped(Shape::cuboid(Vector3::new(s[0], s[1], s[2])), "size")?
        }
        "sphere" => shaped(Shape::sphere(need(e.radius, "radius")?), "radius")?,
        "capsule" => shaped(
            Shape::capsule(need(e.radius, "radius")?, need(e.length, "length")?),
            "radius/length",
        )?,
        "cylinder" => shaped(
            Shape::cylinder(need(e.radius, "radius")?, need(e.length, "length")?),
            "radius/length",
        )?,
        "half-space" => Shape::HalfSpace,
        "mesh" => {
            let file = e
                .file
                .as_deref()
                .ok_or_else(|| bad_field(source, &format!("{at}.file"), "a mesh needs `file`".into()))?;
            let scale = e.scale.unwrap_or([1.0; 3]);
            if let Some(s) = scale.iter().find(|s| !s.is_finite() || **s <= 0.0 || **s > MAX_SIZE) {
                return Err(bad_field(
                    source,
                    &format!("{at}.scale"),
                    format!("value {s} must be positive and finite"),
                ));
            }
            // The mesh's own error names its file; the field says which obstacle it is.
            let points = load_mesh_points(&folder.join(file), scale)
                .map_err(|err| bad_field(source, &format!("{at}.file"), err.to_string()))?;
            shaped(Shape::convex(&points), "file")?
        }
        other => {
            return Err(bad_field(
                source,
                &format!("{at}.kind"),
                format!(
                    "unknown kind `{}` (box, sphere, capsule, cylinder, mesh, half-space)",
                    crate::text::terminal_safe(other)
                ),
            ));
        }
    };
    for (what, values) in [("xyz", e.xyz), ("zyx", e.zyx)] {
        if let Some(v) = values.iter().find(|v| !v.is_finite() || v.abs() > MAX_SIZE) {
            return Err(bad_field(
                source,
                &format!("{at}.{what}"),
                format!("value {v} is not finite or beyond {MAX_SIZE}"),
            ));
        }
    }
    if !e.margin.is_finite() || e.margin < 0.0 || e.margin > MAX_SIZE {
        return Err(bad_field(
            source,
            &format!("{at}.margin"),
            format!("value {} must be finite and ≥ 0", e.margin),
        ));
    }
    let [a, b, c] = e.zyx.map(Real::to_radians);
    Ok(Obstacle {
        name: e.name.clone().unwrap_or_else(|| format!("obstacle {}", i + 1)),
        shape,
        pose: Pose::from_parts(Translation3::new(e.xyz[0], e.xyz[1], e.xyz[2]), euler_zyx(a, b, c)),
        margin: e.margin,
    })
}

/// The smallest gap (m) between the robot placed in `scratch` and the obstacles of
/// `scene`, each obstacle's margin subtracted (≤ 0: in contact), with the (link,
/// obstacle) pair; `(∞, None)` for an empty scene. A link whose bounding sphere is
/// no nearer than the best so far is skipped.
pub fn scene_clearance(
    geometry: &super::RobotGeometry,
    scratch: &super::Scratch,
    scene: &Scene,
) -> (Real, Option<(usize, usize)>) {
    let mut best = (Real::INFINITY, None);
    for (oi, o) in scene.obstacles.iter().enumerate() {
        let (oc, or) = o.shape.bounding_sphere();
        let centre = o.pose * nalgebra::Point3::from(oc);
        for (li, link) in geometry.links().iter().enumerate() {
            let (lc, lr) = scratch.sphere(li);
            let bound = match o.shape {
                Shape::HalfSpace => {
                    let n = o.pose.rotation.matrix().column(2).into_owned();
                    n.dot(&(lc - o.pose.translation.vector)) - lr
                }
                _ => (lc - centre.coords).norm() - lr - or,
            } - o.margin;
            if bound >= best.0 {
                continue;
            }
            for (bi, body) in link.bodies().iter().enumerate() {
                let pose = scratch.body_pose(geometry, li, bi);
                let stop = best.0 + o.margin;
                let gap = super::distance::gap_until(&body.shape, pose, &o.shape, &o.pose, stop) - o.margin;
                if gap < best.0 {
                    best = (gap, Some((li, oi)));
                }
            }
        }
    }
    best
}
