//! Analytic IK of the axis task (tool position `p`, tool z axis along a unit
//! direction `d`, roll about it free) for 5-joint chains, by a virtual roll joint.
//!
//! Let `M5(q) = (R5(q), p5(q))` be the `world_from_tool` of a 5-joint model and
//! append a revolute joint `ψ` about the tool z axis through the tool point (the
//! tool frame is its joint frame; the new tool is that frame): the 6R chain has
//! `M6(q, ψ) = (R5(q) Rz(ψ), p5(q))`.
//!
//! **Claim.** `q` solves the axis task at `(p, d)` iff, for any one rotation `R`
//! with `R e_z = d`, there is a `ψ` with `M6(q, ψ) = (R, p)`.
//! - If `M6(q, ψ) = (R, p)`, then `p5(q) = p` and `R5(q) e_z = R5(q) Rz(ψ) e_z = R e_z = d`.
//! - If `p5(q) = p` and `R5(q) e_z = d`, then `R5(q)ᵀ R` fixes `e_z`, so it is a
//!   rotation about z, `Rz(ψ)` for some `ψ`, and `M6(q, ψ) = (R, p)`.
//!
//! So the 6R pose IK at `(R, p)` for one roll, with `ψ` dropped, gives every axis
//! solution: the 6R solutions are exactly the axis solutions, each once, with
//! `ψ` unlimited (a full turn). This is the case of a robot whose last joint,
//! locked, only rolls the tool about its z axis (axis along tool z, through the
//! tool point, as on the UR5 and ABB IRB 120 with joint 6 locked): the virtual
//! joint is that joint again, and the 6R chain decomposes as the healthy arm does.
//! The map builder uses it wherever the 6R chain has a closed form.
//!
//! Near the reach boundary a least-squares candidate is checked by FK of the
//! 5-joint motion against the axis task's own error (position, angle between the
//! tool z axes). The pruning bounds of the decompositions stay valid: a
//! candidate that meets the axis tolerances, rolled by the best `ψ`, meets the
//! pose tolerances with the same angles on the other joints; only when the chain
//! is read from the tool (the roll is then its first joint) do the bounds that
//! hold per branch not apply, and they are switched off.

use super::{AnalyticIk, LIMIT_SLACK, SolutionSet};
use crate::math::{Pose, Real, Rotation3, Translation3, Vector3};
use crate::model::{Joint, JointKind, JointLimits, Model};
use nalgebra::Unit;
use std::f64::consts::PI;

/// Name of the virtual roll joint.
pub const ROLL_JOINT: &str = "tool roll";

/// The 6R chain of a 5-joint model with the virtual roll joint appended.
#[derive(Debug, Clone)]
pub struct AxisChain {
    six: Model,
}

impl AxisChain {
    /// The chain of `model` (5 revolute joints), or `None` when the model has
    /// another joint count or kind, or the 6R chain has no analytic decomposition.
    pub fn new(model: &Model) -> Option<AxisChain> {
        if model.dof() != 5 || model.joints().iter().any(|j| j.kind != JointKind::Revolute) {
            return None;
        }
        let mut joints = model.joints().to_vec();
        let source_index = joints.last().map_or(0, |j| j.source_index + 1);
        joints.push(Joint {
            name: ROLL_JOINT.into(),
            kind: JointKind::Revolute,
            origin: *model.tool(),
            axis: Unit::new_unchecked(Vector3::z()),
            offset: 0.0,
            limits: JointLimits { lower: -PI, upper: PI },
            source_index,
            max_velocity: None,
            max_acceleration: None,
        });
        let six = model.derived(joints, Pose::identity(), Vec::new(), model.locks().to_vec());
        let chain = AxisChain { six };
        chain.solver(super::DEFAULT_POSITION_TOLERANCE, super::DEFAULT_ORIENTATION_TOLERANCE)?;
        Some(chain)
    }

    /// The 6R model (the 5 joints, then the roll).
    pub fn model(&self) -> &Model {
        &self.six
    }

    /// The analytic solver of the axis task with tolerances (m, rad) on the
    /// position and the angle between the tool z axes; `None` for invalid
    /// tolerances. Its targets are poses whose rotation has z = `d` (any roll).
    pub fn solver(&self, position_tolerance: Real, orientation_tolerance: Real) -> Option<AxisIk<'_>> {
        let mut ik = AnalyticIk::with_tolerances(&self.six, position_tolerance, orientation_tolerance)?;
        ik.axis_task = true;
        Some(AxisIk { ik })
    }
}

/// Analytic IK of the axis task on an [`AxisChain`].
#[derive(Debug, Clone)]
pub struct AxisIk<'c> {
    ik: AnalyticIk<'c>,
}

impl<'c> AxisIk<'c> {
    /// The pose solver on the 6R chain (targets: any rotation with z = `d`).
    pub fn pose_solver(&self) -> &AnalyticIk<'c> {
        &self.ik
    }

    /// The pose the 6R chain must reach: `p`, and a rotation taking `e_z` to `d`.
    pub fn target(position: &Vector3<Real>, direction: &Vector3<Real>) -> Pose {
        let rotation = Rotation3::rotation_between(&Vector3::z(), direction)
            .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), PI));
        Pose::from_parts(Translation3::from(*position), rotation)
    }

    /// Whether the tool can be at `position` with z along `direction` (unit)
    /// within the joint limits.
    pub fn reachable(&self, position: &Vector3<Real>, direction: &Vector3<Real>) -> bool {
        self.ik.reachable(&AxisIk::target(position, direction))
    }

    /// Every solution (5 joint values, rad, model order) within the limits,
    /// written into `out` (cleared first); `set` is scratch space.
    pub fn solve_all(
        &self,
        position: &Vector3<Real>,
        direction: &Vector3<Real>,
        set: &mut SolutionSet,
        out: &mut Vec<[Real; 5]>,
    ) {
        out.clear();
        self.ik.solve_all(&AxisIk::target(position, direction), set);
        // The roll spans one turn: a value at its lower end also appears a turn
        // up (clamped to π); that copy is the same 5-joint solution.
        let copy = PI - LIMIT_SLACK;
        out.extend(
            set.solutions()
                .iter()
                .filter(|s| s[5] < copy)
                .map(|s| [s[0], s[1], s[2], s[3], s[4]]),
        );
    }
}
