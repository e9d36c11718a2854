//! The `dexspace` binary: every command's arguments, outputs, exit codes and error lines,
//! figures and reports, interrupts, the demo and the README's commands.
//!
//! One test binary per area (linking a binary is the slow part of building the suite):
//! each file of this folder is a module, `tests/common/` is shared once.

#[path = "../common/mod.rs"]
mod common;

mod cli;
mod collision_cli;
mod collision_view;
mod demo;
mod errors;
mod figures_cli;
mod ik_axis_cli;
mod interrupt;
mod interrupt_resume;
mod map_cli;
mod names;
mod outputs;
mod plan_cli;
mod readme;
mod report;
mod report_errors;
