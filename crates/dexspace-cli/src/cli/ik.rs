//! `ik` and `bench ik`.

use super::args::{RobotArgs, named, parse_numbers};
use super::collision::CollisionArgs;
use super::kin::axis_decomposition;
use super::kin::{pose_json, print_pose};
use crate::cli::out;
use anyhow::{Result, anyhow, bail};
use dexspace::collision::Checker;
use dexspace::ik::analytic::axis::AxisChain;
use dexspace::ik::analytic::{AnalyticIk, SolutionSet};
use dexspace::ik::free::{Filtered, filter_free, solve_free};
use dexspace::ik::{self, IkMethod, IkOptions, IkSolver, SolverUnavailable, SolverUse, TaskMask};
use dexspace::kinematics::tool_pose;
use dexspace::math::{Pose, Translation3, Vector3, axis_angle, euler_zyx};
use dexspace::model::{JointKind, JointValue, Model, SourceJoint};
use serde::Serialize;
use std::process::ExitCode;
use std::time::Instant;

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
    /// Which pose components to solve for: `full` (position and orientation),
    /// `position` (position only) or `axis` (position and the tool z axis, the roll
    /// about it free, 5 constraints: drilling, welding, spraying).
    #[arg(long, value_parser = named::<TaskMask>(), default_value_t = TaskMask::Full)]
    pub(crate) mask: TaskMask,
}

impl IkArgs {
    pub(crate) fn options(&self) -> Result<IkOptions> {
        let o = IkOptions {
            position_tolerance: self.tol_position,
            orientation_tolerance: self.tol_orientation,
            max_iterations: self.max_iterations,
            random_restarts: self.restarts,
            mask: self.mask,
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

/// The solver picked for a model, built.
pub(crate) enum Chosen<'m> {
    Numeric(IkSolver<'m>),
    Analytic(AnalyticIk<'m>),
    /// The axis task's analytic solver: the 6R chain with the virtual tool roll.
    Axis(AxisChain),
}

/// The solver for `--ik` ([`dexspace::ik::choose`]); `analytic` where it cannot answer
/// is malformed input.
pub(crate) fn choose<'m>(model: &'m Model, method: IkMethod, options: &IkOptions) -> Result<Chosen<'m>> {
    Ok(
        match ik::choose(model, method, options, SolverUse::Queries)
            .map_err(|e| anyhow!(unavailable(&e, options.mask)))?
        {
            ik::Chosen::Numeric => Chosen::Numeric(IkSolver::with_options(model, options)?),
            ik::Chosen::Analytic(a) => Chosen::Analytic(a),
            ik::Chosen::Axis(chain) => Chosen::Axis(chain),
        },
    )
}

/// The one line `ik` and `bench ik` print when `--ik analytic` cannot answer the
/// task of `--mask`.
fn unavailable(why: &SolverUnavailable, mask: TaskMask) -> String {
    format!("--ik analytic --mask {mask}: {why}; use --ik numeric or --ik auto")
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
    #[command(flatten)]
    collision: CollisionArgs,
    /// Solver: numeric (LM), analytic (subproblem decomposition, every solution) or
    /// auto (analytic where the chain decomposes, numeric elsewhere).
    #[arg(long = "ik", value_parser = named::<IkMethod>(), default_value_t = IkMethod::Auto)]
    method: IkMethod,
    /// Print every solution as a JSON array (numeric: the distinct solutions found
    /// by independent searches from each restart); with collision checks only the
    /// collision-free ones, the count of the others on stderr.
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
/// the free joints the solver moved. `singular`: the analytic pose task found a
/// singular spherical wrist here (axes 4 and 6 collinear), so this solution stands
/// for a continuum of them: its point nearest q = 0 within the limits. Always false
/// for the numeric solver and the axis task, which do not test for it.
#[derive(Debug, Serialize)]
struct SolutionOut {
    q_deg: Vec<f64>,
    q: Vec<f64>,
    q_free: Vec<f64>,
    position_error: f64,
    orientation_error: f64,
    singular: bool,
}

/// `q`'s errors at `target` (FK): position (m) and orientation (rad; for the axis
/// task the angle between the tool z axes).
fn solution_out(model: &Model, target: &Pose, q: &[f64], mask: TaskMask) -> SolutionOut {
    let reached = tool_pose(model, q);
    let full = model.full_configuration(q);
    let orientation_error = if mask == TaskMask::Axis {
        axis_angle(&(target.rotation * Vector3::z()), &(reached.rotation * Vector3::z()))
    } else {
        dexspace::math::rotation_distance(&target.rotation, &reached.rotation)
    };
    SolutionOut {
        q_deg: full_display(model, &full),
        q: full,
        q_free: q.to_vec(),
        position_error: (target.translation.vector - reached.translation.vector).norm(),
        orientation_error,
        singular: false,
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
    /// With collision checks: solutions dropped because they collide (analytic:
    /// of every solution; numeric: converged searches whose solution collided).
    #[serde(skip_serializing_if = "Option::is_none")]
    dropped_in_collision: Option<usize>,
    /// The contact of the first dropped solution, in words.
    #[serde(skip_serializing_if = "Option::is_none")]
    contact: Option<String>,
}

/// The collision checks of one `ik` run: the checker and what it dropped.
struct Checks {
    checker: Option<Checker>,
}

impl Checks {
    /// `solutions` without the colliding ones (all of them without a checker).
    fn filter(&self, model: &Model, solutions: Vec<Vec<f64>>) -> Filtered {
        match &self.checker {
            Some(c) => filter_free(c, &mut c.scratch(), model, solutions),
            None => Filtered {
                kept: (0..solutions.len()).collect(),
                free: solutions,
                dropped: 0,
                first_contact: None,
            },
        }
    }

    /// The JSON fields: `None` without a checker.
    fn json(&self, dropped: usize, contact: Option<&dexspace::collision::Contact>) -> (Option<usize>, Option<String>) {
        match &self.checker {
            Some(c) => (Some(dropped), contact.map(|k| c.describe(k))),
            None => (None, None),
        }
    }

    /// The stderr line of `ik --all` with a checker.
    fn note_all(&self, kept: usize, f: &Filtered) {
        if let Some(c) = &self.checker {
            let first = f
                .first_contact
                .as_ref()
                .map(|k| format!(" (the first: {})", c.describe(k)))
                .unwrap_or_default();
            errln!(
                "collision ({}): dropped_in_collision: {} of {} solutions{first}",
                c.mode(),
                f.dropped,
                kept + f.dropped
            );
        }
    }
}

/// The shortest joint vector (largest |q_i| smallest, then the sum of squares).
fn nearest_zero(solutions: &[Vec<f64>]) -> Option<&Vec<f64>> {
    let key = |q: &Vec<f64>| {
        let max = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        (max, q.iter().map(|v| v * v).sum::<f64>())
    };
    solutions
        .iter()
        .min_by(|a, b| key(a).partial_cmp(&key(b)).unwrap_or(std::cmp::Ordering::Equal))
}

/// What an analytic solver answered for one target.
struct AnalyticAnswer {
    /// Every solution within the limits (free joints, rad or m).
    solutions: Vec<Vec<f64>>,
    /// Per solution: a singular wrist's representative ([`AnalyticIk::wrist_singular`]).
    singular: Vec<bool>,
    /// How many of them differ modulo 360°.
    distinct: usize,
    /// Exact solutions outside the joint limits.
    outside_limits: usize,
    /// The best least-squares candidate (when there is no solution).
    best_rejected: Option<Vec<f64>>,
    /// The decomposition in words.
    describe: String,
    micros: f64,
}

impl AnalyticAnswer {
    /// The pose task on a 6R chain.
    fn pose(ik: &AnalyticIk, target: &Pose) -> AnalyticAnswer {
        let mut set = SolutionSet::new();
        let started = Instant::now();
        ik.solve_all_near(target, None, &mut set);
        let micros = started.elapsed().as_secs_f64() * 1e6;
        AnalyticAnswer {
            solutions: set.solutions().iter().map(|q| q.to_vec()).collect(),
            singular: set.solutions().iter().map(|q| ik.wrist_singular(q)).collect(),
            distinct: set.branches().len(),
            outside_limits: set.outside_limits(),
            best_rejected: set.best_residual().map(|(_, q)| q.to_vec()),
            describe: ik.describe(),
            micros,
        }
    }

    /// The axis task (`target`'s position and z axis) of a 5-joint chain, by the
    /// 6R chain with the virtual roll (whose value is dropped).
    fn axis(model: &Model, chain: &AxisChain, options: &IkOptions, target: &Pose) -> Result<AnalyticAnswer> {
        let Some(ik) = chain.solver(options.position_tolerance, options.orientation_tolerance) else {
            bail!("internal check failed: validated tolerances refused by the axis solver");
        };
        let (position, direction) = (target.translation.vector, target.rotation * Vector3::z());
        let (mut set, mut found) = (SolutionSet::new(), Vec::new());
        let started = Instant::now();
        ik.solve_all(&position, &direction, &mut set, &mut found);
        let micros = started.elapsed().as_secs_f64() * 1e6;
        Ok(AnalyticAnswer {
            solutions: found.iter().map(|q| q.to_vec()).collect(),
            singular: vec![false; found.len()],
            distinct: set.branches().len(),
            outside_limits: set.outside_limits(),
            best_rejected: set.best_residual().map(|(_, q)| q[..5].to_vec()),
            describe: axis_decomposition(model).unwrap_or_else(|| ik.pose_solver().describe()),
            micros,
        })
    }
}

impl IkCmd {
    pub(crate) fn run(self) -> Result<ExitCode> {
        let model = self.robot.load()?;
        let checks = Checks {
            checker: self.collision.checker(&self.robot, &self.robot.load_healthy()?)?,
        };
        let target = parse_pose(&self.pose)?;
        let options = self.ik.options()?;
        let mut answer = match choose(&model, self.method, &options)? {
            Chosen::Analytic(ik) => AnalyticAnswer::pose(&ik, &target),
            Chosen::Axis(chain) => AnalyticAnswer::axis(&model, &chain, &options, &target)?,
            Chosen::Numeric(solver) => return self.run_numeric(&model, solver, &target, options.mask, &checks),
        };
        let f = checks.filter(&model, std::mem::take(&mut answer.solutions));
        answer.singular = f.kept.iter().map(|&i| answer.singular[i]).collect();
        answer.solutions = f.free.clone();
        self.report_analytic(&model, &target, options.mask, &answer, &checks, &f)
    }

    fn report_analytic(
        &self,
        model: &Model,
        target: &Pose,
        mask: TaskMask,
        a: &AnalyticAnswer,
        checks: &Checks,
        f: &Filtered,
    ) -> Result<ExitCode> {
        let converged = !a.solutions.is_empty();
        let (dropped_in_collision, contact) = checks.json(f.dropped, f.first_contact.as_ref());
        if self.all {
            let all: Vec<SolutionOut> = a
                .solutions
                .iter()
                .zip(&a.singular)
                .map(|(q, &singular)| SolutionOut {
                    singular,
                    ..solution_out(model, target, q, mask)
                })
                .collect();
            out::json(&all, false)?;
            checks.note_all(all.len(), f);
            return Ok(exit_for(converged));
        }
        if !converged && f.dropped > 0 && !self.json {
            outln!(
                "no collision-free solution: all {} solutions within the limits collide (the first: {}; analytic: {})",
                f.dropped,
                contact.as_deref().unwrap_or("?"),
                a.describe
            );
            return Ok(exit_for(false));
        }
        let best: Vec<f64> = nearest_zero(&a.solutions)
            .or(a.best_rejected.as_ref())
            .cloned()
            .unwrap_or_else(|| vec![0.0; model.dof()]);
        let one = solution_out(model, target, &best, mask);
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
                solutions: a.solutions.len(),
                micros: a.micros,
                reached: pose_json(&tool_pose(model, &best)),
                dropped_in_collision,
                contact,
            };
            out::json(&out, false)?;
            return Ok(exit_for(converged));
        }
        print_analytic(model, mask, a, (f.dropped, contact.as_deref()), &best, &one);
        Ok(exit_for(converged))
    }

    fn run_numeric(
        &self,
        model: &Model,
        mut solver: IkSolver,
        target: &Pose,
        mask: TaskMask,
        checks: &Checks,
    ) -> Result<ExitCode> {
        if self.all {
            return self.list_numeric(model, &solver, target, mask, checks);
        }
        let started = Instant::now();
        let (sol, free, collided, contact) = match &checks.checker {
            Some(c) => {
                let r = solve_free(&mut solver, c, &mut c.scratch(), target, self.seed)?;
                (r.solution, r.free, r.collided, r.contact)
            }
            None => {
                let sol = solver.solve_configured_seeded(target, &[], self.seed)?;
                let converged = sol.converged;
                (sol, converged, 0, None)
            }
        };
        let micros = started.elapsed().as_secs_f64() * 1e6;
        let (dropped_in_collision, contact) = checks.json(collided, contact.as_ref());
        if self.json {
            let one = solution_out(model, target, &sol.q, mask);
            let out = IkOut {
                method: IkMethod::Numeric,
                converged: free,
                joints: model.source_joints(),
                q_deg: one.q_deg,
                q: one.q,
                q_free: one.q_free,
                position_error: sol.position_error,
                orientation_error: sol.orientation_error,
                iterations: sol.iterations,
                searches: sol.searches,
                solutions: free as usize,
                micros,
                reached: pose_json(&tool_pose(model, &sol.q)),
                dropped_in_collision,
                contact,
            };
            out::json(&out, false)?;
            return Ok(exit_for(free));
        }
        print_numeric(model, mask, &sol, (free, collided, contact.as_deref()), micros);
        Ok(exit_for(free))
    }

    /// `ik --all` with the numerical solver: independent searches, one per restart,
    /// each from its own start; the distinct converged (and collision-free) solutions
    /// as a JSON array.
    fn list_numeric(
        &self,
        model: &Model,
        solver: &IkSolver,
        target: &Pose,
        mask: TaskMask,
        checks: &Checks,
    ) -> Result<ExitCode> {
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
        let f = checks.filter(model, found);
        let all: Vec<SolutionOut> = f.free.iter().map(|q| solution_out(model, target, q, mask)).collect();
        out::json(&all, false)?;
        checks.note_all(all.len(), &f);
        Ok(exit_for(!all.is_empty()))
    }
}

/// The text answer of an analytic solver: the count of solutions and the one nearest
/// q = 0 (`best`, its errors in `one`), or why there is none. `dropped` is how many
/// solutions collided, `contact` the first one's contact.
fn print_analytic(
    model: &Model,
    mask: TaskMask,
    a: &AnalyticAnswer,
    (dropped, contact): (usize, Option<&str>),
    best: &[f64],
    one: &SolutionOut,
) {
    if !a.solutions.is_empty() {
        outln!(
            "{} solutions ({} distinct modulo 360°, analytic: {}, {:.1} µs); the one nearest q = 0 (--all lists every one):",
            a.solutions.len(),
            a.distinct,
            a.describe,
            a.micros
        );
        if dropped > 0 {
            outln!(
                "dropped_in_collision: {} more collide (the first: {})",
                dropped,
                contact.unwrap_or("?")
            );
        }
    } else {
        outln!(
            "no solution: out of reach (analytic: {}); best least-squares candidate: position error {:.3e} m, {} {:.3e} rad{}",
            a.describe,
            one.position_error,
            orientation_label(mask),
            one.orientation_error,
            if a.outside_limits > 0 {
                format!(" ({} exact solutions outside the joint limits)", a.outside_limits)
            } else {
                String::new()
            }
        );
    }
    print_joints(model, best, one.position_error, one.orientation_error, mask);
}

/// The text answer of the numerical solver: the solution found (`free`: converged and
/// collision-free), the collided one, or the best failed search; `collided` solutions
/// collided first, `contact` the first one's contact.
fn print_numeric(
    model: &Model,
    mask: TaskMask,
    sol: &ik::IkSolution,
    (free, collided, contact): (bool, usize, Option<&str>),
    micros: f64,
) {
    if free {
        outln!(
            "solution found ({} searches, {} iterations, {:.1} µs)",
            sol.searches,
            sol.iterations,
            micros
        );
        if collided > 0 {
            outln!(
                "dropped_in_collision: {collided} converged solutions collided first (the first: {})",
                contact.unwrap_or("?")
            );
        }
    } else if sol.converged {
        outln!(
            "no collision-free solution: all {collided} converged solutions of {} searches collide (the first: {}); \
             the first of them:",
            sol.searches,
            contact.unwrap_or("?")
        );
    } else {
        outln!(
            "no solution: best position error {:.3e} m, {} {:.3e} rad after {} searches ({} iterations)",
            sol.position_error,
            orientation_label(mask),
            sol.orientation_error,
            sol.searches,
            sol.iterations
        );
    }
    print_joints(model, &sol.q, sol.position_error, sol.orientation_error, mask);
}

/// Two numeric solutions closer than this (rad or m, every joint) are one.
const NUMERIC_SAME_SOLUTION: f64 = 1e-4;

fn exit_for(found: bool) -> ExitCode {
    if found { ExitCode::SUCCESS } else { ExitCode::from(1) }
}

/// What the orientation error measures for `mask`.
fn orientation_label(mask: TaskMask) -> &'static str {
    if mask == TaskMask::Axis {
        "tool z axis error"
    } else {
        "orientation error"
    }
}

fn print_joints(model: &Model, q: &[f64], position_error: f64, orientation_error: f64, mask: TaskMask) {
    for (j, raw) in model.joints().iter().zip(q) {
        outln!(
            "  {:>2} {:<10} {:>12.6}   ({raw:.9})",
            j.source_index + 1,
            j.name,
            JointValue::new(j.kind, *raw)
        );
    }
    outln!("position error     {position_error:.3e} m");
    outln!("{:<18} {orientation_error:.3e} rad", orientation_label(mask));
    outln!("reached pose:");
    print_pose(&tool_pose(model, q));
}
