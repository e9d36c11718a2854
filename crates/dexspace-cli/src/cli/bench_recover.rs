//! `bench recover`: `recover` timed from seeded random configurations of the healthy
//! arm, every joint failing in turn, each recovered trajectory checked while timing.

use super::args::{RobotArgs, parse_numbers};
use super::plan::PlannerArgs;
use super::recover::{LazyArgs, recover_error, recover_request};
use crate::cli::out;
use anyhow::Result;
use dexspace::kinematics::tool_pose;
use dexspace::math::Real;
use dexspace::model::Model;
use dexspace::recover::{self, Failure, Recovery};
use dexspace::trajectory::DEFAULT_MAX_JOINT_JUMP;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use std::collections::BTreeMap;
use std::process::ExitCode;
use std::time::Instant;

/// The goal is reached when the last sample's tool is this close (m and rad).
const GOAL_TOLERANCE: Real = 1e-6;

#[derive(Debug, clap::Args)]
pub(crate) struct BenchRecoverCmd {
    #[command(flatten)]
    robot: RobotArgs,
    /// Goal position `x,y,z` (m) [default: the paper scenario's goal].
    #[arg(long, default_value = "0,-3,1", allow_hyphen_values = true)]
    goal: String,
    /// Random configurations per failed joint.
    #[arg(long, default_value_t = 10)]
    trials: usize,
    /// Seed of the random configurations.
    #[arg(long = "q-seed", default_value_t = 1)]
    q_seed: u64,
    #[command(flatten)]
    lazy: LazyArgs,
    #[command(flatten)]
    planner: PlannerArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// The figures of one failed joint.
#[derive(Debug, Serialize)]
struct JointFigures {
    joint: usize,
    name: String,
    trials: usize,
    recovered: usize,
    /// Why the others were not, by reason.
    not_recovered: BTreeMap<&'static str, usize>,
    median_ms: f64,
    worst_ms: f64,
    median_cubes: usize,
    /// Recovered trajectories failing a check (first sample, locked joint, goal, jumps).
    failed_checks: usize,
}

impl BenchRecoverCmd {
    pub(crate) fn run(self) -> Result<ExitCode> {
        let model = self.robot.load()?;
        let goal = parse_numbers::<3>(&self.goal, "--goal")?;
        let request = recover_request(&self.lazy, &self.planner);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.q_seed);
        let mut figures = Vec::new();
        for joint in 0..model.dof() {
            let mut times = Vec::new();
            let mut cubes = Vec::new();
            let (mut recovered, mut failed_checks) = (0, 0);
            let mut not_recovered = BTreeMap::new();
            for _ in 0..self.trials {
                let q: Vec<Real> = model
                    .joints()
                    .iter()
                    .map(|j| j.limits.lower + rng.random::<Real>() * j.limits.span())
                    .collect();
                let failure = Failure {
                    q: model.full_configuration(&q),
                    joint,
                    goal,
                    goal_attitude: None,
                };
                let clock = Instant::now();
                let recovery = recover::recover(&model, &failure, &request).map_err(recover_error)?;
                times.push(clock.elapsed().as_secs_f64() * 1e3);
                cubes.push(recovery.cubes_decided);
                match &recovery.outcome {
                    Ok(_) => {
                        recovered += 1;
                        failed_checks += usize::from(!checks_pass(&recovery, goal));
                    }
                    Err(no) => *not_recovered.entry(no.kind()).or_insert(0) += 1,
                }
            }
            times.sort_by(f64::total_cmp);
            cubes.sort_unstable();
            let j = &model.joints()[joint];
            figures.push(JointFigures {
                joint: j.source_index + 1,
                name: j.name.clone(),
                trials: self.trials,
                recovered,
                not_recovered,
                median_ms: median(&times),
                worst_ms: times.last().copied().unwrap_or(0.0),
                median_cubes: cubes.get(cubes.len() / 2).copied().unwrap_or(0),
                failed_checks,
            });
        }
        let bad = figures.iter().any(|f| f.failed_checks > 0);
        if self.json {
            out::json(&figures, false)?;
        } else {
            print_table(&model, goal, &figures);
        }
        Ok(if bad { ExitCode::from(1) } else { ExitCode::SUCCESS })
    }
}

fn median(sorted: &[f64]) -> f64 {
    match sorted.len() {
        0 => 0.0,
        n if n % 2 == 1 => sorted[n / 2],
        n => 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]),
    }
}

/// The recovered trajectory starts at q exactly, keeps the failed joint at its lock
/// value, ends at the goal pose (FK) and never jumps more than the follower allows.
fn checks_pass(recovery: &Recovery, goal: [Real; 3]) -> bool {
    let Ok(found) = &recovery.outcome else { return false };
    let failed = &recovery.failed;
    let samples = &found.follow.samples;
    let lock = recovery.lock.source_index();
    let first = samples.first().is_some_and(|s| s.q == recovery.q);
    let held = samples
        .iter()
        .all(|s| failed.full_configuration(&s.q)[lock] == recovery.lock.value());
    let reached = samples.last().is_some_and(|s| {
        let at = tool_pose(failed, &s.q);
        let dp = (at.translation.vector - nalgebra::Vector3::from(goal)).norm();
        // ‖R₁ − R₂‖_F = 2√2·sin(θ/2): exact near 0, where acos of the trace is not.
        let dr = 2.0
            * ((at.rotation.matrix() - recovery.goal.1.matrix()).norm() / 8f64.sqrt())
                .min(1.0)
                .asin();
        dp <= GOAL_TOLERANCE && dr <= GOAL_TOLERANCE
    });
    let steps = samples.windows(2).all(|w| {
        w[0].q
            .iter()
            .zip(&w[1].q)
            .all(|(a, b)| (a - b).abs() <= DEFAULT_MAX_JOINT_JUMP)
    });
    first && held && reached && steps
}

fn print_table(model: &Model, goal: [Real; 3], figures: &[JointFigures]) {
    outln!(
        "bench recover: robot `{}`, goal ({}, {}, {}) m, the tool's attitude at q kept; random q within the limits",
        model.name(),
        goal[0],
        goal[1],
        goal[2]
    );
    outln!("joint  name        trials  recovered  median ms  worst ms  median cubes  checks failed  not recovered");
    for f in figures {
        let reasons: Vec<String> = f.not_recovered.iter().map(|(k, n)| format!("{k} {n}")).collect();
        outln!(
            "{:>5}  {:<10}  {:>6}  {:>9}  {:>9.1}  {:>8.1}  {:>12}  {:>13}  {}",
            f.joint,
            f.name,
            f.trials,
            f.recovered,
            f.median_ms,
            f.worst_ms,
            f.median_cubes,
            f.failed_checks,
            reasons.join(", ")
        );
    }
}
