//! dexspace: fault-tolerant path planning for robot manipulators with locked joints.
//!
//! The road from a robot file to a plan: [`model::Model::load`] → [`fault::lock`] →
//! workspace sampling → voxel grid → dexterity map → planner. Units: metres and
//! radians in the library; degrees only in files and on the command line.
//!
//! ```
//! use dexspace::{attitude::AttitudeSet, dexterity, fault, kinematics, model::Model, planner};
//! let arm = Model::load("paper-7r").unwrap();
//! // FK at the named initial configuration: a straight vertical arm.
//! let q = arm.configuration("initial").unwrap().to_vec();
//! let tool = kinematics::tool_pose(&arm, &q);
//! assert!((tool.translation.vector - nalgebra::Vector3::new(1.5, 0.0, 11.2)).norm() < 1e-9);
//! // Joint 6 locks at 149°: a new 6-DOF model.
//! let failed = fault::lock_one(&arm, 5, 149f64.to_radians()).unwrap();
//! assert_eq!(failed.dof(), 6);
//! // A coarse dexterity map (2 m cubes, 27 uniform attitudes) and a plan through it.
//! let settings = dexterity::MapSettings {
//!     voxel: dexspace::grid::VoxelSize::new(2.0).unwrap(), // m
//!     attitudes: AttitudeSet::uniform(27).unwrap(),
//!     samples: 20_000,
//!     workspace: dexterity::WorkspaceMode::Sampled,
//!     seed: 1,
//!     effort: dexterity::MapEffort::Fast,
//!     ik: dexterity::MapSettings::default_ik(),
//!     method: dexspace::ik::IkMethod::Auto,
//!     collision: None, // no collision checks: the paper arm has no geometry
//! };
//! let map = dexterity::build(&failed, &settings, &dexterity::NoProgress).unwrap();
//! assert!(map.len() > 100 && map.mean_dexterity() > 0.0);
//! let result = planner::plan_points(&map, [0.0, 6.0, -4.0], [0.0, -4.0, 2.0], &planner::SearchOptions::plain()).unwrap();
//! let plan = result.plan().expect("a path exists in the workspace");
//! // Never shorter than the lattice distance of the key displacement (0, -5, 3): 2·(2 + 3√2) m.
//! assert!(plan.length >= 2.0 * (2.0 + 3.0 * 2f64.sqrt()) - 1e-9);
//! ```

#![warn(missing_docs)]

pub mod attitude;
pub mod collision;
pub mod dexterity;
pub mod fault;
pub mod formats;
pub mod grid;
pub mod ik;
pub mod io;
pub mod kinematics;
#[cfg(test)]
mod layers;
pub mod math;
pub mod memory;
pub mod model;
pub mod names;
pub mod planner;
pub mod recover;
#[cfg(feature = "figures")]
pub mod report;
pub mod request;
pub mod shard;
pub mod survey;
pub mod text;
pub mod tolerant;
pub mod trajectory;
#[cfg(feature = "viewer")]
pub mod view;
pub mod workspace;
