//! The arm along a trajectory, as the viewer draws it: per sample, the origins of the
//! robot's joint frames (world frame, m), computed by forward kinematics.

use super::ViewError;
use crate::fault::expand_configuration;
use crate::kinematics::{self, Data};
use crate::math::Real;
use crate::model::{LockedJoint, Model};

/// The locked arm and the full robot must put the tool at the same point (m): they
/// are the same chain, so only rounding separates them.
const SAME_TOOL_POINT: Real = 1e-9;

/// One drawn sample of a trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSample {
    /// Arc length along the path (m).
    pub s: Real,
    /// The robot's full joint vector (source numbering; rad for revolute joints, m
    /// for prismatic ones), locked joints at their lock values.
    pub q: Vec<Real>,
    /// World-frame points (m): the base origin, the origin of each joint frame after
    /// its motion (joint 1 first), then the tool point. Consecutive points are the
    /// links drawn as segments.
    pub points: Vec<[Real; 3]>,
}

/// A trajectory of the locked arm, ready to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmTrajectory {
    /// A label, e.g. the file name.
    pub name: String,
    /// Joint labels of the full robot, `q1`, `q2`, … (source numbering).
    pub joint_labels: Vec<String>,
    /// Whether each joint of the full robot is revolute (its values are shown in degrees).
    pub revolute: Vec<bool>,
    /// 0-based source indices of the locked joints.
    pub locked: Vec<usize>,
    /// The samples in order.
    pub samples: Vec<ArmSample>,
}

impl ArmTrajectory {
    /// Builds the drawing of a trajectory of `arm` (a locked model, or a healthy one)
    /// from `(s, q)` samples, `q` holding one value per free joint of `arm` (rad / m).
    ///
    /// `robot` is the robot as loaded, without locks, from which `arm` was made: the
    /// frames are computed on it, so locked joints are drawn too. Each sample is checked:
    /// the tool point of `robot` at the expanded configuration must equal the one of `arm`.
    pub fn new(
        robot: &Model,
        arm: &Model,
        name: &str,
        samples: impl IntoIterator<Item = (Real, Vec<Real>)>,
    ) -> Result<ArmTrajectory, ViewError> {
        if !robot.locks().is_empty() || robot.dof() != arm.source_dof() {
            return Err(ViewError::Trajectory(format!(
                "`{name}`: robot `{}` ({} joints, {} locked) is not the unlocked robot of the arm ({} joints in all)",
                robot.name(),
                robot.dof(),
                robot.locks().len(),
                arm.source_dof()
            )));
        }
        let mut data = Data::new(robot);
        let mut out = Vec::new();
        for (index, (s, q)) in samples.into_iter().enumerate() {
            if q.len() != arm.dof() || !s.is_finite() || q.iter().any(|v| !v.is_finite()) {
                return Err(ViewError::Trajectory(format!(
                    "`{name}` sample {index}: expected s and {} finite joint values, got {} values",
                    arm.dof(),
                    q.len()
                )));
            }
            let full = expand_configuration(arm, &q);
            let tool = kinematics::forward_kinematics(robot, &mut data, &full);
            let arm_tool = kinematics::tool_pose(arm, &q);
            let gap = (tool.translation.vector - arm_tool.translation.vector).norm();
            if gap > SAME_TOOL_POINT * (1.0 + tool.translation.vector.norm()) {
                return Err(ViewError::Trajectory(format!(
                    "`{name}` sample {index}: robot `{}` puts the tool {gap:.3e} m away from the locked arm: not the same robot",
                    robot.name()
                )));
            }
            let mut points = Vec::with_capacity(robot.dof() + 2);
            let base = robot.base().translation.vector;
            points.push([base.x, base.y, base.z]);
            for frame in &data.joint_frames {
                let p = frame.translation.vector;
                points.push([p.x, p.y, p.z]);
            }
            let t = tool.translation.vector;
            points.push([t.x, t.y, t.z]);
            out.push(ArmSample { s, q: full, points });
        }
        if out.is_empty() {
            return Err(ViewError::Trajectory(format!("`{name}`: no samples")));
        }
        Ok(ArmTrajectory {
            name: name.to_string(),
            joint_labels: robot
                .joints()
                .iter()
                .map(|j| format!("q{}", j.source_index + 1))
                .collect(),
            revolute: robot
                .joints()
                .iter()
                .map(|j| j.kind == crate::model::JointKind::Revolute)
                .collect(),
            locked: arm.locks().iter().map(LockedJoint::source_index).collect(),
            samples: out,
        })
    }

    /// The drawing of a [`crate::trajectory::follow`] result of `arm` (see [`ArmTrajectory::new`]).
    pub fn from_follow(
        robot: &Model,
        arm: &Model,
        name: &str,
        result: &crate::trajectory::FollowResult,
    ) -> Result<ArmTrajectory, ViewError> {
        ArmTrajectory::new(robot, arm, name, result.samples.iter().map(|s| (s.s, s.q.clone())))
    }

    /// Points per sample: the base, one per joint, the tool.
    pub fn points_per_sample(&self) -> usize {
        self.joint_labels.len() + 2
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fault::lock_one;

    #[test]
    fn straight_paper_arm_ends_at_its_published_tool_point() {
        // paper-7r at its `initial` configuration is a straight vertical arm whose tool
        // is at (1.5, 0, 11.2) m (the crate docs' example, from the paper's DH table).
        let robot = Model::load("paper-7r").unwrap();
        let q = robot.configuration("initial").unwrap().to_vec();
        let locked = lock_one(&robot, 5, q[5]).unwrap();
        let free: Vec<Real> = q.iter().enumerate().filter(|(i, _)| *i != 5).map(|(_, v)| *v).collect();
        let t = ArmTrajectory::new(&robot, &locked, "t", [(0.0, free)]).unwrap();
        assert_eq!(t.points_per_sample(), 9);
        assert_eq!(t.locked, vec![5]);
        let p = &t.samples[0].points;
        assert_eq!(p.len(), 9);
        let tool = p[8];
        assert!((tool[0] - 1.5).abs() < 1e-9 && tool[1].abs() < 1e-9 && (tool[2] - 11.2).abs() < 1e-9);
        // Links never get longer than the arm: consecutive points within the tool's reach.
        for w in p.windows(2) {
            let d: Real = (0..3).map(|k| (w[1][k] - w[0][k]).powi(2)).sum::<Real>().sqrt();
            assert!(d <= 11.3, "link of {d} m");
        }
        assert_eq!(t.samples[0].q, q);
    }

    #[test]
    fn a_followed_path_is_drawn_with_the_tool_on_the_path() {
        // The trajectory module's example: UR5 moving its tool 0.1 m along y.
        use crate::trajectory::{AttitudePolicy, FollowOptions, follow};
        let arm = Model::load("ur5").unwrap();
        let q0 = [0.4, -1.2, 1.4, -1.6, -1.5, 0.3];
        let start = kinematics::tool_pose(&arm, &q0);
        let (a, r) = (start.translation.vector, start.rotation);
        let waypoints = [[a.x, a.y, a.z], [a.x, a.y + 0.1, a.z]];
        let options = FollowOptions {
            initial_q: Some(q0.to_vec()),
            ..FollowOptions::default()
        };
        let result = follow(&arm, &waypoints, AttitudePolicy::Fixed(r), &options).unwrap();
        let t = ArmTrajectory::from_follow(&arm, &arm, "ur5", &result).unwrap();
        assert_eq!(t.samples.len(), result.samples.len());
        assert!(t.locked.is_empty());
        for (drawn, sample) in t.samples.iter().zip(&result.samples) {
            // The last point is the tool, on the straight path from a to a + 0.1 y.
            let tool = drawn.points[drawn.points.len() - 1];
            assert!((tool[0] - a.x).abs() < 1e-6 && (tool[2] - a.z).abs() < 1e-6);
            assert!((tool[1] - (a.y + sample.s)).abs() < 1e-6);
            // The first point is the base origin.
            assert_eq!(drawn.points[0], [0.0, 0.0, 0.0]);
        }
    }

    #[test]
    fn a_different_robot_is_refused() {
        let robot = Model::load("ur5").unwrap();
        let paper = Model::load("paper-7r").unwrap();
        let locked = lock_one(&paper, 5, 0.0).unwrap();
        let err = ArmTrajectory::new(&robot, &locked, "t", [(0.0, vec![0.0; 6])]).unwrap_err();
        assert!(err.to_string().contains("not the unlocked robot"), "{err}");
    }
}
