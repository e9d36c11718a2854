//! `plan` and `compare`.

use super::args::{output_path, parse_numbers};
use anyhow::{Result, anyhow, bail};
use clap::ValueEnum;
use dexspace::dexterity::DexterityMap;
use dexspace::grid::GridKey;
use dexspace::io::{mapfile, plan_csv};
use dexspace::math::euler_zyx;
use dexspace::planner::{
    self, AttitudeConstrained, CostModel, DEFAULT_K, DEFAULT_LAMBDA, DexteritySpace, Endpoint, EndpointError, Plan,
    QIn, SearchKind, SearchOptions, SearchResult, Snapped,
};
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum CostArg {
    /// Plain A*: shortest path, dexterity ignored.
    Plain,
    /// Reading A of Eq. 7: cubes with D < k forbidden, λ/D otherwise (default).
    PaperA,
    /// Reading B of Eq. 7: λ if D ≥ k, λ/D otherwise.
    PaperB,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum QInArg {
    /// Q accumulated in the path cost (optimal A*).
    Cost,
    /// Q only in the priority (the paper's literal Eq. 6).
    Priority,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum SearchArg {
    /// A* search.
    Astar,
    /// The paper's STEP 1–3 greedy walk.
    Greedy,
}

/// The dexterity threshold on the command line: a number in (0, 1) or `auto`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum KArg {
    /// Derived from the map: [`planner::auto_k`].
    Auto,
    /// A fixed threshold.
    Value(f64),
}

fn parse_k(text: &str) -> std::result::Result<KArg, String> {
    if text == "auto" {
        return Ok(KArg::Auto);
    }
    text.parse::<f64>()
        .map(KArg::Value)
        .map_err(|_| format!("`{text}` is neither `auto` nor a number"))
}

/// Planner settings on the command line.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct PlannerArgs {
    /// Cost model.
    #[arg(long, value_enum, default_value = "paper-a")]
    pub(crate) cost: CostArg,
    /// Search coefficient λ of the dexterity (voxel lengths).
    #[arg(long, default_value_t = DEFAULT_LAMBDA)]
    pub(crate) lambda: f64,
    /// Dexterity threshold k in (0, 1), or `auto` (the default; `demo`: 0.25, the paper's).
    /// It forbids only the cubes between start and goal, which are exempt. `auto` is the
    /// paper's k = 0.25 when that connects start and goal, otherwise the largest k that
    /// does (the widest path's bottleneck), so a path is found whenever one exists
    /// through cubes with D > 0.
    #[arg(long, value_parser = parse_k, value_name = "K|auto")]
    pub(crate) k: Option<KArg>,
    /// Where Q enters the search.
    #[arg(long, value_enum, default_value = "cost")]
    pub(crate) q_in: QInArg,
    /// Search algorithm.
    #[arg(long, value_enum, default_value = "astar")]
    pub(crate) search: SearchArg,
}

impl PlannerArgs {
    /// The options with threshold `k` (validated).
    pub(crate) fn options_with_k(&self, k: f64) -> Result<SearchOptions> {
        let cost = self.cost_model(self.cost).with_k(k);
        cost.validate().map_err(|e| anyhow!("--lambda/--k: {e}"))?;
        Ok(SearchOptions {
            cost,
            q_in: match self.q_in {
                QInArg::Cost => QIn::Cost,
                QInArg::Priority => QIn::Priority,
            },
            search: match self.search {
                SearchArg::Astar => SearchKind::AStar,
                SearchArg::Greedy => SearchKind::Greedy,
            },
            greedy_step_limit: None,
        })
    }

    /// The options with a fixed k: `--k` or `default_k` when not given; `--k auto` is
    /// refused (for commands without a start and goal to derive it from).
    pub(crate) fn fixed_options(&self, default_k: f64) -> Result<SearchOptions> {
        match self.k {
            None => self.options_with_k(default_k),
            Some(KArg::Value(k)) => self.options_with_k(k),
            Some(KArg::Auto) => bail!("--k auto: this command needs a fixed threshold; give a number in (0, 1)"),
        }
    }

    /// Whether every planner option is at its default.
    pub(crate) fn is_default(&self) -> bool {
        self.cost == CostArg::PaperA
            && self.lambda == DEFAULT_LAMBDA
            && matches!(self.k, None | Some(KArg::Auto))
            && self.q_in == QInArg::Cost
            && self.search == SearchArg::Astar
    }

    pub(crate) fn cost_model(&self, c: CostArg) -> CostModel {
        let k = match self.k {
            Some(KArg::Value(k)) => k,
            None | Some(KArg::Auto) => DEFAULT_K,
        };
        match c {
            CostArg::Plain => CostModel::Plain,
            CostArg::PaperA => CostModel::PaperA { lambda: self.lambda, k },
            CostArg::PaperB => CostModel::PaperB { lambda: self.lambda, k },
        }
    }
}

/// Finds `alpha,beta,gamma` (deg) in the map's attitude set (within 1e-6 rad).
pub(crate) fn attitude_index(map: &DexterityMap, text: &str) -> Result<usize> {
    let [a, b, g] = parse_numbers::<3>(text, "--attitude")?;
    let set = map.attitudes();
    let r = euler_zyx(a.to_radians(), b.to_radians(), g.to_radians());
    let (i, angle) = set.nearest(&r);
    if angle > 1e-6 {
        let near = set
            .euler(i)
            .map(|(x, y, z)| format!(" ({:.1}, {:.1}, {:.1})", x.to_degrees(), y.to_degrees(), z.to_degrees()));
        bail!(
            "--attitude `{text}` is not in the map's attitude set `{}`: the nearest attitude{} is {:.2}° away",
            map.header().attitudes,
            near.unwrap_or_default(),
            angle.to_degrees()
        );
    }
    Ok(i)
}

pub(crate) fn plan_json(plan: &Plan) -> serde_json::Value {
    let m = plan.metrics();
    json!({
        "length": m.length,
        "nodes": m.nodes,
        "mean_dexterity": m.mean_dexterity,
        "min_dexterity": m.min_dexterity,
        "cost": m.cost,
        "expanded": m.expanded,
        "path": plan.points.iter().zip(&plan.dexterity).map(|(p, d)| [p[0], p[1], p[2], *d]).collect::<Vec<_>>(),
    })
}

pub(crate) fn write_plan_csv(path: &std::path::Path, plan: &Plan) -> Result<()> {
    Ok(plan_csv::write(path, plan)?)
}

/// Runs one search over the map (optionally attitude-constrained), options fixed.
pub(crate) fn run_search(
    map: &DexterityMap,
    attitude: Option<usize>,
    start: [f64; 3],
    goal: [f64; 3],
    options: &SearchOptions,
) -> Result<SearchResult> {
    let space = space_of(map, attitude)?;
    planner::plan_points(space.as_dyn(), start, goal, options).map_err(|e| anyhow!("{e}"))
}

/// The space a plan runs over: the map, or the map holding one attitude.
pub(crate) enum Space<'a> {
    Map(&'a DexterityMap),
    Held(AttitudeConstrained<'a>),
}

impl Space<'_> {
    pub(crate) fn as_dyn(&self) -> &dyn DexteritySpace {
        match self {
            Space::Map(m) => *m,
            Space::Held(h) => h,
        }
    }
}

pub(crate) fn space_of(map: &DexterityMap, attitude: Option<usize>) -> Result<Space<'_>> {
    Ok(match attitude {
        Some(a) => Space::Held(
            AttitudeConstrained::new(map, a).ok_or_else(|| anyhow!("attitude index {a} is not in the map"))?,
        ),
        None => Space::Map(map),
    })
}

fn point_text(p: [f64; 3]) -> String {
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
    let result = planner::plan(space, s, g, &options).map_err(|e| anyhow!("{e}"))?;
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
                Some((_, EndpointError::NonFinite { .. })) | None => bail!("{e}"),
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
        (KArg::Auto, cost) => planner::auto_k(space, s, g)
            .map_err(|e| anyhow!("{e}"))?
            .map(|k| SearchOptions {
                cost: cost.with_k(k),
                ..base
            }),
    })
}

/// The largest k that connects start and goal (widest path), if any path does.
fn widest(space: &dyn DexteritySpace, (s, g): (GridKey, GridKey)) -> Result<Option<f64>> {
    planner::widest_k(space, s, g).map_err(|e| anyhow!("{e}"))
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

fn snap_lines(snapped: &[Snapped]) {
    for s in snapped {
        outln!(
            "{} {} moved to cube {} centred at {} ({:.3} m away) by --snap",
            s.role,
            point_text(s.requested),
            s.key,
            point_text(s.centre),
            s.moved.unwrap_or(0.0)
        );
    }
}

/// Reports a "no" result (stdout JSON or stderr line) and gives exit code 1.
fn report_no(no: &NoPlan, json: bool, constraint: &str) -> Result<ExitCode> {
    if json {
        outln!("{}", serde_json::to_string(no)?);
    } else {
        snap_lines(&no.snapped);
    }
    eprintln!("dexspace: {}{constraint}", no.message);
    Ok(ExitCode::from(1))
}

/// A map and the start and goal points planned between.
#[derive(Debug, clap::Args)]
pub(crate) struct EndpointArgs {
    /// Map file (.dexmap).
    #[arg(long)]
    map: PathBuf,
    /// Start point `x,y,z` (m).
    #[arg(long, allow_hyphen_values = true)]
    start: String,
    /// Goal point `x,y,z` (m).
    #[arg(long, allow_hyphen_values = true)]
    goal: String,
    /// Move a start or goal outside the workspace (or in a cube that cannot be used) to
    /// the nearest usable cube, and report the move. Without it that is a "no" result.
    #[arg(long)]
    snap: bool,
}

impl EndpointArgs {
    /// Loads the map and parses the two points.
    pub(crate) fn load(&self) -> Result<(DexterityMap, [f64; 3], [f64; 3])> {
        let map = mapfile::load(&self.map)?;
        let start = parse_numbers::<3>(&self.start, "--start")?;
        let goal = parse_numbers::<3>(&self.goal, "--goal")?;
        Ok((map, start, goal))
    }
}

/// `--plot DIR` of `plan` and `compare`.
#[derive(Debug, clap::Args)]
pub(crate) struct PlotArgs {
    /// Draw Figs. 10–11 into this directory (created if missing): the paths coloured by D
    /// (in their plane when they lie in one, else in 3D) and D along them, named
    /// `<map stem>_plan_fig10_paths.png` (`_compare_` for compare) and
    /// `…_fig11_dexterity_along_paths.png` (default: none, no figures).
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    #[command(flatten)]
    colour: super::figures::ColourArg,
}

impl PlotArgs {
    /// Creates the folder before any work, as `demo` does.
    fn prepare(&self) -> Result<()> {
        match &self.plot {
            Some(dir) => super::figures::create_dir(dir, "--plot"),
            None => Ok(()),
        }
    }

    /// Draws `plans` when --plot is given; the files written.
    fn draw(
        &self,
        map: &DexterityMap,
        endpoints: &EndpointArgs,
        command: &str,
        plans: &[super::figures::LabelledPlan],
        ends: ([f64; 3], [f64; 3]),
    ) -> Result<Vec<PathBuf>> {
        let Some(dir) = &self.plot else {
            return Ok(Vec::new());
        };
        let stem = super::figures::stem_of(&endpoints.map);
        super::figures::plan_figures(dir, map, &stem, command, plans, ends, self.colour.range)
    }
}

/// Label and colour of a plan in the figures: plain A* as in the demo's Fig. 10, the
/// improved planner in the second palette colour.
fn labelled<'a>(planned: &'a Planned, label: &'a str) -> super::figures::LabelledPlan<'a> {
    let index = usize::from(planned.options.cost != CostModel::Plain);
    super::figures::LabelledPlan {
        label,
        plan: &planned.plan,
        color: dexspace::report::colormap::palette(index),
    }
}

fn figure_lines(figures: &[PathBuf]) {
    for f in figures {
        outln!("wrote {}", f.display());
    }
}

#[derive(Debug, clap::Args)]
pub(crate) struct PlanCmd {
    #[command(flatten)]
    endpoints: EndpointArgs,
    #[command(flatten)]
    planner: PlannerArgs,
    /// Plan only through cubes where this attitude `alpha,beta,gamma` (deg, Z-Y-X) was
    /// reached (start and goal included) (default: none, any attitude).
    #[arg(long, allow_hyphen_values = true)]
    attitude: Option<String>,
    /// Write the path as CSV (x,y,z,D) or .npy (default: none, not written).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    plot: PlotArgs,
    /// Print JSON: {"length","nodes","mean_dexterity","min_dexterity","k","snapped","figures","path":[[x,y,z,D],…]};
    /// a "no" result prints {"outcome","message","widest_k","suggestion",…}.
    #[arg(long)]
    json: bool,
}

fn planned_json(p: &Planned) -> Result<serde_json::Value> {
    let mut v = plan_json(&p.plan);
    v["cost_model"] = json!(p.options.cost.to_string());
    v["k"] = json!(p.options.cost.k());
    v["k_auto"] = json!(p.auto_k);
    v["snapped"] = serde_json::to_value(&p.snapped)?;
    Ok(v)
}

impl PlanCmd {
    pub(crate) fn run(self) -> Result<ExitCode> {
        let (map, start, goal) = self.endpoints.load()?;
        let attitude = self.attitude.as_deref().map(|a| attitude_index(&map, a)).transpose()?;
        if let Some(o) = &self.out {
            output_path(o, "--out")?;
        }
        self.plot.prepare()?;
        let constraint = self
            .attitude
            .as_ref()
            .map(|a| format!(" (holding attitude {a})"))
            .unwrap_or_default();
        let space = space_of(&map, attitude)?;
        let planned = match plan_between(
            space.as_dyn(),
            start,
            goal,
            &self.planner,
            KArg::Auto,
            Some(self.endpoints.snap),
        )? {
            Ok(p) => p,
            Err(no) => return report_no(&no, self.json, &constraint),
        };
        let plan = &planned.plan;
        if let Some(o) = &self.out {
            write_plan_csv(o, plan)?;
        }
        let label = if planned.options.cost == CostModel::Plain {
            "plain A*"
        } else {
            "improved A*"
        };
        let figures = self.plot.draw(
            &map,
            &self.endpoints,
            "plan",
            &[labelled(&planned, label)],
            (start, goal),
        )?;
        if self.json {
            let mut v = planned_json(&planned)?;
            v["figures"] = json!(figures);
            outln!("{v}");
        } else {
            snap_lines(&planned.snapped);
            let m = plan.metrics();
            let auto = if planned.auto_k { " (k auto)" } else { "" };
            outln!("{} plan{auto}{constraint}:", planned.options.cost);
            outln!(
                "length {:.3} m, {} cubes, mean D {:.4}, min D {:.4}, cost {:.3}, {} cubes expanded",
                m.length,
                m.nodes,
                m.mean_dexterity,
                m.min_dexterity,
                m.cost,
                m.expanded
            );
            for (p, d) in plan.points.iter().zip(&plan.dexterity) {
                outln!("  ({:>6.2}, {:>6.2}, {:>6.2})  D = {:.3}", p[0], p[1], p[2], d);
            }
            if let Some(o) = &self.out {
                outln!("wrote {}", o.display());
            }
            figure_lines(&figures);
        }
        Ok(ExitCode::SUCCESS)
    }
}

#[derive(Debug, clap::Args)]
pub(crate) struct CompareCmd {
    #[command(flatten)]
    endpoints: EndpointArgs,
    #[command(flatten)]
    planner: PlannerArgs,
    #[command(flatten)]
    plot: PlotArgs,
    /// Print JSON: {"plain","improved","cost_model","figures",…}; "improved" is a "no" result
    /// ({"outcome","message","widest_k",…}) when the improved planner finds no path.
    #[arg(long)]
    json: bool,
}

impl CompareCmd {
    pub(crate) fn run(self) -> Result<ExitCode> {
        let (map, start, goal) = self.endpoints.load()?;
        if self.planner.cost == CostArg::Plain {
            bail!("--cost plain: compare runs plain A* against an improved cost model; choose paper-a or paper-b");
        }
        self.plot.prepare()?;
        let snap = Some(self.endpoints.snap);
        let plain_args = PlannerArgs {
            cost: CostArg::Plain,
            q_in: QInArg::Cost,
            search: SearchArg::Astar,
            ..self.planner.clone()
        };
        let plain = match plan_between(&map, start, goal, &plain_args, KArg::Auto, snap)? {
            Ok(p) => p,
            Err(no) => return report_no(&no, self.json, " (plain A*)"),
        };
        let improved = plan_between(&map, start, goal, &self.planner, KArg::Auto, snap)?;
        let p = &plain.plan;
        let mut plans = vec![labelled(&plain, "plain A*")];
        if let Ok(i) = &improved {
            plans.insert(0, labelled(i, "improved A*"));
        }
        let figures = self
            .plot
            .draw(&map, &self.endpoints, "compare", &plans, (start, goal))?;
        if self.json {
            let mut v = json!({"plain": planned_json(&plain)?, "figures": figures});
            match &improved {
                Ok(i) => {
                    let c = planner::compare(p, &i.plan);
                    v["improved"] = planned_json(i)?;
                    v["cost_model"] = json!(i.options.cost.to_string());
                    v["length_change_pct"] = json!(c.length_change_pct);
                    v["mean_dexterity_change_pct"] = json!(c.mean_dexterity_change_pct);
                    v["min_dexterity_change_pct"] = json!(c.min_dexterity_change_pct);
                }
                Err(no) => v["improved"] = serde_json::to_value(no)?,
            }
            outln!("{v}");
        } else {
            snap_lines(&plain.snapped);
            outln!(
                "{:<10} {:>10} {:>6} {:>8} {:>8}",
                "",
                "length m",
                "cubes",
                "mean D",
                "min D"
            );
            let row = |name: &str, m: planner::PlanMetrics| {
                outln!(
                    "{name:<10} {:>10.3} {:>6} {:>8.4} {:>8.4}",
                    m.length,
                    m.nodes,
                    m.mean_dexterity,
                    m.min_dexterity
                );
            };
            row("plain", p.metrics());
            match &improved {
                Ok(i) => {
                    row("improved", i.plan.metrics());
                    let c = planner::compare(p, &i.plan);
                    let pct = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:+.1} %"));
                    let auto = if i.auto_k { ", k auto" } else { "" };
                    outln!(
                        "improved ({}{auto}): length {}, mean D {}, min D {}",
                        i.options.cost,
                        pct(c.length_change_pct),
                        pct(c.mean_dexterity_change_pct),
                        pct(c.min_dexterity_change_pct)
                    );
                }
                Err(_) => outln!("{:<10} no path", "improved"),
            }
            figure_lines(&figures);
        }
        match improved {
            Ok(_) => Ok(ExitCode::SUCCESS),
            Err(no) => {
                eprintln!("dexspace: improved: {}", no.message);
                Ok(ExitCode::from(1))
            }
        }
    }
}
