//! The chain in the form the decompositions solve (IK-Geo's `H`, `P`): unit axes
//! `h_i` and link vectors `p_{i-1,i}` at the zero motion (world frame), so that
//!
//! `R_0T = R1 ⋯ R6 · R_6T`, `p_0T = p01 + R1 p12 + R1R2 p23 + ⋯ + R1⋯R6 p6T`,
//! with `R_i = R(h_i, θ_i)`.

use super::classify::ChainGeometry;
use crate::math::{Matrix3, Real, Vector3};
use std::ops::ControlFlow;

/// Axes and link vectors of one (possibly reversed) 6R chain.
#[derive(Debug, Clone)]
pub(super) struct Kin {
    /// `h_1 … h_6`.
    pub h: [Vector3<Real>; 6],
    /// `p01, p12, …, p56, p6T`.
    pub p: [Vector3<Real>; 7],
    /// `R_6T`: the tool rotation at the zero motion.
    pub r6t: Matrix3<Real>,
}

impl Kin {
    /// From a geometry whose axis points were already moved to where the
    /// decomposition wants them (intersection points).
    pub fn new(g: &ChainGeometry, point: &[Vector3<Real>; 6]) -> Kin {
        let mut p = [Vector3::zeros(); 7];
        p[0] = point[0];
        for i in 1..6 {
            p[i] = point[i] - point[i - 1];
        }
        p[6] = g.tool.translation.vector - point[5];
        Kin {
            h: g.axis,
            p,
            r6t: *g.tool.rotation.matrix(),
        }
    }
}

/// Receives each candidate: the six angles θ (rad, in `(-π, π]`) along the
/// solved chain and whether every subproblem on its branch was exact.
pub(super) trait Emit {
    /// Whether the receiver needs every candidate's angles. The closed forms then
    /// compute all of a query's candidates first and their angles together
    /// (independent work the processor overlaps), and emit them in the same order
    /// through [`Emit::emit_lazy`].
    const EAGER: bool = false;

    fn emit(&mut self, theta: &[Real; 6], exact: bool) -> ControlFlow<()>;

    /// Said before an eager batch: whether no two of its candidates can be the
    /// same solution modulo 2π (every subproblem's roots were [distinct]), so a
    /// receiver may skip its duplicate check.
    ///
    /// [distinct]: super::subproblems::Turns::distinct
    #[inline]
    fn distinct(&mut self, distinct: bool) {
        let _ = distinct;
    }

    /// A candidate whose angles are computed only if the receiver needs them;
    /// `hopeless` when a [`Pruning`] bound proves that no candidate of its branch
    /// meets the tolerances (then `exact` is false).
    #[inline]
    fn emit_lazy(&mut self, theta: impl FnOnce() -> [Real; 6], exact: bool, hopeless: bool) -> ControlFlow<()> {
        let _ = hopeless;
        self.emit(&theta(), exact)
    }

    /// Said before the candidates sharing the solver's last two angles (a wrist
    /// group; `wrist` gives θ5, θ6 and φ, the same bits the candidates will carry):
    /// whether the receiver may skip them all, none of them being a solution it
    /// could still need. Only the lazy (non-[`Emit::EAGER`]) path asks.
    #[inline]
    fn skip_wrist(&mut self, wrist: impl FnOnce() -> [Real; 3]) -> bool {
        let _ = wrist;
        false
    }

    /// Said before a candidate that is not hopeless (the lazy path only): whether
    /// the receiver may skip it, not being a solution it could still need. `arm`
    /// gives `[cos θ, sin θ]` of the solver's first three angles, unit up to
    /// rounding: the turns the candidate's angles are the `atan2` of.
    #[inline]
    fn skip_arm(&mut self, arm: impl FnOnce() -> [[Real; 2]; 3], exact: bool) -> bool {
        let _ = (arm, exact);
        false
    }

    /// When the receiver discards candidates that miss the tolerances: the
    /// tolerances in the solved chain's frame, so the solver may flag or skip
    /// ([`Pruning::skip`]) a branch that provably has none.
    #[inline]
    fn pruning(&self) -> Option<Pruning> {
        None
    }
}

/// [`Emit::emit_lazy`] of a receiver that keeps only candidates meeting the
/// tolerances: a hopeless branch has none, so its angles are never computed.
#[inline(always)]
pub(super) fn emit_unless_hopeless<E: Emit>(
    out: &mut E,
    theta: impl FnOnce() -> [Real; 6],
    exact: bool,
    hopeless: bool,
) -> ControlFlow<()> {
    if hopeless {
        return ControlFlow::Continue(());
    }
    out.emit(&theta(), exact)
}

/// [`Emit::emit_lazy`] of a receiver that stops at the first solution: as
/// [`emit_unless_hopeless`], and an exact candidate ends the query without its angles
/// when every limit spans a full turn (`all_full_turn`: no limit can bind).
#[inline(always)]
pub(super) fn emit_reach_lazy<E: Emit>(
    out: &mut E,
    theta: impl FnOnce() -> [Real; 6],
    exact: bool,
    hopeless: bool,
    all_full_turn: bool,
) -> ControlFlow<()> {
    if !hopeless && exact && all_full_turn {
        return ControlFlow::Break(());
    }
    emit_unless_hopeless(out, theta, exact, hopeless)
}

/// Relative margin (of the quantity's own scale) a subproblem residual must
/// exceed its bound by before a branch counts as hopeless: far above rounding
/// (~1e-15), far below the tolerances (~1e-6).
pub(super) const PRUNE_MARGIN: Real = 1e-9;

/// The tolerances a candidate must meet, as the decompositions bound them.
///
/// Let `(R, p)` be the FK pose of a candidate and `(R*, p*)` the target (both in
/// the solved chain's frame), with `|p* - p| ≤ position` and the angle `φ` of
/// `R* Rᵀ` at most `orientation`. For any vector `y`, `|(R* - R) y| =
/// |(R* Rᵀ - I) R y| = 2 sin(φ/2) |y| ≤ φ |y|`. So the wrist point
/// `w = p - p01 - R R_6Tᵀ p6T` moves by at most `position + orientation·|p6T|`
/// between FK pose and target, and a unit vector carried by `R R_6Tᵀ` by at most
/// `orientation`. Every subproblem equation of a decomposition is an identity at
/// the FK pose of its own candidate; if the target's residual of that equation
/// (minimised over the subproblem's angle, [`super::subproblems::Turns::residual`])
/// exceeds what these moves can change, no candidate of the branch meets the
/// tolerances.
#[derive(Debug, Clone, Copy)]
pub(super) struct Pruning {
    /// Position tolerance in the solved chain's frame (m).
    pub position: Real,
    /// Orientation tolerance (rad).
    pub orientation: Real,
    /// Whether bounds that hold only among the candidates sharing earlier angles
    /// of the branch apply (see [`super::axis`]: with a virtual roll as the
    /// solved chain's first joint they do not, as a roll changes θ1).
    pub conditional: bool,
    /// Skip hopeless branches (else emit them flagged).
    pub skip: bool,
}

impl Pruning {
    /// The bound on the wrist point's move, `position + orientation·|p6T|` (m).
    #[inline]
    pub fn wrist(&self, p6t_norm: Real) -> Real {
        self.position + self.orientation * p6t_norm
    }
}

/// Whether a subproblem residual exceeds `bound` by more than the rounding
/// margin of a quantity of size `scale`.
#[inline]
pub(super) fn exceeds(residual: Real, bound: Real, scale: Real) -> bool {
    residual > bound + PRUNE_MARGIN * scale
}

impl<F: FnMut(&[Real; 6], bool) -> ControlFlow<()>> Emit for F {
    #[inline]
    fn emit(&mut self, theta: &[Real; 6], exact: bool) -> ControlFlow<()> {
        self(theta, exact)
    }
}

/// `x` wrapped into `(-π, π]` by whole turns (cheap for `|x|` of a few turns).
#[inline]
pub(super) fn wrap_pi(x: Real) -> Real {
    use std::f64::consts::{PI, TAU};
    // Two turns each way by selects (the sums of a few angles in `[-π, π]`),
    // the same steps as the loops below, which a random input's turn count
    // would mispredict.
    let mut a = x;
    a = if a > PI { a - TAU } else { a };
    a = if a > PI { a - TAU } else { a };
    a = if a <= -PI { a + TAU } else { a };
    a = if a <= -PI { a + TAU } else { a };
    while a > PI {
        a -= TAU;
    }
    while a <= -PI {
        a += TAU;
    }
    a
}
