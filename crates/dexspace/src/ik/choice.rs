//! The one choice of solver: what [`IkMethod`] resolves to for a task on a model,
//! for `ik`, the map builder, `follow` and the benchmarks alike.

use super::analytic::axis::AxisChain;
use super::analytic::{AnalyticIk, describe_model_axes};
use super::{IkMethod, IkOptions, TaskMask};
use crate::model::Model;

/// What the solver answers: `auto` weighs the 1-D search differently.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverUse {
    /// Independent queries (`ik`, a map's (cube, attitude) pairs, `bench`): `auto`
    /// takes the analytic solver wherever the chain decomposes
    /// ([`AnalyticIk::chosen_by_auto`]), closed form or 1-D search.
    Queries,
    /// Samples along a path, each warm-started from the last (`follow`): `auto` takes
    /// the analytic solver only where the chain has a closed form, since warm-started
    /// LM is about 30 times cheaper per sample than the 1-D search; the axis and
    /// position tasks are tracked by LM.
    Tracking,
}

/// The solver a method resolved to.
// Made once per command or build and taken apart at once: boxing would buy nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Chosen<'m> {
    /// Levenberg–Marquardt ([`super::IkSolver`], built by the caller with its options).
    Numeric,
    /// The pose task's analytic solver, at the options' tolerances.
    Analytic(AnalyticIk<'m>),
    /// The axis task's analytic solver: the 5-joint chain with a virtual tool roll.
    Axis(AxisChain),
}

impl Chosen<'_> {
    /// [`IkMethod::Analytic`] or [`IkMethod::Numeric`], as headers and outputs record it.
    pub fn method(&self) -> IkMethod {
        match self {
            Chosen::Numeric => IkMethod::Numeric,
            Chosen::Analytic(_) | Chosen::Axis(_) => IkMethod::Analytic,
        }
    }
}

/// Why [`IkMethod::Analytic`] cannot answer.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SolverUnavailable {
    /// The task is not one the analytic solver takes for this use.
    #[error("the analytic solver solves full poses only{}, not the {mask} task", tracking_note(.tracking))]
    NotPose {
        /// The task asked for (`position`, or `axis` when tracking).
        mask: TaskMask,
        /// Whether the use was [`SolverUse::Tracking`] (the axis task is then LM's).
        tracking: bool,
    },
    /// The chain does not decompose.
    #[error(
        "robot `{robot}` ({dof} free joints: {axes}) has no analytic decomposition: it needs 6 revolute joints with a \
         spherical wrist, three parallel axes, or two intersecting pairs (axes 2∩3 and 5∩6, read either way)"
    )]
    NoDecomposition {
        /// The robot's name.
        robot: String,
        /// Its free joints.
        dof: usize,
        /// Its axes in words ([`describe_model_axes`]).
        axes: String,
    },
    /// The axis task's chain with a virtual roll does not decompose.
    #[error(
        "robot `{robot}` ({dof} free joints) has no analytic solver for the axis task: it needs 5 revolute joints \
         whose chain, with a roll joint about the tool z axis appended, decomposes (e.g. a UR-type arm with joint 6 \
         locked)"
    )]
    NoAxisChain {
        /// The robot's name.
        robot: String,
        /// Its free joints.
        dof: usize,
    },
}

fn tracking_note(tracking: &bool) -> &'static str {
    if *tracking {
        " when tracking a path (the axis and position tasks are tracked by LM)"
    } else {
        ""
    }
}

/// The solver `method` resolves to for the task `options.mask` on `model`, at the
/// tolerances of `options` (validated by the caller). `auto` never fails; `analytic`
/// fails where the analytic solver cannot answer, `numeric` is always LM.
pub fn choose<'m>(
    model: &'m Model,
    method: IkMethod,
    options: &IkOptions,
    purpose: SolverUse,
) -> Result<Chosen<'m>, SolverUnavailable> {
    if method == IkMethod::Numeric {
        return Ok(Chosen::Numeric);
    }
    let (position, orientation) = (options.position_tolerance, options.orientation_tolerance);
    let tracking = purpose == SolverUse::Tracking;
    let analytic = method == IkMethod::Analytic;
    match options.mask {
        TaskMask::Axis if !tracking => {
            let chain = AxisChain::new(model).filter(|c| {
                c.solver(position, orientation)
                    .is_some_and(|a| analytic || a.pose_solver().chosen_by_auto())
            });
            match chain {
                Some(chain) => Ok(Chosen::Axis(chain)),
                None if analytic => Err(SolverUnavailable::NoAxisChain {
                    robot: model.name().to_string(),
                    dof: model.dof(),
                }),
                None => Ok(Chosen::Numeric),
            }
        }
        TaskMask::Full => {
            let accepted = |a: &AnalyticIk| {
                analytic
                    || if tracking {
                        a.classification().structure.closed_form()
                    } else {
                        a.chosen_by_auto()
                    }
            };
            match AnalyticIk::with_tolerances(model, position, orientation).filter(accepted) {
                Some(a) => Ok(Chosen::Analytic(a)),
                None if analytic => Err(SolverUnavailable::NoDecomposition {
                    robot: model.name().to_string(),
                    dof: model.dof(),
                    axes: describe_model_axes(model).unwrap_or_else(|| "not a 6R chain".into()),
                }),
                None => Ok(Chosen::Numeric),
            }
        }
        mask if analytic => Err(SolverUnavailable::NotPose { mask, tracking }),
        _ => Ok(Chosen::Numeric),
    }
}
