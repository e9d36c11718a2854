//! `ik` and `bench ik`.

use super::args::{RobotArgs, parse_numbers};
use super::kin::{pose_json, print_pose};
use anyhow::{Result, bail};
use clap::ValueEnum;
use dexspace::ik::analytic::{AnalyticIk, SolutionSet};
use dexspace::ik::{IkMethod, IkOptions, IkSolver, TaskMask};
use dexspace::kinematics::tool_pose;
use dexspace::math::{Pose, Translation3, Vector3, euler_zyx};
use dexspace::model::{JointKind, JointValue, Model, SourceJoint};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Debug, Clone, Copy, ValueEnum)]
pub(crate) enum MaskArg {
    /// Position and orientation.
    Full,
    /// Position only.
    Position,
}

/// Solver settings on the command line.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct IkArgs {
    /// Position tolerance (m).
    #[arg(long, default_value_t = 1e-6)]
    pub(crate) tol_position: f64,
    /// Orientation tolerance (rad).
    #[arg(long, default_value_t = 1e-6)]
    pub(crate) tol_orientation: f64,
    /// Iteration limit per search.
    #[arg(long, default_value_t = IkOptions::default().max_iterations)]
    pub(crate) max_iterations: usize,
    /// Random starts (searches) per query; 0 still makes one search.
    #[arg(long, default_value_t = IkOptions::default().random_restarts)]
    pub(crate) restarts: usize,
    /// Which pose components to solve for.
    #[arg(long, value_enum, default_value = "full")]
    pub(crate) mask: MaskArg,
}

impl IkArgs {
    pub(crate) fn options(&self) -> Result<IkOptions> {
        let o = IkOptions {
            position_tolerance: self.tol_position,
            orientation_tolerance: self.tol_orientation,
            max_iterations: self.max_iterations,
            random_restarts: self.restarts,
            mask: match self.mask {
                MaskArg::Full => TaskMask::Full,
                MaskArg::Position => TaskMask::Position,
            },
            ..IkOptions::default()
        };
        o.validate()?;
        Ok(o)
    }
}

/// Parses `x,y,z,alpha,beta,gamma` (m, deg; Z-Y-X Euler) into `world_from_tool`.
pub(crate) fn parse_pose(text: &str) -> Result<Pose> {
    let [x, y, z, a, b, g] = parse_numbers::<6>(text, "--pose")?;
    Ok(Pose::from_parts(
        Translation3::new(x, y, z),
        euler_zyx(a.to_radians(), b.to_radians(), g.to_radians()),
    ))
}

/// `--ik`: which solver answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum IkMethodArg {
    /// Levenberg–Marquardt from random restarts (any chain).
    Numeric,
    /// Subproblem decomposition (6R chains that decompose); exit 2 otherwise.
    Analytic,
    /// Analytic where the chain decomposes (closed form or 1-D search), numeric
    /// elsewhere.
    Auto,
}

impl From<IkMethodArg> for IkMethod {
    fn from(m: IkMethodArg) -> IkMethod {
        match m {
            IkMethodArg::Numeric => IkMethod::Numeric,
            IkMethodArg::Analytic => IkMethod::Analytic,
            IkMethodArg::Auto => IkMethod::Auto,
        }
    }
}

/// The solver picked for a model.
enum Chosen<'m> {
    Numeric(IkSolver<'m>),
    Analytic(AnalyticIk<'m>),
}

/// Picks the solver for `--ik`; `analytic` on a chain that does not decompose (or
/// with a position-only task) is malformed input.
fn choose<'m>(model: &'m Model, method: IkMethod, options: &IkOptions) -> Result<Chosen<'m>> {
    let analytic = (options.mask == TaskMask::Full)
        .then(|| AnalyticIk::with_tolerances(model, options.position_tolerance, options.orientation_tolerance))
        .flatten();
    Ok(match (method, analytic) {
        (IkMethod::Auto, Some(a)) if a.chosen_by_auto() => Chosen::Analytic(a),
        (IkMethod::Numeric | IkMethod::Auto, _) => Chosen::Numeric(IkSolver::with_options(model, options)?),
        (IkMethod::Analytic, Some(a)) => Chosen::Analytic(a),
        (IkMethod::Analytic, None) => {
            let why = analytic_unavailable(model, (options.mask != TaskMask::Full).then_some("--mask full"));
            bail!("{why}")
        }
    })
}

/// Why `--ik analytic` cannot answer for `model`, as the one line `ik`, `map` and
/// `bench map` print; `not_pose` names the flag that asks for the full pose when
/// the task is not it.
pub(crate) fn analytic_unavailable(model: &Model, not_pose: Option<&str>) -> String {
    let why = if let Some(flag) = not_pose {
        format!("the analytic solver solves full poses only ({flag})")
    } else {
        format!(
            "robot `{}` ({} free joints: {}) has no analytic decomposition: it needs 6 revolute joints with a spherical wrist, three parallel axes, or two intersecting pairs (axes 2∩3 and 5∩6, read either way)",
            model.name(),
            model.dof(),
            dexspace::ik::analytic::describe_model_axes(model).unwrap_or_else(|| "not a 6R chain".into())
        )
    };
    format!("--ik analytic: {why}; use --ik numeric or --ik auto")
}

/// The one-line reason `--ik analytic` cannot decide an axis map of `model`.
pub(crate) fn axis_analytic_unavailable(model: &Model) -> String {
    format!(
        "--ik analytic: robot `{}` ({} free joints) has no analytic solver for --task axis: it needs 5 revolute joints \
         whose chain, with a roll joint about the tool z axis appended, decomposes (e.g. a UR-type arm with joint 6 \
         locked); use --ik numeric or --ik auto",
        model.name(),
        model.dof()
    )
}

#[derive(Debug, clap::Args)]
pub(crate) struct IkCmd {
    #[command(flatten)]
    robot: RobotArgs,
    /// Target tool pose `x,y,z,alpha,beta,gamma`: metres and degrees, R = Rz(alpha)·Ry(beta)·Rx(gamma).
    #[arg(long, allow_hyphen_values = true)]
    pose: String,
    /// Seed of the random restarts.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    ik: IkArgs,
    /// Solver: numeric (LM), analytic (subproblem decomposition, every solution) or
    /// auto (analytic where the chain decomposes, numeric elsewhere).
    #[arg(long = "ik", value_enum, default_value = "auto")]
    method: IkMethodArg,
    /// Print every solution as a JSON array (numeric: the distinct solutions found
    /// by independent searches from each restart).
    #[arg(long)]
    all: bool,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// A full joint vector (every joint of the robot file) in degrees for revolute and
/// metres for prismatic joints (the JSON `q_deg`).
fn full_display(model: &Model, full: &[f64]) -> Vec<f64> {
    model
        .source_joints()
        .iter()
        .zip(full)
        .map(|(j, v)| {
            if j.kind == JointKind::Revolute {
                v.to_degrees()
            } else {
                *v
            }
        })
        .collect()
}

/// One solution of `ik --all`, its errors measured by FK. `q` and `q_deg` hold every
/// joint of the robot file (locked ones at their lock values, see `joints`); `q_free`
/// the free joints the solver moved.
#[derive(Debug, Serialize)]
struct SolutionOut {
    q_deg: Vec<f64>,
    q: Vec<f64>,
    q_free: Vec<f64>,
    position_error: f64,
    orientation_error: f64,
}

fn solution_out(model: &Model, target: &Pose, q: &[f64]) -> SolutionOut {
    let reached = tool_pose(model, q);
    let full = model.full_configuration(q);
    SolutionOut {
        q_deg: full_display(model, &full),
        q: full,
        q_free: q.to_vec(),
        position_error: (target.translation.vector - reached.translation.vector).norm(),
        orientation_error: dexspace::math::rotation_distance(&target.rotation, &reached.rotation),
    }
}

/// The answer of `ik` (one solution). `q`/`q_deg`: every joint of the robot file, in
/// file order (`joints` names them and marks the locked ones); `q_free`: the free joints.
#[derive(Debug, Serialize)]
struct IkOut {
    method: IkMethod,
    converged: bool,
    joints: Vec<SourceJoint>,
    q_deg: Vec<f64>,
    q: Vec<f64>,
    q_free: Vec<f64>,
    position_error: f64,
    orientation_error: f64,
    iterations: usize,
    searches: usize,
    /// Number of solutions (analytic: all within the limits; numeric: 1 or 0).
    solutions: usize,
    micros: f64,
    reached: serde_json::Value,
}

/// The shortest joint vector (largest |q_i| smallest, then the sum of squares).
fn nearest_zero(solutions: &[[f64; 6]]) -> Option<&[f64; 6]> {
    let key = |q: &[f64; 6]| {
        let max = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        (max, q.iter().map(|v| v * v).sum::<f64>())
    };
    solutions
        .iter()
        .min_by(|a, b| key(a).partial_cmp(&key(b)).unwrap_or(std::cmp::Ordering::Equal))
}

impl IkCmd {
    pub(crate) fn run(self) -> Result<ExitCode> {
        let model = self.robot.load()?;
        let target = parse_pose(&self.pose)?;
        let options = self.ik.options()?;
        match choose(&model, self.method.into(), &options)? {
            Chosen::Analytic(ik) => self.run_analytic(&model, &ik, &target),
            Chosen::Numeric(solver) => self.run_numeric(&model, solver, &target),
        }
    }

    fn run_analytic(&self, model: &Model, ik: &AnalyticIk, target: &Pose) -> Result<ExitCode> {
        let mut set = SolutionSet::new();
        let started = Instant::now();
        ik.solve_all(target, &mut set);
        let micros = started.elapsed().as_secs_f64() * 1e6;
        if self.all {
            let all: Vec<SolutionOut> = set.solutions().iter().map(|q| solution_out(model, target, q)).collect();
            outln!("{}", serde_json::to_string(&all)?);
            return Ok(exit_for(!set.is_empty()));
        }
        let best: Vec<f64> = match nearest_zero(set.solutions()) {
            Some(q) => q.to_vec(),
            None => set
                .best_residual()
                .map(|(_, q)| q.to_vec())
                .unwrap_or_else(|| vec![0.0; 6]),
        };
        let one = solution_out(model, target, &best);
        let converged = !set.is_empty();
        if self.json {
            let out = IkOut {
                method: IkMethod::Analytic,
                converged,
                joints: model.source_joints(),
                q_deg: one.q_deg,
                q: one.q,
                q_free: one.q_free,
                position_error: one.position_error,
                orientation_error: one.orientation_error,
                iterations: 0,
                searches: 0,
                solutions: set.len(),
                micros,
                reached: pose_json(&tool_pose(model, &best)),
            };
            outln!("{}", serde_json::to_string(&out)?);
        } else {
            if converged {
                outln!(
                    "{} solutions ({} distinct modulo 360°, analytic: {}, {micros:.1} µs); the one nearest q = 0 (--all lists every one):",
                    set.len(),
                    set.branches().len(),
                    ik.describe()
                );
            } else {
                outln!(
                    "no solution: out of reach (analytic: {}); best least-squares candidate: position error {:.3e} m, orientation error {:.3e} rad{}",
                    ik.describe(),
                    one.position_error,
                    one.orientation_error,
                    if set.outside_limits() > 0 {
                        format!(" ({} exact solutions outside the joint limits)", set.outside_limits())
                    } else {
                        String::new()
                    }
                );
            }
            print_joints(model, &best, one.position_error, one.orientation_error);
        }
        Ok(exit_for(converged))
    }

    fn run_numeric(&self, model: &Model, mut solver: IkSolver, target: &Pose) -> Result<ExitCode> {
        if self.all {
            // Independent searches, one per restart, each from its own start.
            let mut single = solver.options().clone();
            let searches = single.random_restarts.max(1);
            single.random_restarts = 0;
            let mut one = IkSolver::with_options(model, &single)?;
            let mut found: Vec<Vec<f64>> = Vec::new();
            for s in 0..searches {
                let sol = one.solve_configured_seeded(target, &[], self.seed.wrapping_add(s as u64))?;
                let new = !found
                    .iter()
                    .any(|f| f.iter().zip(&sol.q).all(|(a, b)| (a - b).abs() < NUMERIC_SAME_SOLUTION));
                if sol.converged && new {
                    found.push(sol.q);
                }
            }
            let all: Vec<SolutionOut> = found.iter().map(|q| solution_out(model, target, q)).collect();
            outln!("{}", serde_json::to_string(&all)?);
            return Ok(exit_for(!found.is_empty()));
        }
        let started = Instant::now();
        let sol = solver.solve_configured_seeded(target, &[], self.seed)?;
        let micros = started.elapsed().as_secs_f64() * 1e6;
        if self.json {
            let one = solution_out(model, target, &sol.q);
            let out = IkOut {
                method: IkMethod::Numeric,
                converged: sol.converged,
                joints: model.source_joints(),
                q_deg: one.q_deg,
                q: one.q,
                q_free: one.q_free,
                position_error: sol.position_error,
                orientation_error: sol.orientation_error,
                iterations: sol.iterations,
                searches: sol.searches,
                solutions: sol.converged as usize,
                micros,
                reached: pose_json(&tool_pose(model, &sol.q)),
            };
            outln!("{}", serde_json::to_string(&out)?);
        } else {
            if sol.converged {
                outln!(
                    "solution found ({} searches, {} iterations, {:.1} µs)",
                    sol.searches,
                    sol.iterations,
                    micros
                );
            } else {
                outln!(
                    "no solution: best position error {:.3e} m, orientation error {:.3e} rad after {} searches ({} iterations)",
                    sol.position_error,
                    sol.orientation_error,
                    sol.searches,
                    sol.iterations
                );
            }
            print_joints(model, &sol.q, sol.position_error, sol.orientation_error);
        }
        Ok(exit_for(sol.converged))
    }
}

/// Two numeric solutions closer than this (rad or m, every joint) are one.
const NUMERIC_SAME_SOLUTION: f64 = 1e-4;

fn exit_for(found: bool) -> ExitCode {
    if found { ExitCode::SUCCESS } else { ExitCode::from(1) }
}

fn print_joints(model: &Model, q: &[f64], position_error: f64, orientation_error: f64) {
    for (j, raw) in model.joints().iter().zip(q) {
        outln!(
            "  {:>2} {:<10} {:>12.6}   ({raw:.9})",
            j.source_index + 1,
            j.name,
            JointValue::new(j.kind, *raw)
        );
    }
    outln!("position error     {position_error:.3e} m");
    outln!("orientation error  {orientation_error:.3e} rad");
    outln!("reached pose:");
    print_pose(&tool_pose(model, q));
}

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
    #[arg(long = "ik", value_enum, default_value = "numeric")]
    method: IkMethodArg,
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
    /// Numeric: converged; analytic: the generating configuration is among the solutions.
    success_rate: f64,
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
    let reach: f64 = 10.0 * max_reach(model);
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

/// Two analytic joint vectors closer than this (rad, modulo 2π) are the same.
const ANALYTIC_SAME_SOLUTION: f64 = 1e-7;

/// Spreads the per-target seeds of the numeric benchmark (the 64-bit golden ratio).
const TARGET_SEED_SALT: u64 = 0x9E37_79B9_7F4A_7C15;

/// What `bench ik` measured: times (µs) and counts over the targets, times over the
/// unreachable targets.
#[derive(Default)]
struct Tally {
    times: Vec<f64>,
    far_times: Vec<f64>,
    ok: usize,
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
fn time_analytic(ik: &AnalyticIk, targets: &[(Vec<f64>, Pose)], far: &[Pose]) -> Result<Tally> {
    let mut tally = Tally::default();
    let mut set = SolutionSet::new();
    for (q, t) in targets {
        let start = Instant::now();
        ik.solve_all(t, &mut set);
        tally.times.push(start.elapsed().as_secs_f64() * 1e6);
        tally.solutions += set.len();
        let found = set.solutions().iter().any(|s| {
            s.iter()
                .zip(q)
                .all(|(a, b)| dexspace::math::wrap_angle(a - b).abs() < ANALYTIC_SAME_SOLUTION)
        });
        tally.ok += found as usize;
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

impl BenchIkCmd {
    pub(crate) fn run(self) -> Result<ExitCode> {
        let model = self.robot.load()?;
        if self.targets == 0 {
            bail!("--targets 0: need at least one target");
        }
        let options = self.ik.options()?;
        let chosen = choose(&model, self.method.into(), &options)?;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.seed);
        let targets = bench_targets(&model, self.targets, &mut rng);
        let far = far_targets(&model, self.unreachable, &mut rng);
        let (method, classification, mut tally) = match chosen {
            Chosen::Numeric(mut solver) => (
                IkMethod::Numeric,
                None,
                time_numeric(&mut solver, &targets, &far, self.seed)?,
            ),
            Chosen::Analytic(ik) => (
                IkMethod::Analytic,
                Some(ik.describe()),
                time_analytic(&ik, &targets, &far)?,
            ),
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
            outln!("{}", serde_json::to_string(&summary)?);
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

/// An upper bound on the distance from the base origin to the tool (m): the sum
/// of joint-origin and tool translations plus prismatic ranges.
pub(crate) fn max_reach(model: &Model) -> f64 {
    let mut r = model.tool().translation.vector.norm();
    for j in model.joints() {
        r += j.origin.translation.vector.norm();
        if j.kind == JointKind::Prismatic {
            r += j.limits.lower.abs().max(j.limits.upper.abs()) + j.offset.abs();
        }
    }
    r + model.base().translation.vector.norm()
}
