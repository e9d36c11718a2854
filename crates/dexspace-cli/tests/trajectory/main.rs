//! Following a planned path in joint space: trajectories, timed trajectories and the
//! analytic solver's branches; recovering from a joint failure where the arm stands.
//!
//! One test binary per area (linking a binary is the slow part of building the suite):
//! each file of this folder is a module, `tests/common/` is shared once.

#[path = "../common/mod.rs"]
mod common;

mod chain_links;
mod collision_follow;
mod follow_branches;
mod follow_cli;
mod follow_tolerant;
mod recover;
mod recover_cache;
mod recover_cli;
mod recover_scene;
mod timed_trajectory;
mod tolerance;
mod tolerance_cli;
mod trajectory;
