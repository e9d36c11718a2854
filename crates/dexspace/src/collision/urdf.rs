//! Collision geometry of a URDF file: every `<collision>` element (box, cylinder,
//! sphere, capsule, mesh with its `scale`) of the links in the loaded chain's
//! subtree, each link fixed to the model frame it moves with.
//!
//! A link below a joint of the chain moves with that joint's frame (URDF's child
//! link frame); a link below a fixed joint, or below a movable joint that is not
//! part of the chain (a gripper's fingers), is fixed to its parent at that joint's
//! zero position. Links above the chain's base link are not read. A mesh becomes
//! the convex hull of its vertices (exact hull: it holds the mesh).

use super::CollisionError;
use super::mesh::load_mesh_points;
use super::resolve::PackageResolver;
use super::robot::{Body, LinkSpec, RobotGeometry};
use super::shape::Shape;
use crate::math::{Pose, Translation3, Vector3, rpy};
use crate::model::{Model, ModelSource};
use std::collections::{HashMap, VecDeque};
use std::path::Path;

fn urdf_error(path: &str, message: String) -> CollisionError {
    CollisionError::Urdf {
        path: path.to_string(),
        message,
    }
}

fn pose_of(p: &urdf_rs::Pose) -> Option<Pose> {
    let (x, r) = (p.xyz.0, p.rpy.0);
    x.iter()
        .chain(&r)
        .all(|v| v.is_finite())
        .then(|| Pose::from_parts(Translation3::new(x[0], x[1], x[2]), rpy(r[0], r[1], r[2])))
}

/// The shape of one `<geometry>`; `at` names the element in errors.
fn shape_of(
    g: &urdf_rs::Geometry,
    path: &str,
    at: &str,
    resolver: &PackageResolver,
    folder: &Path,
) -> Result<Shape, CollisionError> {
    let checked = |r: Result<Shape, super::ShapeError>| r.map_err(|e| urdf_error(path, format!("{at}: {e}")));
    match g {
        urdf_rs::Geometry::Box { size } => checked(Shape::cuboid(Vector3::new(size.0[0], size.0[1], size.0[2]))),
        urdf_rs::Geometry::Cylinder { radius, length } => checked(Shape::cylinder(*radius, *length)),
        urdf_rs::Geometry::Capsule { radius, length } => checked(Shape::capsule(*radius, *length)),
        urdf_rs::Geometry::Sphere { radius } => checked(Shape::sphere(*radius)),
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.map_or([1.0; 3], |s| s.0);
            if let Some(s) = scale
                .iter()
                .find(|s| !s.is_finite() || **s <= 0.0 || **s > super::shape::MAX_SIZE)
            {
                return Err(urdf_error(
                    path,
                    format!("{at}: mesh scale {s} must be positive and finite"),
                ));
            }
            let file = resolver
                .resolve(filename, folder)
                .map_err(|m| urdf_error(path, format!("{at}: {m}")))?;
            // The mesh's own error names its file; the URDF element says where it is used.
            let points = load_mesh_points(&file, scale).map_err(|e| urdf_error(path, format!("{at}: {e}")))?;
            Shape::convex(&points).map_err(|e| CollisionError::Mesh {
                path: file.display().to_string(),
                message: e.to_string(),
            })
        }
    }
}

/// The collision geometry of the URDF `text` at `path` for `model` (loaded from
/// it, unlocked); `None` when no link of the chain's subtree has a `<collision>`.
pub fn urdf_geometry(
    text: &str,
    path: &Path,
    model: &Model,
    resolver: &PackageResolver,
) -> Result<Option<RobotGeometry>, CollisionError> {
    let shown = path.display().to_string();
    let ModelSource::Urdf { base_link, .. } = model.source() else {
        return Err(urdf_error(&shown, "the model was not loaded from a URDF file".into()));
    };
    let robot = urdf_rs::read_from_string(text).map_err(|e| urdf_error(&shown, format!("malformed URDF: {e}")))?;
    let folder = path.parent().unwrap_or(Path::new("."));
    let link_index: HashMap<&str, usize> = robot
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    let chain_frame: HashMap<&str, usize> = model
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| (j.name.as_str(), i + 1))
        .collect();
    let Some(&base) = link_index.get(base_link.as_str()) else {
        return Err(urdf_error(
            &shown,
            format!("base link `{base_link}` is not in the file"),
        ));
    };
    // Breadth first from the base, so a parent comes before its children.
    let mut specs: Vec<LinkSpec> = Vec::new();
    let mut offsets: Vec<Pose> = Vec::new();
    let mut queue = VecDeque::from([(base, None::<usize>, 0usize, Pose::identity())]);
    let mut seen = vec![false; robot.links.len()];
    while let Some((li, parent, frame, offset)) = queue.pop_front() {
        if std::mem::replace(&mut seen[li], true) {
            continue;
        }
        let link = &robot.links[li];
        let me = specs.len();
        let mut bodies = Vec::new();
        for (ci, c) in link.collision.iter().enumerate() {
            let at = format!("link `{}` collision {}", crate::text::terminal_safe(&link.name), ci + 1);
            let origin = pose_of(&c.origin).ok_or_else(|| urdf_error(&shown, format!("{at}: origin is not finite")))?;
            let shape = shape_of(&c.geometry, &shown, &at, resolver, folder)?;
            bodies.push(Body {
                shape,
                pose: offset * origin,
            });
        }
        specs.push(LinkSpec {
            name: link.name.clone(),
            frame,
            bodies,
            parent,
        });
        offsets.push(offset);
        for j in robot.joints.iter().filter(|j| j.parent.link == link.name) {
            let Some(&child) = link_index.get(j.child.link.as_str()) else {
                continue;
            };
            let below = match chain_frame.get(j.name.as_str()) {
                Some(&f) => (child, Some(me), f, Pose::identity()),
                None => {
                    let origin = pose_of(&j.origin)
                        .ok_or_else(|| urdf_error(&shown, format!("joint `{}`: origin is not finite", j.name)))?;
                    (child, Some(me), frame, offset * origin)
                }
            };
            queue.push_back(below);
        }
    }
    if specs.iter().all(|s| s.bodies.is_empty()) {
        return Ok(None);
    }
    RobotGeometry::new(model, specs)
        .map(Some)
        .map_err(|e| urdf_error(&shown, e.to_string()))
}
