//! A trajectory as users' tools read it: the table of `follow --out traj.csv` and a
//! ROS `trajectory_msgs/JointTrajectory` (`follow --out traj.json`). Both carry every
//! joint of the robot file in file order, locked joints at their lock values.

use super::{FollowResult, Timing};
use crate::math::Real;
use crate::model::{JointKind, Model};

/// Leading columns of the trajectory table, before one column per joint of the robot
/// file: arc length `s` (m), time `t` (s), tool position `x, y, z` (m, world frame) and
/// attitude `alpha, beta, gamma` (deg, Z-Y-X Euler).
pub const TABLE_LEADING_COLUMNS: [&str; 8] = ["s", "t", "x", "y", "z", "alpha", "beta", "gamma"];
/// Suffix of a locked joint's column name (`j6 (locked)`).
pub const LOCKED_COLUMN_SUFFIX: &str = " (locked)";

/// A joint name as a CSV column: commas and quotes become `_`, so the header stays one
/// field per column.
fn column_name(name: &str) -> String {
    name.replace([',', '"'], "_")
}

/// The trajectory table's columns: [`TABLE_LEADING_COLUMNS`], then each joint of the
/// robot file by name (file order), a locked one with [`LOCKED_COLUMN_SUFFIX`].
pub fn table_columns(model: &Model) -> Vec<String> {
    let mut columns: Vec<String> = TABLE_LEADING_COLUMNS.iter().map(|c| c.to_string()).collect();
    columns.extend(model.source_joints().iter().map(|j| {
        let name = column_name(&j.name);
        if j.locked {
            format!("{name}{LOCKED_COLUMN_SUFFIX}")
        } else {
            name
        }
    }));
    columns
}

/// A joint value in the table's units: degrees for revolute, metres for prismatic joints.
pub fn table_value(kind: JointKind, v: Real) -> Real {
    match kind {
        JointKind::Revolute => v.to_degrees(),
        JointKind::Prismatic => v,
    }
}

/// The trajectory table's rows (see [`table_columns`]) of a [`super::follow`] result of
/// `model` timed by `timing`.
pub fn table_rows(model: &Model, result: &FollowResult, timing: &Timing) -> Vec<Vec<Real>> {
    let joints = model.source_joints();
    result
        .samples
        .iter()
        .zip(&timing.times)
        .map(|(sample, t)| {
            let (a, b, g) = sample.euler_zyx();
            let p = sample.position;
            let mut row = vec![
                sample.s,
                *t,
                p.x,
                p.y,
                p.z,
                a.to_degrees(),
                b.to_degrees(),
                g.to_degrees(),
            ];
            let full = model.full_configuration(&sample.q);
            row.extend(joints.iter().zip(full).map(|(j, v)| table_value(j.kind, v)));
            // Adding 0 turns -0 into 0, so files do not show "-0".
            row.iter_mut().for_each(|v| *v += 0.0);
            row
        })
        .collect()
}

/// ROS `builtin_interfaces/Time` and `Duration`: whole seconds and nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct RosTime {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds, `0 ..= 999_999_999`.
    pub nanosec: u32,
}

impl RosTime {
    /// `seconds` (finite, ≥ 0) rounded to the nanosecond.
    pub fn from_seconds(seconds: Real) -> RosTime {
        let total = (seconds.max(0.0) * 1e9).round() as u64;
        RosTime {
            sec: i32::try_from(total / 1_000_000_000).unwrap_or(i32::MAX),
            nanosec: (total % 1_000_000_000) as u32,
        }
    }
}

/// ROS `std_msgs/Header`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RosHeader {
    /// Zero: "start when received", as controllers read it.
    pub stamp: RosTime,
    /// Empty: joint positions need no frame.
    pub frame_id: String,
}

/// ROS `trajectory_msgs/JointTrajectoryPoint`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointTrajectoryPoint {
    /// Every joint's position (rad or m), in `joint_names` order.
    pub positions: Vec<Real>,
    /// Every joint's velocity (rad/s or m/s); locked joints 0.
    pub velocities: Vec<Real>,
    /// Empty: accelerations are not given (the limits bound them, see [`super::timing`]).
    pub accelerations: Vec<Real>,
    /// Empty: no efforts.
    pub effort: Vec<Real>,
    /// Time from the first point.
    pub time_from_start: RosTime,
}

/// ROS `trajectory_msgs/JointTrajectory` (the field names of ROS 2's message).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointTrajectory {
    /// Header (zero stamp, empty frame).
    pub header: RosHeader,
    /// Every joint of the robot file, file order, locked ones included.
    pub joint_names: Vec<String>,
    /// One point per trajectory sample.
    pub points: Vec<JointTrajectoryPoint>,
}

/// The ROS message of a [`super::follow`] result of `model` timed by `timing`.
pub fn ros_joint_trajectory(model: &Model, result: &FollowResult, timing: &Timing) -> JointTrajectory {
    let joints = model.source_joints();
    let points = result
        .samples
        .iter()
        .zip(&timing.times)
        .zip(&timing.velocities)
        .map(|((sample, t), v)| {
            let mut velocities = vec![0.0; joints.len()];
            for (j, full) in joints.iter().zip(velocities.iter_mut()) {
                if let Some(i) = j.free_index {
                    *full = v[i] + 0.0;
                }
            }
            JointTrajectoryPoint {
                positions: model.full_configuration(&sample.q),
                velocities,
                accelerations: Vec::new(),
                effort: Vec::new(),
                time_from_start: RosTime::from_seconds(*t),
            }
        })
        .collect();
    JointTrajectory {
        header: RosHeader {
            stamp: RosTime { sec: 0, nanosec: 0 },
            frame_id: String::new(),
        },
        joint_names: joints.into_iter().map(|j| j.name).collect(),
        points,
    }
}
