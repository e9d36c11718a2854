//! The choice of the solver that decides a map's pairs ([`ik::choose`] for the map's
//! task: the analytic solver where the locked chain decomposes, closed form or 1-D
//! search, and the task allows it; the 1-D search over an end joint of a healthy 7R
//! arm that has a closed form with it fixed ([`redundant`], also for `auto`); LM
//! elsewhere), and the
//! settings a build actually uses.

use super::{MapEffort, MapError, MapSettings};
use crate::ik::redundant::RedundantChain;
use crate::ik::{self, Chosen, IkMethod, IkOptions, SolverUnavailable, SolverUse, TaskMask};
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

/// The solver that decides the pairs of a map of `model` built with `settings`:
/// [`ik::choose`] for the map's task at its IK tolerances.
pub(crate) fn chosen<'m>(model: &'m Model, settings: &MapSettings) -> Result<Chosen<'m>, SolverUnavailable> {
    let options = IkOptions {
        mask: super::task_mask(settings.attitudes.task(), TaskMask::Full),
        ..settings.ik.clone()
    };
    ik::choose(model, settings.method, &options, SolverUse::Queries)
}

/// The healthy 7R chain whose pairs a 1-D search over an end joint decides
/// ([`RedundantChain`]): the pose task without collision checks, asked for with
/// `analytic`, or with `auto` where the chain has a rejection
/// ([`RedundantChain::chosen_by_auto`]), on a chain that has a closed form with that
/// joint fixed. The search finds the pairs LM misses and is faster than LM where a
/// rejection skips the unreachable pairs (the paper arm, the iiwa and the Panda:
/// 0.12–0.37 times LM's CPU time); without one it would test every grid value of
/// every unreachable pair (the paper arm without the reach: 2.2× LM's CPU time;
/// docs/performance.md).
pub(crate) fn redundant(model: &Model, settings: &MapSettings) -> Option<RedundantChain> {
    if !redundant_applies(model, settings) {
        return None;
    }
    RedundantChain::new(model)
}

/// Whether [`redundant`] gives a chain, without building it (its reach's branch
/// and bound is most of the cost; the settings checks ask several times a map).
pub(crate) fn redundant_applies(model: &Model, settings: &MapSettings) -> bool {
    let pose = super::task_mask(settings.attitudes.task(), TaskMask::Full) == TaskMask::Full;
    if !pose || settings.collision.is_some() {
        return false;
    }
    match settings.method {
        IkMethod::Analytic => RedundantChain::applies(model, false),
        IkMethod::Auto => RedundantChain::applies(model, true),
        IkMethod::Numeric => false,
    }
}

/// The solver that decides the pairs of a map of `model` built with `settings`:
/// [`IkMethod::Analytic`] or [`IkMethod::Numeric`] (what the header records).
pub fn decided_by(model: &Model, settings: &MapSettings) -> IkMethod {
    if redundant_applies(model, settings) {
        return IkMethod::Analytic;
    }
    chosen(model, settings).map_or(IkMethod::Numeric, |c| c.method())
}

/// Whether the solver `settings` ask for can decide the pairs of `model`'s map.
pub(crate) fn available(model: &Model, settings: &MapSettings) -> Result<(), SolverUnavailable> {
    if redundant_applies(model, settings) {
        return Ok(());
    }
    chosen(model, settings).map(|_| ())
}

/// Why `settings` ask for the analytic solver where it cannot decide the pairs.
pub(super) fn check_method(model: &Model, settings: &MapSettings) -> Result<(), MapError> {
    available(model, settings).map_err(|e| MapError::Settings {
        field: "ik",
        message: format!("analytic: {e}"),
    })
}
