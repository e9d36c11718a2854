//! `bench ik`: the IK solvers timed on reachable targets (FK of random in-limit
//! configurations) and on unreachable ones, one thread.

use super::args::{RobotArgs, named};
use super::ik::{Chosen, IkArgs, choose};
use super::kin::axis_decomposition;
use crate::cli::out;
use anyhow::{Result, bail};
use dexspace::ik::IkMethod;
use dexspace::ik::IkSolver;
use dexspace::ik::analytic::axis::AxisIk;
use dexspace::ik::analytic::{AnalyticIk, DUPLICATE_TOLERANCE, SolutionSet};
use dexspace::io::policy::Outputs;
use dexspace::kinematics::tool_pose;
use dexspace::math::{Pose, Translation3, Vector3, axis_angle, euler_zyx, rotation_distance};
use dexspace::model::Model;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub(crate) struct BenchIkCmd {
    #[command(flatten)]
    robot: RobotArgs,
    /// Number of reachable targets (FK of uniformly random configurations).
    #[arg(long, default_value_t = 2000)]
    targets: usize,
    /// Seed of targets and starts.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// Also time this many unreachable queries (targets 10× beyond the reach).
    #[arg(long, default_value_t = 20)]
    unreachable: usize,
    #[command(flatten)]
    ik: IkArgs,
    /// Solver: numeric, analytic (times all solutions per query) or auto.
    #[arg(long = "ik", value_parser = named::<IkMethod>(), default_value_t = IkMethod::Numeric)]
    method: IkMethod,
    /// Also write the targets (and dexspace's analytic solutions) to this JSON file, for
    /// timing another solver on the same targets (scripts/compare-ik.py; docs/performance.md)
    /// (default: none, not written).
    #[arg(long, value_name = "FILE.json")]
    write_targets: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let idx = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[idx]
}

/// Timings of one benchmark run (µs per query, one thread).
#[derive(Debug, Serialize)]
struct BenchOut {
    robot: String,
    dof: usize,
    method: IkMethod,
    /// The analytic decomposition, when that solver ran.
    classification: Option<String>,
    targets: usize,
    /// Numeric: converged; analytic: the generating configuration is among the
    /// solutions (`generating_rate`).
    success_rate: f64,
    /// Some returned solution reaches the target by FK (the tolerances of `--tol-*`);
    /// 1 on reachable targets.
    reached_rate: f64,
    /// Analytic: the generating configuration is among the solutions (within
    /// [`ANALYTIC_SAME_SOLUTION`], modulo 2π). Below `reached_rate` only where a
    /// continuum (a singular wrist) stands for the generating q; null for numeric.
    generating_rate: Option<f64>,
    median_us: f64,
    p90_us: f64,
    mean_us: f64,
    mean_iterations: f64,
    mean_searches: f64,
    /// Analytic: solutions per query.
    mean_solutions: f64,
    /// `None` (JSON null) with `--unreachable 0`.
    unreachable_median_us: Option<f64>,
    restarts: usize,
}

/// `(q, world_from_tool)` of uniformly random in-limit configurations.
fn bench_targets(model: &Model, count: usize, rng: &mut Xoshiro256PlusPlus) -> Vec<(Vec<f64>, Pose)> {
    (0..count)
        .map(|_| {
            let q: Vec<f64> = model
                .joints()
                .iter()
                .map(|j| j.limits.lower + rng.random::<f64>() * j.limits.span())
                .collect();
            let pose = tool_pose(model, &q);
            (q, pose)
        })
        .collect()
}

/// Poses ten times the reach away from the base.
fn far_targets(model: &Model, count: usize, rng: &mut Xoshiro256PlusPlus) -> Vec<Pose> {
    let reach: f64 = 10.0 * dexspace::workspace::max_reach(model);
    (0..count)
        .map(|i| {
            let dir = Vector3::new(
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
            )
            .normalize();
            Pose::from_parts(Translation3::from(dir * reach), euler_zyx(0.1 * i as f64, 0.2, 0.3))
        })
        .collect()
}

/// Two analytic joint vectors closer than this (rad, modulo 2π) are the same: the
/// solver merges roots closer than [`DUPLICATE_TOLERANCE`], so the one it keeps may
/// be that far from the generating q.
const ANALYTIC_SAME_SOLUTION: f64 = 2.0 * DUPLICATE_TOLERANCE;

/// Spreads the per-target seeds of the numeric benchmark (the 64-bit golden ratio).
const TARGET_SEED_SALT: u64 = 0x9E37_79B9_7F4A_7C15;

/// What `bench ik` measured: times (µs) and counts over the targets, times over the
/// unreachable targets.
#[derive(Default)]
struct Tally {
    times: Vec<f64>,
    far_times: Vec<f64>,
    ok: usize,
    /// Targets some solution reaches by FK.
    reached: usize,
    iterations: usize,
    searches: usize,
    solutions: usize,
}

/// Times the numeric solver on each target (seeded per target from `seed`) and on
/// each unreachable target, which must not converge.
fn time_numeric(solver: &mut IkSolver, targets: &[(Vec<f64>, Pose)], far: &[Pose], seed: u64) -> Result<Tally> {
    let mut tally = Tally::default();
    for (i, (_, t)) in targets.iter().enumerate() {
        let seed = seed.wrapping_mul(TARGET_SEED_SALT).wrapping_add(i as u64);
        let start = Instant::now();
        let sol = solver.solve_configured_seeded(t, &[], seed)?;
        tally.times.push(start.elapsed().as_secs_f64() * 1e6);
        tally.ok += sol.converged as usize;
        // Converged is FK-checked by the solver itself.
        tally.reached += sol.converged as usize;
        tally.solutions += sol.converged as usize;
        tally.iterations += sol.iterations;
        tally.searches += sol.searches;
    }
    for (i, t) in far.iter().enumerate() {
        let start = Instant::now();
        let sol = solver.solve_configured_seeded(t, &[], i as u64)?;
        tally.far_times.push(start.elapsed().as_secs_f64() * 1e6);
        if sol.converged {
            bail!("internal check failed: an unreachable target was reported reachable");
        }
    }
    Ok(tally)
}

/// Times the analytic solver on each target (a success when one of its solutions is
/// the target's own joint vector) and on each unreachable target, which must have none.
fn time_analytic(ik: &AnalyticIk, targets: &[(Vec<f64>, Pose)], far: &[Pose], tol: Tolerances) -> Result<Tally> {
    let mut tally = Tally::default();
    let mut set = SolutionSet::new();
    for (q, t) in targets {
        let start = Instant::now();
        ik.solve_all_near(t, None, &mut set);
        tally.times.push(start.elapsed().as_secs_f64() * 1e6);
        tally.solutions += set.len();
        tally.ok += among(set.solutions(), q) as usize;
        tally.reached += set.solutions().iter().any(|s| tol.reaches(ik.model(), s, t, false)) as usize;
    }
    for t in far {
        let start = Instant::now();
        ik.solve_all(t, &mut set);
        tally.far_times.push(start.elapsed().as_secs_f64() * 1e6);
        if !set.is_empty() {
            bail!("internal check failed: an unreachable target was reported reachable");
        }
    }
    Ok(tally)
}

/// The FK check of `reached_rate` (m, rad).
#[derive(Debug, Clone, Copy)]
struct Tolerances {
    position: f64,
    orientation: f64,
}

impl Tolerances {
    /// Whether FK of `q` meets `target` (the axis task: its position and tool z axis).
    fn reaches(&self, model: &Model, q: &[f64], target: &Pose, axis: bool) -> bool {
        let reached = tool_pose(model, q);
        let position = (target.translation.vector - reached.translation.vector).norm();
        let orientation = if axis {
            axis_angle(&(target.rotation * Vector3::z()), &(reached.rotation * Vector3::z()))
        } else {
            rotation_distance(&target.rotation, &reached.rotation)
        };
        position <= self.position && orientation <= self.orientation
    }
}

/// Whether `q` is among `solutions` (modulo 2π).
fn among(solutions: &[impl AsRef<[f64]>], q: &[f64]) -> bool {
    solutions.iter().any(|s| {
        s.as_ref()
            .iter()
            .zip(q)
            .all(|(a, b)| dexspace::math::wrap_angle(a - b).abs() < ANALYTIC_SAME_SOLUTION)
    })
}

/// [`time_analytic`] for the axis task: each target's position and tool z axis.
fn time_axis(model: &Model, ik: &AxisIk, targets: &[(Vec<f64>, Pose)], far: &[Pose], tol: Tolerances) -> Result<Tally> {
    let mut tally = Tally::default();
    let (mut set, mut found) = (SolutionSet::new(), Vec::new());
    let axis_of = |t: &Pose| (t.translation.vector, t.rotation * Vector3::z());
    for (q, t) in targets {
        let (p, d) = axis_of(t);
        let start = Instant::now();
        ik.solve_all(&p, &d, &mut set, &mut found);
        tally.times.push(start.elapsed().as_secs_f64() * 1e6);
        tally.solutions += found.len();
        tally.ok += among(&found, q) as usize;
        tally.reached += found.iter().any(|s| tol.reaches(model, s, t, true)) as usize;
    }
    for t in far {
        let (p, d) = axis_of(t);
        let start = Instant::now();
        ik.solve_all(&p, &d, &mut set, &mut found);
        tally.far_times.push(start.elapsed().as_secs_f64() * 1e6);
        if !found.is_empty() {
            bail!("internal check failed: an unreachable target was reported reachable");
        }
    }
    Ok(tally)
}

impl BenchIkCmd {
    pub(crate) fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        self.robot.protect(outputs);
        let model = self.robot.load()?;
        if self.targets == 0 {
            bail!("--targets 0: need at least one target");
        }
        if let Some(path) = &self.write_targets {
            super::args::output_path(path, "--write-targets", outputs)?;
        }
        let options = self.ik.options()?;
        let chosen = choose(&model, self.method, &options)?;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.seed);
        let targets = bench_targets(&model, self.targets, &mut rng);
        let far = far_targets(&model, self.unreachable, &mut rng);
        let tol = Tolerances {
            position: options.position_tolerance,
            orientation: options.orientation_tolerance,
        };
        if let Some(path) = &self.write_targets {
            let healthy = self.robot.load_healthy()?;
            let tolerances = (tol.position, tol.orientation);
            super::bench_ik_targets::write_targets(path, &healthy, &model, &targets, tolerances, outputs)?;
        }
        let (method, classification, mut tally) = match chosen {
            Chosen::Numeric(mut solver) => (
                IkMethod::Numeric,
                None,
                time_numeric(&mut solver, &targets, &far, self.seed)?,
            ),
            Chosen::Analytic(ik) => (
                IkMethod::Analytic,
                Some(ik.describe()),
                time_analytic(&ik, &targets, &far, tol)?,
            ),
            Chosen::Axis(chain) => {
                let Some(ik) = chain.solver(options.position_tolerance, options.orientation_tolerance) else {
                    bail!("internal check failed: validated tolerances refused by the axis solver");
                };
                (
                    IkMethod::Analytic,
                    axis_decomposition(&model),
                    time_axis(&model, &ik, &targets, &far, tol)?,
                )
            }
        };
        let mut sorted = tally.times.clone();
        sorted.sort_by(f64::total_cmp);
        tally.far_times.sort_by(f64::total_cmp);
        let n = self.targets as f64;
        let summary = BenchOut {
            robot: model.name().to_string(),
            dof: model.dof(),
            method,
            classification,
            targets: self.targets,
            success_rate: tally.ok as f64 / n,
            reached_rate: tally.reached as f64 / n,
            generating_rate: (method == IkMethod::Analytic).then(|| tally.ok as f64 / n),
            median_us: percentile(&sorted, 0.5),
            p90_us: percentile(&sorted, 0.9),
            mean_us: tally.times.iter().sum::<f64>() / n,
            mean_iterations: tally.iterations as f64 / n,
            mean_searches: tally.searches as f64 / n,
            mean_solutions: tally.solutions as f64 / n,
            unreachable_median_us: (!tally.far_times.is_empty()).then(|| percentile(&tally.far_times, 0.5)),
            restarts: options.random_restarts,
        };
        if self.json {
            out::json(&summary, false)?;
        } else {
            print_bench(&summary);
        }
        Ok(ExitCode::SUCCESS)
    }
}

fn print_bench(s: &BenchOut) {
    outln!(
        "robot {} ({} free joints), {} reachable targets, {} solver, one thread",
        s.robot,
        s.dof,
        s.targets,
        s.method
    );
    if let Some(c) = &s.classification {
        outln!("decomposition     {c}");
    }
    outln!("success rate      {:.4} %", 100.0 * s.success_rate);
    outln!(
        "reached           {:.4} % (some solution reaches the target by FK)",
        100.0 * s.reached_rate
    );
    if let Some(g) = s.generating_rate {
        outln!("generating q      {:.4} % (among the solutions)", 100.0 * g);
    }
    let what = if s.method == IkMethod::Analytic {
        "query (all solutions)"
    } else {
        "solve"
    };
    outln!("median / p90      {:.2} / {:.2} µs per {what}", s.median_us, s.p90_us);
    if s.method == IkMethod::Analytic {
        outln!("mean solutions    {:.3}", s.mean_solutions);
        if let Some(t) = s.unreachable_median_us {
            outln!("unreachable query {t:.2} µs median");
        }
    } else {
        outln!(
            "mean iterations   {:.2}, mean searches {:.3}",
            s.mean_iterations,
            s.mean_searches
        );
        if let Some(t) = s.unreachable_median_us {
            outln!("unreachable query {t:.1} µs median at {} restarts", s.restarts);
        }
    }
}
