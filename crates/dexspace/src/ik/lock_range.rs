//! The lock-range scan: for a joint `J` and a closed interval `[lo, hi]` of its
//! values, the set of lock values `c` at which the model with `J` locked at `c`
//! reaches a target (pose, or position for the position task), the other joints
//! within their limits, at the IK tolerances. Used by the failure-tolerant space
//! (`dexterity::tolerant`) and tolerant lock ranges of a trajectory.
//!
//! # Method and what it guarantees
//! 1. **Coarse samples**: `K + 1` values `lo + k (hi − lo) / K`, `K` a power of two
//!    with spacing `h ≤ step` ([`LockScanOptions::step`]). The locked models and
//!    their solvers at these values are built once per [`LockFamily`] /
//!    [`LockScanner`], so the coarse pass neither locks nor classifies.
//! 2. **Ends**: between a reachable and an unreachable sample, bisection down to
//!    [`LockScanOptions::end_tolerance`]; a reported end is a value the locked IK
//!    reached, and the true transition lies within `end_tolerance` of it.
//! 3. **Narrow reachable intervals** between two unreachable samples: the scalar
//!    residual `e = max(|Δp| / L, |Δθ|)` (`L` the reach bound of the tool from joint
//!    `J`, [`LockFamily::lipschitz`]) of the solver's best candidate changes by at
//!    most `|Δc|` per unit of `c` (a lock value moved by `Δc` moves the tool by at
//!    most `L |Δc|` and turns it by `|Δc|`). A gap `[a, b]` is certified
//!    unreachable when `(e_a + e_b − (b − a)) / 2 > e_tol`; otherwise it is
//!    bisected, up to [`REFINE_DEPTH`] levels, and any reachable midpoint opens an
//!    interval whose ends are bisected as in 2. So a reachable interval is missed
//!    only if it is narrower than `h / 2^REFINE_DEPTH`, or if the best
//!    least-squares residual overstates the true distance (it is an upper bound of
//!    it; the analytic solver's candidates are the exact subproblems' nearest
//!    points, so near the reach boundary it is the distance), or if the target is
//!    only lost to the *other joints' limits* there (no residual: such gaps are
//!    not refined).
//! 4. **Gaps between two reachable samples** narrower than `h` are not looked
//!    for: every reported value lies within `h / 2` of a value the IK reached, so
//!    there the target is reached within `tol + L h / 2` (m) and `tol + h / 2` (rad).
//!
//! [`LockScanner::exists`] (stop at the first reachable value) and
//! [`LockScanner::forall`] (stop at the first unreachable sample) evaluate the
//! samples coarse to fine (both ends, the middle, the quarters, ...), and agree
//! with [`LockScanner::ranges`]: `exists` is `Some` iff `ranges` is not empty,
//! `forall` is `Ok` iff `ranges` is `[[lo, hi]]`, for the analytic solver exactly
//! (each value's answer is a function of the value alone); LM (the fallback where
//! the locked chain does not decompose, and the position and axis tasks) is seeded
//! from the value, so it too answers each value the same way in every variant.
//!
//! Values are rad for revolute joints and m for prismatic ones.

use super::analytic::{AnalyticIk, SolutionSet};
use super::{Chosen, IkError, IkMethod, IkOptions, IkSolver, SolverUnavailable, SolverUse, TaskMask, choose};
use crate::fault;
use crate::math::{Pose, Real, Rotation3, Translation3, Vector3};
use crate::model::{JointKind, LockError, Model};
use std::f64::consts::TAU;

/// Default largest spacing of the coarse samples (rad): 128 a turn, 2.8125°.
pub const DEFAULT_SCAN_STEP: Real = TAU / 128.0;
/// Default width (rad or m) to which the ends of an interval are bisected.
pub const DEFAULT_END_TOLERANCE: Real = 1e-8;
/// Levels of bisection of a gap between two unreachable samples whose residuals
/// do not rule out a reachable value between them (see the module docs, 3).
pub const REFINE_DEPTH: u32 = 8;
/// Most coarse intervals of one scan (`K`): a range of 4 turns at the default step.
pub const MAX_SAMPLES: usize = 512;
/// Slack (rad or m) of the check that a range lies within the joint's limits.
const RANGE_SLACK: Real = 1e-9;

/// What the locked arm must reach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LockTarget {
    /// A tool pose `world_from_tool` (the task of the options' mask: full or axis).
    Pose(Pose),
    /// A tool position (m, world frame), orientation free.
    Position(Vector3<Real>),
}

/// How a scan samples and solves.
#[derive(Debug, Clone, PartialEq)]
pub struct LockScanOptions {
    /// Largest spacing of the coarse samples (rad or m).
    pub step: Real,
    /// Width (rad or m) to which interval ends are bisected.
    pub end_tolerance: Real,
    /// Tolerances and LM budget; the mask follows the target (position targets
    /// are solved with [`TaskMask::Position`]).
    pub ik: IkOptions,
    /// The solver of the locked chain (`auto`: analytic where it decomposes).
    pub method: IkMethod,
    /// Seed of LM's random restarts (mixed with the lock value).
    pub seed: u64,
}

impl Default for LockScanOptions {
    fn default() -> LockScanOptions {
        LockScanOptions {
            step: DEFAULT_SCAN_STEP,
            end_tolerance: DEFAULT_END_TOLERANCE,
            ik: IkOptions::default(),
            method: IkMethod::Auto,
            seed: 1,
        }
    }
}

/// Why a scan cannot be set up.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum LockScanError {
    /// The joint cannot be locked (no such joint, already locked, ...).
    #[error(transparent)]
    Lock(#[from] LockError),
    /// The interval is not a range of the joint's values.
    #[error("lock range of joint {joint}: {message}")]
    Range {
        /// The joint, 1-based as the robot numbers it.
        joint: usize,
        /// What is wrong.
        message: String,
    },
    /// Bad scan or IK options.
    #[error("lock scan: {0}")]
    Options(String),
    /// The IK options were refused.
    #[error(transparent)]
    Ik(#[from] IkError),
    /// `analytic` asked of a locked chain that does not decompose.
    #[error(transparent)]
    Solver(#[from] SolverUnavailable),
}

/// The locked models of one joint at the coarse samples of one range: built once,
/// shared by every scan of that joint and range (`Sync`).
#[derive(Debug, Clone)]
pub struct LockFamily {
    healthy: Model,
    joint: usize,
    lo: Real,
    hi: Real,
    values: Vec<Real>,
    models: Vec<Model>,
    lipschitz: Real,
    revolute: bool,
    options: LockScanOptions,
}

impl LockFamily {
    /// The family of joint `joint` (0-based index in the robot as first loaded) of
    /// `model` over `[lo, hi]` (within the joint's limits, `lo ≤ hi`).
    pub fn new(
        model: &Model,
        joint: usize,
        lo: Real,
        hi: Real,
        options: &LockScanOptions,
    ) -> Result<Self, LockScanError> {
        let Some(position) = model.joints().iter().position(|j| j.source_index == joint) else {
            // Not a free joint: the lock's own error says why.
            return Err(fault::LockedJoint::new(model, joint, 0.0).err().map_or_else(
                || LockScanError::Options(format!("joint {} is not free", joint + 1)),
                LockScanError::Lock,
            ));
        };
        let j = &model.joints()[position];
        let bad = |message: String| LockScanError::Range {
            joint: joint + 1,
            message,
        };
        if !(lo.is_finite() && hi.is_finite()) || lo > hi {
            return Err(bad(format!("[{lo}, {hi}] is not an interval")));
        }
        if lo < j.limits.lower - RANGE_SLACK || hi > j.limits.upper + RANGE_SLACK {
            return Err(bad(format!(
                "[{lo}, {hi}] leaves the limits [{}, {}]",
                j.limits.lower, j.limits.upper
            )));
        }
        let positive = |t: Real| t > 0.0 && t.is_finite();
        if !positive(options.step) || !positive(options.end_tolerance) {
            return Err(LockScanError::Options(format!(
                "step {} and end tolerance {} must be positive",
                options.step, options.end_tolerance
            )));
        }
        options.ik.validate()?;
        let intervals = ((hi - lo) / options.step).ceil().max(1.0) as usize;
        let k = intervals.next_power_of_two();
        if k > MAX_SAMPLES {
            return Err(bad(format!(
                "{} samples at step {} exceed {MAX_SAMPLES}",
                k, options.step
            )));
        }
        let k = if hi == lo { 0 } else { k };
        let values: Vec<Real> = (0..=k)
            .map(|i| {
                if i == k {
                    hi
                } else {
                    lo + (hi - lo) * i as Real / k.max(1) as Real
                }
            })
            .collect();
        let models = values
            .iter()
            .map(|&c| fault::lock_one(model, joint, c))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(LockFamily {
            healthy: model.clone(),
            joint,
            lo,
            hi,
            values,
            models,
            lipschitz: reach_bound(model, position),
            revolute: j.kind == JointKind::Revolute,
            options: options.clone(),
        })
    }

    /// The coarse sample values, ascending (`lo` first, `hi` last).
    pub fn values(&self) -> &[Real] {
        &self.values
    }

    /// The locked models at [`LockFamily::values`].
    pub fn models(&self) -> &[Model] {
        &self.models
    }

    /// The joint (0-based, robot numbering) and the range.
    pub fn range(&self) -> (usize, Real, Real) {
        (self.joint, self.lo, self.hi)
    }

    /// `L` (m): an upper bound of the tool point's distance from the joint's frame
    /// origin in any configuration, so of how far a lock value change of 1 rad moves it.
    pub fn lipschitz(&self) -> Real {
        self.lipschitz
    }

    /// The scanner: the coarse samples' solvers, chosen once.
    pub fn scanner(&self, target_kind: TaskMask) -> Result<LockScanner<'_>, LockScanError> {
        let options = self.ik_options(target_kind);
        let solvers = self
            .models
            .iter()
            .map(|m| solver_for(m, self.options.method, &options))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(LockScanner {
            family: self,
            solvers,
            options,
        })
    }

    fn ik_options(&self, mask: TaskMask) -> IkOptions {
        IkOptions {
            mask,
            ..self.options.ik.clone()
        }
    }
}

/// Upper bound of the tool point's distance from joint `position`'s frame origin:
/// the later origins' and the tool's offsets, plus the prismatic travels.
fn reach_bound(model: &Model, position: usize) -> Real {
    let joints = &model.joints()[position + 1..];
    let links: Real = joints.iter().map(|j| j.origin.translation.vector.norm()).sum();
    let travel: Real = joints
        .iter()
        .filter(|j| j.kind == JointKind::Prismatic)
        .map(|j| (j.limits.lower + j.offset).abs().max((j.limits.upper + j.offset).abs()))
        .sum();
    links + travel + model.tool().translation.vector.norm()
}

fn solver_for<'m>(
    model: &'m Model,
    method: IkMethod,
    options: &IkOptions,
) -> Result<Option<AnalyticIk<'m>>, LockScanError> {
    Ok(match choose(model, method, options, SolverUse::Queries)? {
        Chosen::Analytic(a) => Some(a),
        Chosen::Numeric | Chosen::Axis(_) => None,
    })
}

/// [`LockScanner::coverage`]: the share of a range's coarse samples that keep a target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Coverage {
    /// Samples whose lock reaches the target.
    pub reached: usize,
    /// Samples of the range ([`LockFamily::values`]).
    pub samples: usize,
    /// The first unreached sample in `forall`'s coarse-to-fine order, `None` when all reach.
    pub witness: Option<usize>,
}

impl Coverage {
    /// `reached / samples`, in [0, 1].
    pub fn fraction(&self) -> Real {
        self.reached as Real / self.samples.max(1) as Real
    }
}

/// One evaluated lock value.
#[derive(Debug, Clone, Copy)]
struct Point {
    c: Real,
    reached: bool,
    /// The scaled residual `e` of the best candidate (0 when reached, +∞ when
    /// unknown: the candidates failed only on the other joints' limits).
    residual: Real,
}

/// Two neighbouring evaluated lock values and how many times the coarse gap they
/// lie in has been halved to reach them.
#[derive(Debug, Clone, Copy)]
struct Gap {
    a: Point,
    b: Point,
    depth: u32,
}

impl Gap {
    /// Neighbouring coarse samples.
    fn new(a: Point, b: Point) -> Gap {
        Gap { a, b, depth: 0 }
    }
}

/// Scans targets over one [`LockFamily`]. Immutable and `Sync`: share it across
/// threads, each with its own [`ScanScratch`].
#[derive(Debug, Clone)]
pub struct LockScanner<'f> {
    family: &'f LockFamily,
    /// Per coarse sample: its analytic solver, or `None` for LM.
    solvers: Vec<Option<AnalyticIk<'f>>>,
    options: IkOptions,
}

/// Per-thread scratch of a [`LockScanner`]: the analytic solution set and LM
/// solvers of the coarse samples (made on first use).
#[derive(Debug, Default)]
pub struct ScanScratch<'f> {
    set: SolutionSet,
    numeric: Vec<Option<IkSolver<'f>>>,
    coarse: Vec<Point>,
}

impl<'f> LockScanner<'f> {
    /// Fresh scratch for one thread.
    pub fn scratch(&self) -> ScanScratch<'f> {
        ScanScratch {
            set: SolutionSet::new(),
            numeric: (0..self.solvers.len()).map(|_| None).collect(),
            coarse: Vec::with_capacity(self.solvers.len()),
        }
    }

    /// The family scanned.
    pub fn family(&self) -> &'f LockFamily {
        self.family
    }

    /// The set of lock values in `[lo, hi]` at which `target` is reached: sorted,
    /// disjoint closed intervals `[start, end]` (see the module docs for what is
    /// guaranteed).
    pub fn ranges(&self, target: &LockTarget, scratch: &mut ScanScratch<'f>) -> Vec<[Real; 2]> {
        let n = self.family.values.len();
        let mut coarse = std::mem::take(&mut scratch.coarse);
        coarse.clear();
        for k in 0..n {
            coarse.push(self.coarse(k, target, scratch));
        }
        let mut out = Vec::new();
        let mut open = coarse[0].reached.then_some(coarse[0].c);
        for w in coarse.windows(2) {
            self.segment(Gap::new(w[0], w[1]), target, scratch, &mut open, &mut out);
        }
        if let Some(start) = open {
            out.push([start, coarse[n - 1].c]);
        }
        scratch.coarse = coarse;
        out
    }

    /// A lock value in `[lo, hi]` at which `target` is reached, or `None` when
    /// [`LockScanner::ranges`] is empty. Stops at the first reached value.
    pub fn exists(&self, target: &LockTarget, scratch: &mut ScanScratch<'f>) -> Option<Real> {
        let n = self.family.values.len();
        for k in coarse_to_fine(n) {
            let p = self.coarse(k, target, scratch);
            if p.reached {
                return Some(p.c);
            }
        }
        // Every sample missed: look into the gaps (the same refinement as `ranges`).
        let mut a = self.coarse(0, target, scratch);
        for k in 1..n {
            let b = self.coarse(k, target, scratch);
            if let Some(c) = self.find_in_gap(Gap::new(a, b), target, scratch) {
                return Some(c);
            }
            a = b;
        }
        None
    }

    /// `Ok(())` when every coarse sample of `[lo, hi]` is reached (then
    /// [`LockScanner::ranges`] is `[[lo, hi]]`), else `Err(c)`: the first
    /// unreached sample found, coarse to fine.
    pub fn forall(&self, target: &LockTarget, scratch: &mut ScanScratch<'f>) -> Result<(), Real> {
        self.forall_sample(target, scratch).map_err(|k| self.family.values[k])
    }

    /// [`LockScanner::forall`], the unreached sample as its index into
    /// [`LockFamily::values`].
    pub fn forall_sample(&self, target: &LockTarget, scratch: &mut ScanScratch<'f>) -> Result<(), usize> {
        match coarse_to_fine(self.family.values.len()).find(|&k| !self.sample_reached(k, target, scratch)) {
            Some(k) => Err(k),
            None => Ok(()),
        }
    }

    /// Every coarse sample evaluated (no early stop): how many reach `target`, and
    /// the first unreached one in [`LockScanner::forall_sample`]'s order (its `Err`),
    /// skipping the sample `skip` (counted unreached and, when no other sample is
    /// found unreached first, the witness: a degenerate lock).
    pub fn coverage(&self, target: &LockTarget, skip: Option<usize>, scratch: &mut ScanScratch<'f>) -> Coverage {
        let mut reached = 0;
        let mut witness = None;
        for k in coarse_to_fine(self.family.values.len()) {
            let hit = skip != Some(k) && self.sample_reached(k, target, scratch);
            reached += usize::from(hit);
            if !hit && witness.is_none() {
                witness = Some(k);
            }
        }
        Coverage {
            reached,
            samples: self.family.values.len(),
            witness,
        }
    }

    /// Whether the lock at coarse sample `k` ([`LockFamily::values`]) reaches
    /// `target`, by its prebuilt solver (the quick test, no residual).
    pub fn sample_reached(&self, k: usize, target: &LockTarget, scratch: &mut ScanScratch<'f>) -> bool {
        match (&self.solvers[k], target) {
            (Some(ik), LockTarget::Pose(pose)) => ik.reachable(pose),
            _ => self.coarse(k, target, scratch).reached,
        }
    }

    /// Evaluates coarse sample `k` with its prebuilt solver.
    fn coarse(&self, k: usize, target: &LockTarget, scratch: &mut ScanScratch<'f>) -> Point {
        let c = self.family.values[k];
        match (&self.solvers[k], target) {
            (Some(ik), LockTarget::Pose(_)) => self.analytic(ik, c, target, &mut scratch.set),
            _ => {
                let model = &self.family.models[k];
                let options = &self.options;
                let solver = scratch.numeric[k]
                    .get_or_insert_with(|| IkSolver::with_options(model, options).expect("options validated"));
                self.numeric(solver, c, target)
            }
        }
    }

    /// Evaluates an arbitrary lock value: locks and chooses the solver on demand
    /// (refinement only, so rare next to the coarse samples).
    fn at(&self, c: Real, target: &LockTarget, scratch: &mut ScanScratch<'f>) -> Point {
        let f = self.family;
        let Ok(model) = fault::lock_one(&f.healthy, f.joint, c) else {
            return unreached(c, Real::INFINITY);
        };
        match solver_for(&model, f.options.method, &self.options) {
            Ok(Some(ik)) if matches!(target, LockTarget::Pose(_)) => self.analytic(&ik, c, target, &mut scratch.set),
            _ => match IkSolver::with_options(&model, &self.options) {
                Ok(mut solver) => self.numeric(&mut solver, c, target),
                Err(_) => unreached(c, Real::INFINITY),
            },
        }
    }

    fn analytic(&self, ik: &AnalyticIk, c: Real, target: &LockTarget, set: &mut SolutionSet) -> Point {
        let LockTarget::Pose(pose) = target else {
            unreachable!("position targets are solved by LM (the analytic solver takes poses)")
        };
        ik.solve_all(pose, set);
        if !set.is_empty() {
            return reached(c);
        }
        let e = set
            .best_residual()
            .map_or(Real::INFINITY, |(r, _)| self.scaled(r.position, r.orientation));
        unreached(c, e)
    }

    fn numeric(&self, solver: &mut IkSolver, c: Real, target: &LockTarget) -> Point {
        let pose = match target {
            LockTarget::Pose(p) => *p,
            LockTarget::Position(p) => Pose::from_parts(Translation3::from(*p), Rotation3::identity()),
        };
        let seed = self.family.options.seed ^ c.to_bits().rotate_left(17);
        match solver.solve_configured_seeded(&pose, &[], seed) {
            Ok(s) if s.converged => reached(c),
            Ok(s) => {
                let orientation = if self.options.mask == TaskMask::Position {
                    0.0
                } else {
                    s.orientation_error
                };
                unreached(c, self.scaled(s.position_error, orientation))
            }
            Err(_) => unreached(c, Real::INFINITY),
        }
    }

    /// `e = max(|Δp| / L, |Δθ|)`, the orientation only for a revolute lock (a
    /// prismatic lock does not turn the tool).
    fn scaled(&self, position: Real, orientation: Real) -> Real {
        let f = self.family;
        let p = if f.lipschitz > 0.0 {
            position / f.lipschitz
        } else {
            Real::INFINITY
        };
        if f.revolute { p.max(orientation) } else { p }
    }

    /// `e` of a reached value at the tolerances.
    fn tolerance(&self) -> Real {
        self.scaled(self.options.position_tolerance, self.options.orientation_tolerance)
    }

    /// Whether the residuals at `a` and `b` rule out a reached value between them.
    fn certified(&self, a: Point, b: Point) -> bool {
        if a.residual.is_infinite() || b.residual.is_infinite() {
            return true;
        }
        (a.residual + b.residual - (b.c - a.c)) / 2.0 > self.tolerance()
    }

    /// The halves of `gap` at its middle sample, or `None` where it is refined no
    /// further: at [`REFINE_DEPTH`], or where the residuals rule out a reached value
    /// inside it.
    fn split(&self, gap: Gap, target: &LockTarget, scratch: &mut ScanScratch<'f>) -> Option<(Gap, Gap)> {
        let Gap { a, b, depth } = gap;
        if depth >= REFINE_DEPTH || self.certified(a, b) {
            return None;
        }
        let m = self.at(0.5 * (a.c + b.c), target, scratch);
        let depth = depth + 1;
        Some((Gap { a, b: m, depth }, Gap { a: m, b, depth }))
    }

    fn segment(
        &self,
        gap: Gap,
        target: &LockTarget,
        scratch: &mut ScanScratch<'f>,
        open: &mut Option<Real>,
        out: &mut Vec<[Real; 2]>,
    ) {
        let Gap { a, b, .. } = gap;
        match (a.reached, b.reached) {
            (true, true) => {}
            (true, false) => {
                let (last, _) = self.bisect(a, b, target, scratch);
                out.push([open.take().unwrap_or(a.c), last.c]);
            }
            (false, true) => {
                let (_, first) = self.bisect(a, b, target, scratch);
                *open = Some(first.c);
            }
            (false, false) => {
                if let Some((left, right)) = self.split(gap, target, scratch) {
                    self.segment(left, target, scratch, open, out);
                    self.segment(right, target, scratch, open, out);
                }
            }
        }
    }

    /// The first reached value in `gap` that [`LockScanner::segment`]'s refinement
    /// would find, if any.
    fn find_in_gap(&self, gap: Gap, target: &LockTarget, scratch: &mut ScanScratch<'f>) -> Option<Real> {
        let (left, right) = self.split(gap, target, scratch)?;
        if left.b.reached {
            return Some(left.b.c);
        }
        self.find_in_gap(left, target, scratch)
            .or_else(|| self.find_in_gap(right, target, scratch))
    }

    /// Bisects a transition between `a` and `b` (one reached, one not) down to the
    /// end tolerance; returns the final `(left, right)` points.
    fn bisect(&self, mut a: Point, mut b: Point, target: &LockTarget, scratch: &mut ScanScratch<'f>) -> (Point, Point) {
        while b.c - a.c > self.family.options.end_tolerance {
            let m = self.at(0.5 * (a.c + b.c), target, scratch);
            if m.c <= a.c || m.c >= b.c {
                break;
            }
            if m.reached == a.reached {
                a = m;
            } else {
                b = m;
            }
        }
        (a, b)
    }
}

fn reached(c: Real) -> Point {
    Point {
        c,
        reached: true,
        residual: 0.0,
    }
}

fn unreached(c: Real, residual: Real) -> Point {
    Point {
        c,
        reached: false,
        residual,
    }
}

/// The indices `0..n` (`n − 1` a power of two, or `n = 1`) coarse to fine: both
/// ends, then the middle, the quarters, ... each once.
fn coarse_to_fine(n: usize) -> impl Iterator<Item = usize> {
    let k = n.saturating_sub(1);
    let levels = if k == 0 { 0 } else { k.trailing_zeros() };
    std::iter::once(0)
        .chain((k > 0).then_some(k))
        .chain((0..levels).rev().flat_map(move |level| {
            let s = 1usize << level;
            (s..k).step_by(2 * s)
        }))
}

#[cfg(test)]
#[path = "lock_range_tests.rs"]
mod tests;
