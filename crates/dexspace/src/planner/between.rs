//! Planning between two points: the endpoints (snapped or not), the threshold (`auto`
//! or fixed), the search, and the "no" result that says why and what would work (the
//! widest path's k, for the caller to turn into a command).

use super::{
    CostModel, DEFAULT_K, DexteritySpace, Endpoint, EndpointError, Plan, PlanError, PlanRequest, SearchKind,
    SearchOptions, SearchResult, Snapped, StuckReason, Threshold, auto_k, snap_endpoint, snap_point, widest_k,
};
use crate::grid::GridKey;

/// A point as `(x, y, z) m`, three decimals, for messages.
pub fn point_text(p: [f64; 3]) -> String {
    format!("({:.3}, {:.3}, {:.3}) m", p[0], p[1], p[2])
}

/// `k` as the shortest decimal text (at least 3 decimals' worth) whose value does not
/// exceed `k`, so a suggested threshold still connects start and goal.
pub fn k_text(k: f64) -> String {
    for digits in 3..=17 {
        let scale = 10f64.powi(digits);
        for candidate in [k, (k * scale).floor() / scale] {
            let text = format!("{candidate:.prec$}", prec = digits as usize);
            let text = text.trim_end_matches('0').trim_end_matches('.').to_string();
            if text.parse::<f64>().is_ok_and(|v| v <= k && v > 0.0) {
                return text;
            }
        }
    }
    format!("{k}")
}

/// What to do with an endpoint outside the workspace or in a cube that cannot be used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Snapping {
    /// Move it to the nearest usable cube and report the move.
    Snap,
    /// A "no" result; `hint` (e.g. `; rerun with --snap to move it there`) follows
    /// the message when a usable cube exists.
    Refuse {
        /// Text appended to the message.
        hint: &'static str,
    },
}

/// A "no" result of planning (exit 1): why, and what would work.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NoPlan {
    /// `no-endpoint` (an endpoint cannot be used) or `no-path`.
    pub outcome: &'static str,
    /// One line for the user.
    pub message: String,
    /// The threshold searched with, if any.
    pub k: Option<f64>,
    /// The largest k that connects start and goal (widest path), when known.
    pub widest_k: Option<f64>,
    /// A command that would find a path ([`NoPlan::suggest`]).
    pub suggestion: Option<String>,
    /// Endpoints moved by snapping.
    pub snapped: Vec<Snapped>,
    /// Nodes expanded by the search, if it ran.
    pub expanded: Option<usize>,
    /// The threshold that would connect start and goal ([`k_text`] of the widest k),
    /// when a smaller k is the fix.
    #[serde(skip)]
    pub suggested_k: Option<String>,
}

impl NoPlan {
    /// A "no" result with only its outcome, message and snapped endpoints.
    fn new(outcome: &'static str, message: String, snapped: Vec<Snapped>) -> NoPlan {
        NoPlan {
            outcome,
            message,
            k: None,
            widest_k: None,
            suggestion: None,
            snapped,
            expanded: None,
            suggested_k: None,
        }
    }

    /// The result with the command that would work, `command(k)` of the suggested k
    /// (the caller knows how its interface spells it): `…; try: COMMAND`.
    pub fn suggest(mut self, command: impl FnOnce(&str) -> String) -> NoPlan {
        if let Some(k) = &self.suggested_k {
            let command = command(k);
            self.message = format!("{}; try: {command}", self.message);
            self.suggestion = Some(command);
        }
        self
    }
}

/// A plan found, with the settings that found it.
#[derive(Debug, Clone)]
pub struct Planned {
    /// The plan.
    pub plan: Plan,
    /// The options it was searched with (k resolved).
    pub options: SearchOptions,
    /// Whether k came from `auto`.
    pub auto_k: bool,
    /// Endpoints moved by snapping.
    pub snapped: Vec<Snapped>,
}

/// Plans from `start` to `goal` (m) over `space` with `request` (k `auto` when it
/// names none): unusable endpoints, no k and no path are "no" results; bad input
/// (a cost model out of range, a non-finite point) is an error.
pub fn plan_between(
    space: &dyn DexteritySpace,
    start: [f64; 3],
    goal: [f64; 3],
    request: &PlanRequest,
    snapping: Snapping,
) -> Result<Result<Planned, NoPlan>, PlanError> {
    let threshold = request.k.unwrap_or(Threshold::Auto);
    let base = request.options_with_k(match threshold {
        Threshold::Fixed(k) => k,
        Threshold::Auto => DEFAULT_K,
    })?;
    let ((s, g), snapped) = match resolve_endpoints(space, [start, goal], &base.cost, snapping)? {
        Ok(found) => found,
        Err(no) => return Ok(Err(no)),
    };
    let Some(options) = resolve_threshold(space, threshold, base, (s, g))? else {
        let w = widest_k(space, s, g)?;
        return Ok(Err(NoPlan {
            widest_k: w,
            ..NoPlan::new("no-path", no_k_message(w), snapped)
        }));
    };
    let result = super::plan(space, s, g, &options)?;
    if let SearchResult::Found(plan) = result {
        return Ok(Ok(Planned {
            plan,
            options,
            auto_k: threshold == Threshold::Auto && options.cost != CostModel::Plain,
            snapped,
        }));
    }
    Ok(Err(explain_no_path(space, &result, &options, (s, g), snapped)?))
}

/// The start and goal cubes, and the endpoints snapping moved.
type Resolved = ((GridKey, GridKey), Vec<Snapped>);

/// The cubes of the start and goal, snapped or not; an endpoint that cannot be used is
/// a "no" result, a non-finite one an error.
fn resolve_endpoints(
    space: &dyn DexteritySpace,
    ends: [[f64; 3]; 2],
    cost: &CostModel,
    snapping: Snapping,
) -> Result<Result<Resolved, NoPlan>, PlanError> {
    let mut snapped = Vec::new();
    let mut keys = Vec::new();
    for (role, point) in [(Endpoint::Start, ends[0]), (Endpoint::Goal, ends[1])] {
        let found = match snapping {
            Snapping::Snap => snap_endpoint(space, role, point, cost).map(|s| {
                if s.moved.is_some() {
                    snapped.push(s);
                }
                s.key
            }),
            Snapping::Refuse { .. } => snap_point(space, role, point, cost),
        };
        match found {
            Ok(key) => keys.push(key),
            Err(e) => match e.endpoint() {
                Some((_, EndpointError::NonFinite { .. })) | None => return Err(e),
                Some((_, err)) => {
                    let hint = match snapping {
                        Snapping::Refuse { hint } if err.nearest().is_some() => hint,
                        _ => "",
                    };
                    return Ok(Err(NoPlan::new("no-endpoint", format!("{e}{hint}"), snapped)));
                }
            },
        }
    }
    Ok(Ok(((keys[0], keys[1]), snapped)))
}

/// The search options with the threshold resolved: fixed, or `auto` from the space
/// (`None` when no k > 0 connects start and goal).
fn resolve_threshold(
    space: &dyn DexteritySpace,
    threshold: Threshold,
    base: SearchOptions,
    (s, g): (GridKey, GridKey),
) -> Result<Option<SearchOptions>, PlanError> {
    Ok(match (threshold, base.cost) {
        (_, CostModel::Plain) | (Threshold::Fixed(_), _) => Some(base),
        (Threshold::Auto, cost) => auto_k(space, s, g)?.map(|k| SearchOptions {
            cost: cost.with_k(k),
            ..base
        }),
    })
}

/// Why a search found nothing and, under reading A with A*, the largest k that would
/// connect start and goal.
fn explain_no_path(
    space: &dyn DexteritySpace,
    result: &SearchResult,
    options: &SearchOptions,
    (s, g): (GridKey, GridKey),
    snapped: Vec<Snapped>,
) -> Result<NoPlan, PlanError> {
    let mut no = NoPlan {
        k: options.cost.k(),
        expanded: Some(result.expanded()),
        ..NoPlan::new("no-path", describe_failure(result), snapped)
    };
    // Reading A under A*: the threshold is what cut the path, and the widest path says by how much.
    if let (CostModel::PaperA { k, .. }, SearchKind::AStar) = (options.cost, options.search) {
        let w = widest_k(space, s, g)?;
        no.widest_k = w;
        match w {
            Some(w) if w > 0.0 && w < k => {
                let text = k_text(w);
                no.message = format!(
                    "{}; no path keeps the cubes between start and goal at D ≥ {k}: the largest k that connects them is {text} (widest path)",
                    no.message
                );
                no.suggested_k = Some(text);
            }
            w => no.message = format!("{}; {}", no.message, no_k_message(w)),
        }
    }
    Ok(no)
}

fn no_k_message(widest: Option<f64>) -> String {
    match widest {
        None => "start and goal are not connected through the workspace cubes of this space".to_string(),
        Some(_) => "every path from start to goal crosses a cube with D = 0, so no threshold k > 0 connects them; `--cost plain` ignores dexterity".to_string(),
    }
}

fn describe_failure(result: &SearchResult) -> String {
    match result {
        SearchResult::Found(_) => String::new(),
        SearchResult::Unreachable { expanded } => {
            format!("no path: the goal cannot be reached from the start ({expanded} cubes explored)")
        }
        SearchResult::Stuck { walked, reason } => format!(
            "no path: the greedy walk got stuck ({}) after {} cubes at {}",
            match reason {
                StuckReason::DeadEnd => "every neighbour already visited or not traversable".to_string(),
                StuckReason::StepLimit { limit } => format!("step limit {limit}"),
            },
            walked.node_count(),
            walked.points.last().map_or_else(|| "?".to_string(), |p| point_text(*p)),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn k_text_never_exceeds_k() {
        // Hand-checked: 0.3 is exact at 3 decimals; 0.123456 floors to 0.123.
        assert_eq!(k_text(0.3), "0.3");
        assert_eq!(k_text(0.123456), "0.123");
        assert_eq!(k_text(0.0004), "0.0004");
        assert_eq!(point_text([1.0, -2.0, 0.5]), "(1.000, -2.000, 0.500) m");
    }
}
