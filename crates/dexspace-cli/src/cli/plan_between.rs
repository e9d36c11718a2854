//! Planning between two points for `plan` and `compare`: the endpoints (snapped or not),
//! the threshold (`--k auto` or fixed), the search, and the "no" result that says why and
//! what would work (the widest path's k and a command that uses it).

use super::plan::{KArg, PlannerArgs};
use anyhow::Result;
use dexspace::grid::GridKey;
use dexspace::planner::{
    self, CostModel, DEFAULT_K, DexteritySpace, Endpoint, EndpointError, Plan, SearchKind, SearchOptions, SearchResult,
    Snapped,
};

pub(crate) fn point_text(p: [f64; 3]) -> String {
    format!("({:.3}, {:.3}, {:.3}) m", p[0], p[1], p[2])
}

/// `k` as the shortest decimal text (at least 3 decimals' worth) whose value does not
/// exceed `k`, so the suggested `--k` still connects start and goal.
pub(crate) fn k_text(k: f64) -> String {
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

/// The command line of this run with `--k` set to `k` (other arguments kept, shell-quoted).
pub(crate) fn command_with_k(k: &str) -> String {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut out = vec!["dexspace".to_string()];
    let mut i = 0;
    while i < args.len() {
        if args[i] == "--k" {
            i += 2;
            continue;
        }
        if args[i].starts_with("--k=") {
            i += 1;
            continue;
        }
        out.push(std::mem::take(&mut args[i]));
        i += 1;
    }
    out.push("--k".to_string());
    out.push(k.to_string());
    out.iter()
        .map(|a| {
            if !a.is_empty() && a.chars().all(|c| c.is_ascii_alphanumeric() || "-_.,/=:+@".contains(c)) {
                a.clone()
            } else {
                format!("'{}'", a.replace('\'', r"'\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// A "no" result of planning (exit 1): why, and what would work.
#[derive(Debug, Clone, serde::Serialize)]
pub(crate) struct NoPlan {
    /// `no-endpoint` (an endpoint cannot be used) or `no-path`.
    pub(crate) outcome: &'static str,
    /// One line for the user.
    pub(crate) message: String,
    /// The threshold searched with, if any.
    pub(crate) k: Option<f64>,
    /// The largest k that connects start and goal (widest path), when known.
    pub(crate) widest_k: Option<f64>,
    /// A command line that would find a path.
    pub(crate) suggestion: Option<String>,
    /// Endpoints moved by --snap.
    pub(crate) snapped: Vec<Snapped>,
    /// Nodes expanded by the search, if it ran.
    pub(crate) expanded: Option<usize>,
}

/// A plan found, with the settings that found it.
#[derive(Debug, Clone)]
pub(crate) struct Planned {
    pub(crate) plan: Plan,
    pub(crate) options: SearchOptions,
    /// Whether k came from `--k auto`.
    pub(crate) auto_k: bool,
    pub(crate) snapped: Vec<Snapped>,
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
        }
    }
}

/// Resolves the endpoints (snapping if `snap` is `Some(true)`), the threshold (`auto` or fixed) and plans.
/// Unusable endpoints, no k and no path are "no" results; bad input is an error.
pub(crate) fn plan_between(
    space: &dyn DexteritySpace,
    start: [f64; 3],
    goal: [f64; 3],
    planner_args: &PlannerArgs,
    default_k: KArg,
    snap: Option<bool>,
) -> Result<std::result::Result<Planned, NoPlan>> {
    let k_arg = planner_args.k.unwrap_or(default_k);
    let base = planner_args.options_with_k(match k_arg {
        KArg::Value(k) => k,
        KArg::Auto => DEFAULT_K,
    })?;
    let ((s, g), snapped) = match resolve_endpoints(space, [start, goal], &base.cost, snap)? {
        Ok(found) => found,
        Err(no) => return Ok(Err(no)),
    };
    let Some(options) = threshold(space, k_arg, base, (s, g))? else {
        let w = widest(space, (s, g))?;
        return Ok(Err(NoPlan {
            widest_k: w,
            ..NoPlan::new("no-path", no_k_message(w), snapped)
        }));
    };
    let result = planner::plan(space, s, g, &options)?;
    if let SearchResult::Found(plan) = result {
        return Ok(Ok(Planned {
            plan,
            options,
            auto_k: matches!(k_arg, KArg::Auto) && options.cost != CostModel::Plain,
            snapped,
        }));
    }
    Ok(Err(explain_no_path(space, &result, &options, (s, g), snapped)?))
}

/// The start and goal cubes, and the endpoints --snap moved.
type Resolved = ((GridKey, GridKey), Vec<Snapped>);

/// The cubes of the start and goal, snapped when `snap` is `Some(true)`; an endpoint that
/// cannot be used is a "no" result (with a hint at --snap when the command has it, i.e.
/// `snap` is `Some(false)`), a non-finite one an error.
fn resolve_endpoints(
    space: &dyn DexteritySpace,
    ends: [[f64; 3]; 2],
    cost: &CostModel,
    snap: Option<bool>,
) -> Result<std::result::Result<Resolved, NoPlan>> {
    let mut snapped = Vec::new();
    let mut keys = Vec::new();
    for (role, point) in [(Endpoint::Start, ends[0]), (Endpoint::Goal, ends[1])] {
        let found = if snap == Some(true) {
            planner::snap_endpoint(space, role, point, cost).map(|s| {
                if s.moved.is_some() {
                    snapped.push(s);
                }
                s.key
            })
        } else {
            planner::snap_point(space, role, point, cost)
        };
        match found {
            Ok(key) => keys.push(key),
            Err(e) => match e.endpoint() {
                Some((_, EndpointError::NonFinite { .. })) | None => return Err(e.into()),
                Some((_, err)) => {
                    let hint = if err.nearest().is_some() && snap == Some(false) {
                        "; rerun with --snap to move it there"
                    } else {
                        ""
                    };
                    return Ok(Err(NoPlan::new("no-endpoint", format!("{e}{hint}"), snapped)));
                }
            },
        }
    }
    Ok(Ok(((keys[0], keys[1]), snapped)))
}

/// The search options with the threshold resolved: fixed, or `auto` from the map
/// (`None` when no k > 0 connects start and goal).
fn threshold(
    space: &dyn DexteritySpace,
    k_arg: KArg,
    base: SearchOptions,
    (s, g): (GridKey, GridKey),
) -> Result<Option<SearchOptions>> {
    Ok(match (k_arg, base.cost) {
        (_, CostModel::Plain) | (KArg::Value(_), _) => Some(base),
        (KArg::Auto, cost) => planner::auto_k(space, s, g)?.map(|k| SearchOptions {
            cost: cost.with_k(k),
            ..base
        }),
    })
}

/// The largest k that connects start and goal (widest path), if any path does.
fn widest(space: &dyn DexteritySpace, (s, g): (GridKey, GridKey)) -> Result<Option<f64>> {
    Ok(planner::widest_k(space, s, g)?)
}

/// Why a search found nothing and, under reading A with A*, the largest k that would
/// connect start and goal and the command that uses it.
fn explain_no_path(
    space: &dyn DexteritySpace,
    result: &SearchResult,
    options: &SearchOptions,
    ends: (GridKey, GridKey),
    snapped: Vec<Snapped>,
) -> Result<NoPlan> {
    let mut no = NoPlan {
        k: options.cost.k(),
        expanded: Some(result.expanded()),
        ..NoPlan::new("no-path", describe_failure(result), snapped)
    };
    // Reading A under A*: the threshold is what cut the path, and the widest path says by how much.
    if let (CostModel::PaperA { k, .. }, SearchKind::AStar) = (options.cost, options.search) {
        let w = widest(space, ends)?;
        no.widest_k = w;
        match w {
            Some(w) if w > 0.0 && w < k => {
                let text = k_text(w);
                let command = command_with_k(&text);
                no.message = format!(
                    "{}; no path keeps the cubes between start and goal at D ≥ {k}: the largest k that connects them is {text} (widest path); try: {command}",
                    no.message
                );
                no.suggestion = Some(command);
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
                planner::StuckReason::DeadEnd => "every neighbour already visited or not traversable".to_string(),
                planner::StuckReason::StepLimit { limit } => format!("step limit {limit}"),
            },
            walked.node_count(),
            walked.points.last().map_or_else(|| "?".to_string(), |p| point_text(*p)),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dexspace::grid::VoxelSize;
    use dexspace::planner::PlanError;

    /// One cube of dexterity 2: a space the planner must refuse.
    struct Broken;

    impl DexteritySpace for Broken {
        fn voxel(&self) -> VoxelSize {
            VoxelSize::new(1.0).expect("1 m is a valid voxel")
        }
        fn cube_count(&self) -> usize {
            1
        }
        fn cube_key(&self, _: usize) -> GridKey {
            GridKey::new(0, 0, 0)
        }
        fn cube_index(&self, key: GridKey) -> Option<usize> {
            (key == GridKey::new(0, 0, 0)).then_some(0)
        }
        fn cube_dexterity(&self, _: usize) -> Option<f64> {
            Some(2.0)
        }
    }

    /// A planner error reaches the binary as itself (it was `anyhow!("{e}")`, its
    /// text alone): the `PlanError` stays in the chain, and the line is its text once.
    #[test]
    fn a_planner_error_keeps_its_type_in_the_chain() {
        let key = GridKey::new(0, 0, 0);
        let err = widest(&Broken, (key, key)).unwrap_err();
        let planner = err
            .chain()
            .find_map(|c| c.downcast_ref::<PlanError>())
            .expect("the PlanError itself is in the chain");
        assert!(planner.to_string().contains("dexterity 2"), "{planner}");
        assert_eq!(crate::message::error_line(&err), planner.to_string());
    }
}
