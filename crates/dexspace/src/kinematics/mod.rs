//! Forward kinematics (paper Eq. 1) and the geometric Jacobian.
//!
//! Algorithms are free functions over an immutable [`Model`] and a per-thread
//! [`Data`] scratch; after [`Data::new`] no call allocates.

use crate::math::{Pose, Real, Rotation3, Translation3, Vector3, rodrigues};
use crate::model::{JointKind, Model};
use nalgebra::{Dyn, OMatrix, U6};

pub mod effective;
pub mod measures;
mod plan;
pub mod poe;
pub mod sincos;

pub use plan::{FkPlan, SNAP};

/// A 6×n geometric Jacobian: rows 0–2 linear velocity of the tool point (m/s per
/// unit joint speed), rows 3–5 angular velocity (rad/s), both in the world frame.
pub type Jacobian = OMatrix<Real, U6, Dyn>;

/// Per-thread scratch for kinematics: joint frames, the tool pose and the Jacobian
/// of the last evaluation.
#[derive(Debug, Clone)]
pub struct Data {
    /// `world_from_joint_i` after joint `i`'s motion (its axis is the joint axis).
    pub joint_frames: Vec<Pose>,
    /// `world_from_tool` of the last evaluation.
    pub tool: Pose,
    /// Geometric Jacobian of the last [`forward_kinematics_with_jacobian`] call.
    pub jacobian: Jacobian,
}

impl Data {
    /// Scratch sized for `model`.
    pub fn new(model: &Model) -> Data {
        Data {
            joint_frames: vec![Pose::identity(); model.dof()],
            tool: Pose::identity(),
            jacobian: Jacobian::zeros(model.dof()),
        }
    }
}

/// `frame · R(axis, θ)` in place, from `sin θ` and `cos θ` (a revolute joint's
/// motion; `axis` unit, in the joint's frame).
#[inline(always)]
pub(crate) fn turn_frame(frame: &mut Pose, axis: &Vector3<Real>, s: Real, c: Real) {
    // Fast path for DH joints (axis = +z): R·Rz(v) mixes the first two columns.
    if axis.x == 0.0 && axis.y == 0.0 && axis.z == 1.0 {
        let m = frame.rotation.matrix();
        let c0 = m.column(0).into_owned();
        let c1 = m.column(1).into_owned();
        let n0 = c0 * c + c1 * s;
        let n1 = c1 * c - c0 * s;
        let mut r = *m;
        r.set_column(0, &n0);
        r.set_column(1, &n1);
        frame.rotation = Rotation3::from_matrix_unchecked(r);
    } else {
        let rot = Rotation3::from_matrix_unchecked(rodrigues(axis, s, c));
        frame.rotation *= rot;
    }
}

/// `joint_before_motion_from_after` for a joint value, built without allocation.
#[inline(always)]
fn apply_motion(frame: &mut Pose, kind: JointKind, axis: &Vector3<Real>, v: Real) {
    match kind {
        JointKind::Revolute => {
            let (s, c) = sincos::sin_cos(v);
            turn_frame(frame, axis, s, c);
        }
        JointKind::Prismatic => {
            let t = frame.rotation * (axis * v);
            frame.translation.vector += t;
        }
    }
}

/// `world_from_tool` at `q` (rad / m), without storing joint frames.
///
/// # Panics
/// If `q.len() != model.dof()` (a programming error; validate user input first).
#[inline]
pub fn tool_pose(model: &Model, q: &[Real]) -> Pose {
    assert_eq!(q.len(), model.dof(), "joint vector length");
    let mut frame = *model.base();
    for (joint, &qi) in model.joints().iter().zip(q) {
        joint_step(&mut frame, joint, qi);
    }
    frame * model.tool()
}

/// Moves `frame` (`world_from_joint_before`) through `joint` at value `q`: its
/// origin, then its motion. Every FK here goes through it, so a chain placed one
/// joint at a time (the collision checker's lazy placement) has the same bits.
#[inline(always)]
pub(crate) fn joint_step(frame: &mut Pose, joint: &crate::model::Joint, q: Real) {
    *frame *= joint.origin;
    apply_motion(frame, joint.kind, &joint.axis, q + joint.offset);
}

/// Forward kinematics at `q`: fills `data.joint_frames` and `data.tool` and returns
/// `world_from_tool`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[Real]) -> Pose {
    assert_eq!(q.len(), model.dof(), "joint vector length");
    let mut frame = *model.base();
    for ((joint, &qi), slot) in model.joints().iter().zip(q).zip(data.joint_frames.iter_mut()) {
        joint_step(&mut frame, joint, qi);
        *slot = frame;
    }
    data.tool = frame * model.tool();
    data.tool
}

/// Forward kinematics and the geometric Jacobian at `q` (see [`Jacobian`] for the
/// layout). Returns `world_from_tool`.
pub fn forward_kinematics_with_jacobian(model: &Model, data: &mut Data, q: &[Real]) -> Pose {
    let tool = forward_kinematics(model, data, q);
    jacobian_from_frames(model, data);
    tool
}

/// Fills `data.jacobian` from the joint frames and tool pose left in `data` by the
/// last [`forward_kinematics`] call.
pub fn jacobian_from_frames(model: &Model, data: &mut Data) {
    let p_tool = data.tool.translation.vector;
    let columns = data.jacobian.as_mut_slice().chunks_exact_mut(6);
    for ((joint, frame), col) in model.joints().iter().zip(&data.joint_frames).zip(columns) {
        // A DH axis (+z) is the frame's third column: skip the product.
        let axis_world = if joint.axis.into_inner() == Vector3::z() {
            frame.rotation.matrix().column(2).into_owned()
        } else {
            frame.rotation * joint.axis.into_inner()
        };
        let a = axis_world;
        let values = match joint.kind {
            JointKind::Revolute => {
                let lin = a.cross(&(p_tool - frame.translation.vector));
                [lin.x, lin.y, lin.z, a.x, a.y, a.z]
            }
            JointKind::Prismatic => [a.x, a.y, a.z, 0.0, 0.0, 0.0],
        };
        col.copy_from_slice(&values);
    }
}

/// A slow, independent FK used by tests: composes each joint's 4×4 homogeneous
/// matrix from [`crate::model::Joint::motion`].
pub fn tool_pose_reference(model: &Model, q: &[Real]) -> Pose {
    let mut m = model.base().to_homogeneous();
    for (j, &qi) in model.joints().iter().zip(q) {
        m = m * j.origin.to_homogeneous() * j.motion(qi).to_homogeneous();
    }
    m *= model.tool().to_homogeneous();
    let r = Rotation3::from_matrix_unchecked(m.fixed_view::<3, 3>(0, 0).into_owned());
    Pose::from_parts(Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]), r)
}
