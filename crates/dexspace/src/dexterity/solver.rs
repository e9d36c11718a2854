//! The choice of the solver that decides a map's pairs: the analytic solver where
//! the locked chain decomposes (closed form or 1-D search) and the task allows it,
//! LM elsewhere; and the settings a build actually uses.

use super::{MapEffort, MapError, MapSettings};
use crate::attitude::Task;
use crate::ik::IkMethod;
use crate::ik::analytic::axis::AxisChain;
use crate::ik::analytic::{AnalyticIk, describe_model_axes};
use crate::model::Model;

/// The settings a build actually uses: the reference mode searches without the
/// fast mode's early exits.
pub(crate) fn effective_settings(settings: &MapSettings) -> MapSettings {
    match settings.effort {
        MapEffort::Fast => settings.clone(),
        MapEffort::Exhaustive => MapSettings {
            ik: MapSettings::reference_ik(&settings.ik),
            ..settings.clone()
        },
    }
}

/// The analytic solver of `model` at the map's IK tolerances, when `settings`
/// let it decide the pairs: the pose task, a chain that decomposes, and either
/// `analytic`, or `auto` where [`AnalyticIk::chosen_by_auto`] accepts the solver.
pub(super) fn analytic_solver<'m>(model: &'m Model, settings: &MapSettings) -> Option<AnalyticIk<'m>> {
    if settings.method == IkMethod::Numeric || settings.attitudes.task() != Task::Pose {
        return None;
    }
    AnalyticIk::with_tolerances(model, settings.ik.position_tolerance, settings.ik.orientation_tolerance)
        .filter(|a| settings.method == IkMethod::Analytic || a.chosen_by_auto())
}

/// The solver that decides the pairs of a map of `model` built with `settings`:
/// [`IkMethod::Analytic`] or [`IkMethod::Numeric`] (what the header records).
pub fn decided_by(model: &Model, settings: &MapSettings) -> IkMethod {
    if analytic_solver(model, settings).is_some() || axis_chain(model, settings).is_some() {
        IkMethod::Analytic
    } else {
        IkMethod::Numeric
    }
}

/// The chain of the axis task's analytic solver ([`AxisChain`]: 5 joints and a
/// virtual roll about the tool z axis), when `settings` let it decide the pairs:
/// the axis task, and `analytic`, or `auto` with a closed form.
pub(super) fn axis_chain(model: &Model, settings: &MapSettings) -> Option<AxisChain> {
    if settings.method == IkMethod::Numeric || settings.attitudes.task() != Task::Axis {
        return None;
    }
    AxisChain::new(model).filter(|c| {
        c.solver(settings.ik.position_tolerance, settings.ik.orientation_tolerance)
            .is_some_and(|a| settings.method == IkMethod::Analytic || a.pose_solver().chosen_by_auto())
    })
}

/// Why `settings` ask for the analytic solver where it cannot decide the pairs.
pub(super) fn check_method(model: &Model, settings: &MapSettings) -> Result<(), MapError> {
    if settings.method != IkMethod::Analytic || decided_by(model, settings) == IkMethod::Analytic {
        return Ok(());
    }
    let message = if settings.attitudes.task() == Task::Axis {
        format!(
            "analytic: robot `{}` ({} free joints) has no analytic solver for task `axis`: it needs 5 revolute joints \
             whose chain, with a roll joint about the tool z axis appended, decomposes (e.g. a UR-type arm with joint 6 locked)",
            model.name(),
            model.dof()
        )
    } else if settings.attitudes.task() != Task::Pose {
        format!(
            "analytic: the analytic solver solves full poses only, not task `{}`",
            settings.attitudes.task().name()
        )
    } else {
        format!(
            "analytic: robot `{}` ({} free joints: {}) has no analytic decomposition: it needs 6 revolute joints with a \
             spherical wrist, three parallel axes, or two intersecting pairs (axes 2∩3 and 5∩6, read either way)",
            model.name(),
            model.dof(),
            describe_model_axes(model).unwrap_or_else(|| "not a 6R chain".into())
        )
    };
    Err(MapError::Settings { field: "ik", message })
}
