//! The command-line interface: parse → validate → call the library → print.

// First, so its `out!`/`outln!` macros are in scope in every module below.
#[macro_use]
pub(crate) mod out;

pub(crate) mod args;
mod bench_collision;
mod bench_ik;
mod bench_ik_targets;
mod bench_map;
mod bench_recover;
mod bench_sweep;
mod collision;
mod demo;
mod demo_failure;
mod export_format;
mod export_mcap;
mod figures;
mod follow;
mod follow_collision;
mod follow_tolerant;
mod ik;
mod kin;
mod map;
mod merge;
mod plan;
mod progress;
mod quality;
mod query;
mod recover;
mod shard;
mod survey;
mod survey_pairs;
mod tolerance;
mod tolerant;
mod trajectory_csv;
mod view;
mod xacro;

use anyhow::Result;
use clap::{Parser, Subcommand};
use dexspace::io::policy::{Outputs, Replace};
use std::process::ExitCode;

/// Fault-tolerant path planning for robot manipulators with locked joints.
#[derive(Debug, Parser)]
#[command(name = "dexspace", version, about, long_about = None)]
pub(crate) struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Overwrite outputs even when the file is an input of this command or holds
    /// another kind of content (symlinks, devices and directories are never replaced).
    #[arg(long, global = true)]
    force: bool,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Reproduce the paper's experiment (§4): maps, plans, figures and report.md.
    Demo(demo::DemoCmd),
    /// Print a robot's joints, limits, conventions and DOF.
    Robot(kin::RobotCmd),
    /// Forward kinematics: the tool pose at a joint configuration.
    Fk(kin::FkCmd),
    /// Inverse kinematics: joint values that put the tool at a pose.
    Ik(ik::IkCmd),
    /// Monte Carlo degraded workspace (paper Fig. 5): tool positions to CSV/.npy.
    Workspace(map::WorkspaceCmd),
    /// Build a dexterity map (paper §2.3, Figs. 6–9) and save it.
    Map(map::MapCmd),
    /// The cube and dexterity of a point in a map (exit 1 when the point is outside the workspace).
    Query(query::QueryCmd),
    /// Export a map as x,y,z,D rows (.csv or .npy), Reuleaux HDF5, or ROS 2 MCAP (with plans and a trajectory).
    Export(map::ExportCmd),
    /// Draw a map's figures: the 3D dexterity space and sections (x=0, y=0, z=0, or --section AXIS=V).
    Plot(map::PlotCmd),
    /// Follow a planned path in joint space with the locked arm, verified by FK.
    Follow(follow::FollowCmd),
    /// Plan a tool path through a dexterity map (improved A* by default).
    Plan(plan::PlanCmd),
    /// Plain A* against the improved planner on the same map and endpoints.
    Compare(plan::CompareCmd),
    /// A joint fails where the arm stands: lock it there and recover to the goal from q itself.
    Recover(recover::RecoverCmd),
    /// Which failures (joint × instant) a planned trajectory survives, each recovered as `recover` would.
    Tolerance(tolerance::ToleranceCmd),
    /// Fault-tolerance survey: every joint locked at N angles, what the arm keeps.
    Survey(survey::SurveyCmd),
    /// The failure-tolerant space: what the arm keeps whatever joint fails at whatever angle in its range.
    Tolerant(tolerant::TolerantCmd),
    /// An interactive 3D viewer (one self-contained HTML file): map, plans, arm.
    View(view::ViewCmd),
    /// Merge the parts of sharded `map --shard` / `survey --shard` runs.
    Merge(merge::MergeCmd),
    /// Expand a .xacro robot description into a plain URDF file (no ROS needed).
    Xacro(xacro::XacroCmd),
    /// Benchmarks measured by the tool itself.
    #[command(subcommand)]
    Bench(BenchCmd),
}

#[derive(Debug, Subcommand)]
enum BenchCmd {
    /// Self-collision checks at random configurations: ns per link pair and per configuration.
    Collision(bench_collision::BenchCollisionCmd),
    /// IK on reachable targets (FK of random configurations), one thread.
    Ik(bench_ik::BenchIkCmd),
    /// Build a dexterity map, time it, and audit its false-negative rate.
    Map(bench_map::BenchMapCmd),
    /// `recover` from random configurations, every joint failing in turn: time and checks.
    Recover(bench_recover::BenchRecoverCmd),
    /// Every joint locked at every `--every` degrees: one timed, checked map per lock.
    Sweep(bench_sweep::BenchSweepCmd),
}

/// Parses the process's arguments. A value that starts with `-` and reads as a
/// number (`--k -1`, `--step -72`, `--goal -1,0,0`) is taken as the flag's value in
/// every command, so the flag's own check names it, not clap's "unexpected argument".
pub(crate) fn parse() -> Result<Cli, clap::Error> {
    use clap::{CommandFactory, FromArgMatches};
    fn negatives(command: clap::Command) -> clap::Command {
        command.allow_negative_numbers(true).mut_subcommands(negatives)
    }
    let matches = negatives(Cli::command()).try_get_matches()?;
    Cli::from_arg_matches(&matches)
}

/// Runs the parsed command. `Ok(code)` for results (0 success, 1 "no solution"-type
/// outcomes); `Err` for bad input (exit code 2). Commands that write files get the
/// run's output policy, built from `--force`; each protects the files it reads.
pub(crate) fn run(cli: Cli) -> Result<ExitCode> {
    let outputs = Outputs::new(if cli.force { Replace::Any } else { Replace::SameKind });
    let outputs = &outputs;
    match cli.command {
        Command::Demo(c) => c.run(outputs),
        Command::Robot(c) => c.run(),
        Command::Fk(c) => c.run(),
        Command::Ik(c) => c.run(),
        Command::Bench(BenchCmd::Collision(c)) => c.run(),
        Command::Bench(BenchCmd::Ik(c)) => c.run(outputs),
        Command::Bench(BenchCmd::Map(c)) => c.run(),
        Command::Bench(BenchCmd::Recover(c)) => c.run(),
        Command::Bench(BenchCmd::Sweep(c)) => c.run(outputs),
        Command::Workspace(c) => c.run(outputs),
        Command::Map(c) => c.run(outputs),
        Command::Query(c) => c.run(),
        Command::Export(c) => c.run(outputs),
        Command::Plot(c) => c.run(outputs),
        Command::Follow(c) => c.run(outputs),
        Command::Plan(c) => c.run(outputs),
        Command::Compare(c) => c.run(outputs),
        Command::Recover(c) => c.run(outputs),
        Command::Survey(c) => c.run(outputs),
        Command::Tolerance(c) => c.run(outputs),
        Command::Tolerant(c) => c.run(outputs),
        Command::View(c) => c.run(outputs),
        Command::Merge(c) => c.run(outputs),
        Command::Xacro(c) => c.run(outputs),
    }
}
