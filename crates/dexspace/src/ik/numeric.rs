//! Numerical inverse kinematics: Levenberg–Marquardt on the geometric Jacobian.
//!
//! A target is a tool pose `world_from_tool`. Each *search* starts from one joint
//! vector and iterates damped least-squares steps
//! `dq = Jᵀ (J Jᵀ + λ I)⁻¹ e` (6×6 solve, stack only), where `e` stacks the
//! position error (m) and the angle-axis orientation error (rad, world frame);
//! a step is accepted when it lowers `½|e|²` (λ shrinks) and rejected otherwise
//! (λ grows). Joint values are wrapped by 2π towards the middle of their limits,
//! then clamped. A search ends on success, after `max_iterations`, or when it
//! stalls in a local minimum. Seeds given by the caller are tried first, then
//! random restarts drawn from a seeded generator.
//!
//! The axis task ([`TaskMask::Axis`]) keeps the position rows and replaces the
//! three orientation rows by two: with `z` the tool z axis, `d` the target's and
//! `(u, v)` an orthonormal basis of the plane orthogonal to `z`, the error is the
//! rotation vector `θ·(z × d)/|z × d|` (θ = ∠(z, d)) written in `(u, v)`, and the
//! Jacobian rows are `uᵀ J_ω`, `vᵀ J_ω`. Rotation about `z` moves neither, so
//! the roll is free and a 5-joint arm has a square system.
//!
//! Success is sharp: position error ≤ `position_tolerance` (m) and orientation
//! error ≤ `orientation_tolerance` (rad), re-checked with the exact errors at the
//! FK of the returned, within-limits `q` (not the loop's approximate residual). Not converging is a result
//! ([`IkSolution::converged`] is false), not an error.

use super::axis::{axis_error, project_axis_rows};
use crate::kinematics::{Data, FkPlan, Jacobian};
use crate::math::{Matrix3, Pose, Real, Vector3, Vector6, axis_angle, orientation_error};
use crate::model::Model;
use rand::Rng;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Which components of the pose error the solver drives to zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TaskMask {
    /// Position and orientation (6 constraints).
    #[default]
    Full,
    /// Position only (3 constraints); orientation is free.
    Position,
    /// Position and the tool z axis (5 constraints): the tool z axis must point
    /// along the target's z axis (the third column of its rotation); the roll
    /// about that axis is free. The orientation error is the angle between the two
    /// z axes.
    Axis,
}

crate::names::named_enum!(TaskMask, "task mask", {
    TaskMask::Full => "full",
    TaskMask::Position => "position",
    TaskMask::Axis => "axis",
});

/// Solver settings. Tolerances are absolute: metres and radians.
#[derive(Debug, Clone, PartialEq)]
pub struct IkOptions {
    /// Largest accepted position error (m). Default 1e-6.
    pub position_tolerance: Real,
    /// Largest accepted orientation error (rad). Default 1e-6.
    pub orientation_tolerance: Real,
    /// Iteration limit of one search. Default 100.
    pub max_iterations: usize,
    /// Random starts tried after the caller's seeds. Default 30. A query always
    /// makes at least one search: with no seeds and 0 restarts, one random start.
    pub random_restarts: usize,
    /// Which error components to solve for. Default [`TaskMask::Full`].
    pub mask: TaskMask,
    /// Largest joint change of one step (rad or m), guarding against wild steps
    /// near singularities. Default 0.8.
    pub max_step: Real,
    /// A search is abandoned after this many consecutive iterations that lower the
    /// error by less than 0.1 % (a local minimum). Default 6.
    pub stall_iterations: usize,
    /// A search is abandoned when, after `progress_window` iterations, the error
    /// energy `½|e|²` is still above `progress_ratio` times its value
    /// `progress_window` iterations earlier (slow progress far from a solution).
    /// 0 disables the check. Default 0.
    pub progress_window: usize,
    /// See `progress_window`. Default 0.5.
    pub progress_ratio: Real,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            position_tolerance: 1e-6,
            orientation_tolerance: 1e-6,
            max_iterations: 100,
            random_restarts: 30,
            mask: TaskMask::Full,
            max_step: 0.8,
            stall_iterations: 6,
            progress_window: 0,
            progress_ratio: 0.5,
        }
    }
}

impl IkOptions {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), IkError> {
        let bad = |field: &'static str, value: String| Err(IkError::Option { field, value });
        if !(self.position_tolerance > 0.0 && self.position_tolerance.is_finite()) {
            return bad("position_tolerance", self.position_tolerance.to_string());
        }
        if !(self.orientation_tolerance > 0.0 && self.orientation_tolerance.is_finite()) {
            return bad("orientation_tolerance", self.orientation_tolerance.to_string());
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", "0".into());
        }
        if !(self.max_step > 0.0 && self.max_step.is_finite()) {
            return bad("max_step", self.max_step.to_string());
        }
        if self.stall_iterations == 0 {
            return bad("stall_iterations", "0".into());
        }
        Ok(())
    }
}

/// The outcome of an IK query.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Best joint vector found (within limits); a solution when `converged`.
    pub q: Vec<Real>,
    /// Whether both tolerances are met at `q` (checked by FK).
    pub converged: bool,
    /// Position error at `q` (m).
    pub position_error: Real,
    /// Orientation error at `q` (rad): the angle of the rotation between target
    /// and tool, or for [`TaskMask::Axis`] the angle between their z axes. For
    /// [`TaskMask::Position`] it is measured, just not required.
    pub orientation_error: Real,
    /// Iterations over all searches.
    pub iterations: usize,
    /// Searches started (seeds plus random restarts).
    pub searches: usize,
}

/// Bad input to the solver.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum IkError {
    /// A seed has the wrong number of values or a non-finite value.
    #[error("ik: seed {index}: {message}")]
    Seed {
        /// Which seed.
        index: usize,
        /// What is wrong.
        message: String,
    },
    /// The target pose is not finite.
    #[error("ik: target pose is not finite")]
    Target,
    /// An option has an invalid value.
    #[error("ik: option `{field}` has invalid value {value}")]
    Option {
        /// The option.
        field: &'static str,
        /// The value.
        value: String,
    },
}

/// Reusable solver state for one model (one per thread). Holds all scratch, so
/// the iteration loop does not allocate.
#[derive(Debug, Clone)]
pub struct IkSolver<'m> {
    model: &'m Model,
    /// The model's FK in its cheapest form, built once (boxed: it holds two
    /// poses, and the solver sits in enums next to smaller solvers).
    plan: Box<FkPlan>,
    /// Options checked once by [`IkSolver::with_options`] (defaults for [`IkSolver::new`]).
    options: IkOptions,
    /// FK scratch of the current point (`data[current]`, always the FK of `q`) and
    /// of the candidate (`data[1 − current]`); accepting a step flips `current`.
    data: [Data; 2],
    current: usize,
    /// Per joint `(lower, upper, middle)` of the limits and whether it is revolute,
    /// packed for [`project`] and the active set.
    bounds: Vec<Bounds>,
    q: Vec<Real>,
    q_new: Vec<Real>,
    best_q: Vec<Real>,
    dq: Vec<Real>,
    /// The Jacobian with its orientation rows projected for [`TaskMask::Axis`]
    /// (rows 3 and 4: `uᵀ J_ω`, `vᵀ J_ω`; row 5 unused).
    projected: Jacobian,
    /// `J Jᵀ` of the current Jacobian, reused while steps are rejected.
    normal: Normal,
    /// The largest diagonal entry of `J Jᵀ` at the start of the search (m² or
    /// rad²): the unit of the damping.
    diagonal_scale: Real,
}

/// Pose error of one evaluation.
#[derive(Debug, Clone, Copy)]
struct Residual {
    e: Vector6<Real>,
    position: Real,
    orientation: Real,
    energy: Real,
}

impl<'m> IkSolver<'m> {
    /// A solver for `model`.
    pub fn new(model: &'m Model) -> Self {
        let n = model.dof();
        IkSolver {
            model,
            plan: Box::new(FkPlan::new(model)),
            options: IkOptions::default(),
            data: [Data::new(model), Data::new(model)],
            current: 0,
            bounds: model.joints().iter().map(Bounds::of).collect(),
            q: vec![0.0; n],
            q_new: vec![0.0; n],
            best_q: vec![0.0; n],
            dq: vec![0.0; n],
            projected: Jacobian::zeros(n),
            normal: Normal::default(),
            diagonal_scale: 1.0,
        }
    }

    /// A solver for `model` with `options`, validated here once: the
    /// [`IkSolver::solve_configured`] queries do not check them again.
    pub fn with_options(model: &'m Model, options: &IkOptions) -> Result<Self, IkError> {
        options.validate()?;
        let mut solver = IkSolver::new(model);
        solver.options = options.clone();
        Ok(solver)
    }

    /// The model this solver works on.
    pub fn model(&self) -> &'m Model {
        self.model
    }

    /// The options of [`IkSolver::solve_configured`] (validated).
    pub fn options(&self) -> &IkOptions {
        &self.options
    }

    /// Solves for `target` with the solver's own (validated) options: tries each
    /// of `seeds`, then random restarts from `rng`, as [`IkSolver::solve`].
    pub fn solve_configured(
        &mut self,
        target: &Pose,
        seeds: &[&[Real]],
        rng: &mut Xoshiro256PlusPlus,
    ) -> Result<IkSolution, IkError> {
        check_query(target, seeds, self.model.dof())?;
        // Moved out while the searches borrow the solver mutably; put back below.
        let options = std::mem::take(&mut self.options);
        let mut iterations = 0;
        let mut searches = 0;
        let mut best: Option<Residual> = None;
        let mut best_pose = Pose::identity();
        // At least one search, so the answer never is a stale or unset `best_q`.
        let total = (seeds.len() + options.random_restarts).max(1);
        for s in 0..total {
            if s < seeds.len() {
                self.q.copy_from_slice(seeds[s]);
                self.project_q();
            } else {
                self.random_configuration(rng);
            }
            searches += 1;
            let (res, iters) = self.search(target, &options);
            iterations += iters;
            if best.is_none_or(|b| res.energy < b.energy) {
                best = Some(res);
                self.best_q.copy_from_slice(&self.q);
                best_pose = self.data[self.current].tool;
            }
            if self.meets(&res, &options) {
                break;
            }
        }
        let solution = self.verified(target, &best_pose, &options, iterations, searches);
        self.options = options;
        Ok(solution)
    }

    /// [`IkSolver::solve_configured`] with a generator seeded from `seed`.
    pub fn solve_configured_seeded(
        &mut self,
        target: &Pose,
        seeds: &[&[Real]],
        seed: u64,
    ) -> Result<IkSolution, IkError> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        self.solve_configured(target, seeds, &mut rng)
    }

    /// Solves for `target` with a generator seeded from `seed`.
    pub fn solve_seeded(
        &mut self,
        target: &Pose,
        seeds: &[&[Real]],
        options: &IkOptions,
        seed: u64,
    ) -> Result<IkSolution, IkError> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        self.solve(target, seeds, options, &mut rng)
    }

    /// Solves for `target` (`world_from_tool`): tries each of `seeds`, then up to
    /// `options.random_restarts` random starts from `rng`, and stops at the first
    /// converged search. Checks `options` on every call; a solver built by
    /// [`IkSolver::with_options`] and [`IkSolver::solve_configured`] checks them once.
    pub fn solve(
        &mut self,
        target: &Pose,
        seeds: &[&[Real]],
        options: &IkOptions,
        rng: &mut Xoshiro256PlusPlus,
    ) -> Result<IkSolution, IkError> {
        options.validate()?;
        let own = std::mem::replace(&mut self.options, options.clone());
        let result = self.solve_configured(target, seeds, rng);
        self.options = own;
        result
    }

    /// The answer at `best_q`, re-checked from `pose`, the FK there (the search
    /// evaluated it at that very vector: `data[current]` always holds the FK of
    /// `self.q`), with the exact errors, not the loop's approximate residual.
    fn verified(
        &self,
        target: &Pose,
        pose: &Pose,
        options: &IkOptions,
        iterations: usize,
        searches: usize,
    ) -> IkSolution {
        let position_error = (target.translation.vector - pose.translation.vector).norm();
        let orientation_error = match options.mask {
            TaskMask::Axis => axis_angle(
                &target.rotation.matrix().column(2).into_owned(),
                &pose.rotation.matrix().column(2).into_owned(),
            ),
            TaskMask::Full | TaskMask::Position => {
                orientation_error(target.rotation.matrix(), pose.rotation.matrix()).norm()
            }
        };
        let within_limits = self
            .model
            .joints()
            .iter()
            .zip(&self.best_q)
            .all(|(j, v)| j.limits.contains(*v, 0.0));
        let converged = within_limits
            && position_error <= options.position_tolerance
            && (options.mask == TaskMask::Position || orientation_error <= options.orientation_tolerance);
        IkSolution {
            q: self.best_q.clone(),
            converged,
            position_error,
            orientation_error,
            iterations,
            searches,
        }
    }

    fn meets(&self, r: &Residual, o: &IkOptions) -> bool {
        r.position <= o.position_tolerance && (o.mask == TaskMask::Position || r.orientation <= o.orientation_tolerance)
    }

    /// FK, Jacobian (projected for the axis task) and residual at `self.q`, into `data[current]`.
    fn evaluate_current(&mut self, target: &Pose, mask: TaskMask) -> Residual {
        let current = &mut self.data[self.current];
        let tool = self.plan.forward(current, &self.q);
        self.plan.jacobian(current);
        if mask == TaskMask::Axis {
            project_axis_rows(&current.jacobian, &tool, &mut self.projected);
        }
        self.normal.valid = false;
        residual(target, &tool, mask)
    }

    /// One LM search from `self.q`; leaves the best point in `self.q`.
    ///
    /// The damping follows Nielsen's rule (Madsen, Nielsen & Tingleff, "Methods for
    /// non-linear least squares problems", 2004, §3.2): it starts at
    /// [`INITIAL_DAMPING`] times the largest diagonal entry of `J Jᵀ`, so the first
    /// steps are scaled to the arm's size, and moves with the gain ratio ρ (actual
    /// over predicted decrease of `½|e|²`): an accepted step multiplies λ by
    /// `max(1/3, 1 − (2ρ − 1)³)`, a rejected one by ν, which doubles while steps are
    /// rejected.
    fn search(&mut self, target: &Pose, o: &IkOptions) -> (Residual, usize) {
        let mut res = self.evaluate_current(target, o.mask);
        let mut lambda = INITIAL_DAMPING * self.largest_normal_diagonal(o.mask);
        // `diagonal_scale` is at least `Real::EPSILON`: λ starts positive.
        let mut nu = NIELSEN_GROWTH;
        let mut stalled = 0;
        let mut iterations = 0;
        let mut window_start = res.energy;
        while iterations < o.max_iterations {
            if o.progress_window > 0 && iterations > 0 && iterations % o.progress_window == 0 {
                if res.energy > o.progress_ratio * window_start {
                    break;
                }
                window_start = res.energy;
            }
            if self.meets(&res, o) {
                break;
            }
            iterations += 1;
            let Some(largest) = self.active_set_step(&res.e, lambda, o.mask) else {
                lambda = lambda.max(Real::MIN_POSITIVE) * nu;
                nu *= 2.0;
                continue;
            };
            let scale = if largest > o.max_step {
                o.max_step / largest
            } else {
                1.0
            };
            let res_new = self.evaluate_candidate(target, o.mask, scale);
            if res_new.energy < res.energy {
                let decrease = res.energy - res_new.energy;
                stalled = if decrease < STALL_GAIN * res.energy {
                    stalled + 1
                } else {
                    0
                };
                let predicted = self.normal.predicted_decrease(&res.e, lambda, scale);
                let t = 2.0 * (decrease / predicted.max(Real::MIN_POSITIVE)) - 1.0;
                lambda *= (1.0 - t * t * t).max(NIELSEN_SHRINK_LIMIT);
                nu = NIELSEN_GROWTH;
                self.accept_candidate(o.mask);
                res = res_new;
            } else {
                stalled += 1;
                lambda *= nu;
                nu *= 2.0;
                if lambda > MAX_DAMPING * self.diagonal_scale {
                    break;
                }
            }
            if stalled >= o.stall_iterations {
                break;
            }
        }
        (res, iterations)
    }

    /// The largest diagonal entry of `J Jᵀ` over the mask's rows at the current
    /// point, at least `Real::EPSILON`; kept as the scale of [`MAX_DAMPING`].
    fn largest_normal_diagonal(&mut self, mask: TaskMask) -> Real {
        let (jacobian, rows) = match mask {
            TaskMask::Full => (&self.data[self.current].jacobian, 6),
            TaskMask::Axis => (&self.projected, 5),
            TaskMask::Position => (&self.data[self.current].jacobian, 3),
        };
        let mut d = [0.0 as Real; 6];
        for col in jacobian.as_slice().chunks_exact(6) {
            for r in 0..rows {
                d[r] += col[r] * col[r];
            }
        }
        self.diagonal_scale = d.iter().fold(Real::EPSILON, |m: Real, v| m.max(*v));
        self.diagonal_scale
    }

    /// The damped step into `self.dq` with an active set: joints resting on a limit
    /// that the step would push further out are left out of the solve, so the other
    /// joints take up the motion instead of the clamp bending the step. Returns the
    /// largest `|dq_k|`, `None` when the system is not positive definite.
    fn active_set_step(&mut self, e: &Vector6<Real>, lambda: Real, mask: TaskMask) -> Option<Real> {
        let jacobian = if mask == TaskMask::Axis {
            &self.projected
        } else {
            &self.data[self.current].jacobian
        };
        let largest = self.normal.step(jacobian, e, lambda, mask, 0, &mut self.dq)?;
        let mut blocked: u64 = 0;
        for (k, (b, (&qk, &dk))) in self.bounds.iter().zip(self.q.iter().zip(self.dq.iter())).enumerate() {
            if k < 64 && ((qk <= b.lower && dk < 0.0) || (qk >= b.upper && dk > 0.0)) {
                blocked |= 1 << k;
            }
        }
        if blocked == 0 {
            return Some(largest);
        }
        self.normal.step(jacobian, e, lambda, mask, blocked, &mut self.dq)
    }

    /// `q_new = project(q + scale·dq)` (`scale` keeps the largest change within
    /// `max_step`); FK (no Jacobian: only an accepted step needs it) and residual there.
    fn evaluate_candidate(&mut self, target: &Pose, mask: TaskMask, scale: Real) -> Residual {
        for k in 0..self.dq.len() {
            self.q_new[k] = self.q[k] + scale * self.dq[k];
        }
        project_within(&self.bounds, &mut self.q_new);
        let tool_new = self.plan.forward(&mut self.data[1 - self.current], &self.q_new);
        residual(target, &tool_new, mask)
    }

    /// Makes the candidate the current point and computes its Jacobian.
    fn accept_candidate(&mut self, mask: TaskMask) {
        self.current = 1 - self.current;
        std::mem::swap(&mut self.q, &mut self.q_new);
        let current = &mut self.data[self.current];
        self.plan.jacobian(current);
        if mask == TaskMask::Axis {
            project_axis_rows(&current.jacobian, &current.tool, &mut self.projected);
        }
        self.normal.valid = false;
    }

    fn random_configuration(&mut self, rng: &mut Xoshiro256PlusPlus) {
        for (v, j) in self.q.iter_mut().zip(self.model.joints()) {
            let u: Real = rng.random();
            *v = j.limits.lower + u * j.limits.span();
        }
    }

    fn project_q(&mut self) {
        project_within(&self.bounds, &mut self.q);
    }
}

/// Checks a query: a finite target and seeds of the model's length with finite values.
fn check_query(target: &Pose, seeds: &[&[Real]], n: usize) -> Result<(), IkError> {
    if !target
        .translation
        .vector
        .iter()
        .chain(target.rotation.matrix().iter())
        .all(|v| v.is_finite())
    {
        return Err(IkError::Target);
    }
    for (index, s) in seeds.iter().enumerate() {
        if s.len() != n {
            return Err(IkError::Seed {
                index,
                message: format!("has {} values, the model has {n} joints", s.len()),
            });
        }
        if let Some(v) = s.iter().find(|v| !v.is_finite()) {
            return Err(IkError::Seed {
                index,
                message: format!("value {v} is not finite"),
            });
        }
    }
    Ok(())
}

/// `1 + trace(R)` (= 4 cos²(θ/2)) above which the iteration's orientation error
/// divides by its square root; below it (θ beyond about 161°) it takes the exact
/// angle and axis.
const HALF_ANGLE_MIN_TRACE: Real = 0.1;

/// `|e|` below which the angle is recovered from `|e| = 2 sin(θ/2)` by the series of
/// `asin` (the first dropped term, `5x⁷/112`, is below 1e-22 relative).
const SERIES_HALF_CHORD: Real = 1e-3;

/// The orientation error of the iteration loop: `e = 2 sin(θ/2)·axis` of the
/// rotation `target · currentᵀ` (world frame; the vector part of its unit quaternion,
/// doubled), and the angle θ (rad). From the skew part `v = 2 sin θ·axis` and the
/// trace, `e = v / √(1 + tr R)`: one square root, no `atan2`. `e` agrees with the
/// angle-axis vector θ·axis to second order and has no spurious zero (|e| grows
/// with θ up to π); θ is exact where the convergence test needs it (|e| below
/// [`SERIES_HALF_CHORD`]), and `|e|` (≤ θ) farther out.
#[inline]
fn loop_orientation_error(target: &Matrix3<Real>, current: &Matrix3<Real>) -> (Vector3<Real>, Real) {
    let r = target * current.transpose();
    let v = Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]);
    let t = 1.0 + r.trace();
    let e = if t > HALF_ANGLE_MIN_TRACE {
        v / t.sqrt()
    } else {
        let angle_axis = orientation_error(target, current);
        let theta = angle_axis.norm();
        angle_axis * (2.0 * (0.5 * theta).sin() / theta)
    };
    let chord = e.norm();
    let theta = if chord < SERIES_HALF_CHORD {
        // θ = 2 asin(x), x = |e|/2; asin x = x (1 + x²/6 + 3x⁴/40 + …).
        let x = 0.5 * chord;
        let x2 = x * x;
        2.0 * x * (1.0 + x2 * (1.0 / 6.0 + x2 * (3.0 / 40.0)))
    } else {
        chord
    };
    (e, theta)
}

#[inline]
fn residual(target: &Pose, tool: &Pose, mask: TaskMask) -> Residual {
    let dp: Vector3<Real> = target.translation.vector - tool.translation.vector;
    if mask == TaskMask::Axis {
        let d = target.rotation.matrix().column(2).into_owned();
        let z = tool.rotation.matrix().column(2).into_owned();
        let (eu, ev, theta) = axis_error(&d, &z);
        let e = Vector6::new(dp.x, dp.y, dp.z, eu, ev, 0.0);
        return Residual {
            e,
            position: dp.norm(),
            orientation: theta,
            energy: 0.5 * e.norm_squared(),
        };
    }
    let (dr, orientation) = loop_orientation_error(target.rotation.matrix(), tool.rotation.matrix());
    let position = dp.norm();
    let e = if mask == TaskMask::Full {
        Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
    } else {
        Vector6::new(dp.x, dp.y, dp.z, 0.0, 0.0, 0.0)
    };
    let energy = 0.5 * e.norm_squared();
    Residual {
        e,
        position,
        orientation,
        energy,
    }
}

/// Initial damping of a search relative to the largest diagonal entry of `J Jᵀ`
/// (Nielsen's τ). Measured on 4000 random targets of the paper arm with joint 6
/// locked: 1e-3 gives 21.9 mean iterations and 92.5 % first-search success, 1e-2
/// 19.4 and 93.3 %, 1e-1 20.3 and 93.3 %, 1 21.7.
const INITIAL_DAMPING: Real = 1e-2;

/// Nielsen's smallest factor by which an accepted step shrinks the damping
/// (1/3; 0.1 and 0.03 measured worse: 21.0 and 22.6 mean iterations).
const NIELSEN_SHRINK_LIMIT: Real = 1.0 / 3.0;

/// The factor ν by which the first rejected step grows the damping; ν doubles with
/// every further rejection in a row.
const NIELSEN_GROWTH: Real = 2.0;

/// A search ends when the damping exceeds this multiple of its scale (the largest
/// diagonal entry of `J Jᵀ` at the start): the steps are then too small to matter.
const MAX_DAMPING: Real = 1e8;

/// An accepted step that lowers the error energy by less than this fraction counts
/// as stalled (see [`IkOptions::stall_iterations`]).
const STALL_GAIN: Real = 1e-3;

#[path = "numeric_step.rs"]
mod step;
use step::Normal;

#[path = "numeric_limits.rs"]
mod limits;
pub use limits::project;
use limits::{Bounds, project_within};

#[cfg(test)]
#[path = "numeric_tests.rs"]
mod tests;
