//! Tracing the path sample by sample: the start configurations, each segment's
//! samples, the candidate attitudes in turn, and the FK check of the result; the
//! run's description and state are in `job`, the diagnosis of a stop in `diagnose`.

use super::diagnose::{Failure, Pending};
use super::job::{Job, Step, Tracer, keep_lower, largest_jump};
use super::path::attitude_angle;
use super::{FailureReason, FollowOutcome, FollowResult, TrajectoryError, TrajectorySample};
use crate::ik::{IkMethod, TaskMask};
use crate::kinematics::tool_pose;
use crate::math::{Real, Rotation3, Vector3, axis_angle, pose};
use rand::Rng;

/// A sample placed (its configuration) or refused (why), or bad input.
type StepResult = Result<Result<Vec<Real>, Pending>, TrajectoryError>;

/// Two start configurations closer than this (rad or m, on every joint) count as one.
const DISTINCT_START: Real = 1e-3;
/// Angles to the current attitude are compared in steps of 1e-9 rad, so two candidates
/// equally near up to rounding tie (and the longer run ahead decides).
const NEAREST_STEPS_PER_RAD: Real = 1e9;

/// One way along the path from one start: the samples accepted and where it stopped.
pub(super) struct Attempt {
    samples: Vec<TrajectorySample>,
    waypoint_samples: Vec<usize>,
    failure: Option<Failure>,
}

impl Attempt {
    fn stopped(samples: Vec<TrajectorySample>, waypoint_samples: Vec<usize>, failure: Failure) -> Attempt {
        Attempt {
            samples,
            waypoint_samples,
            failure: Some(failure),
        }
    }
}

impl Job<'_> {
    /// The whole run: every start configuration in turn until one gets through, the
    /// farthest attempt otherwise, diagnosed and verified.
    pub(super) fn run(&self, tracer: &mut Tracer) -> Result<FollowResult, TrajectoryError> {
        let attempt = self.best_attempt(tracer)?;
        let solver = tracer.method();
        let outcome = match attempt.failure {
            None => FollowOutcome::Followed,
            Some(f) => {
                let reason = self.classify(tracer, &f)?;
                FollowOutcome::Failed {
                    s: f.s,
                    segment: f.segment,
                    point: [f.point.x, f.point.y, f.point.z],
                    attitude: f.attitude,
                    reason,
                }
            }
        };
        let mut result = self.verify(attempt.samples, attempt.waypoint_samples, outcome, tracer.attempts);
        result.solver = solver;
        Ok(result)
    }

    fn best_attempt(&self, tracer: &mut Tracer) -> Result<Attempt, TrajectoryError> {
        let start_failure = |attitude, reason, previous| Failure {
            s: 0.0,
            segment: 0,
            point: self.path.points[0],
            attitude,
            reason,
            previous,
        };
        if self.candidates[0].is_empty() {
            let reason = Pending::Final(FailureReason::NoAttitude { waypoint: 0 });
            return Ok(Attempt::stopped(
                Vec::new(),
                Vec::new(),
                start_failure(None, reason, None),
            ));
        }
        let mut best: Option<Attempt> = None;
        let starts = self.start_configurations(tracer)?;
        if starts.is_empty() {
            // The start pose itself is the failure. From a given start configuration,
            // random restarts still tell "unreachable" from "elsewhere"; a random
            // search already failed `start_restarts` times.
            let first = self.start_order()[0];
            let (position_error, orientation_error) = tracer.start_error;
            let reason = match (&self.options.initial_q, tracer.start_blocked.take()) {
                (_, Some(blocked)) => Pending::Final(blocked.reason()),
                (Some(_), None) => Pending::NoSolution {
                    position_error,
                    orientation_error,
                },
                (None, None) => Pending::Final(FailureReason::Unreachable {
                    restarts: self.options.start_restarts,
                    position_error,
                    orientation_error,
                }),
            };
            let failure = start_failure(Some(self.candidates[0][first]), reason, self.options.initial_q.clone());
            best = Some(Attempt::stopped(Vec::new(), Vec::new(), failure));
        }
        for (attitude, q) in starts {
            let attempt = self.trace(tracer, attitude, q)?;
            let Some(failure) = &attempt.failure else {
                return Ok(attempt);
            };
            if best
                .as_ref()
                .is_none_or(|b| b.failure.as_ref().is_some_and(|f| failure.s > f.s))
            {
                best = Some(attempt);
            }
        }
        Ok(best.expect("at least one attempt or a start failure"))
    }

    /// The attitude a sample at `q` reports for the commanded `attitude`: itself for the
    /// pose task; for the axis task the commanded one turned about its own z axis to
    /// the roll FK gives at `q` (the roll is free, the z axis stays the commanded one);
    /// for the position task the attitude FK gives.
    fn realized(&self, attitude: &Rotation3<Real>, q: &[Real]) -> Rotation3<Real> {
        match self.ik.mask {
            TaskMask::Full => *attitude,
            TaskMask::Position => tool_pose(self.model, q).rotation,
            TaskMask::Axis => {
                let turn = attitude.inverse() * tool_pose(self.model, q).rotation;
                let roll = turn[(1, 0)].atan2(turn[(0, 0)]);
                attitude * Rotation3::from_axis_angle(&Vector3::z_axis(), roll)
            }
        }
    }

    /// How far apart two attitudes are for the task (rad): the rotation angle for the
    /// pose task, the angle between the tool z axes for the axis task, 0 for position.
    fn task_angle(&self, a: &Rotation3<Real>, b: &Rotation3<Real>) -> Real {
        match self.ik.mask {
            TaskMask::Full => attitude_angle(a, b),
            TaskMask::Axis => axis_angle(&(a * Vector3::z()), &(b * Vector3::z())),
            TaskMask::Position => 0.0,
        }
    }

    /// Candidate order at the start: longest run of waypoints first, then index.
    fn start_order(&self) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.candidates[0].len()).collect();
        order.sort_by_key(|&c| (std::cmp::Reverse(self.runs[0][c]), c));
        order
    }

    /// Candidate order at waypoint `w` coming from attitude `current`: nearest first (to
    /// 1e-9 rad), then the longer run ahead, then index.
    fn order_from(&self, w: usize, current: &Rotation3<Real>) -> Vec<usize> {
        let mut keyed: Vec<(i64, std::cmp::Reverse<usize>, usize)> = self.candidates[w]
            .iter()
            .enumerate()
            .map(|(c, r)| {
                (
                    (self.task_angle(current, r) * NEAREST_STEPS_PER_RAD).round() as i64,
                    std::cmp::Reverse(self.runs[w][c]),
                    c,
                )
            })
            .collect();
        keyed.sort();
        keyed
            .into_iter()
            .map(|(_, _, c)| c)
            .take(self.options.max_candidates)
            .collect()
    }

    /// `(candidate index at waypoint 0, start q)` pairs to try, at most `start_branches`.
    fn start_configurations(&self, tracer: &mut Tracer) -> Result<Vec<(usize, Vec<Real>)>, TrajectoryError> {
        let mut starts: Vec<(usize, Vec<Real>)> = Vec::new();
        let order = self.start_order();
        for c in order.into_iter().take(self.options.max_candidates) {
            let target = pose(self.path.points[0], self.candidates[0][c]);
            let initial = self.options.initial_q.as_deref();
            if let Some(q) = initial.filter(|q| self.options.exact_start && self.starts_at(&target, q)) {
                // The arm stands there: in collision, it cannot start at all.
                if tracer.free_start(self.model, q) {
                    starts.push((c, q.to_vec()));
                }
                break;
            }
            if let Some(answer) = tracer.analytic_solutions(self.model, &target, initial) {
                let mut solutions = answer.solutions;
                let any = !solutions.is_empty();
                solutions.retain(|(q, _)| tracer.free_start(self.model, q));
                if any && solutions.is_empty() {
                    continue;
                }
                if solutions.is_empty() {
                    keep_lower(&mut tracer.start_error, answer.residual);
                    continue;
                }
                if initial.is_some() {
                    // The branch of the given start: the solution nearest it.
                    solutions.sort_by(|a, b| a.1.1.total_cmp(&b.1.1));
                    if let Some((q, _)) = solutions.into_iter().next() {
                        starts.push((c, q));
                        break;
                    }
                    continue;
                }
                let room = self.options.start_branches - starts.len();
                starts.extend(solutions.into_iter().take(room).map(|(q, _)| (c, q)));
                if starts.len() >= self.options.start_branches {
                    break;
                }
                continue;
            }
            if let Some(initial) = &self.options.initial_q {
                let solution = tracer.solver.solve(&target, &[initial], &self.ik, &mut tracer.rng)?;
                if solution.converged && tracer.free_start(self.model, &solution.q) {
                    starts.push((c, solution.q));
                    break;
                }
                tracer.note_start_error(&solution);
                continue;
            }
            let mut found: Vec<Vec<Real>> = Vec::new();
            for _ in 0..self.options.start_restarts {
                let solution = tracer.solver.solve(&target, &[], &self.ik, &mut tracer.rng)?;
                if !solution.converged {
                    tracer.note_start_error(&solution);
                }
                if solution.converged
                    && found.iter().all(|q| largest_jump(q, &solution.q).1 > DISTINCT_START)
                    && tracer.free_start(self.model, &solution.q)
                {
                    found.push(solution.q);
                    if starts.len() + found.len() >= self.options.start_branches {
                        break;
                    }
                }
            }
            starts.extend(found.into_iter().map(|q| (c, q)));
            if starts.len() >= self.options.start_branches {
                break;
            }
        }
        Ok(starts)
    }

    /// Whether the tool of `q` is at `target` within the IK tolerances (the task's
    /// components only: the axis task compares tool z axes, the position task no attitude).
    fn starts_at(&self, target: &crate::math::Pose, q: &[Real]) -> bool {
        let at = tool_pose(self.model, q);
        let position = (at.translation.vector - target.translation.vector).norm();
        position <= self.ik.position_tolerance
            && self.task_angle(&at.rotation, &target.rotation) <= self.ik.orientation_tolerance
    }

    /// Follows the whole path from candidate `start` at waypoint 0 and configuration `q0`.
    fn trace(&self, tracer: &mut Tracer, start: usize, q0: Vec<Real>) -> Result<Attempt, TrajectoryError> {
        let points = &self.path.points;
        let mut current = self.candidates[0][start];
        let mut samples = vec![TrajectorySample {
            s: 0.0,
            segment: 0,
            position: points[0],
            attitude: self.realized(&current, &q0),
            q: q0,
        }];
        let mut waypoint_samples = vec![0];
        for k in 0..points.len() - 1 {
            let order = self.order_from(k + 1, &current);
            if order.is_empty() {
                let failure = Failure {
                    s: self.path.arc[k + 1],
                    segment: k,
                    point: points[k + 1],
                    attitude: None,
                    reason: Pending::Final(FailureReason::NoAttitude { waypoint: k + 1 }),
                    previous: samples.last().map(|x| x.q.clone()),
                };
                return Ok(Attempt::stopped(samples, waypoint_samples, failure));
            }
            let n = samples.len();
            let before = (n >= 2).then(|| samples[n - 2].q.clone());
            let last = samples[n - 1].q.clone();
            let mut farthest: Option<(Failure, Vec<TrajectorySample>)> = None;
            let mut reached = None;
            for c in order {
                let to = self.candidates[k + 1][c];
                let mut segment = Vec::new();
                tracer.attempts += 1;
                match self.trace_segment(tracer, k, (current, to), (&last, before.as_deref()), &mut segment)? {
                    None => {
                        reached = Some((to, segment));
                        break;
                    }
                    Some(f) => {
                        if farthest.as_ref().is_none_or(|(b, _)| f.s > b.s) {
                            farthest = Some((f, segment));
                        }
                    }
                }
            }
            match reached {
                Some((to, segment)) => {
                    samples.extend(segment);
                    waypoint_samples.push(samples.len() - 1);
                    current = to;
                }
                None => {
                    let (failure, segment) = farthest.expect("at least one candidate was tried");
                    samples.extend(segment);
                    return Ok(Attempt::stopped(samples, waypoint_samples, failure));
                }
            }
        }
        Ok(Attempt {
            samples,
            waypoint_samples,
            failure: None,
        })
    }

    /// Samples segment `k` between the attitudes `(from, to)`, starting at configuration
    /// `q` (`before`: the configuration one sample earlier). Appends accepted samples to
    /// `out`; returns the failure, if any.
    fn trace_segment(
        &self,
        tracer: &mut Tracer,
        k: usize,
        (from, to): (Rotation3<Real>, Rotation3<Real>),
        (q, before): (&[Real], Option<&[Real]>),
        out: &mut Vec<TrajectorySample>,
    ) -> Result<Option<Failure>, TrajectoryError> {
        let mut previous = q.to_vec();
        let mut before = before.map(|x| x.to_vec());
        for (position, s, attitude) in self.path.segment_samples(k, from, to, self.options) {
            let target = pose(position, attitude);
            let step = Step {
                target: &target,
                previous: &previous,
                before: before.as_deref(),
            };
            match self.step_to(tracer, step)? {
                Ok(q) => {
                    out.push(TrajectorySample {
                        s,
                        segment: k,
                        position,
                        attitude: self.realized(&attitude, &q),
                        q: q.clone(),
                    });
                    before = Some(std::mem::replace(&mut previous, q));
                }
                Err(reason) => {
                    return Ok(Some(Failure {
                        s,
                        segment: k,
                        point: position,
                        attitude: Some(attitude),
                        reason,
                        previous: Some(previous),
                    }));
                }
            }
        }
        Ok(None)
    }

    /// One sample: IK warm-started from `previous`, accepted if no joint jumps too far.
    fn step_to(&self, tracer: &mut Tracer, step: Step) -> StepResult {
        let Step { previous, before, .. } = step;
        let limit = self.options.max_joint_jump;
        let mut nearest_far: Option<(usize, Real)> = None;
        let mut best_error = (Real::INFINITY, Real::INFINITY);
        if tracer.analytic.is_some() {
            return self.analytic_step_to(tracer, step);
        }
        let mut budget = 2 + self.options.restarts;
        let mut blocked = None;
        let mut attempt = 0;
        while attempt < budget {
            attempt += 1;
            match attempt - 1 {
                0 => tracer.seed_buffer.copy_from_slice(previous),
                1 => {
                    let Some(before) = before else { continue };
                    for ((s, p), b) in tracer.seed_buffer.iter_mut().zip(previous).zip(before) {
                        *s = 2.0 * p - b;
                    }
                }
                _ => {
                    for (s, p) in tracer.seed_buffer.iter_mut().zip(previous) {
                        *s = p + limit * (2.0 * tracer.rng.random::<Real>() - 1.0);
                    }
                }
            }
            let Some((q, (joint, jump))) = self.solve_near(tracer, step.target, true, previous, &mut best_error)?
            else {
                continue;
            };
            if jump <= limit {
                match tracer.admit(self.model, previous, &q) {
                    Ok(()) => return Ok(Ok(q)),
                    Err(b) => {
                        if blocked.is_none() {
                            budget += super::COLLISION_RESTARTS;
                        }
                        blocked.get_or_insert(b);
                        continue;
                    }
                }
            }
            if nearest_far.is_none_or(|(_, j)| jump < j) {
                nearest_far = Some((joint, jump));
            }
        }
        if let Some(b) = blocked {
            return Ok(Err(Pending::Final(b.reason())));
        }
        self.refused_step(tracer, step, nearest_far, best_error)
    }

    /// Why no sample could be accepted at `target`: the continuous solution would
    /// leave a joint's limits, or the nearest solution found, `nearest_far` (joint,
    /// change), jumps too far, or there is none (`residual`: the best position and
    /// orientation error, m and rad).
    fn refused_step(
        &self,
        tracer: &mut Tracer,
        step: Step,
        nearest_far: Option<(usize, Real)>,
        residual: (Real, Real),
    ) -> StepResult {
        if let Some(reason) = self.limit_blocks(tracer, step)? {
            return Ok(Err(Pending::Final(reason)));
        }
        if let Some((joint, jump)) = nearest_far {
            return Ok(Err(Pending::Final(self.jump_reason(joint, jump))));
        }
        Ok(Err(Pending::NoSolution {
            position_error: residual.0,
            orientation_error: residual.1,
        }))
    }

    /// [`Job::step_to`] with the analytic solver: the solution nearest `previous`,
    /// accepted if no joint jumps too far; otherwise the same diagnosis.
    fn analytic_step_to(&self, tracer: &mut Tracer, step: Step) -> StepResult {
        let answer = tracer
            .analytic_solutions(self.model, step.target, Some(step.previous))
            .expect("called with an analytic solver");
        let mut solutions = answer.solutions;
        solutions.sort_by(|a, b| a.1.1.total_cmp(&b.1.1));
        // The nearest collision-free solution within the jump limit.
        let mut blocked = None;
        for (q, _) in solutions.iter().take_while(|s| s.1.1 <= self.options.max_joint_jump) {
            match tracer.admit(self.model, step.previous, q) {
                Ok(()) => return Ok(Ok(q.clone())),
                Err(b) => {
                    blocked.get_or_insert(b);
                }
            }
        }
        if let Some(b) = blocked {
            return Ok(Err(Pending::Final(b.reason())));
        }
        let nearest_far = solutions.into_iter().next().map(|(_, jump)| jump);
        self.refused_step(tracer, step, nearest_far, answer.residual)
    }

    /// Re-checks every sample by FK and assembles the result.
    fn verify(
        &self,
        samples: Vec<TrajectorySample>,
        waypoint_samples: Vec<usize>,
        outcome: FollowOutcome,
        attempts: usize,
    ) -> FollowResult {
        let mut max_position_error: Real = 0.0;
        let mut max_orientation_error: Real = 0.0;
        let mut max_joint_jump: Real = 0.0;
        let mut within_limits = true;
        for (i, sample) in samples.iter().enumerate() {
            let tool = tool_pose(self.model, &sample.q);
            max_position_error = max_position_error.max((tool.translation.vector - sample.position).norm());
            max_orientation_error = max_orientation_error.max(attitude_angle(&tool.rotation, &sample.attitude));
            within_limits &= self
                .model
                .joints()
                .iter()
                .zip(&sample.q)
                .all(|(j, v)| j.limits.contains(*v, 0.0));
            if i > 0 {
                max_joint_jump = max_joint_jump.max(largest_jump(&sample.q, &samples[i - 1].q).1);
            }
        }
        let clearance = self
            .checker
            .map(|checker| super::collide::measure(checker, self.model, &samples));
        FollowResult {
            clearance,
            samples,
            waypoint_samples,
            length: self.path.length(),
            max_position_error,
            max_orientation_error,
            max_joint_jump,
            within_limits,
            attempts,
            solver: IkMethod::Numeric,
            outcome,
        }
    }
}
