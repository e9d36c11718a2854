//! `--optimise-ranges`: coordinate ascent over the ends of the artificial ranges
//! (after Bader & Maciejewski 2020), maximising the tolerant volume (the area for
//! a planar arm).
//!
//! - **Start**: the middle quarter of each given range (its centre ± span/8),
//!   each joint's step span/8; the search stays within the given ranges. With
//!   [`OptimiseOptions::from_given`] (`--from-given`): the given ranges themselves,
//!   steps span/8, the search within the joints' limits (to refine an earlier
//!   ascent's result, e.g. on a finer grid).
//! - **Round**: every end of every joint moved by ±its step (kept inside the
//!   given range, the range at least [`MIN_STEP`] wide) is evaluated by a full
//!   tolerant build; the best strict improvement is taken (ties: the lowest joint,
//!   lower end before upper, − before +). With none, every step is halved.
//! - **Stop**: after [`OptimiseOptions::max_iterations`] rounds, or when every
//!   step is below [`OptimiseOptions::min_step`].
//! - **Soft key** ([`OptimiseOptions::soft`], `--soft`): range sets are compared by
//!   the tolerant volume, then by the soft tolerant volume
//!   ([`super::TolerantSummary::soft_objective`], built by [`super::build_soft`]).
//!   The volume is a count of cubes, flat at 0 over whole regions of range sets (the
//!   paper arm's from every start tried); the soft volume grows as the ranges move
//!   toward ones every lock of which keeps the cubes' attitudes, so the ascent climbs
//!   there too. Where the volume improves, the soft key only breaks ties.
//!
//! Every evaluation uses the request's seed (Monte Carlo, LM), so the ascent is
//! deterministic and the objective of a range set is the same whenever it is
//! evaluated.

use super::{JointRange, Tolerant, TolerantError, TolerantRequest, build, build_soft};
use crate::dexterity::{ArtificialRange, NoProgress};
use crate::math::Real;
use crate::model::{JointLimits, Model};
use serde::Serialize;

/// Default rounds of the ascent.
pub const DEFAULT_MAX_ITERATIONS: usize = 12;
/// Default smallest step (rad or m), and the narrowest range the ascent makes: 1°.
pub const MIN_STEP: Real = std::f64::consts::PI / 180.0;
/// The starting ranges' and steps' share of each given span: 1/8.
const START_FRACTION: Real = 0.125;

/// Bounds of the ascent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimiseOptions {
    /// Most rounds (each evaluates up to 4 × joints range sets).
    pub max_iterations: usize,
    /// Steps below this (rad or m) end the ascent.
    pub min_step: Real,
    /// Compare range sets by (volume, soft volume) instead of the volume alone.
    pub soft: bool,
    /// Start at the given ranges themselves (steps: an eighth of each span) and
    /// search within the joints' limits, instead of the middle quarter of the given
    /// ranges within them.
    pub from_given: bool,
}

impl Default for OptimiseOptions {
    fn default() -> OptimiseOptions {
        OptimiseOptions {
            max_iterations: DEFAULT_MAX_ITERATIONS,
            min_step: MIN_STEP,
            soft: false,
            from_given: false,
        }
    }
}

/// One round of the ascent.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OptimiseStep {
    /// Round number, from 1 (0: the start).
    pub iteration: usize,
    /// The ranges after the round, `[lower, upper]` per free joint (rad or m).
    pub ranges: Vec<[Real; 2]>,
    /// The objective after the round (m³, or m² for a planar arm).
    pub objective: Real,
    /// With the soft key: the soft objective after the round (same units).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub soft_objective: Option<Real>,
    /// The move taken, e.g. `joint 2 upper +0.39`, or `halve steps`.
    pub action: String,
    /// Range sets evaluated so far.
    pub evaluations: usize,
}

/// The ascent's result.
#[derive(Debug, Clone)]
pub struct Optimised {
    /// The best ranges found.
    pub ranges: Vec<ArtificialRange>,
    /// Their objective (m³, or m² when `planar`).
    pub objective: Real,
    /// Whether the objective is the area (every cube centre in one plane).
    pub planar: bool,
    /// Every round, the start first.
    pub history: Vec<OptimiseStep>,
    /// The tolerant map at the best ranges.
    pub best: Tolerant,
}

/// Runs the ascent from `request`'s ranges (module docs); `on_step` sees every round.
pub fn optimise(
    model: &Model,
    request: &TolerantRequest,
    options: &OptimiseOptions,
    on_step: &mut dyn FnMut(&OptimiseStep),
) -> Result<Optimised, TolerantError> {
    let (outer, mut ranges, mut steps) = start(model, request, options)?;
    let mut evaluations = 0;
    let mut evaluate = |ranges: &[[Real; 2]]| -> Result<(Key, Tolerant), TolerantError> {
        evaluations += 1;
        let request = with_ranges(model, request, ranges);
        let t = if options.soft {
            build_soft(model, &request, &NoProgress)?
        } else {
            build(model, &request, &NoProgress)?
        };
        Ok((Key::of(&t), t))
    };
    let (mut value, mut best) = evaluate(&ranges)?;
    let mut history = Vec::new();
    let mut record = |iteration: usize, ranges: &[[Real; 2]], value: Key, action: String, evaluations: usize| {
        let step = OptimiseStep {
            iteration,
            ranges: ranges.to_vec(),
            objective: value.objective,
            soft_objective: value.soft,
            action,
            evaluations,
        };
        on_step(&step);
        history.push(step);
    };
    record(0, &ranges, value, "start".into(), 1);
    let mut done = 1;
    for iteration in 1..=options.max_iterations {
        if steps.iter().all(|&s| s < options.min_step) {
            break;
        }
        let mut improved: Option<(Vec<[Real; 2]>, Key, Tolerant, String)> = None;
        for (p, outer) in outer.iter().enumerate() {
            for end in 0..2 {
                for sign in [-1.0, 1.0] {
                    let mut candidate = ranges.clone();
                    let moved = (candidate[p][end] + sign * steps[p]).clamp(outer.lower, outer.upper);
                    candidate[p][end] = moved;
                    if candidate[p][1] - candidate[p][0] < options.min_step || candidate == ranges {
                        continue;
                    }
                    let (v, t) = evaluate(&candidate)?;
                    done += 1;
                    if v.beats(improved.as_ref().map_or(value, |i| i.1)) {
                        let number = model.joints()[p].source_index + 1;
                        let action = format!("joint {number} {} {:+.4}", ["lower", "upper"][end], sign * steps[p]);
                        improved = Some((candidate, v, t, action));
                    }
                }
            }
        }
        match improved {
            Some((r, v, t, action)) => {
                (ranges, value, best) = (r, v, t);
                record(iteration, &ranges, value, action, done);
            }
            None => {
                steps.iter_mut().for_each(|s| *s *= 0.5);
                record(iteration, &ranges, value, "halve steps".into(), done);
            }
        }
    }
    Ok(Optimised {
        ranges: best.summary.ranges.clone(),
        objective: value.objective,
        planar: best.summary.tolerant_area.is_some(),
        history,
        best,
    })
}

/// The search bounds (per joint), the starting ranges and the steps (module docs).
type Start = (Vec<JointLimits>, Vec<[Real; 2]>, Vec<Real>);

fn start(model: &Model, request: &TolerantRequest, options: &OptimiseOptions) -> Result<Start, TolerantError> {
    let given = request.limits(model)?;
    let steps: Vec<Real> = given.iter().map(|l| l.span() * START_FRACTION).collect();
    if options.from_given {
        let ranges = given.iter().map(|l| [l.lower, l.upper]).collect();
        return Ok((model.joints().iter().map(|j| j.limits).collect(), ranges, steps));
    }
    let ranges = given
        .iter()
        .zip(&steps)
        .map(|(l, s)| {
            let c = 0.5 * (l.lower + l.upper);
            [c - s, c + s]
        })
        .collect();
    Ok((given, ranges, steps))
}

/// A range set's rank: the objective, then (with the soft key) the soft objective.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Key {
    objective: Real,
    soft: Option<Real>,
}

impl Key {
    fn of(t: &Tolerant) -> Key {
        Key {
            objective: objective(t),
            soft: t.summary.soft_objective,
        }
    }

    /// Strictly better: a larger objective, or the same one and a larger soft one.
    fn beats(self, other: Key) -> bool {
        let soft = |k: Key| k.soft.unwrap_or(0.0);
        self.objective > other.objective || (self.objective == other.objective && soft(self) > soft(other))
    }
}

/// The objective of a tolerant map: its area for a planar arm, else its volume.
pub(super) fn objective(t: &Tolerant) -> Real {
    t.summary.tolerant_area.unwrap_or(t.summary.tolerant_volume)
}

fn with_ranges(model: &Model, request: &TolerantRequest, ranges: &[[Real; 2]]) -> TolerantRequest {
    TolerantRequest {
        ranges: model
            .joints()
            .iter()
            .zip(ranges)
            .map(|(j, r)| JointRange {
                joint: j.source_index,
                lower: r[0],
                upper: r[1],
            })
            .collect(),
        ..request.clone()
    }
}
