//! Healthy 7R arms decided exactly: a 1-D search over one end joint with the
//! closed form of the other six inside.
//!
//! Fix the first (or last) joint of a 7R chain at `c`: what is left is a 6R chain
//! `T_0` (the arm with that joint locked at 0), moved rigidly with `c`:
//! - first joint, `F = base · origin_1` (world frame of the joint's line):
//!   `world_from_tool = F R(c) F⁻¹ · T_0(q)`, so the 6R solves `F R(-c) F⁻¹ · target`;
//! - last joint, `X = tool` (joint frame to tool frame):
//!   `world_from_tool = T_0(q) · X⁻¹ R(c) X`, so the 6R solves `target · X⁻¹ R(-c) X`.
//!
//! One [`AnalyticIk`] of `T_0` serves every `c`. The pose is reachable iff some `c`
//! within the joint's limits gives a 6R solution within the other limits.
//!
//! # The search and what it guarantees
//! The lock values tried are the hint (the value that solved the previous target
//! of the caller's scratch), then a grid of spacing at most [`RESOLUTION`] over the
//! joint's limits, coarse to fine (both ends, the middle, the quarters, ...), each
//! a closed-form existence test; the first value with a solution ends the search.
//! When no grid value reaches, the lock values within one spacing of the grid
//! values whose closed-form candidates came nearest are searched by golden
//! section on that miss (`redundant_refine.rs`): intervals narrower than the spacing where
//! a miss leads to them (the paper arm's six pairs LM reached and the grid
//! missed). So "reachable" is always a solution, and "unreachable" means neither
//! the grid nor the refinement reaches: a pose can still be missed where every
//! reaching lock interval is narrower than the grid spacing and no near miss of
//! the closed form points to it.
//!
//! Before the closed form, a lock value is rejected when the 6R target's wrist
//! point lies outside the 6R's wrist-to-base reach ([`Reach`]): a necessary
//! condition, so the answer is the same, and on the paper arm most unreachable
//! pairs (beyond the outer shell) are rejected without a closed form at all.
//!
//! Why no Lipschitz certificate between samples: the closed form's best
//! least-squares candidate is not the distance to the 6R's reach. On the paper
//! arm (joint 7 searched) at (5, 1, −9) m, Euler (0°, 72°, 288°), the candidate at
//! c = 100° is 0.477 m off while c = 105° reaches: a step certified by that
//! residual would skip the whole reaching interval (about 101°–110.2°).

use super::analytic::classify::{Classification, Structure};
use super::analytic::{AnalyticIk, SolutionSet};
use crate::fault;
use crate::math::{Matrix3, Pose, Real, Rotation3, Vector3};
use crate::model::{JointKind, Model};
pub use cones::Cones;
use nalgebra::Unit;
pub use reach::Reach;
use std::f64::consts::TAU;

/// Largest spacing (rad) of the grid of lock values: 512 a turn, 0.70°.
pub const RESOLUTION: Real = TAU / 512.0;

/// Most grid intervals (limits spanning many turns are searched more coarsely).
const MAX_INTERVALS: usize = 4096;

/// Which end joint is searched over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FreeEnd {
    /// The chain's first joint.
    First,
    /// The chain's last joint.
    Last,
}

/// A 7R model whose chain, one end joint locked, has a closed form.
#[derive(Debug, Clone)]
pub struct RedundantChain {
    /// The model with the searched joint locked at 0.
    six: Model,
    end: FreeEnd,
    /// The searched joint's index in the robot as first loaded (0-based).
    joint: usize,
    /// `F` (first joint) or `X` (last joint), see the module docs.
    frame: Pose,
    axis: Unit<Vector3<Real>>,
    /// The grid's lock values coarse to fine, with their cosines and sines.
    grid: Vec<[Real; 3]>,
    /// The searched joint's limits and the grid's spacing (rad).
    limits: (Real, Real),
    spacing: Real,
    reach: Option<Reach>,
    cones: Option<Cones>,
    classification: Classification,
}

/// Cost rank of a closed form (lower first): the spherical wrist's, then the
/// three-parallel one's.
fn cost(s: &Structure) -> u8 {
    match s {
        Structure::SphericalWrist { .. } => 0,
        Structure::ThreeParallel => 1,
        Structure::TwoIntersecting => 2,
    }
}

impl RedundantChain {
    /// The chain of `model` (seven revolute joints), searched over the end joint
    /// whose lock gives the cheapest closed form (the last on a tie: its moved
    /// target keeps its point when the tool lies on the axis); `None` when neither
    /// end's lock has one.
    pub fn new(model: &Model) -> Option<RedundantChain> {
        RedundantChain::chosen_end(model).map(|end| end.finish(model))
    }

    /// Whether [`RedundantChain::new`] gives a chain (with `auto`: one
    /// [`RedundantChain::chosen_by_auto`] takes), without bounding its reach: the
    /// settings checks ask this several times a map, and the reach's branch and
    /// bound is most of a chain's construction.
    pub fn applies(model: &Model, auto: bool) -> bool {
        RedundantChain::chosen_end(model).is_some_and(|end| !auto || Reach::applies(&end.six))
    }

    /// The end whose lock gives the cheapest closed form (the last on a tie).
    fn chosen_end(model: &Model) -> Option<EndLock> {
        if model.dof() != 7 || model.joints().iter().any(|j| j.kind != JointKind::Revolute) {
            return None;
        }
        [FreeEnd::Last, FreeEnd::First]
            .into_iter()
            .filter_map(|end| EndLock::new(model, end))
            .min_by_key(|c| cost(&c.classification.structure))
    }
}

/// One end joint locked at 0 whose 6R has a closed form: what choosing the end
/// needs, before the grid, the reach and the cones.
struct EndLock {
    six: Model,
    end: FreeEnd,
    classification: Classification,
}

impl EndLock {
    fn new(model: &Model, end: FreeEnd) -> Option<EndLock> {
        let i = if end == FreeEnd::First { 0 } else { 6 };
        let six = fault::lock_one(model, model.joints()[i].source_index, 0.0).ok()?;
        let classification = AnalyticIk::new(&six)?.classification();
        classification.structure.closed_form().then_some(EndLock {
            six,
            end,
            classification,
        })
    }

    fn finish(self, model: &Model) -> RedundantChain {
        let EndLock {
            six,
            end,
            classification,
        } = self;
        let j = &model.joints()[if end == FreeEnd::First { 0 } else { 6 }];
        let frame = match end {
            FreeEnd::First => *model.base() * j.origin,
            FreeEnd::Last => *model.tool(),
        };
        // Grid intervals: a power of two, spacing at most RESOLUTION.
        let intervals = ((j.limits.span() / RESOLUTION).ceil() as usize)
            .clamp(1, MAX_INTERVALS)
            .next_power_of_two();
        let (lo, hi) = (j.limits.lower, j.limits.upper);
        let grid = coarse_to_fine(intervals)
            .map(|i| {
                let v = if i == intervals {
                    hi
                } else {
                    lo + (hi - lo) * i as Real / intervals as Real
                };
                [v, v.cos(), v.sin()]
            })
            .collect();
        let reach = Reach::new(&six);
        // The searched axis in the 6R's tool frame (last end: through `X⁻¹ 0`).
        let cones = reach.as_ref().filter(|_| end == FreeEnd::Last).and_then(|r| {
            let x = frame.inverse();
            let line = (x.translation.vector, x.rotation * j.axis.into_inner());
            Cones::new(&six, r.points(), line, r.scale())
        });
        RedundantChain {
            reach,
            cones,
            six,
            end,
            joint: j.source_index,
            frame,
            axis: j.axis,
            grid,
            limits: (lo, hi),
            spacing: (hi - lo) / intervals as Real,
            classification,
        }
    }
}

impl RedundantChain {
    /// The searched joint (0-based, robot numbering) and its end.
    pub fn joint(&self) -> (usize, FreeEnd) {
        (self.joint, self.end)
    }

    /// The 6R model: the arm with the searched joint locked at 0.
    pub fn six(&self) -> &Model {
        &self.six
    }

    /// The 6R's wrist-to-base reach, if its axes give one.
    pub fn reach(&self) -> Option<&Reach> {
        self.reach.as_ref()
    }

    /// Whether `--ik auto` takes the search: the chain has a rejection before the
    /// closed form (the reach, [`Reach`]; the cones need it), so the unreachable
    /// pairs beyond it cost no grid of closed forms. Every 6R inside has a reach
    /// today ([`Reach::new`]); without one the search would cost about 2.2 times
    /// LM's CPU time on the paper arm (docs/performance.md).
    pub fn chosen_by_auto(&self) -> bool {
        self.reach.is_some()
    }

    /// The shoulder and wrist cones of joints 2 and 6's limits, if the axes give them.
    pub fn cones(&self) -> Option<&Cones> {
        self.cones.as_ref()
    }

    /// The search in words, e.g. `1-D search over joint 7, closed form inside
    /// (three parallel axes 3, 4, 5, axes 1 and 2 intersect)` on the
    /// paper arm.
    pub fn describe(&self) -> String {
        let inside = self
            .classification
            .describe_with(|m| self.six.joints()[m].source_index + 1);
        let inside = inside.trim_end_matches(", closed form");
        format!(
            "1-D search over joint {}, closed form inside ({inside})",
            self.joint + 1
        )
    }

    /// The solver at tolerances (m, rad); `None` for invalid tolerances.
    pub fn solver(&self, position_tolerance: Real, orientation_tolerance: Real) -> Option<RedundantIk<'_>> {
        Some(RedundantIk {
            chain: self,
            ik: AnalyticIk::with_tolerances(&self.six, position_tolerance, orientation_tolerance)?,
            near: refine::near_solver(self, position_tolerance, orientation_tolerance)?,
            window: self
                .reach
                .as_ref()
                .map(|r| r.window(position_tolerance, orientation_tolerance)),
            tolerances: (position_tolerance, orientation_tolerance),
        })
    }
}

/// Per-thread scratch of a [`RedundantIk`]: the solution set and the lock value
/// that solved the last reached target.
#[derive(Debug, Clone, Default)]
pub struct RedundantScratch {
    set: SolutionSet,
    hint: Option<Real>,
}

impl RedundantScratch {
    /// Fresh scratch, no hint.
    pub fn new() -> RedundantScratch {
        RedundantScratch::default()
    }

    /// Forgets the hint (so that answers do not depend on earlier targets' order).
    pub fn forget_hint(&mut self) {
        self.hint = None;
    }
}

/// The 1-D search of a [`RedundantChain`] at fixed tolerances. Immutable and `Sync`.
#[derive(Debug, Clone)]
pub struct RedundantIk<'c> {
    chain: &'c RedundantChain,
    ik: AnalyticIk<'c>,
    /// The same closed form at the loose tolerances of the refinement (`redundant_refine.rs`).
    near: AnalyticIk<'c>,
    /// The admitted interval of the squared wrist-to-base distance (m²).
    window: Option<(Real, Real)>,
    /// Position (m) and orientation (rad) tolerances.
    tolerances: (Real, Real),
}

/// One target's 6R targets over the lock values `c`: `A R(-c) B` (`A = F`,
/// `B = F⁻¹ target` for the first joint, `A = target X⁻¹`, `B = X` for the last),
/// whose rotation and translation are `x₀ + cos c · x₁ + sin c · x₂` since
/// `R(k, -c) = kkᵀ + cos c (I - kkᵀ) - sin c [k]×`: a lock value's target costs a
/// few multiply-adds, no sine or pose product.
struct Moved {
    rotation: [Matrix3<Real>; 3],
    translation: [Vector3<Real>; 3],
}

impl Moved {
    /// The 6R target at the lock value of cosine `cos` and sine `sin`.
    #[inline]
    fn at(&self, cos: Real, sin: Real) -> Pose {
        let [r0, r1, r2] = &self.rotation;
        let [t0, t1, t2] = &self.translation;
        Pose::from_parts(
            nalgebra::Translation3::from(t0 + t1 * cos + t2 * sin),
            Rotation3::from_matrix_unchecked(r0 + r1 * cos + r2 * sin),
        )
    }

    /// The circle `k + cos c · u + sin c · v` of the point `x` of the 6R's tool frame.
    fn circle_of(&self, x: &Vector3<Real>) -> [Vector3<Real>; 3] {
        std::array::from_fn(|i| self.rotation[i] * x + self.translation[i])
    }
}

impl<'c> RedundantIk<'c> {
    /// The chain.
    pub fn chain(&self) -> &'c RedundantChain {
        self.chain
    }

    fn moved(&self, target: &Pose) -> Moved {
        let c = self.chain;
        let (a, b) = match c.end {
            FreeEnd::First => (c.frame, c.frame.inverse() * target),
            FreeEnd::Last => (target * c.frame.inverse(), c.frame),
        };
        // With `a = Ra k`, `b = Rbᵀ k`, `M = Ra Rb`: `Ra kkᵀ Rb = a bᵀ` and
        // `Ra [k]× Rb = [a]× M` (`R [k]× Rᵀ = [Rk]×`); likewise for `tb`.
        let k = c.axis.into_inner();
        let (ra, rb) = (a.rotation.matrix(), b.rotation.matrix());
        let tb = b.translation.vector;
        let (ak, bk, m) = (ra * k, rb.tr_mul(&k), ra * rb);
        let along = ak * bk.transpose();
        let ra_tb = ra * tb;
        let t_along = ak * k.dot(&tb);
        Moved {
            rotation: [along, m - along, -ak.cross_matrix() * m],
            translation: [t_along + a.translation.vector, ra_tb - t_along, -ak.cross(&ra_tb)],
        }
    }

    /// The 6R target at lock value `value` (rad).
    fn at(&self, m: &Moved, value: Real) -> Pose {
        let (sin, cos) = value.sin_cos();
        m.at(cos, sin)
    }

    /// Whether `target` (`world_from_tool`) has a solution within the limits (see
    /// the module docs for the guarantee).
    pub fn reachable(&self, target: &Pose, scratch: &mut RedundantScratch) -> bool {
        self.lock_value(target, scratch).is_some()
    }

    /// A lock value (rad) of the searched joint at which `target` is reached, or
    /// `None` when no grid value is (see the module docs). Remembered as the hint.
    pub fn lock_value(&self, target: &Pose, scratch: &mut RedundantScratch) -> Option<Real> {
        let m = self.moved(target);
        let admits = self.admitted(&m)?;
        let turn = |v: Real| {
            let (sin, cos) = v.sin_cos();
            [v, cos, sin]
        };
        let mut nearest = Nearest::default();
        let found = scratch
            .hint
            .map(turn)
            .iter()
            .chain(&self.chain.grid)
            .find(|&&[v, cos, sin]| {
                if !admits(cos, sin) {
                    return false;
                }
                let near = self
                    .near
                    .reachable_or_near(&m.at(cos, sin), self.tolerances, refine::NEAR_EXCESS);
                nearest.keep(v, near.miss);
                near.reached
            })
            .map(|&[v, ..]| v)
            .or_else(|| self.refine(&m, &admits, &nearest));
        if found.is_some() {
            scratch.hint = found;
        }
        found
    }

    /// The test of a lock value `c` (by `cos c`, `sin c`) against the reach, or
    /// `None` when the whole circle of the target's wrist point misses it or the
    /// cones reject the pose.
    fn admitted(&self, m: &Moved) -> Option<impl Fn(Real, Real) -> bool + use<>> {
        let (mut abc, mut window) = ([0.0; 3], (Real::NEG_INFINITY, Real::INFINITY));
        if let (Some(reach), Some(w)) = (&self.chain.reach, self.window) {
            // w(c) = k + cos c · u + sin c · v: a rotation about a fixed line.
            let [k, u, v] = m.circle_of(&reach.points().1);
            abc = reach.circle(&k, &u, &v);
            let amplitude = abc[1].hypot(abc[2]);
            if abc[0] - amplitude > w.1 || abc[0] + amplitude < w.0 {
                return None;
            }
            let (p, r) = self.tolerances;
            if self
                .chain
                .cones
                .as_ref()
                .is_some_and(|c| !c.admits(&m.at(1.0, 0.0), p, r))
            {
                return None;
            }
            window = w;
        }
        Some(move |cos: Real, sin: Real| {
            let d2 = abc[0] + abc[1] * cos + abc[2] * sin;
            d2 >= window.0 && d2 <= window.1
        })
    }

    /// The model's joint vector (rad, 7 values) of a solution of `target` with the
    /// searched joint at `value`, if there is one there.
    pub fn configuration(&self, target: &Pose, value: Real, scratch: &mut RedundantScratch) -> Option<Vec<Real>> {
        let m = self.moved(target);
        self.ik.solve_all(&self.at(&m, value), &mut scratch.set);
        let q6 = scratch.set.solutions().first()?;
        let mut q = q6.to_vec();
        match self.chain.end {
            FreeEnd::First => q.insert(0, value),
            FreeEnd::Last => q.push(value),
        }
        Some(q)
    }
}

/// The indices `0..=k` (`k` a power of two) coarse to fine: both ends, then the
/// middle, the quarters, ... each once.
fn coarse_to_fine(k: usize) -> impl Iterator<Item = usize> {
    let levels = k.trailing_zeros();
    [0, k].into_iter().chain((0..levels).rev().flat_map(move |level| {
        let s = 1usize << level;
        (s..k).step_by(2 * s)
    }))
}

#[path = "redundant_refine.rs"]
mod refine;
use refine::Nearest;

#[path = "redundant_reach.rs"]
mod reach;

#[path = "redundant_cones.rs"]
mod cones;

#[cfg(test)]
#[path = "redundant_tests.rs"]
mod tests;
