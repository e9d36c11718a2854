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
//! error ≤ `orientation_tolerance` (rad), re-checked by an independent FK call on
//! the returned, within-limits `q`. Not converging is a result
//! ([`IkSolution::converged`] is false), not an error.

use super::axis::{axis_angle, axis_error, project_axis_rows};
use crate::kinematics::{
    Data, Jacobian, forward_kinematics, forward_kinematics_with_jacobian, jacobian_from_frames, tool_pose,
};
use crate::math::{Matrix3, Pose, Real, Vector3, Vector6, orientation_error};
use crate::model::{JointKind, Model};
use rand::Rng;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::TAU;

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
    /// Options checked once by [`IkSolver::with_options`] (defaults for [`IkSolver::new`]).
    options: IkOptions,
    current: Data,
    candidate: Data,
    q: Vec<Real>,
    q_new: Vec<Real>,
    best_q: Vec<Real>,
    dq: Vec<Real>,
    /// The Jacobian with its orientation rows projected for [`TaskMask::Axis`]
    /// (rows 3 and 4: `uᵀ J_ω`, `vᵀ J_ω`; row 5 unused).
    projected: Jacobian,
    /// `J Jᵀ` of the current Jacobian, reused while steps are rejected.
    normal: Normal,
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
            options: IkOptions::default(),
            current: Data::new(model),
            candidate: Data::new(model),
            q: vec![0.0; n],
            q_new: vec![0.0; n],
            best_q: vec![0.0; n],
            dq: vec![0.0; n],
            projected: Jacobian::zeros(n),
            normal: Normal::default(),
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
        let options = std::mem::take(&mut self.options);
        let result = self.run(target, seeds, &options, rng);
        self.options = options;
        result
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
        self.run(target, seeds, options, rng)
    }

    /// The query behind both `solve` forms; `options` are valid.
    fn run(
        &mut self,
        target: &Pose,
        seeds: &[&[Real]],
        options: &IkOptions,
        rng: &mut Xoshiro256PlusPlus,
    ) -> Result<IkSolution, IkError> {
        check_query(target, seeds, self.model.dof())?;
        let mut iterations = 0;
        let mut searches = 0;
        let mut best: Option<Residual> = None;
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
            let (res, iters) = self.search(target, options);
            iterations += iters;
            if best.is_none_or(|b| res.energy < b.energy) {
                best = Some(res);
                self.best_q.copy_from_slice(&self.q);
            }
            if self.meets(&res, options) {
                break;
            }
        }
        Ok(self.verified(target, options, iterations, searches))
    }

    /// The answer at `best_q`, re-checked by an independent FK call.
    fn verified(&self, target: &Pose, options: &IkOptions, iterations: usize, searches: usize) -> IkSolution {
        let pose = tool_pose(self.model, &self.best_q);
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

    /// FK, Jacobian (projected for the axis task) and residual at `self.q`, into `self.current`.
    fn evaluate_current(&mut self, target: &Pose, mask: TaskMask) -> Residual {
        let tool = forward_kinematics_with_jacobian(self.model, &mut self.current, &self.q);
        if mask == TaskMask::Axis {
            project_axis_rows(&self.current.jacobian, &tool, &mut self.projected);
        }
        self.normal.valid = false;
        residual(target, &tool, mask)
    }

    /// One LM search from `self.q`; leaves the best point in `self.q`.
    fn search(&mut self, target: &Pose, o: &IkOptions) -> (Residual, usize) {
        let mut res = self.evaluate_current(target, o.mask);
        let mut lambda: Real = 1e-3;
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
                lambda *= 10.0;
                continue;
            };
            let res_new = self.evaluate_candidate(target, o, largest);
            if res_new.energy < res.energy {
                let gain = (res.energy - res_new.energy) / res.energy.max(Real::MIN_POSITIVE);
                stalled = if gain < 1e-3 { stalled + 1 } else { 0 };
                self.accept_candidate(o.mask);
                res = res_new;
                lambda = (lambda * 0.1).max(1e-12);
            } else {
                stalled += 1;
                lambda *= 10.0;
                if lambda > 1e8 {
                    break;
                }
            }
            if stalled >= o.stall_iterations {
                break;
            }
        }
        (res, iterations)
    }

    /// The damped step into `self.dq` with an active set: joints resting on a limit
    /// that the step would push further out are left out of the solve, so the other
    /// joints take up the motion instead of the clamp bending the step. Returns the
    /// largest `|dq_k|`, `None` when the system is not positive definite.
    fn active_set_step(&mut self, e: &Vector6<Real>, lambda: Real, mask: TaskMask) -> Option<Real> {
        let jacobian = if mask == TaskMask::Axis {
            &self.projected
        } else {
            &self.current.jacobian
        };
        let largest = self.normal.step(jacobian, e, lambda, mask, 0, &mut self.dq)?;
        let mut blocked: u64 = 0;
        for (k, (jt, (&qk, &dk))) in self
            .model
            .joints()
            .iter()
            .zip(self.q.iter().zip(self.dq.iter()))
            .enumerate()
        {
            if k < 64 && ((qk <= jt.limits.lower && dk < 0.0) || (qk >= jt.limits.upper && dk > 0.0)) {
                blocked |= 1 << k;
            }
        }
        if blocked == 0 {
            return Some(largest);
        }
        self.normal.step(jacobian, e, lambda, mask, blocked, &mut self.dq)
    }

    /// `q_new = project(q + s·dq)` with `s` keeping the largest change within
    /// `max_step`; FK (no Jacobian: only an accepted step needs it) and residual there.
    fn evaluate_candidate(&mut self, target: &Pose, o: &IkOptions, largest: Real) -> Residual {
        let scale = if largest > o.max_step {
            o.max_step / largest
        } else {
            1.0
        };
        for k in 0..self.dq.len() {
            self.q_new[k] = self.q[k] + scale * self.dq[k];
        }
        project(self.model, &mut self.q_new);
        let tool_new = forward_kinematics(self.model, &mut self.candidate, &self.q_new);
        residual(target, &tool_new, o.mask)
    }

    /// Makes the candidate the current point and computes its Jacobian.
    fn accept_candidate(&mut self, mask: TaskMask) {
        std::mem::swap(&mut self.current, &mut self.candidate);
        std::mem::swap(&mut self.q, &mut self.q_new);
        jacobian_from_frames(self.model, &mut self.current);
        if mask == TaskMask::Axis {
            project_axis_rows(&self.current.jacobian, &self.current.tool, &mut self.projected);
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
        project(self.model, &mut self.q);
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

/// Distance (rad) from the middle of a joint's limits within which [`project`]
/// wraps by zero turns without dividing: `NO_WRAP / TAU` ≈ 0.4995 < ½ even after
/// rounding.
const NO_WRAP: Real = 0.999 * std::f64::consts::PI;

/// Wraps revolute joints by 2π towards the middle of their limits, then clamps.
#[inline]
pub fn project(model: &Model, q: &mut [Real]) {
    for (v, j) in q.iter_mut().zip(model.joints()) {
        if j.kind == JointKind::Revolute {
            let mid = 0.5 * (j.limits.lower + j.limits.upper);
            let offset = *v - mid;
            // `round` is a library call and the division is slow; within
            // [`NO_WRAP`] of the middle `offset / TAU` is below half a turn, its
            // rounding is ±0 with the sign of `offset`, and the result is
            // bit-identical to `TAU · round(offset / TAU)`.
            let whole = if offset.abs() < NO_WRAP {
                (0.0 as Real).copysign(offset)
            } else {
                (offset / TAU).round()
            };
            *v -= TAU * whole;
        }
        *v = j.limits.clamp(*v);
    }
}

/// `sin² θ` below which (with `cos θ > 0`) the iteration's orientation error takes
/// `θ / sin θ` from a series instead of `atan2` (θ up to about 2.9°; the first
/// dropped term is below 1e-17 relative).
const SERIES_SIN2: Real = 2.5e-3;

/// [`orientation_error`] for the iteration loop: the same angle-axis vector, with
/// `θ = asin(sin θ)` from its series near zero, where the search spends its last
/// iterations, and `atan2` only farther out.
#[inline]
fn loop_orientation_error(target: &Matrix3<Real>, current: &Matrix3<Real>) -> Vector3<Real> {
    let r = target * current.transpose();
    // 2·sin(θ)·axis from the skew part, cos(θ) from the trace.
    let v = Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]);
    let s2 = 0.25 * v.norm_squared();
    let cos = 0.5 * (r.trace() - 1.0);
    if cos > 0.0 && s2 < SERIES_SIN2 {
        // asin(s)/s = 1 + s²/6 + 3s⁴/40 + 5s⁶/112 + 35s⁸/1152 + 63s¹⁰/2816 + …
        let k = 1.0
            + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0 + s2 * (5.0 / 112.0 + s2 * (35.0 / 1152.0 + s2 * (63.0 / 2816.0)))));
        return v * (0.5 * k);
    }
    orientation_error(target, current)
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
    let dr = loop_orientation_error(target.rotation.matrix(), tool.rotation.matrix());
    let position = dp.norm();
    let orientation = dr.norm();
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

#[path = "numeric_step.rs"]
mod step;
use step::Normal;

#[cfg(test)]
#[path = "numeric_tests.rs"]
mod tests;
