//! Inverse kinematics: a numerical solver for every chain and an analytic one for
//! the 6R chains whose axes decompose into canonical subproblems.
//!
//! - [`numeric`]: Levenberg–Marquardt on the geometric Jacobian ([`IkSolver`]); any
//!   chain, one solution per query, from seeds and seeded random restarts.
//! - [`analytic`]: subproblem decomposition ([`analytic::AnalyticIk`]); 6R chains
//!   with a spherical wrist or three parallel axes (closed form) or two
//!   intersecting pairs of axes (1-D search), *every* solution within the joint
//!   limits, and "out of reach" with a least-squares residual.
//!
//! - [`redundant`]: healthy 7R arms whose chain has a closed form once an end
//!   joint is fixed: a 1-D search over that joint ([`redundant::RedundantIk`]).
//!
//! [`IkMethod`] names the choice; [`IkMethod::Auto`] takes the analytic solver
//! wherever the chain decomposes ([`analytic::AnalyticIk::chosen_by_auto`]).

pub mod analytic;
mod axis;
mod choice;
pub mod free;
pub mod lock_range;
pub mod numeric;
pub mod redundant;
#[cfg(test)]
pub(crate) mod test_poses;

pub use choice::{Chosen, SolverUnavailable, SolverUse, choose};
pub use numeric::{IkError, IkOptions, IkSolution, IkSolver, TaskMask, project};

/// Which inverse-kinematics solver answers a query.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IkMethod {
    /// Levenberg–Marquardt from seeds and random restarts (any chain).
    Numeric,
    /// Subproblem decomposition; only for chains [`analytic::AnalyticIk::new`] accepts.
    Analytic,
    /// Analytic where the chain decomposes ([`analytic::AnalyticIk::chosen_by_auto`]), numeric elsewhere.
    #[default]
    Auto,
}

crate::names::named_enum!(IkMethod, "solver", {
    IkMethod::Auto => "auto",
    IkMethod::Analytic => "analytic",
    IkMethod::Numeric => "numeric",
});
