//! Collision checks of a followed trajectory (issue 24; docs/collision.md
//! "Trajectories and the swept bound"): each sample's configuration must be free and
//! the joint-space motion from the previous sample certified free by
//! [`crate::collision::certify_motion`]. The tracer offers every candidate solution to
//! [`Collisions::admit`]; the result reports the trajectory's clearance.

use super::TrajectorySample;
use crate::collision::{Checker, Clearance, MIN_SWEEP_STEP, Motion, Scratch, SweepBound, certify_motion};
use crate::math::Real;
use crate::model::Model;

/// Extra LM searches per sample, seeded within the joint-jump limit of the previous
/// sample, when a solution was found but collides (or its motion does): the search
/// budget of a colliding sample is `2 + restarts + COLLISION_RESTARTS`.
pub const COLLISION_RESTARTS: usize = 16;

/// Why a candidate configuration was refused.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Blocked {
    /// The pair, in words ([`Checker::describe`]).
    pub(super) contact: String,
    /// Where: at the sample (`false`) or between the previous sample and it.
    pub(super) between: bool,
    /// The swept bound could not prove the motion free (no contact found).
    pub(super) unproven: bool,
}

/// The checker, its swept bound and scratch, and the clearance of the last admitted
/// configuration (the next motion starts there).
pub(super) struct Collisions<'a> {
    checker: &'a Checker,
    bound: SweepBound,
    scratch: Scratch,
    last: Option<(Vec<Real>, Clearance)>,
}

impl<'a> Collisions<'a> {
    pub(super) fn new(checker: &'a Checker) -> Collisions<'a> {
        Collisions {
            checker,
            bound: SweepBound::new(checker.geometry()),
            scratch: checker.scratch(),
            last: None,
        }
    }

    fn clearance_of(&mut self, model: &Model, q: &[Real]) -> Clearance {
        match &self.last {
            Some((p, c)) if p.as_slice() == q => *c,
            _ => self.checker.clearance(&mut self.scratch, model, q),
        }
    }

    /// `Ok` when `q` (a configuration of `model`) is free; else the contact.
    pub(super) fn free(&mut self, model: &Model, q: &[Real]) -> Result<Clearance, Blocked> {
        let c = self.clearance_of(model, q);
        if c.gap > 0.0 {
            self.last = Some((q.to_vec(), c));
            return Ok(c);
        }
        let contact = c.pair.map_or_else(String::new, |p| self.checker.describe(&p));
        Err(Blocked {
            contact,
            between: false,
            unproven: false,
        })
    }

    /// `Ok` when `q` is free and the motion from `previous` (free) to it is certified.
    pub(super) fn admit(&mut self, model: &Model, previous: &[Real], q: &[Real]) -> Result<(), Blocked> {
        let from = self.clearance_of(model, previous);
        let to = self.free(model, q)?;
        let check = certify_motion(
            self.checker,
            &self.bound,
            &mut self.scratch,
            model,
            (previous, from),
            (q, to),
            MIN_SWEEP_STEP,
        );
        match check.motion {
            Motion::Free { .. } => Ok(()),
            Motion::Contact { contact, .. } => Err(Blocked {
                contact: self.checker.describe(&contact),
                between: true,
                unproven: false,
            }),
            Motion::Unproven { clearance, .. } => Err(Blocked {
                contact: clearance.pair.map_or_else(String::new, |p| self.checker.describe(&p)),
                between: true,
                unproven: true,
            }),
        }
    }
}

/// The clearance of a trajectory, measured after tracing by the checker alone.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrajectoryClearance {
    /// The smallest clearance over the samples (m; `∞`, JSON `null`, when nothing is checked).
    pub min_gap: Real,
    /// The pair that has it, in words (`link `tool` and obstacle `box``).
    pub pair: Option<String>,
    /// The sample that has it (index from 0) and its arc length (m).
    pub sample: usize,
    /// Its arc length (m).
    pub s: Real,
    /// A certified lower bound of the clearance over every motion between consecutive
    /// samples (m): the smallest `(g_a + g_b − M) / 2` over the swept check's intervals;
    /// `∞` (JSON `null`) with fewer than two samples.
    pub swept_lower_bound: Real,
    /// Whether every sample is free and every motion between consecutive samples was
    /// certified free.
    pub certified: bool,
    /// Clearances computed to measure this: one per sample plus the bisection's midpoints.
    pub evaluations: usize,
}

/// Measures `samples` (configurations of `model`) with `checker`: each sample's
/// clearance, and each motion between consecutive samples certified again.
pub fn measure(checker: &Checker, model: &Model, samples: &[TrajectorySample]) -> TrajectoryClearance {
    let bound = SweepBound::new(checker.geometry());
    let mut scratch = checker.scratch();
    let mut out = TrajectoryClearance {
        min_gap: Real::INFINITY,
        pair: None,
        sample: 0,
        s: 0.0,
        swept_lower_bound: Real::INFINITY,
        certified: true,
        evaluations: samples.len(),
    };
    let mut previous: Option<(&[Real], Clearance)> = None;
    for (i, sample) in samples.iter().enumerate() {
        let c = checker.clearance(&mut scratch, model, &sample.q);
        out.certified &= c.gap > 0.0;
        if i == 0 || c.gap < out.min_gap {
            out.min_gap = c.gap;
            out.pair = c.pair.map(|p| checker.describe(&p));
            out.sample = i;
            out.s = sample.s;
        }
        if let Some(a) = previous {
            let check = certify_motion(checker, &bound, &mut scratch, model, a, (&sample.q, c), MIN_SWEEP_STEP);
            out.evaluations += check.evaluations;
            match check.motion {
                Motion::Free { lower } => out.swept_lower_bound = out.swept_lower_bound.min(lower),
                _ => out.certified = false,
            }
        }
        previous = Some((&sample.q, c));
    }
    out
}
