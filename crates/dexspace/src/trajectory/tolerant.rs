//! Tolerant lock ranges of a task, and following a path so that the arm stays inside
//! them (docs/tolerant-ranges.md).
//!
//! For a goal pose and a free joint `J`, the **tolerant lock range** `R_J` is the set of
//! values `c` of `J` at which the arm with `J` locked at `c` still reaches the goal: the
//! lock-range scan of [`crate::ik::lock_range`] over `J`'s limits (sorted disjoint
//! closed intervals, ends exact to its end tolerance). A trajectory is tolerant to a
//! failure of `J` at sample `t` when `q_J(t) ∈ R_J`: locked there, the arm can still
//! reach the goal pose (whether a path to it exists is `recover`'s question).
//!
//! The **tolerant fraction** of a trajectory is the share of (joint, sample) pairs
//! that are tolerant, each joint weighted equally.
//!
//! [`follow_tolerant`] follows the same path from several starts on the arm's solution
//! set at the first pose — for a closed-form arm every IK branch there, then the branch
//! nearest each of [`TOLERANT_STARTS`] seeded random configurations; for a redundant one
//! the point of the self-motion LM reaches from each of them — and keeps the followed trajectory with the
//! largest tolerant fraction (ties: the earlier candidate). The self-motion is chosen at
//! the start only: along the path each candidate is tracked as [`super::follow`] tracks it. The default trajectory ([`super::follow`] with the caller's options) is always
//! among the candidates and wins ties, so the result is never less tolerant than it.

use super::{AttitudePolicy, FollowOptions, FollowResult, TrajectoryError};
use crate::ik::TaskMask;
use crate::ik::analytic::{AnalyticIk, SolutionSet};
use crate::ik::lock_range::{LockFamily, LockScanError, LockScanOptions, LockTarget};
use crate::math::{Pose, Real, wrap_angle};
use crate::model::Model;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

/// Random starts tried by [`follow_tolerant`] besides the default trajectory's.
pub const TOLERANT_STARTS: usize = 16;
/// Salt of the start seeds (distinct from the follower's own seed use).
const START_SALT: u64 = 0x7017_e2a7;
/// A candidate ends at the default trajectory's goal when its last target is within
/// this (m, and rad) of it: the same waypoint, the same attitude chosen there.
const SAME_GOAL: Real = 1e-9;

/// `R_J` of one free joint (see the module docs).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TolerantRange {
    /// The joint's index in the robot file (1-based, as the CLI numbers joints).
    pub joint: usize,
    /// The joint's name.
    pub name: String,
    /// Sorted disjoint closed intervals of lock values (rad, or m for prismatic joints).
    pub ranges: Vec<[Real; 2]>,
}

impl TolerantRange {
    /// Whether the value `v` lies in `R_J`.
    pub fn contains(&self, v: Real) -> bool {
        self.ranges.iter().any(|[lo, hi]| (*lo..=*hi).contains(&v))
    }
}

/// `R_J` for every free joint of `model` at the goal pose `goal` (`world_from_tool`),
/// each over the joint's limits, in the model's joint order.
pub fn tolerant_ranges(
    model: &Model,
    goal: &Pose,
    options: &LockScanOptions,
) -> Result<Vec<TolerantRange>, LockScanError> {
    model
        .joints()
        .par_iter()
        .map(|j| {
            let family = LockFamily::new(model, j.source_index, j.limits.lower, j.limits.upper, options)?;
            let scanner = family.scanner(TaskMask::Full)?;
            let mut scratch = scanner.scratch();
            Ok(TolerantRange {
                joint: j.source_index + 1,
                name: j.name.clone(),
                ranges: scanner.ranges(&LockTarget::Pose(*goal), &mut scratch),
            })
        })
        .collect()
}

/// The tolerant fraction of a trajectory: overall and per joint (model order).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TolerantFraction {
    /// Share of (joint, sample) pairs with `q_J ∈ R_J`, in [0, 1].
    pub overall: Real,
    /// Share of samples with `q_J ∈ R_J`, per joint.
    pub per_joint: Vec<Real>,
}

/// The tolerant fraction of the joint vectors `samples` (each one value per free joint,
/// in the order of `ranges`).
pub fn tolerant_fraction<'a>(
    samples: impl IntoIterator<Item = &'a [Real]>,
    ranges: &[TolerantRange],
) -> TolerantFraction {
    let mut inside = vec![0usize; ranges.len()];
    let mut n = 0usize;
    for q in samples {
        n += 1;
        for ((count, r), v) in inside.iter_mut().zip(ranges).zip(q) {
            *count += usize::from(r.contains(*v));
        }
    }
    let per_joint: Vec<Real> = inside.iter().map(|c| *c as Real / n.max(1) as Real).collect();
    let overall = per_joint.iter().sum::<Real>() / per_joint.len().max(1) as Real;
    TolerantFraction { overall, per_joint }
}

/// The branches among `solutions`, one per class of joint vectors equal modulo whole
/// turns (within [`SAME_GOAL`]): the follower shifts angles by turns itself, so copies
/// 2π apart would follow the same joint path.
fn distinct_modulo_turns<'a>(solutions: impl Iterator<Item = &'a [Real]>) -> Vec<Vec<Real>> {
    let mut out: Vec<Vec<Real>> = Vec::new();
    for q in solutions {
        let same = |p: &Vec<Real>| p.iter().zip(q).all(|(a, b)| wrap_angle(a - b).abs() <= SAME_GOAL);
        if !out.iter().any(same) {
            out.push(q.to_vec());
        }
    }
    out
}

/// What [`follow_tolerant`] found.
#[derive(Debug, Clone)]
pub struct TolerantFollow {
    /// The trajectory [`super::follow`] gives with the caller's options.
    pub default: FollowResult,
    /// Its tolerant fraction.
    pub default_fraction: TolerantFraction,
    /// The most tolerant followed trajectory (the default one when none is better).
    pub tolerant: FollowResult,
    /// Its tolerant fraction.
    pub tolerant_fraction: TolerantFraction,
    /// Followed trajectories compared (the default one included).
    pub candidates: usize,
}

fn fraction_of(result: &FollowResult, ranges: &[TolerantRange]) -> TolerantFraction {
    tolerant_fraction(result.samples.iter().map(|s| s.q.as_slice()), ranges)
}

/// The goal pose of a followed trajectory: its last sample's target (`world_from_tool`).
pub fn goal_of(result: &FollowResult) -> Option<Pose> {
    result
        .samples
        .last()
        .map(|s| Pose::from_parts(s.position.into(), s.attitude))
}

/// Follows `waypoints` from every analytic IK branch at `default`'s first pose (arms
/// with a closed form) and [`TOLERANT_STARTS`] more starts than `default` (the
/// trajectory [`super::follow_checked`] gave with `options` and `checker`) and keeps
/// the one that stays inside `ranges` (of the same `model`, at `default`'s goal) most
/// (see the module docs). Only trajectories that follow the whole path to `default`'s
/// goal pose compete; when `default` does not follow the path, it is returned as both.
/// With `checker`, every candidate is followed with it (collision-free samples and
/// motions).
pub fn follow_tolerant(
    model: &Model,
    waypoints: &[[Real; 3]],
    attitude: AttitudePolicy,
    options: &FollowOptions,
    default: FollowResult,
    ranges: &[TolerantRange],
    checker: Option<&crate::collision::Checker>,
) -> Result<TolerantFollow, TrajectoryError> {
    let default_fraction = fraction_of(&default, ranges);
    let goal = goal_of(&default);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(options.seed ^ START_SALT);
    let starts: Vec<Vec<Real>> = (0..TOLERANT_STARTS)
        .map(|_| {
            model
                .joints()
                .iter()
                .map(|j| j.limits.lower + rng.random::<Real>() * j.limits.span())
                .collect()
        })
        .collect();
    // A closed-form arm: every IK branch at the default's first pose starts one candidate.
    let mut starts = starts;
    let first = default
        .samples
        .first()
        .map(|s| Pose::from_parts(s.position.into(), s.attitude));
    let branches = match (AnalyticIk::new(model), first) {
        (Some(ik), Some(pose)) => {
            let mut set = SolutionSet::new();
            ik.solve_all(&pose, &mut set);
            distinct_modulo_turns(set.solutions().iter().map(|q| q.as_slice()))
        }
        _ => Vec::new(),
    };
    let branch_count = branches.len();
    starts.splice(0..0, branches);
    let others = if default.followed() {
        starts
            .into_par_iter()
            .map(|q| {
                let o = FollowOptions {
                    initial_q: Some(q),
                    exact_start: false,
                    ..options.clone()
                };
                super::follow_checked(model, waypoints, attitude.clone(), &o, checker)
            })
            .collect::<Result<Vec<_>, _>>()?
    } else {
        Vec::new()
    };
    let same_goal = |r: &FollowResult| match (goal_of(r), goal) {
        (Some(a), Some(b)) => {
            (a.translation.vector - b.translation.vector).norm() <= SAME_GOAL
                && a.rotation.angle_to(&b.rotation) <= SAME_GOAL
        }
        _ => false,
    };
    let mut best: Option<(FollowResult, TolerantFraction)> = None;
    for r in others.into_iter().filter(|r| r.followed() && same_goal(r)) {
        let f = fraction_of(&r, ranges);
        let bar = best.as_ref().map_or(default_fraction.overall, |(_, b)| b.overall);
        if f.overall > bar {
            best = Some((r, f));
        }
    }
    let (tolerant, tolerant_fraction) = best.unwrap_or_else(|| (default.clone(), default_fraction.clone()));
    Ok(TolerantFollow {
        default,
        default_fraction,
        tolerant,
        tolerant_fraction,
        candidates: TOLERANT_STARTS + branch_count + 1,
    })
}
