//! The robot model: forward kinematics, IK (numeric and analytic, pose and axis tasks),
//! robot files (TOML and URDF) and their checks, attitude sets and the voxel grid.
//!
//! One test binary per area (linking a binary is the slow part of building the suite):
//! each file of this folder is a module, `tests/common/` is shared once.

#[path = "../common/mod.rs"]
mod common;

mod attitude;
mod collision_robot;
mod collision_scene;
mod collision_shapes;
mod fk_paper;
mod grid;
mod ik;
mod ik_analytic;
mod ik_axis;
mod ik_axis_analytic;
mod ik_singular;
mod ik_where;
mod kinematics;
mod measures;
mod model_checks;
mod urdf;
mod urdf_hand;
mod urdf_vendor;
