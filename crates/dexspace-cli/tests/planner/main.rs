//! The planners on hand-built grids (greedy, optimal, widest path, endpoints) and the
//! paper's §4.3 scenario end to end.
//!
//! One test binary per area (linking a binary is the slow part of building the suite):
//! each file of this folder is a module, `tests/common/` is shared once.

#[path = "../common/mod.rs"]
mod common;

mod paper_scenario;
mod plan_obstacles;
mod planner_endpoints;
mod planner_greedy;
mod planner_lazy;
mod planner_search;
mod planner_widest;
