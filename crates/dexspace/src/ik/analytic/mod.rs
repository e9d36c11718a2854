//! Analytic inverse kinematics of 6R chains by subproblem decomposition (after
//! IK-Geo, Elias & Wen, and EAIK, Ostermeier, Külz & Althoff).
//!
//! [`AnalyticIk::new`] reads the model's joint lines at the zero motion
//! ([`classify::ChainGeometry`]), and looks for a decomposition
//! ([`classify::Structure`]) of the chain as given or read from the tool:
//! - a spherical wrist (axes 4, 5, 6 meet) with axes 1, 2 or 2, 3 intersecting,
//!   or 2, 3 parallel;
//! - three parallel axes 2, 3, 4 with axes 5, 6 intersecting (UR-type);
//! - else axes 2, 3 and axes 5, 6 intersecting: a 1-D search over θ1 (`search`).
//!
//! The first two are closed form: subproblems 1–4 ([`subproblems`]), up to 8
//! branches. The search samples four branch errors on the θ1 arcs where
//! subproblem 3 is exact (closed form), refines each sign change and each
//! minimum of `|e|` that may touch zero, and polishes the six angles by Newton
//! steps; its candidates are always checked by FK.
//! [`AnalyticIk::solve_all`] returns every solution within the joint limits,
//! including the 2π-shifted copies of a joint value when its limits span more
//! than one turn; when there is none it reports the residual of the best
//! least-squares candidate. No allocation once the [`SolutionSet`] has grown to
//! its working size.
//!
//! Candidates whose subproblems all had exact solutions are returned as they are
//! (their FK error is rounding, ~1e-14). A candidate from a least-squares
//! subproblem (the pose at or beyond the reach boundary) is checked by FK and
//! accepted only if it meets the tolerances.

pub mod axis;
pub mod classify;
pub mod subproblems;

pub use near::NearMiss;
pub use prepared::PreparedAttitudes;
pub use singular::SINGULAR_TOLERANCE;

mod chain;
mod near;
mod parallel;
mod prepared;
mod search;
mod search_certify;
#[cfg(test)]
mod search_certify_tests;
#[cfg(test)]
mod search_reference;
mod search_scan;
mod singular;
mod spherical;
mod wrist;

use crate::kinematics::tool_pose;
use crate::math::{Pose, Real, Vector3, orientation_error};
use crate::model::Model;
use chain::Emit;
use classify::{ChainGeometry, Classification, Structure};
use std::f64::consts::TAU;
use std::ops::ControlFlow;
pub use wrist::WristReach;

/// Joint values this close (rad) to a limit count as within it (then clamped).
pub const LIMIT_SLACK: Real = 1e-12;
/// Margin (rad) of [`AnalyticIk`]'s quick test for a joint value's second copy
/// within the limits: far above the rounding of `x + 2π` (~1e-15 for values of a
/// few turns), so the test never misses a copy.
const COPY_MARGIN: Real = 1e-9;
/// Two solutions closer than this (rad, every joint, modulo 2π) are one: the
/// default orientation tolerance, below which a solution is not determined. A
/// double root of a subproblem comes out as two roots 5e-8 to 8e-7 rad apart
/// (the square root of a rounded discriminant); this merges them.
pub const DUPLICATE_TOLERANCE: Real = DEFAULT_ORIENTATION_TOLERANCE;
/// Default position tolerance (m) for least-squares candidates: the numeric solver's default.
pub const DEFAULT_POSITION_TOLERANCE: Real = 1e-6;
/// Default orientation tolerance (rad) for least-squares candidates.
pub const DEFAULT_ORIENTATION_TOLERANCE: Real = 1e-6;

/// The pose error of a joint vector: position (m) and orientation (rad).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Residual {
    /// Distance between target and reached tool point (m).
    pub position: Real,
    /// Rotation angle between target and reached attitude (rad).
    pub orientation: Real,
}

/// Every solution of one query. Reused between queries: [`AnalyticIk::solve_all`]
/// clears it and keeps its capacity.
#[derive(Debug, Clone, Default)]
pub struct SolutionSet {
    /// All solutions within the limits, one joint vector (rad) after another.
    solutions: Vec<[Real; 6]>,
    /// One representative per distinct solution modulo 2π (within the limits).
    branches: Vec<[Real; 6]>,
    /// Branches rejected because a joint has no value within its limits.
    outside_limits: usize,
    /// The best rejected least-squares candidate, if any.
    residual: Option<(Residual, [Real; 6])>,
}

impl SolutionSet {
    /// An empty set.
    pub fn new() -> SolutionSet {
        SolutionSet::default()
    }

    fn clear(&mut self) {
        self.solutions.clear();
        self.branches.clear();
        self.outside_limits = 0;
        self.residual = None;
    }

    /// Every solution within the joint limits (rad, model joint order).
    pub fn solutions(&self) -> &[[Real; 6]] {
        &self.solutions
    }

    /// Number of solutions.
    pub fn len(&self) -> usize {
        self.solutions.len()
    }

    /// No solution: the pose is out of reach (or only reachable outside the limits).
    pub fn is_empty(&self) -> bool {
        self.solutions.is_empty()
    }

    /// The distinct solutions modulo 2π (each once, as its first in-limit copy).
    pub fn branches(&self) -> &[[Real; 6]] {
        &self.branches
    }

    /// Exact candidates rejected by the joint limits.
    pub fn outside_limits(&self) -> usize {
        self.outside_limits
    }

    /// When no candidate met the tolerances: the error and joint vector of the
    /// best least-squares candidate (the pose is out of reach by about that much).
    pub fn best_residual(&self) -> Option<(Residual, &[Real; 6])> {
        self.residual.as_ref().map(|(r, q)| (*r, q))
    }
}

/// The decomposition with its precomputed constants (the three-parallel one's
/// are the largest, so boxed: one pointer per query).
#[derive(Debug, Clone)]
enum Solver {
    Spherical(spherical::Spherical),
    ThreeParallel(Box<parallel::ThreeParallel>),
    Search(search::Search),
}

/// Analytic IK for one 6R model. Immutable and `Sync`: share one across threads,
/// each with its own [`SolutionSet`].
#[derive(Debug, Clone)]
pub struct AnalyticIk<'m> {
    model: &'m Model,
    classification: Classification,
    solver: Solver,
    /// Joint offsets (q = θ - offset), limits, and whether a limit span covers a turn.
    offset: [Real; 6],
    lower: [Real; 6],
    upper: [Real; 6],
    full_turn: [bool; 6],
    /// Joint values (rad) above which a first copy has no second one within the
    /// limits for certain: `upper + LIMIT_SLACK - 2π + COPY_MARGIN`, or -∞ for
    /// joints whose limits span less than a turn.
    copy_max: [Real; 6],
    /// `lower - LIMIT_SLACK` and `upper + LIMIT_SLACK` (rad): the bounds every
    /// candidate is tested against, computed once.
    turn_lo: [Real; 6],
    upper_slack: [Real; 6],
    position_tolerance: Real,
    orientation_tolerance: Real,
    /// The axis task ([`axis`]): the model's last joint is a virtual roll about
    /// the tool z axis, and a candidate's orientation error is the angle between
    /// its tool z axis and the target's.
    axis_task: bool,
}

impl<'m> AnalyticIk<'m> {
    /// The analytic solver for `model` with the default tolerances, or `None` when
    /// the chain does not decompose (not six revolute joints, or no known structure).
    pub fn new(model: &'m Model) -> Option<AnalyticIk<'m>> {
        AnalyticIk::with_tolerances(model, DEFAULT_POSITION_TOLERANCE, DEFAULT_ORIENTATION_TOLERANCE)
    }

    /// As [`AnalyticIk::new`], with the tolerances (m, rad) a least-squares
    /// candidate must meet to count as a solution (non-positive or non-finite
    /// values give `None`).
    pub fn with_tolerances(
        model: &'m Model,
        position_tolerance: Real,
        orientation_tolerance: Real,
    ) -> Option<AnalyticIk<'m>> {
        let valid = |t: Real| t > 0.0 && t.is_finite();
        if !valid(position_tolerance) || !valid(orientation_tolerance) {
            return None;
        }
        let forward = ChainGeometry::from_model(model)?;
        let classification = classify::classify(&forward)?;
        let g = if classification.reversed {
            forward.reversed()
        } else {
            forward
        };
        let solver = match classification.structure {
            Structure::SphericalWrist { position } => Solver::Spherical(spherical::Spherical::new(&g, position)?),
            Structure::ThreeParallel => Solver::ThreeParallel(Box::new(parallel::ThreeParallel::new(&g)?)),
            Structure::TwoIntersecting => Solver::Search(search::Search::new(&g)?),
        };
        let mut offset = [0.0; 6];
        let mut lower = [0.0; 6];
        let mut upper = [0.0; 6];
        let mut full_turn = [false; 6];
        for (i, j) in model.joints().iter().enumerate() {
            offset[i] = j.offset;
            lower[i] = j.limits.lower;
            upper[i] = j.limits.upper;
            full_turn[i] = j.limits.span() >= TAU;
        }
        Some(AnalyticIk {
            model,
            classification,
            solver,
            offset,
            lower,
            upper,
            full_turn,
            copy_max: std::array::from_fn(|i| {
                if full_turn[i] {
                    upper[i] + LIMIT_SLACK - TAU + COPY_MARGIN
                } else {
                    Real::NEG_INFINITY
                }
            }),
            turn_lo: lower.map(|l| l - LIMIT_SLACK),
            upper_slack: upper.map(|u| u + LIMIT_SLACK),
            position_tolerance,
            orientation_tolerance,
            axis_task: false,
        })
    }

    /// The model.
    pub fn model(&self) -> &'m Model {
        self.model
    }

    /// The decomposition in use.
    pub fn classification(&self) -> Classification {
        self.classification
    }

    /// Whether `--ik auto` (and the map builder's auto mode) uses this solver: every
    /// decomposition. The 1-D search scans the closed-form θ1 arcs where the elbow
    /// reaches (a pose out of reach ends before any sampling) and refines sign
    /// changes and touching zeros of its branch errors; on the paper arm's lock-3,
    /// -4 and -5 maps it decides every pair faster than LM and reaches every pair
    /// LM's exhaustive reference reaches.
    pub fn chosen_by_auto(&self) -> bool {
        true
    }

    /// The decomposition in words, joints in the robot's own 1-based numbering
    /// (as first loaded, before locks).
    pub fn describe(&self) -> String {
        self.classification
            .describe_with(|m| self.model.joints()[m].source_index + 1)
    }

    /// Runs the decomposition for `target`; candidates in the solved chain's order.
    #[inline]
    fn enumerate(&self, target: &Pose, out: &mut impl Emit) -> ControlFlow<()> {
        let (r, p) = if self.classification.reversed {
            let inv = target.inverse();
            (*inv.rotation.matrix(), inv.translation.vector)
        } else {
            (*target.rotation.matrix(), target.translation.vector)
        };
        match &self.solver {
            Solver::Spherical(s) => s.solve(&r, &p, out),
            Solver::ThreeParallel(s) => s.solve(&r, &p, out),
            Solver::Search(s) => s.solve(&r, &p, out),
        }
    }

    /// The model joint values (rad) of a candidate's angles θ.
    #[inline]
    fn joint_values(&self, theta: &[Real; 6]) -> [Real; 6] {
        let mut q = [0.0; 6];
        for (i, t) in theta.iter().enumerate() {
            let m = if self.classification.reversed { 5 - i } else { i };
            q[m] = t - self.offset[m];
        }
        q
    }

    /// The smallest value of `v + 2πk` not below `lower - LIMIT_SLACK`.
    #[inline]
    fn first_in_turn(&self, i: usize, v: Real) -> Real {
        let lo = self.turn_lo[i];
        if v >= lo && v < lo + TAU {
            return v;
        }
        v - TAU * ((v - lo) / TAU).floor()
    }

    fn error(&self, target: &Pose, q: &[Real; 6]) -> Residual {
        let reached = tool_pose(self.model, q);
        let d: Vector3<Real> = target.translation.vector - reached.translation.vector;
        let (t, r) = (target.rotation.matrix(), reached.rotation.matrix());
        let orientation = if self.axis_task {
            crate::math::axis_angle(&t.column(2).into_owned(), &r.column(2).into_owned())
        } else {
            orientation_error(t, r).norm()
        };
        Residual {
            position: d.norm(),
            orientation,
        }
    }

    fn meets(&self, r: &Residual) -> bool {
        r.position <= self.position_tolerance && r.orientation <= self.orientation_tolerance
    }

    /// Every solution for `target` (`world_from_tool`) within the joint limits,
    /// written into `out` (cleared first).
    pub fn solve_all(&self, target: &Pose, out: &mut SolutionSet) {
        out.clear();
        let mut collect = Collect {
            ik: self,
            target,
            pruning: self.pruning(target, false),
            out,
            deferred: [[0.0; 6]; MAX_DEFERRED],
            n_deferred: 0,
            distinct: false,
        };
        let _ = self.enumerate(target, &mut collect);
        // Hopeless candidates cannot be solutions; their residuals matter only
        // when nothing else is. (Borrowed, not moved out: a move copies the array.)
        let Collect {
            out,
            deferred,
            n_deferred,
            ..
        } = &mut collect;
        if out.solutions.is_empty() {
            for theta in &deferred[..*n_deferred] {
                let q = self.joint_values(theta);
                let r = self.error(target, &q);
                self.consider_residual(r, q, out);
            }
        } else {
            out.residual = None;
        }
    }

    /// Keeps `(r, q)` as the best rejected candidate if it beats the current one.
    fn consider_residual(&self, r: Residual, q: [Real; 6], out: &mut SolutionSet) {
        if out
            .residual
            .is_none_or(|(b, _)| r.position + r.orientation < b.position + b.orientation)
        {
            out.residual = Some((r, q));
        }
    }

    /// The tolerances in the solved chain's frame ([`chain::Pruning`]). Read from
    /// the tool, the target is `(R*ᵀ, -R*ᵀp*)`: the orientation error is the
    /// same angle, and `|R*ᵀp* - Rᵀp| ≤ |p* - p| + φ|p|` with `|p| ≤ |p*| + |p* - p|`.
    fn pruning(&self, target: &Pose, skip: bool) -> chain::Pruning {
        let position = if self.classification.reversed {
            let reach = target.translation.vector.norm() + self.position_tolerance;
            self.position_tolerance + self.orientation_tolerance * reach
        } else {
            self.position_tolerance
        };
        chain::Pruning {
            position,
            orientation: self.orientation_tolerance,
            // Read from the tool, the axis task's virtual roll is the solved
            // chain's first joint ([`axis`]).
            conditional: !(self.axis_task && self.classification.reversed),
            skip,
        }
    }

    /// Adds the in-limit copies of one candidate (unless it repeats a branch;
    /// `distinct` when it cannot, see [`chain::Emit::distinct`]).
    #[inline(always)]
    fn push_branch(&self, q: &[Real; 6], distinct: bool, out: &mut SolutionSet) {
        let mut first = [0.0; 6];
        for i in 0..6 {
            first[i] = self.first_in_turn(i, q[i]);
            if first[i] > self.upper_slack[i] {
                out.outside_limits += 1;
                return;
            }
        }
        // Both are first copies in the same turn: equal, or a turn apart at its ends.
        let same = |a: &[Real; 6]| {
            a.iter().zip(&first).all(|(x, y)| {
                let d = (x - y).abs();
                !(DUPLICATE_TOLERANCE..=TAU - DUPLICATE_TOLERANCE).contains(&d)
            })
        };
        if !distinct && out.branches.iter().any(same) {
            return;
        }
        let first_clamped = std::array::from_fn(|i| self.clamp(i, first[i]));
        out.branches.push(first_clamped);
        // The common case: no joint has a second copy within its limits (a
        // conservative test; `push_copies` applies the exact one).
        let copies = (0..6).any(|i| first[i] <= self.copy_max[i]);
        if !copies {
            out.solutions.push(first_clamped);
            return;
        }
        self.push_copies(&first, out);
    }

    /// `x` (rad) clamped into joint `i`'s limits: `x.max(lo).min(hi)` by selects
    /// (NaN-aware max and min cost several instructions each); a NaN gives `lo`.
    #[inline(always)]
    fn clamp(&self, i: usize, x: Real) -> Real {
        let y = if x >= self.lower[i] { x } else { self.lower[i] };
        if y > self.upper[i] { self.upper[i] } else { y }
    }

    /// Every combination of the 2π copies of `first`'s joint values within the
    /// limits, joint 1 turning fastest: each joint's copies tabulated once.
    #[inline(never)]
    fn push_copies(&self, first: &[Real; 6], out: &mut SolutionSet) {
        let mut value = [[0.0; MAX_COPIES]; 6];
        let mut count = [0; 6];
        for i in 0..6 {
            let mut x = first[i];
            loop {
                if count[i] == MAX_COPIES {
                    return self.push_copies_odometer(first, out);
                }
                value[i][count[i]] = self.clamp(i, x);
                count[i] += 1;
                x += TAU;
                if !(self.full_turn[i] && x <= self.upper_slack[i]) {
                    break;
                }
            }
        }
        out.solutions.reserve(count.iter().product());
        let mut k = [0; 6];
        loop {
            out.solutions.push(std::array::from_fn(|i| value[i][k[i]]));
            let mut i = 0;
            loop {
                if i == 6 {
                    return;
                }
                k[i] += 1;
                if k[i] < count[i] {
                    break;
                }
                k[i] = 0;
                i += 1;
            }
        }
    }

    /// [`AnalyticIk::push_copies`] for limits spanning more than [`MAX_COPIES`]
    /// turns: an odometer over the copies' values.
    fn push_copies_odometer(&self, first: &[Real; 6], out: &mut SolutionSet) {
        let mut v = *first;
        loop {
            out.solutions.push(std::array::from_fn(|i| self.clamp(i, v[i])));
            let mut i = 0;
            loop {
                if i == 6 {
                    return;
                }
                if !self.full_turn[i] {
                    i += 1;
                    continue;
                }
                v[i] += TAU;
                if v[i] <= self.upper_slack[i] {
                    break;
                }
                v[i] = first[i];
                i += 1;
            }
        }
    }

    /// Whether `target` has a solution within the limits; stops at the first one,
    /// skips the angle computation for joints whose limits span a full turn, and
    /// skips branches that provably miss the tolerances ([`chain::Pruning`]).
    pub fn reachable(&self, target: &Pose) -> bool {
        let mut reach = Reach {
            ik: self,
            target,
            pruning: self.pruning(target, true),
            all_full_turn: self.full_turn.iter().all(|&f| f),
        };
        self.enumerate(target, &mut reach).is_break()
    }

    /// Whether `target` has a solution within the limits that `accept` takes (a
    /// collision check, say): every candidate branch in turn, its first copy within
    /// the limits (2π copies of a joint place the arm alike), until `accept` says yes.
    pub fn reachable_where(&self, target: &Pose, accept: impl FnMut(&[Real; 6]) -> bool) -> bool {
        let mut reach = ReachWhere {
            ik: self,
            target,
            pruning: self.pruning(target, true),
            accept,
        };
        self.enumerate(target, &mut reach).is_break()
    }

    /// `q`'s first 2π copy within the limits (clamped onto them within the slack),
    /// `None` when no copy is within them.
    #[inline]
    fn within_limits(&self, q: &[Real; 6]) -> Option<[Real; 6]> {
        let mut out = [0.0; 6];
        for i in 0..6 {
            let first = self.first_in_turn(i, q[i]);
            if first > self.upper_slack[i] {
                return None;
            }
            out[i] = self.clamp(i, first);
        }
        Some(out)
    }

    /// Whether a candidate is a solution within the limits (checked by FK unless exact).
    #[inline]
    fn accepts(&self, target: &Pose, theta: &[Real; 6], exact: bool) -> bool {
        let q = self.joint_values(theta);
        if !exact && !self.meets(&self.error(target, &q)) {
            return false;
        }
        (0..6).all(|i| self.first_in_turn(i, q[i]) <= self.upper_slack[i])
    }
}

/// Copies of one joint value (2π apart) within its limits that
/// [`AnalyticIk::push_copies`] tabulates: limits spanning up to 3 turns (more
/// take the odometer).
const MAX_COPIES: usize = 4;

/// Least-squares candidates [`AnalyticIk::solve_all`] keeps aside (the closed
/// forms emit at most 8 candidates; beyond this they are checked at once).
const MAX_DEFERRED: usize = 8;

/// The receiver of [`AnalyticIk::solve_all`].
struct Collect<'a, 'm> {
    ik: &'a AnalyticIk<'m>,
    target: &'a Pose,
    pruning: chain::Pruning,
    out: &'a mut SolutionSet,
    /// Hopeless candidates (angles θ), checked only if no solution turns up.
    deferred: [[Real; 6]; MAX_DEFERRED],
    n_deferred: usize,
    /// The candidates being emitted cannot repeat each other ([`Emit::distinct`]).
    distinct: bool,
}

impl Emit for Collect<'_, '_> {
    const EAGER: bool = true;

    #[inline]
    fn distinct(&mut self, distinct: bool) {
        self.distinct = distinct;
    }

    #[inline(always)]
    fn emit(&mut self, theta: &[Real; 6], exact: bool) -> ControlFlow<()> {
        let q = self.ik.joint_values(theta);
        if !exact {
            let r = self.ik.error(self.target, &q);
            if !self.ik.meets(&r) {
                self.ik.consider_residual(r, q, self.out);
                return ControlFlow::Continue(());
            }
        }
        self.ik.push_branch(&q, self.distinct, self.out);
        ControlFlow::Continue(())
    }

    #[inline]
    fn emit_lazy(&mut self, theta: impl FnOnce() -> [Real; 6], exact: bool, hopeless: bool) -> ControlFlow<()> {
        if hopeless && self.n_deferred < MAX_DEFERRED {
            self.deferred[self.n_deferred] = theta();
            self.n_deferred += 1;
            return ControlFlow::Continue(());
        }
        self.emit(&theta(), exact)
    }

    #[inline]
    fn pruning(&self) -> Option<chain::Pruning> {
        Some(self.pruning)
    }
}

/// The receiver of [`AnalyticIk::reachable`]: breaks at the first solution.
struct Reach<'a, 'm> {
    ik: &'a AnalyticIk<'m>,
    target: &'a Pose,
    pruning: chain::Pruning,
    all_full_turn: bool,
}

impl Emit for Reach<'_, '_> {
    #[inline]
    fn emit(&mut self, theta: &[Real; 6], exact: bool) -> ControlFlow<()> {
        if self.ik.accepts(self.target, theta, exact) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }

    #[inline]
    fn emit_lazy(&mut self, theta: impl FnOnce() -> [Real; 6], exact: bool, hopeless: bool) -> ControlFlow<()> {
        chain::emit_reach_lazy(self, theta, exact, hopeless, self.all_full_turn)
    }

    #[inline]
    fn pruning(&self) -> Option<chain::Pruning> {
        Some(self.pruning)
    }
}

/// The receiver of [`AnalyticIk::reachable_where`]: breaks at the first solution
/// within the limits that its predicate accepts.
struct ReachWhere<'a, 'm, F> {
    ik: &'a AnalyticIk<'m>,
    target: &'a Pose,
    pruning: chain::Pruning,
    accept: F,
}

impl<F: FnMut(&[Real; 6]) -> bool> Emit for ReachWhere<'_, '_, F> {
    #[inline]
    fn emit(&mut self, theta: &[Real; 6], exact: bool) -> ControlFlow<()> {
        let q = self.ik.joint_values(theta);
        if !exact && !self.ik.meets(&self.ik.error(self.target, &q)) {
            return ControlFlow::Continue(());
        }
        match self.ik.within_limits(&q) {
            Some(q) if (self.accept)(&q) => ControlFlow::Break(()),
            _ => ControlFlow::Continue(()),
        }
    }

    #[inline]
    fn emit_lazy(&mut self, theta: impl FnOnce() -> [Real; 6], exact: bool, hopeless: bool) -> ControlFlow<()> {
        chain::emit_unless_hopeless(self, theta, exact, hopeless)
    }

    #[inline]
    fn pruning(&self) -> Option<chain::Pruning> {
        Some(self.pruning)
    }
}

/// The decomposition of `model`'s chain, if any (the same test as [`AnalyticIk::new`]).
pub fn classify_model(model: &Model) -> Option<Classification> {
    AnalyticIk::new(model).map(|ik| ik.classification())
}

/// Relations of consecutive joint axes of a 6R model (`None` otherwise), joints
/// in the robot's own 1-based numbering, e.g. `1∩2 2∩3 3∥5 5∩6 6∩7` for the paper
/// arm with joint 4 locked.
pub fn describe_model_axes(model: &Model) -> Option<String> {
    ChainGeometry::from_model(model).map(|g| classify::describe_axes(&g, |i| model.joints()[i].source_index + 1))
}
