//! The collision part of the page: the robot's link shapes on their frames, posed at
//! every trajectory sample (or the arm's default configuration), and the scene's
//! obstacles with their margins (docs/collision.md). World frame, metres.

use super::{ArmTrajectory, ViewError, encode, hull};
use crate::collision::{RobotGeometry, Scene, Scratch, Shape};
use crate::math::{Pose, Real, euler_zyx_from_rotation};
use crate::model::Model;
use serde::Serialize;

/// Collision geometry and obstacles to draw.
#[derive(Debug, Clone)]
pub struct CollisionView {
    /// The robot's link shapes (built on the robot as loaded), if its file has any.
    pub geometry: Option<RobotGeometry>,
    /// The arm posed at its default configuration (free joints at 0 clamped into
    /// their limits, locked joints at their lock values) when there is no trajectory:
    /// the map's arm, a locked model of the geometry's robot (`None`: that robot).
    pub arm: Option<Model>,
    /// The obstacles (world frame).
    pub scene: Scene,
}

#[derive(Serialize)]
pub(super) struct CollisionPayload {
    links: Vec<LinkPayload>,
    /// Frames per pose (the robot's dof + 2: base, joints, tool).
    frames: usize,
    /// `trajectory`: one pose per trajectory sample; `default`: one pose, the default configuration.
    posed_at: &'static str,
    /// Poses: `count` × `frames` × (x, y, z, qx, qy, qz, qw), world frame (m), float32.
    poses: String,
    count: usize,
    obstacles: Vec<ObstaclePayload>,
}

#[derive(Serialize)]
struct LinkPayload {
    name: String,
    frame: usize,
    bodies: Vec<ShapePayload>,
}

#[derive(Serialize)]
struct ObstaclePayload {
    name: String,
    #[serde(flatten)]
    shape: ShapePayload,
    /// Z-Y-X Euler angles of the pose (deg), for people reading the data.
    zyx: [Real; 3],
    margin: Real,
}

/// A shape and its pose in its parent frame (a link frame, or the world).
#[derive(Serialize)]
struct ShapePayload {
    kind: &'static str,
    xyz: [Real; 3],
    /// The rotation as a unit quaternion `x, y, z, w`.
    quaternion: [Real; 4],
    #[serde(skip_serializing_if = "Option::is_none")]
    radius: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    length: Option<Real>,
    /// A box's full sizes (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    size: Option<[Real; 3]>,
    /// A convex hull's vertices (float32 x, y, z) and triangles (uint32 indices).
    #[serde(skip_serializing_if = "Option::is_none")]
    vertices: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    triangles: Option<String>,
}

fn shape_payload(shape: &Shape, pose: &Pose) -> ShapePayload {
    let t = pose.translation.vector;
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&pose.rotation);
    let mut out = ShapePayload {
        kind: shape.kind(),
        xyz: [t.x, t.y, t.z],
        quaternion: [q.i, q.j, q.k, q.w],
        radius: None,
        length: None,
        size: None,
        vertices: None,
        triangles: None,
    };
    match shape {
        Shape::Sphere { radius } => out.radius = Some(*radius),
        Shape::Capsule { radius, half_length } | Shape::Cylinder { radius, half_length } => {
            out.radius = Some(*radius);
            out.length = Some(2.0 * half_length);
        }
        Shape::Cuboid { half } => out.size = Some([2.0 * half.x, 2.0 * half.y, 2.0 * half.z]),
        Shape::Convex { points } => {
            let (v, t) = hull::hull_triangles(points);
            out.vertices = Some(encode::base64_f32(v.iter().flat_map(|p| [p.x, p.y, p.z])));
            let bytes: Vec<u8> = t.iter().flatten().flat_map(|i| i.to_le_bytes()).collect();
            out.triangles = Some(encode::base64(&bytes));
        }
        Shape::HalfSpace => {}
    }
    out
}

/// The world frames of `geometry`'s robot at each configuration of `qs` (full joint
/// vectors of the robot as loaded), flat.
fn frames_at<'q>(geometry: &RobotGeometry, qs: impl Iterator<Item = &'q [Real]>) -> Vec<Real> {
    let mut scratch = Scratch::new(geometry);
    let mut out = Vec::new();
    for q in qs {
        scratch.place(geometry, geometry.model(), q);
        for f in scratch.frames() {
            let (t, r) = (
                f.translation.vector,
                nalgebra::UnitQuaternion::from_rotation_matrix(&f.rotation),
            );
            out.extend([t.x, t.y, t.z, r.i, r.j, r.k, r.w]);
        }
    }
    out
}

pub(super) fn collision_payload(
    view: &CollisionView,
    trajectory: Option<&ArmTrajectory>,
) -> Result<CollisionPayload, ViewError> {
    let obstacles = view
        .scene
        .obstacles()
        .iter()
        .map(|o| {
            let (a, b, c) = euler_zyx_from_rotation(&o.pose.rotation);
            ObstaclePayload {
                name: o.name.clone(),
                shape: shape_payload(&o.shape, &o.pose),
                zyx: [a.to_degrees(), b.to_degrees(), c.to_degrees()],
                margin: o.margin,
            }
        })
        .collect();
    let Some(geometry) = &view.geometry else {
        return Ok(CollisionPayload {
            links: Vec::new(),
            frames: 0,
            posed_at: "default",
            poses: String::new(),
            count: 0,
            obstacles,
        });
    };
    let robot = geometry.model();
    let (posed_at, flat, count) = match trajectory {
        Some(t) => {
            if t.joint_labels.len() != robot.dof() {
                return Err(ViewError::Trajectory(format!(
                    "`{}`: {} joints, but the collision geometry's robot `{}` has {}",
                    t.name,
                    t.joint_labels.len(),
                    robot.name(),
                    robot.dof()
                )));
            }
            let qs = t.samples.iter().map(|s| s.q.as_slice());
            ("trajectory", frames_at(geometry, qs), t.samples.len())
        }
        None => {
            let arm = view.arm.as_ref().unwrap_or(robot);
            if arm.source_dof() != robot.dof() {
                return Err(ViewError::Trajectory(format!(
                    "arm `{}` is not the collision geometry's robot `{}`",
                    arm.name(),
                    robot.name()
                )));
            }
            let free: Vec<Real> = arm.joints().iter().map(|j| j.limits.clamp(0.0)).collect();
            let full = crate::fault::expand_configuration(arm, &free);
            ("default", frames_at(geometry, std::iter::once(full.as_slice())), 1)
        }
    };
    let links = geometry
        .links()
        .iter()
        .map(|l| LinkPayload {
            name: l.name().to_string(),
            frame: l.frame(),
            bodies: l.bodies().iter().map(|b| shape_payload(&b.shape, &b.pose)).collect(),
        })
        .collect();
    Ok(CollisionPayload {
        links,
        frames: robot.dof() + 2,
        posed_at,
        poses: encode::base64_f32(flat),
        count,
        obstacles,
    })
}
