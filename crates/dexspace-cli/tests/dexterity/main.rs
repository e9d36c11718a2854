//! Dexterity maps: workspace sampling, the map builder's solvers and stages, task modes,
//! the `.dexmap` file, sharded and checkpointed builds, and the fault-tolerance survey.
//!
//! One test binary per area (linking a binary is the slow part of building the suite):
//! each file of this folder is a module, `tests/common/` is shared once.

#[path = "../common/mod.rs"]
mod common;

mod bench_sweep;
mod collision_map;
mod dexterity;
mod healthy_7r;
mod map_quality;
mod map_solvers;
mod map_stages;
mod mapfile;
mod memory_estimate;
mod shard;
mod survey;
mod survey_angles;
mod survey_pairs;
mod task_modes;
mod tolerant;
mod tolerant_soft;
mod workspace;
