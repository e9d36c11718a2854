//! Failure diagnosis: why the arm cannot go on at a sample — no IK solution at all,
//! only by reconfiguring (a joint jump), or only beyond a joint limit (found with a
//! copy of the model whose limits are lifted).

use super::TrajectoryError;
use super::job::{Job, Step, Tracer, largest_jump, unwrap_towards};
use crate::ik::IkSolution;
use crate::math::{Real, Rotation3, Vector3, pose};
use crate::model::{JointKind, JointLimits, Model, ModelSpec, fmt_joint_value};
use std::f64::consts::PI;
use std::fmt;

/// The relaxed model widens a prismatic joint's range by this many times its length
/// (at least 1 m) on each side.
const PRISMATIC_RELAX_FACTOR: Real = 10.0;

/// Why the arm cannot go on along the path. Joints are numbered as in the robot as
/// first loaded (1-based, locked joints keep their numbers).
#[derive(Debug, Clone, PartialEq)]
pub enum FailureReason {
    /// [`super::AttitudePolicy::Best`]: no candidate attitude at this waypoint.
    NoAttitude {
        /// The waypoint (from 0).
        waypoint: usize,
    },
    /// No IK solution at this pose: not from the previous configuration, its
    /// neighbourhood, nor `restarts` random starts.
    Unreachable {
        /// Random searches made at the pose.
        restarts: usize,
        /// Smallest position error found (m).
        position_error: Real,
        /// Orientation error at that configuration (rad).
        orientation_error: Real,
    },
    /// The pose is reachable, but only by a configuration far from the previous one:
    /// the arm would have to reconfigure (or it is at a singularity).
    JointJump {
        /// Joint number (1-based, robot numbering).
        joint: usize,
        /// Joint name.
        name: String,
        /// Joint kind (for units).
        kind: JointKind,
        /// Change of that joint from the previous sample (rad or m), the smallest found.
        jump: Real,
        /// The threshold it exceeds (rad or m).
        threshold: Real,
    },
    /// Continuing needs a joint beyond its limits.
    JointLimit {
        /// Joint number (1-based, robot numbering).
        joint: usize,
        /// Joint name.
        name: String,
        /// Joint kind (for units).
        kind: JointKind,
        /// The value the continuous solution needs (rad or m).
        value: Real,
        /// The joint's lower limit.
        lower: Real,
        /// The joint's upper limit.
        upper: Real,
    },
    /// Every continuous IK solution here collides (`--collision`), or the motion to it
    /// from the previous sample does (the swept check), or cannot be proven free.
    Collision {
        /// The pair, in words: `link `tool` and obstacle `box``, `links `a` and `b``.
        contact: String,
        /// The contact is on the motion from the previous sample, not at this sample.
        between: bool,
        /// No contact was found, but the swept bound exceeds the clearance down to the
        /// minimum step ([`crate::collision::MIN_SWEEP_STEP`]).
        unproven: bool,
    },
}

impl fmt::Display for FailureReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FailureReason::NoAttitude { waypoint } => {
                write!(
                    f,
                    "no candidate attitude at waypoint {waypoint} (none is known to be reachable there)"
                )
            }
            FailureReason::Unreachable {
                restarts,
                position_error,
                orientation_error,
            } => write!(
                f,
                "inverse kinematics finds no solution at this pose, nor from {restarts} random starts \
                 (best position error {position_error:.3e} m, orientation error {orientation_error:.3e} rad)"
            ),
            FailureReason::JointJump {
                joint,
                name,
                kind,
                jump,
                threshold,
            } => write!(
                f,
                "the pose is reachable only by moving joint {joint} (`{name}`) by {} in one sample, more than \
                 the limit of {}: the arm would have to reconfigure",
                fmt_joint_value(*kind, *jump),
                fmt_joint_value(*kind, *threshold)
            ),
            FailureReason::JointLimit {
                joint,
                name,
                kind,
                value,
                lower,
                upper,
            } => write!(
                f,
                "joint {joint} (`{name}`) would have to reach {}, outside its limits [{}, {}]",
                fmt_joint_value(*kind, *value),
                fmt_joint_value(*kind, *lower),
                fmt_joint_value(*kind, *upper)
            ),
            FailureReason::Collision {
                contact,
                between: false,
                ..
            } => write!(f, "every continuous IK solution here is in collision ({contact})"),
            FailureReason::Collision {
                contact,
                unproven: false,
                ..
            } => write!(
                f,
                "the motion from the previous sample to every continuous IK solution here collides ({contact})"
            ),
            FailureReason::Collision { contact, .. } => write!(
                f,
                "the motion from the previous sample cannot be proven collision-free: the swept bound exceeds \
                 the clearance ({contact}) down to the minimum step"
            ),
        }
    }
}

impl super::collide::Blocked {
    /// The failure this refusal is when no candidate is left.
    pub(super) fn reason(self) -> FailureReason {
        FailureReason::Collision {
            contact: self.contact,
            between: self.between,
            unproven: self.unproven,
        }
    }
}

/// A failure found while tracing, before its final classification.
#[derive(Debug, Clone)]
pub(super) enum Pending {
    Final(FailureReason),
    /// No solution near the previous configuration; random restarts decide the reason.
    NoSolution {
        position_error: Real,
        orientation_error: Real,
    },
}

/// Where a trace stopped and what was known then.
#[derive(Debug, Clone)]
pub(super) struct Failure {
    pub(super) s: Real,
    pub(super) segment: usize,
    pub(super) point: Vector3<Real>,
    pub(super) attitude: Option<Rotation3<Real>>,
    pub(super) reason: Pending,
    /// The last accepted configuration (for the jump of a solution found elsewhere).
    pub(super) previous: Option<Vec<Real>>,
}

/// The model with limits lifted (revolute: the full turn around the middle; prismatic:
/// widened [`PRISMATIC_RELAX_FACTOR`]-fold), to tell "blocked by a limit" from "no continuation".
pub(super) fn relaxed_model(model: &Model) -> Option<Model> {
    let joints = model
        .joints()
        .iter()
        .map(|j| {
            let mut j = j.clone();
            let JointLimits { lower, upper } = j.limits;
            let mid = 0.5 * (lower + upper);
            j.limits = match j.kind {
                JointKind::Revolute => JointLimits {
                    lower: lower.min(mid - PI),
                    upper: upper.max(mid + PI),
                },
                JointKind::Prismatic => {
                    let margin = PRISMATIC_RELAX_FACTOR * (upper - lower).max(1.0);
                    JointLimits {
                        lower: lower - margin,
                        upper: upper + margin,
                    }
                }
            };
            j
        })
        .collect();
    let spec = ModelSpec {
        name: model.name().to_string(),
        source: model.source().clone(),
        base: *model.base(),
        joints,
        tool: *model.tool(),
        configurations: Vec::new(),
    };
    Model::new(spec, model.name()).ok()
}

impl Job<'_> {
    /// With the limits lifted, does the step continue within the jump threshold but
    /// outside a limit? Then that limit is what stops the arm.
    pub(super) fn limit_blocks(
        &self,
        tracer: &mut Tracer,
        step: Step,
    ) -> Result<Option<FailureReason>, TrajectoryError> {
        let Step {
            target,
            previous,
            before,
        } = step;
        let Some(relaxed) = tracer.relaxed.as_mut() else {
            return Ok(None);
        };
        let relaxed_model = relaxed.model();
        let extrapolated: Option<Vec<Real>> =
            before.map(|b| previous.iter().zip(b).map(|(p, b)| 2.0 * p - b).collect());
        let seeds: Vec<&[Real]> = std::iter::once(previous).chain(extrapolated.as_deref()).collect();
        for seed in seeds {
            let mut solution: IkSolution = relaxed.solve(target, &[seed], &self.ik, &mut tracer.rng)?;
            if !solution.converged {
                continue;
            }
            unwrap_towards(relaxed_model, &mut solution.q, previous, false);
            if largest_jump(&solution.q, previous).1 > self.options.max_joint_jump {
                continue;
            }
            // The joint farthest outside its limits.
            let outside = self
                .model
                .joints()
                .iter()
                .zip(&solution.q)
                .map(|(j, &v)| (j, v, (j.limits.lower - v).max(v - j.limits.upper)))
                .filter(|(_, _, excess)| *excess > 0.0)
                .max_by(|a, b| a.2.total_cmp(&b.2));
            if let Some((j, value, _)) = outside {
                return Ok(Some(FailureReason::JointLimit {
                    joint: j.source_index + 1,
                    name: j.name.clone(),
                    kind: j.kind,
                    value,
                    lower: j.limits.lower,
                    upper: j.limits.upper,
                }));
            }
        }
        Ok(None)
    }

    /// Joint `joint` (index into the model's joints) would move by `jump`.
    pub(super) fn jump_reason(&self, joint: usize, jump: Real) -> FailureReason {
        let j = &self.model.joints()[joint];
        FailureReason::JointJump {
            joint: j.source_index + 1,
            name: j.name.clone(),
            kind: j.kind,
            jump,
            threshold: self.options.max_joint_jump,
        }
    }

    /// Final reason of the reported failure: a pose with no solution near the previous
    /// configuration is tried from random starts.
    pub(super) fn classify(&self, tracer: &mut Tracer, failure: &Failure) -> Result<FailureReason, TrajectoryError> {
        let (position_error, orientation_error) = match &failure.reason {
            Pending::Final(reason) => return Ok(reason.clone()),
            Pending::NoSolution {
                position_error,
                orientation_error,
            } => (*position_error, *orientation_error),
        };
        // Every pose failure has an attitude and a configuration to measure jumps from
        // (the last accepted sample or the given start configuration).
        let (Some(attitude), Some(previous)) = (failure.attitude, failure.previous.as_deref()) else {
            return Ok(FailureReason::Unreachable {
                restarts: 0,
                position_error,
                orientation_error,
            });
        };
        let target = pose(failure.point, attitude);
        let mut best_error = (position_error, orientation_error);
        let mut nearest: Option<(usize, Real)> = None;
        for _ in 0..self.options.start_restarts {
            let Some((_, (joint, jump))) = self.solve_near(tracer, &target, false, previous, &mut best_error)? else {
                continue;
            };
            if nearest.is_none_or(|(_, j)| jump < j) {
                nearest = Some((joint, jump));
            }
        }
        Ok(match nearest {
            Some((joint, jump)) => self.jump_reason(joint, jump),
            None => FailureReason::Unreachable {
                restarts: self.options.start_restarts,
                position_error: best_error.0,
                orientation_error: best_error.1,
            },
        })
    }
}
